#include "guidance/perception/lines.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace guidance::perception {

std::string LineOptions::Validate() const {
  if (!(canny_low > 0 && canny_high >= canny_low)) return "canny thresholds: need 0 < low <= high";
  if (!(split_tolerance_px > 0)) return "split_tolerance_px: must be > 0";
  if (min_points < 3) return "min_points: must be >= 3";
  if (!(min_length_px >= 2)) return "min_length_px: must be >= 2";
  if (!(merge_angle_rad >= 0 && merge_angle_rad < 0.5)) return "merge_angle_rad: must be in [0, 0.5)";
  if (!(merge_offset_px >= 0 && merge_gap_px >= 0 && merge_rms_px > 0)) return "merge limits: must be >= 0";
  return {};
}

void LineMoments::Add(const Eigen::Vector2d& p) {
  n += 1;
  sx += p.x();
  sy += p.y();
  sxx += p.x() * p.x();
  sxy += p.x() * p.y();
  syy += p.y() * p.y();
}

void LineMoments::Add(const LineMoments& m) {
  n += m.n;
  sx += m.sx;
  sy += m.sy;
  sxx += m.sxx;
  sxy += m.sxy;
  syy += m.syy;
}

Eigen::Vector2d LineMoments::Direction(double* rms) const {
  // Principal axis of the scatter matrix: the total least-squares line.
  const double mx = sx / n, my = sy / n;
  const double cxx = sxx / n - mx * mx, cxy = sxy / n - mx * my, cyy = syy / n - my * my;
  const double theta = 0.5 * std::atan2(2 * cxy, cxx - cyy);
  const Eigen::Vector2d d(std::cos(theta), std::sin(theta));
  if (rms) {
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double lmin = 0.5 * tr - std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
    *rms = std::sqrt(std::max(0.0, lmin));
  }
  return d;
}

Eigen::Vector3d Segment::Line() const {
  const Eigen::Vector2d d = Dir();
  const Eigen::Vector2d nrm(-d.y(), d.x());
  return {nrm.x(), nrm.y(), -nrm.dot(0.5 * (a + b))};
}

double Segment::DistanceToLine(const Eigen::Vector2d& p) const {
  const Eigen::Vector3d l = Line();
  return std::abs(l.x() * p.x() + l.y() * p.y() + l.z());
}

namespace {

// 8-neighbourhood, clockwise from east (image v down).
constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

inline float Mag(const cv::Mat& dx, const cv::Mat& dy, int x, int y) {
  const float gx = dx.at<short>(y, x), gy = dy.at<short>(y, x);
  return std::sqrt(gx * gx + gy * gy);
}

// Parabolic fit of the gradient magnitude across the edge along the 8-neighbour direction closest to
// the gradient: the magnitude of a straight blurred step peaks on the edge along any crossing line.
Eigen::Vector2d SubPixel(const cv::Mat& dx, const cv::Mat& dy, int x, int y) {
  const float gx = dx.at<short>(y, x), gy = dy.at<short>(y, x);
  const float ax = std::abs(gx), ay = std::abs(gy);
  int sx, sy;
  if (ay < 0.4142f * ax) {
    sx = 1, sy = 0;
  } else if (ax < 0.4142f * ay) {
    sx = 0, sy = 1;
  } else {
    sx = 1, sy = (gx * gy > 0) ? 1 : -1;
  }
  const float m0 = std::sqrt(gx * gx + gy * gy);
  const float mm = Mag(dx, dy, x - sx, y - sy), mp = Mag(dx, dy, x + sx, y + sy);
  const float den = mm - 2 * m0 + mp;
  double off = 0.0;
  if (den < 0) off = std::clamp(0.5 * (mm - mp) / den, -0.5, 0.5);
  return {x + off * sx, y + off * sy};
}

struct Piece {
  int i0, i1;  // inclusive index range into the contour
};

void Split(const std::vector<Eigen::Vector2d>& p, int i0, int i1, double tol, std::vector<Piece>& out) {
  // Iterative Douglas-Peucker: split where the contour strays farthest from the chord.
  std::vector<Piece> stack{{i0, i1}};
  while (!stack.empty()) {
    const Piece r = stack.back();
    stack.pop_back();
    const Eigen::Vector2d a = p[r.i0], b = p[r.i1];
    Eigen::Vector2d d = b - a;
    const double len = d.norm();
    int imax = -1;
    double dmax = 0;
    if (len > 1e-9) {
      d /= len;
      for (int i = r.i0 + 1; i < r.i1; ++i) {
        const Eigen::Vector2d q = p[i] - a;
        const double dist = std::abs(q.x() * d.y() - q.y() * d.x());
        if (dist > dmax) dmax = dist, imax = i;
      }
    } else if (r.i1 - r.i0 >= 2) {
      imax = (r.i0 + r.i1) / 2, dmax = 2 * tol;  // closed loop: split in the middle
    }
    if (dmax > tol && imax > r.i0 && imax < r.i1) {
      stack.push_back({imax, r.i1});  // right half processed after the left one
      stack.push_back({r.i0, imax});
    } else {
      out.push_back(r);
    }
  }
}

LineMoments Moments(const std::vector<Eigen::Vector2d>& p, int i0, int i1) {
  LineMoments m;
  for (int i = i0; i <= i1; ++i) m.Add(p[i]);
  return m;
}

Segment FromMoments(const LineMoments& m, const Eigen::Vector2d& first, const Eigen::Vector2d& last) {
  Segment s;
  s.moments = m;
  Eigen::Vector2d d = m.Direction(&s.rms);
  if (d.dot(last - first) < 0) d = -d;
  const Eigen::Vector2d c = m.Centroid();
  s.a = c + d * d.dot(first - c);
  s.b = c + d * d.dot(last - c);
  return s;
}

double DistToLine(const Eigen::Vector2d& c, const Eigen::Vector2d& d, const Eigen::Vector2d& p) {
  const Eigen::Vector2d q = p - c;
  return std::abs(q.x() * d.y() - q.y() * d.x());
}

// Fits one piece, dropping end points that bend away from the line (rounded corners).
bool FitPiece(const std::vector<Eigen::Vector2d>& p, Piece r, const LineOptions& o, Segment& out) {
  constexpr int kMaxTrim = 3;
  constexpr double kTrimPx = 0.6;
  for (int pass = 0; pass < 2; ++pass) {
    if (r.i1 - r.i0 + 1 < o.min_points) return false;
    const LineMoments m = Moments(p, r.i0, r.i1);
    const Eigen::Vector2d d = m.Direction(), c = m.Centroid();
    if (pass == 1) break;
    int t0 = 0, t1 = 0;
    while (t0 < kMaxTrim && DistToLine(c, d, p[r.i0 + t0]) > kTrimPx) ++t0;
    while (t1 < kMaxTrim && DistToLine(c, d, p[r.i1 - t1]) > kTrimPx) ++t1;
    if (t0 == 0 && t1 == 0) break;
    r.i0 += t0;
    r.i1 -= t1;
  }
  if (r.i1 - r.i0 + 1 < o.min_points) return false;
  out = FromMoments(Moments(p, r.i0, r.i1), p[r.i0], p[r.i1]);
  return true;
}

double Angle(const Segment& s) {
  double a = std::atan2(s.b.y() - s.a.y(), s.b.x() - s.a.x());
  if (a < 0) a += std::numbers::pi;
  if (a >= std::numbers::pi) a -= std::numbers::pi;
  return a;
}

// Joins two segments when they lie on one line with a small gap; returns false otherwise.
bool TryMerge(const Segment& s, const Segment& t, const LineOptions& o, Segment& out) {
  const Eigen::Vector2d ds = s.Dir();
  Eigen::Vector2d dt = t.Dir();
  if (ds.dot(dt) < 0) dt = -dt;
  if (std::abs(ds.x() * dt.y() - ds.y() * dt.x()) > std::sin(o.merge_angle_rad)) return false;
  if (s.DistanceToLine(t.a) > o.merge_offset_px || s.DistanceToLine(t.b) > o.merge_offset_px ||
      t.DistanceToLine(s.a) > o.merge_offset_px || t.DistanceToLine(s.b) > o.merge_offset_px)
    return false;
  const double s0 = 0.0, s1 = s.Length();
  double t0 = ds.dot(t.a - s.a), t1 = ds.dot(t.b - s.a);
  if (t0 > t1) std::swap(t0, t1);
  const double gap = std::max(t0 - s1, s0 - t1);
  if (gap > o.merge_gap_px) return false;  // overlapping pieces within merge_offset_px are one edge traced twice
  LineMoments m = s.moments;
  m.Add(t.moments);
  double rms = 0;
  Eigen::Vector2d d = m.Direction(&rms);
  if (rms > o.merge_rms_px) return false;
  if (d.dot(ds) < 0) d = -d;
  const Eigen::Vector2d c = m.Centroid();
  double lo = 1e18, hi = -1e18;
  for (const Eigen::Vector2d& q : {s.a, s.b, t.a, t.b}) {
    const double k = d.dot(q - c);
    lo = std::min(lo, k), hi = std::max(hi, k);
  }
  out.moments = m;
  out.rms = rms;
  out.a = c + lo * d;
  out.b = c + hi * d;
  return true;
}

}  // namespace

std::vector<EdgeContour> ExtractContours(const cv::Mat& gray, const LineOptions& o, cv::Mat* dx_out,
                                         cv::Mat* dy_out) {
  if (gray.empty() || gray.type() != CV_8UC1) throw std::invalid_argument("ExtractLines: need a non-empty CV_8UC1 image");
  if (const std::string e = o.Validate(); !e.empty()) throw std::invalid_argument("LineOptions." + e);
  cv::Mat dx, dy, edges;
  cv::Sobel(gray, dx, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Sobel(gray, dy, CV_16S, 0, 1, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Canny(dx, dy, edges, o.canny_low, o.canny_high, true);
  const int W = gray.cols, H = gray.rows;
  // Keep a one-pixel frame free so that neighbours and the sub-pixel fit never leave the image.
  edges.row(0).setTo(0);
  edges.row(H - 1).setTo(0);
  edges.col(0).setTo(0);
  edges.col(W - 1).setTo(0);

  std::vector<EdgeContour> contours;
  std::vector<cv::Point> fwd, bwd;
  cv::Point start;
  auto walk = [&](cv::Point p, int dir, std::vector<cv::Point>& out) {
    for (;;) {
      int next = -1;
      if (dir < 0) {
        for (int k = 0; k < 8 && next < 0; ++k)
          if (edges.at<uchar>(p.y + kDy[k], p.x + kDx[k])) next = k;
      } else {
        // Prefer going straight on, then gentle turns.
        static constexpr int kTurn[7] = {0, 1, -1, 2, -2, 3, -3};
        for (int t : kTurn) {
          const int k = (dir + t + 8) & 7;
          if (edges.at<uchar>(p.y + kDy[k], p.x + kDx[k])) {
            next = k;
            break;
          }
        }
      }
      if (next < 0) return;
      const cv::Point prev = p;
      p = {p.x + kDx[next], p.y + kDy[next]};
      edges.at<uchar>(p.y, p.x) = 0;
      // The other edge pixels around the one just left are redundant (4-connected staircase steps) or
      // the roots of branches: clearing them keeps the walk from doubling back along the same edge.
      if (!(prev == start)) {
        for (int k = 0; k < 8; ++k) edges.at<uchar>(prev.y + kDy[k], prev.x + kDx[k]) = 0;
      }
      out.push_back(p);
      dir = next;
    }
  };
  for (int y = 1; y < H - 1; ++y) {
    const uchar* row = edges.ptr<uchar>(y);
    for (int x = 1; x < W - 1; ++x) {
      if (!row[x]) continue;
      edges.at<uchar>(y, x) = 0;
      start = {x, y};
      fwd.clear();
      bwd.clear();
      walk({x, y}, -1, fwd);
      walk({x, y}, -1, bwd);
      if (static_cast<int>(fwd.size() + bwd.size()) + 1 < o.min_points) continue;
      EdgeContour c;
      c.points.reserve(fwd.size() + bwd.size() + 1);
      auto add = [&](const cv::Point& q) {
        c.points.push_back(o.subpixel ? SubPixel(dx, dy, q.x, q.y) : Eigen::Vector2d(q.x, q.y));
      };
      for (auto it = bwd.rbegin(); it != bwd.rend(); ++it) add(*it);
      add({x, y});
      for (const auto& q : fwd) add(q);
      contours.push_back(std::move(c));
    }
  }
  if (dx_out) *dx_out = dx;
  if (dy_out) *dy_out = dy;
  return contours;
}

Segments SegmentContours(const std::vector<EdgeContour>& contours, const LineOptions& o) {
  Segments segs;
  std::vector<Piece> pieces;
  for (const auto& c : contours) {
    const auto& p = c.points;
    pieces.clear();
    Split(p, 0, static_cast<int>(p.size()) - 1, o.split_tolerance_px, pieces);
    // Merge step of split-and-merge: neighbouring pieces of one contour that fit one line.
    Segments local;
    for (const Piece& r : pieces) {
      Segment s;
      if (!FitPiece(p, r, o, s)) continue;
      Segment merged;
      if (!local.empty() && TryMerge(local.back(), s, o, merged)) {
        local.back() = merged;
      } else {
        local.push_back(s);
      }
    }
    for (auto& s : local)
      if (s.Length() >= o.min_length_px) segs.push_back(s);
  }
  // Merge collinear segments of different contours (lines broken at junctions or by noise),
  // comparing only neighbours in angle.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> idx(segs.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::vector<double> ang(segs.size());
    for (size_t i = 0; i < segs.size(); ++i) ang[i] = Angle(segs[i]);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return ang[a] < ang[b]; });
    std::vector<char> dead(segs.size(), 0);
    bool any = false;
    const size_t n = idx.size();
    for (size_t ii = 0; ii < n; ++ii) {
      const int i = idx[ii];
      if (dead[i]) continue;
      for (size_t step = 1; step < n; ++step) {
        const int j = idx[(ii + step) % n];
        double da = ang[j] - ang[i];
        if (da < 0) da += std::numbers::pi;
        if (da > o.merge_angle_rad) break;
        if (dead[j] || j == i) continue;
        Segment m;
        if (TryMerge(segs[i], segs[j], o, m)) {
          segs[i] = m;
          dead[j] = 1;
          any = true;
        }
      }
    }
    if (!any) break;
    Segments kept;
    for (size_t i = 0; i < segs.size(); ++i)
      if (!dead[i]) kept.push_back(segs[i]);
    segs.swap(kept);
  }
  return segs;
}

Segments ExtractLines(const cv::Mat& gray, const LineOptions& options) {
  return SegmentContours(ExtractContours(gray, options), options);
}

}  // namespace guidance::perception

namespace guidance::perception {

std::string CornerOptions::Validate() const {
  if (!(max_gap_px > 0)) return "max_gap_px: must be > 0";
  if (!(min_angle_rad > 0 && min_angle_rad < 1.5)) return "min_angle_rad: must be in (0, 1.5)";
  return {};
}

std::vector<Corner> RefineCorners(Segments& segs, const CornerOptions& o) {
  struct End {
    double u;
    int seg, end;
  };
  std::vector<End> ends;
  ends.reserve(2 * segs.size());
  for (size_t i = 0; i < segs.size(); ++i) {
    ends.push_back({segs[i].a.x(), static_cast<int>(i), 0});
    ends.push_back({segs[i].b.x(), static_cast<int>(i), 1});
  }
  std::sort(ends.begin(), ends.end(), [](const End& a, const End& b) { return a.u < b.u; });
  auto pt = [&](int s, int e) -> Eigen::Vector2d& { return e == 0 ? segs[s].a : segs[s].b; };
  // Candidate pairs by a sweep over u, best (smallest gap) first, each endpoint used once.
  struct Cand {
    double gap;
    int i, j;
  };
  std::vector<Cand> cands;
  for (size_t i = 0; i < ends.size(); ++i) {
    for (size_t j = i + 1; j < ends.size() && ends[j].u - ends[i].u <= o.max_gap_px; ++j) {
      if (ends[i].seg == ends[j].seg) continue;
      const double gap = (pt(ends[i].seg, ends[i].end) - pt(ends[j].seg, ends[j].end)).norm();
      if (gap <= o.max_gap_px) cands.push_back({gap, static_cast<int>(i), static_cast<int>(j)});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.gap < b.gap; });
  std::vector<char> used(2 * segs.size(), 0);
  std::vector<Corner> corners;
  const double sin_min = std::sin(o.min_angle_rad);
  for (const Cand& c : cands) {
    const End &ei = ends[c.i], &ej = ends[c.j];
    if (used[2 * ei.seg + ei.end] || used[2 * ej.seg + ej.end]) continue;
    const Segment &s = segs[ei.seg], &t = segs[ej.seg];
    const Eigen::Vector2d ds = s.Dir(), dt = t.Dir();
    const double cr = ds.x() * dt.y() - ds.y() * dt.x();
    if (std::abs(cr) < sin_min) continue;
    // s.a + k ds = t.a + m dt
    const Eigen::Vector2d w = t.a - s.a;
    const double k = (w.x() * dt.y() - w.y() * dt.x()) / cr;
    const Eigen::Vector2d X = s.a + k * ds;
    Eigen::Vector2d& pi = pt(ei.seg, ei.end);
    Eigen::Vector2d& pj = pt(ej.seg, ej.end);
    if ((X - pi).norm() > o.max_gap_px || (X - pj).norm() > o.max_gap_px) continue;
    pi = X;
    pj = X;
    used[2 * ei.seg + ei.end] = used[2 * ej.seg + ej.end] = 1;
    corners.push_back({X, ei.seg, ei.end, ej.seg, ej.end});
  }
  return corners;
}

}  // namespace guidance::perception
