#include "guidance/perception/classify.h"

#include "guidance/perception/sample.h"
#include "guidance/perception/view.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace guidance::perception {

std::string ClassifyOptions::Validate() const {
  if (!(vertical_angle_rad > 0 && vertical_angle_rad < 0.5)) return "vertical_angle_rad: must be in (0, 0.5)";
  if (!(side_angle_rad >= 0 && side_angle_rad < 0.5)) return "side_angle_rad: must be in [0, 0.5)";
  if (!(parallel_angle_rad > 0 && parallel_angle_rad < 0.5)) return "parallel_angle_rad: must be in (0, 0.5)";
  if (!(rect_angle_rad > 0 && rect_angle_rad < 0.7)) return "rect_angle_rad: must be in (0, 0.7)";
  if (!(collinear_offset_m > 0)) return "collinear_offset_m: must be > 0";
  if (!(same_edge_px > 0)) return "same_edge_px: must be > 0";
  if (!(min_riser_px >= 0) || !std::isfinite(min_riser_px) || !(max_rise_error_m > 0))
    return "min_riser_px, max_rise_error_m: must be >= 0 (error > 0)";
  if (!(min_rise_m > 0 && min_depth_m > 0)) return "min_rise_m, min_depth_m: must be > 0";
  if (!(max_length_m > 0 && max_height_m > 0)) return "max_length_m, max_height_m: must be > 0";
  if (!(min_base_length_m >= 0)) return "min_base_length_m: must be >= 0";
  if (!(corner_piece_m >= 0) || !(corner_piece_px >= 0) || !(corner_share >= 0 && corner_share < 1))
    return "corner_piece_m, corner_piece_px, corner_share: must be >= 0 (share < 1)";
  if (!(unseen_depth_m >= 0)) return "unseen_depth_m: must be >= 0";
  if (!(unseen_gap_m > 0)) return "unseen_gap_m: must be > 0";
  if (!(unknown_height_m > 0)) return "unknown_height_m: must be > 0";
  if (!(max_range_m > 0)) return "max_range_m: must be > 0";
  if (!(unknown_sigma_m > 0)) return "unknown_sigma_m: must be > 0";
  if (!(min_footprint_m > 0 && max_footprint_m > min_footprint_m)) return "min_footprint_m, max_footprint_m: need 0 < min < max";
  if (!(min_object_side_m >= 0 && min_object_side_m < max_footprint_m)) return "min_object_side_m: must be in [0, max_footprint_m)";
  if (!(faint_step_gray > 0) || !std::isfinite(faint_step_gray)) return "faint_step_gray: must be > 0";
  if (!(faint_clear_px >= 0) || !std::isfinite(faint_clear_px)) return "faint_clear_px: must be >= 0";
  if (!(faint_min_face_px > 0) || !std::isfinite(faint_min_face_px)) return "faint_min_face_px: must be > 0";
  if (!(faint_max_obliquity_rad > 0 && faint_max_obliquity_rad < kPi / 2)) return "faint_max_obliquity_rad: must be in (0, pi/2)";
  if (!(pose_sigma_rad >= 0 && pixel_sigma >= 0)) return "pose_sigma_rad, pixel_sigma: must be >= 0";
  return {};
}

namespace {

struct FloorSeg {
  int seg;
  Eigen::Vector2d A, B;
  double len;
};

// One side of the base and the staircase profile found above it by alternating plane intersections.
struct Profile {
  Eigen::Vector2d d, nrm;  // along the side, and its horizontal normal pointing away from the camera
  double off = 0.0;        // nrm . p = off on the base line
  double lo = 0, hi = 0;   // extent of the base along d
  double base_len = 0.0;
  std::vector<double> t, z;  // profile corners: riser tops (t_k, z_k); t.back() = t_end when complete
  int edges = 0;           // clusters consumed after the base (a hidden riser below the base counts)
  bool complete = false;   // the last consumed edge closed the top (even count)
  bool interrupted = false;  // an edge above the last consumed one does not span its width: more above, unmeasured
  double ext_lo = 1e18, ext_hi = -1e18;  // extent along d of all consumed edges
  std::vector<EdgeUse> uses;
  double support = 0.0;    // px of segments explained
  int Steps() const { return static_cast<int>(z.size()); }
  double Height() const { return z.empty() ? 0.0 : z.back(); }
};

Eigen::Vector2d Mid(const Segment& s) { return 0.5 * (s.a + s.b); }

// Closest point of the ray through m to the vertical line through q (S_F): its height.
std::optional<Eigen::Vector3d> OnVertical(const View& v, const Eigen::Vector2d& m, const Eigen::Vector3d& q) {
  const Eigen::Vector3d r = v.Ray(m), e = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d w = v.c_F - q;
  const double a = r.dot(r), b = r.dot(e), c = e.dot(e), d = r.dot(w), f = e.dot(w);
  const double den = a * c - b * b;
  if (std::abs(den) < 1e-9) return std::nullopt;
  const double zl = (a * f - b * d) / den;  // parameter on the vertical line
  return Eigen::Vector3d(q.x(), q.y(), q.z() + zl);
}

// Seed 000, 3.C (E_i: the object's other edges inside G_i), for an edge the detector missed: the gray
// levels of the face plane above the base (off along nrm, extent lo..hi along d) at heights 0..z_top,
// averaged along the edge, and the height of their one clear step, if any. The outline's top was read
// on the face plane at z_top; camera above, it is the top face's far edge, and the step is the near one.
std::optional<double> FaintRiserTop(const View& view, const cv::Mat& gray, const Profile& P, double z_top,
                                    const ClassifyOptions& o) {
  if (gray.empty() || gray.type() != CV_8UC1 || !(z_top > 2 * o.min_rise_m)) return std::nullopt;
  const double mid = 0.5 * (P.lo + P.hi);
  const Eigen::Vector2d c = mid * P.d + P.off * P.nrm;
  // A face seen nearly edge-on (a box's side along the line of sight) is a sliver in the image, its
  // samples spilling onto the neighbouring faces: a step there is no edge of it.
  const Eigen::Vector2d to_face = (c - view.c_F.head<2>()).normalized();
  if (std::abs(to_face.dot(P.nrm)) < std::cos(o.faint_max_obliquity_rad)) return std::nullopt;
  const auto a = view.ProjectF({c.x(), c.y(), 0.0}), b = view.ProjectF({c.x(), c.y(), z_top});
  if (!a || !b) return std::nullopt;
  const double span_px = (*b - *a).norm();
  const int m = std::clamp(static_cast<int>(std::ceil(4.0 * span_px)), 8, 400);  // heights, 1/4 px apart
  constexpr int kAlong = 32;
  std::vector<double> g(m + 1, 0.0);
  std::vector<int> n(m + 1, 0);
  for (int i = 0; i < kAlong; ++i) {
    const double s = P.lo + (P.hi - P.lo) * (0.15 + 0.7 * (i + 0.5) / kAlong);  // corners are rounded
    const Eigen::Vector2d q = s * P.d + P.off * P.nrm;
    for (int j = 0; j <= m; ++j) {
      const auto px = view.ProjectF({q.x(), q.y(), z_top * j / m});
      if (!px || px->x() < 0 || px->y() < 0 || px->x() > gray.cols - 2 || px->y() > gray.rows - 2) continue;
      g[j] += Bilinear(gray, px->x(), px->y());
      ++n[j];
    }
  }
  for (int j = 0; j <= m; ++j) {
    if (n[j] < kAlong / 2) return std::nullopt;  // most of the face out of the image
    g[j] /= n[j];
  }
  // The step: the largest change across a 2 px window, faint_clear_px clear of the outline's blurred
  // edges, with a flat face on each side of it (one face each, not a shading gradient, nor the blur of
  // a neighbour's edge reaching in): no gray there strays from its face's mean by a third of the step.
  const double per_px = m / span_px;
  const int w = std::max(1, static_cast<int>(std::lround(per_px)));
  const int clear = static_cast<int>(std::ceil(o.faint_clear_px * per_px));
  auto mean = [&](int j0, int j1) {
    double acc = 0;
    for (int j = j0; j <= j1; ++j) acc += g[j];
    return acc / (j1 - j0 + 1);
  };
  int best = -1;
  double best_step = 0;
  for (int j = clear + 3 * w; j <= m - clear - 3 * w; ++j) {
    const double step = g[j + w] - g[j - w];
    if (std::abs(step) > std::abs(best_step)) best_step = step, best = j;
  }
  if (best < 0 || std::abs(best_step) < o.faint_step_gray) return std::nullopt;
  const int b1 = best - 2 * w, a0 = best + 2 * w;
  const int face = static_cast<int>(std::ceil(o.faint_min_face_px * per_px));
  if (b1 - clear < face || m - clear - a0 < face) return std::nullopt;  // a face too thin to tell from a blur
  const double below = mean(clear, b1), above = mean(a0, m - clear), contrast = std::abs(above - below);
  if (contrast < o.faint_step_gray) return std::nullopt;
  for (int j = clear; j <= m - clear; ++j)
    if ((j <= b1 && std::abs(g[j] - below) > contrast / 3) || (j >= a0 && std::abs(g[j] - above) > contrast / 3))
      return std::nullopt;
  const double h = z_top * best / m;
  if (h < o.min_rise_m || h > z_top - o.min_rise_m) return std::nullopt;
  return h;
}

// base_z > 0: the base pieces lie on the plane at that height, the top of a riser whose foot is below
// the image (SceneObject::base_hidden); the profile starts with that riser.
// gray (may be empty): the image, for a riser's top edge the detector missed (FaintRiserTop).
Profile BuildProfile(const View& view, const Segments& S, const std::vector<FloorSeg>& base, const std::vector<int>& edges,
                     const ClassifyOptions& o, const std::vector<char>& vertical, double base_z, const cv::Mat& gray) {
  Profile P;
  // Direction from the longest piece, extent from all pieces.
  const FloorSeg* longest = &base.front();
  for (const auto& b : base)
    if (b.len > longest->len) longest = &b;
  P.d = (longest->B - longest->A).normalized();
  P.nrm = Eigen::Vector2d(-P.d.y(), P.d.x());
  if (P.nrm.dot(longest->A - view.c_F.head<2>()) < 0) P.nrm = -P.nrm;
  double offs = 0, lens = 0;
  P.lo = 1e18, P.hi = -1e18;
  for (const auto& b : base) {
    offs += 0.5 * (P.nrm.dot(b.A) + P.nrm.dot(b.B)) * b.len;
    lens += b.len;
    P.lo = std::min({P.lo, P.d.dot(b.A), P.d.dot(b.B)});
    P.hi = std::max({P.hi, P.d.dot(b.A), P.d.dot(b.B)});
    P.uses.push_back({b.seg, {b.A.x(), b.A.y(), base_z}, {b.B.x(), b.B.y(), base_z}, EdgeUse::Kind::kBase});
    P.support += S[b.seg].Length();
  }
  P.off = offs / lens;
  P.base_len = P.hi - P.lo;

  // Edges parallel to this side (horizontal hypothesis, eq. (5)), ordered along the image vertical
  // through the base's middle: the order of the staircase profile's corners.
  const Segment& bs = S[longest->seg];
  const Eigen::Vector2d m0 = Mid(bs);
  const Eigen::Vector2d up0 = view.ImageDirection(Eigen::Vector3d::UnitZ(), m0);
  const Eigen::Vector3d d3(P.d.x(), P.d.y(), 0);
  struct Cand {
    double key;
    int seg;
  };
  std::vector<Cand> cands;
  const double sin_par = std::sin(o.parallel_angle_rad);
  for (int j : edges) {
    if (vertical[j]) continue;
    const Segment& s = S[j];
    if (SinAngle(s.Dir(), view.ImageDirection(d3, Mid(s))) > sin_par) continue;
    // The key: where the line through the segment's middle toward the side's vanishing point crosses
    // the vertical through the base's middle. A short piece's own direction, extended that far, would
    // scatter the pieces of one broken edge over several clusters.
    const Eigen::Vector2d sm = Mid(s), sd = view.ImageDirection(d3, sm);
    const double cr = up0.x() * sd.y() - up0.y() * sd.x();
    if (std::abs(cr) < 1e-6) continue;
    const Eigen::Vector2d w = sm - m0;
    const double k = (w.x() * sd.y() - w.y() * sd.x()) / cr;
    if (k > o.same_edge_px) cands.push_back({k, j});
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.key < b.key; });
  struct Cluster {
    std::vector<int> segs;
    double nearest = 0, farthest = 0;  // px, its keys nearest to and farthest from the base
  };
  std::vector<Cluster> clusters;
  for (const auto& c : cands) {
    if (clusters.empty() || c.key - clusters.back().farthest > o.same_edge_px) clusters.push_back({{}, c.key, c.key});
    clusters.back().segs.push_back(c.seg);
    clusters.back().farthest = c.key;
  }

  // Alternation (seed 000, 3.C: points from the base by eqs. (1), (2), (4), (5)): a riser's top edge
  // lies in the vertical plane of the riser, the next edge on the tread at that height, and so on.
  double t = 0.0, z = 0.0;
  const int hidden = base_z > 0 ? 1 : 0;
  if (hidden) {
    z = base_z;
    P.t.push_back(0.0);
    P.z.push_back(z);
    P.edges = 1;
  }
  const Eigen::Vector3d n3(P.nrm.x(), P.nrm.y(), 0);
  double below_lo = P.lo, below_hi = P.hi;  // along d: the base, then the last riser's top edge
  double below_key = 0.0;  // px, the last consumed edge's farthest key (the base's is 0)
  for (size_t k = 0; k < clusters.size(); ++k) {
    const bool riser_top = ((k + hidden) % 2 == 0);
    double acc = 0, w = 0;
    std::vector<EdgeUse> uses;
    bool ok = true;
    for (int j : clusters[k].segs) {
      const Segment& s = S[j];
      std::optional<Eigen::Vector3d> A, B;
      if (riser_top) {
        A = view.IntersectPlane(s.a, n3, P.off + t), B = view.IntersectPlane(s.b, n3, P.off + t);
      } else {
        A = view.OnFloor(s.a, z), B = view.OnFloor(s.b, z);
      }
      if (!A || !B) {
        ok = false;
        break;
      }
      const double val = riser_top ? 0.5 * (A->z() + B->z()) : 0.5 * (n3.dot(*A + *B)) - P.off;
      acc += val * s.Length();
      w += s.Length();
      uses.push_back({j, *A, *B, EdgeUse::Kind::kHorizontal});
    }
    if (!ok || w <= 0) break;
    if (riser_top) {
      double a = 1e18, b = -1e18;
      for (const auto& u : uses) a = std::min({a, P.d.dot(u.p0_F.head<2>()), P.d.dot(u.p1_F.head<2>())}), b = std::max({b, P.d.dot(u.p0_F.head<2>()), P.d.dot(u.p1_F.head<2>())});
      const double overlap = std::min(b, below_hi) - std::max(a, below_lo);
      if (overlap < o.riser_overlap * std::min(b - a, below_hi - below_lo)) {
        P.interrupted = true;
        break;
      }
      below_lo = a, below_hi = b;
    }
    const double val = acc / w;
    const double gap = clusters[k].nearest - below_key;
    if (riser_top && gap < o.min_riser_px && (val - z) / std::max(gap, 1.0) > o.max_rise_error_m) {
      P.interrupted = true;
      break;
    }
    if (riser_top) {
      if (val - z < o.min_rise_m || val > o.max_height_m || val > view.c_F.z() - o.min_rise_m) break;
      z = val;
      P.t.push_back(t);
      P.z.push_back(z);
    } else {
      if (val - t < o.min_depth_m || val > o.max_length_m) break;
      t = val;
    }
    P.edges = static_cast<int>(k) + 1 + hidden;
    below_key = clusters[k].farthest;
    for (const auto& u : uses) {
      P.ext_lo = std::min({P.ext_lo, P.d.dot(u.p0_F.head<2>()), P.d.dot(u.p1_F.head<2>())});
      P.ext_hi = std::max({P.ext_hi, P.d.dot(u.p0_F.head<2>()), P.d.dot(u.p1_F.head<2>())});
      P.support += S[u.segment].Length();
      P.uses.push_back(u);
    }
  }
  P.complete = P.edges >= 2 && P.edges % 2 == 0 && !P.interrupted;
  if (P.edges == 1 && !hidden && !P.interrupted) {
    // One edge above the base: the outline's top, read as a riser's top. Its near edge found faint
    // in the image, the outline's top is the tread's far edge at that height.
    if (const auto h = FaintRiserTop(view, gray, P, z, o)) {
      double acc = 0, wsum = 0;
      std::vector<EdgeUse> tread;
      for (auto& u : P.uses) {
        if (u.kind != EdgeUse::Kind::kHorizontal) continue;
        const Segment& s = S[u.segment];
        const auto A = view.OnFloor(s.a, *h), B = view.OnFloor(s.b, *h);
        if (!A || !B) return P;
        acc += (0.5 * n3.dot(*A + *B) - P.off) * s.Length();
        wsum += s.Length();
        tread.push_back({u.segment, *A, *B, EdgeUse::Kind::kHorizontal});
      }
      const double depth = wsum > 0 ? acc / wsum : 0.0;
      if (depth >= o.min_depth_m && depth <= o.max_length_m) {
        std::erase_if(P.uses, [](const EdgeUse& u) { return u.kind == EdgeUse::Kind::kHorizontal; });
        P.uses.insert(P.uses.end(), tread.begin(), tread.end());
        P.z.back() = *h;
        P.t.push_back(depth);
        P.edges = 2;
        P.complete = true;
      }
    }
    return P;
  }
  // Profile corners: replace each riser's t by the tread start, and append the end.
  if (P.complete) P.t.push_back(t);
  return P;
}

// How far the top tread of profile P runs on in the image from its front, along P's normal through
// the point mid_d along its side (m, at most max_depth): where it leaves the image.
double SeenTreadDepth(const View& view, const Profile& P, double mid_d, double max_depth) {
  const Eigen::Vector2d p0 = mid_d * P.d + (P.off + P.t.back()) * P.nrm;
  auto inside = [&](double s) {
    const Eigen::Vector2d p = p0 + s * P.nrm;
    const auto m = view.ProjectF({p.x(), p.y(), P.z.back()});
    return m && m->x() >= 0 && m->y() >= 0 && m->x() <= view.K.width - 1 && m->y() <= view.K.height - 1;
  };
  if (!inside(0.0)) return 0.0;
  if (inside(max_depth)) return max_depth;
  double a = 0.0, b = max_depth;
  for (int k = 0; k < 20; ++k) (inside(0.5 * (a + b)) ? a : b) = 0.5 * (a + b);
  return a;
}

// Kasa circle fit to floor points; returns false when degenerate.
bool FitCircle(const std::vector<Eigen::Vector2d>& pts, Eigen::Vector2d& c, double& r) {
  if (pts.size() < 3) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    const double rhs = -(p.squaredNorm());
    A += row * row.transpose();
    b += row * rhs;
  }
  const Eigen::Vector3d x = A.ldlt().solve(b);
  if (!x.allFinite()) return false;
  c = Eigen::Vector2d(-0.5 * x(0), -0.5 * x(1));
  const double r2 = c.squaredNorm() - x(2);
  if (!(r2 > 0)) return false;
  r = std::sqrt(r2);
  return true;
}

}  // namespace

double BaseDistance(const Obstacle& o) {
  const Polygon2 rect = RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width);
  const Eigen::Vector2d origin(0, 0);
  return PointInPolygon(rect, origin) ? 0.0 : DistanceToBoundary(rect, origin);
}

std::vector<std::array<Eigen::Vector3d, 2>> Wireframe(const Obstacle& o, bool rectangular) {
  std::vector<std::array<Eigen::Vector3d, 2>> w;
  auto prism = [&](const Polygon2& base, double z0, double z1) {
    for (size_t i = 0; i < base.size(); ++i) {
      const auto& p = base[i];
      const auto& q = base[(i + 1) % base.size()];
      w.push_back({Eigen::Vector3d(p.x(), p.y(), z0), Eigen::Vector3d(q.x(), q.y(), z0)});
      w.push_back({Eigen::Vector3d(p.x(), p.y(), z1), Eigen::Vector3d(q.x(), q.y(), z1)});
      w.push_back({Eigen::Vector3d(p.x(), p.y(), z0), Eigen::Vector3d(p.x(), p.y(), z1)});
    }
  };
  if (!rectangular) {
    Polygon2 circle;
    for (int k = 0; k < 16; ++k) {
      const double a = 2 * kPi * k / 16;
      circle.push_back(o.pose.p() + 0.5 * o.length * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
    prism(circle, o.z, o.z + o.height);
    return w;
  }
  if (o.cls == ObstacleClass::kStairs && !o.steps.empty()) {
    double start = 0, top = o.z;
    for (const auto& st : o.steps) {
      top += st.rise;
      const double len = o.length - start;
      const Eigen::Vector2d c = o.pose.Apply({-0.5 * o.length + start + 0.5 * len, 0.0});
      prism(RectangleCorners(c, o.pose.yaw, len, o.width), o.z, top);
      start += st.depth;
    }
    return w;
  }
  prism(RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width), o.z, o.z + o.height);
  return w;
}

std::vector<ObjectModel> ClassifyObjects(const SceneAnalysis& scene, const CameraIntrinsics& K,
                                         const Eigen::Isometry3d& X_FC, const RobotModel& robot,
                                         const ClassifyOptions& o, const cv::Mat& gray) {
  if (const std::string e = o.Validate(); !e.empty()) throw std::invalid_argument("ClassifyOptions." + e);
  const View view(K, X_FC);
  const Segments& S = scene.segments;
  const double cam_h = view.c_F.z();
  // Eq. (4): a segment can be a vertical edge only when it runs along the image of the vertical.
  std::vector<char> vertical(S.size(), 0);
  const double sin_v = std::sin(o.vertical_angle_rad);
  for (size_t i = 0; i < S.size(); ++i)
    vertical[i] = SinAngle(S[i].Dir(), view.ImageDirection(Eigen::Vector3d::UnitZ(), Mid(S[i]))) < sin_v;

  std::vector<ObjectModel> out;
  for (size_t oi = 0; oi < scene.objects.size(); ++oi) {
    const SceneObject& so = scene.objects[oi];
    ObjectModel model;
    model.scene_object = static_cast<int>(oi);
    // A chain with faces hanging below it to the image's edge is no base: it lies on the plane of its
    // measured height; unmeasured, at the least height the hanging faces allow (the farthest place),
    // and the footprint is stretched below toward the camera over every height it could have.
    double base_z = 0.0, near_z = 0.0;
    if (so.base_hidden) {
      if (so.chain_z) {
        base_z = *so.chain_z;
      } else {
        for (int j : so.hanging) {
          const Segment& s = S[j];
          const auto fu = view.OnFloor(s.Upper()), fl = view.OnFloor(s.Lower());
          if (!fu || !fl) continue;
          const double du = (fu->head<2>() - view.c_F.head<2>()).norm(), dl = (fl->head<2>() - view.c_F.head<2>()).norm();
          if (du > 1e-6) base_z = std::max(base_z, cam_h * (1.0 - dl / du));
        }
        base_z = std::clamp(base_z, o.min_rise_m, cam_h - 2 * o.min_rise_m);
        near_z = std::clamp(std::min(o.max_height_m, cam_h - o.unseen_gap_m), base_z, cam_h - o.min_rise_m);
      }
    }
    std::vector<FloorSeg> base;
    for (int i : so.base) {
      const auto A = view.OnFloor(S[i].a, base_z), B = view.OnFloor(S[i].b, base_z);
      if (!A || !B) continue;
      const double len = (A->head<2>() - B->head<2>()).norm();
      base.push_back({i, A->head<2>(), B->head<2>(), len});
    }
    if (base.empty()) continue;
    // The far base edges of a convex solid are hidden by the solid itself: a piece of the chain parallel
    // to its longest base edge but wholly beyond it in the image (by more than same_edge_px) is an upper
    // edge showing through a gap in the outline's corner (a barrier's top edge), not a base. It is one of
    // the object's edges.
    std::vector<int> edges = so.edges;
    {
      const FloorSeg& lb = *std::max_element(base.begin(), base.end(), [](const FloorSeg& a, const FloorSeg& b) { return a.len < b.len; });
      const Segment& ls = S[lb.seg];
      const Eigen::Vector2d d = ls.Dir();
      Eigen::Vector2d up(-d.y(), d.x());
      if (up.y() > 0) up = -up;  // image rows grow downwards: beyond the base is up
      const double sin_rect = std::sin(o.rect_angle_rad);
      std::vector<FloorSeg> kept;
      for (const auto& b : base) {
        const Segment& s = S[b.seg];
        const bool beyond = &b != &lb && SinAngle(s.Dir(), d) < sin_rect && up.dot(s.a - ls.a) > o.same_edge_px &&
                            up.dot(s.b - ls.a) > o.same_edge_px;
        // Nearly along the image vertical (eq. (4), with the slack of a vertical edge merged with the top
        // face's receding side into one segment): the solid's side, not a base edge.
        const bool side = &b != &lb && SinAngle(s.Dir(), view.ImageDirection(Eigen::Vector3d::UnitZ(), Mid(s))) < std::sin(o.side_angle_rad);
        if (beyond || side) edges.push_back(b.seg);
        else kept.push_back(b);
      }
      base.swap(kept);
    }
    double total_len = 0;
    for (const auto& b : base) total_len += b.len;
    if (total_len < o.min_base_length_m) continue;

    // Vertical edges standing on the base: their tops give heights directly.
    std::vector<EdgeUse> verticals;
    double vert_top = 0.0;
    for (int j : edges) {
      if (!vertical[j]) continue;
      const Segment& s = S[j];
      const Eigen::Vector2d &lower = s.Lower(), &upper = s.Upper();
      const auto foot = view.OnFloor(lower, base_z);
      if (!foot) continue;
      // Only edges whose foot lies on the base chain stand on the floor.
      double dmin = 1e18;
      for (const auto& b : base) dmin = std::min(dmin, DistancePointSegment(foot->head<2>(), b.A, b.B));
      if (dmin > 0.03) continue;
      const auto top = OnVertical(view, upper, *foot);
      if (!top || top->z() <= base_z || top->z() > o.max_height_m) continue;
      vert_top = std::max(vert_top, top->z());
      EdgeUse u{j, *foot, *top, EdgeUse::Kind::kVertical};
      if (lower == s.b) std::swap(u.p0_F, u.p1_F);
      verticals.push_back(u);
    }

    // Rectangularity: every base piece parallel or orthogonal to the longest one.
    const FloorSeg* longest = &base.front();
    for (const auto& b : base)
      if (b.len > longest->len) longest = &b;
    const Eigen::Vector2d d1 = (longest->B - longest->A).normalized();
    std::vector<FloorSeg> g1, g2;
    bool rect = true;
    double odd_len = 0;  // base pieces neither parallel nor orthogonal
    bool odd_long = false;  // one of them longer than a corner piece, on the floor and in the image
    for (const auto& b : base) {
      if (b.len < o.min_base_length_m) continue;
      const Eigen::Vector2d db = (b.B - b.A) / b.len;
      const double c = std::abs(db.dot(d1)), s = std::abs(db.x() * d1.y() - db.y() * d1.x());
      if (s < std::sin(o.rect_angle_rad)) {
        g1.push_back(b);
      } else if (c < std::sin(o.rect_angle_rad)) {
        g2.push_back(b);
      } else {
        odd_len += b.len;
        odd_long = odd_long || (b.len > o.corner_piece_m && S[b.seg].Length() > o.corner_piece_px);
      }
    }
    if (odd_long || odd_len > o.corner_share * total_len) rect = false;
    // Measured against the group's longest piece: a corner's short piece (the contour bending into
    // the next edge) carries a direction a few degrees off, which put the far end of its side 4 cm
    // off its line and made a box at 1.6 m "not rectangular" in 3 of a trial's 6 frames.
    auto collinear = [&](const std::vector<FloorSeg>& g) {
      if (g.empty()) return true;
      const FloorSeg& ref = *std::max_element(g.begin(), g.end(), [](const FloorSeg& a, const FloorSeg& b) { return a.len < b.len; });
      const Eigen::Vector2d d = (ref.B - ref.A).normalized(), n(-d.y(), d.x());
      for (const auto& b : g)
        if (std::abs(n.dot(b.A - ref.A)) > o.collinear_offset_m || std::abs(n.dot(b.B - ref.A)) > o.collinear_offset_m)
          return false;
      return true;
    };
    // Both sides of one direction in view: a lifted top face seen from above, its near part below the
    // image. Its outline bounds the object except toward the camera, where the face goes on unseen.
    const bool top_from_above = rect && so.base_hidden && so.chain_z && (!collinear(g1) || !collinear(g2));
    rect = rect && collinear(g1) && collinear(g2);
    Obstacle& ob = model.obstacle;
    ob.fully_visible = !so.touches_border;
    bool height_known = true;
    if (top_from_above) {
      Eigen::Vector2d n1(-d1.y(), d1.x());
      Eigen::Vector2d mean(0, 0);
      for (const auto& b : base) mean += 0.5 * (b.A + b.B);
      mean /= static_cast<double>(base.size());
      if (n1.dot(mean - view.c_F.head<2>()) < 0) n1 = -n1;
      double lo_d = 1e18, hi_d = -1e18, lo_n = 1e18, hi_n = -1e18;
      for (const auto& b : base)
        for (const Eigen::Vector2d& p : {b.A, b.B}) {
          lo_d = std::min(lo_d, d1.dot(p)), hi_d = std::max(hi_d, d1.dot(p));
          lo_n = std::min(lo_n, n1.dot(p)), hi_n = std::max(hi_n, n1.dot(p));
        }
      const double cam_n = n1.dot(view.c_F.head<2>()) + o.unseen_gap_m;
      lo_n = std::min(lo_n, std::max(lo_n - o.unseen_depth_m, cam_n));
      const Eigen::Vector2d centre = 0.5 * (lo_d + hi_d) * d1 + 0.5 * (lo_n + hi_n) * n1;
      const std::array<Eigen::Vector2d, 4> axes{n1, -n1, d1, -d1};
      int best = 0;
      for (int k = 1; k < 4; ++k)
        if (axes[k].x() > axes[best].x()) best = k;
      ob.pose = {centre.x(), centre.y(), std::atan2(axes[best].y(), axes[best].x())};
      ob.length = best < 2 ? hi_n - lo_n : hi_d - lo_d;
      ob.width = best < 2 ? hi_d - lo_d : hi_n - lo_n;
      ob.height = base_z;
      ob.cls = ObstacleClass::kGoAround;  // its depth toward the camera is not known
      ob.fully_visible = false;
      model.rectangular = true;
      model.note = "top face seen from above, its near side below the image";
      for (const auto& b : base)
        model.support.push_back({b.seg, {b.A.x(), b.A.y(), base_z}, {b.B.x(), b.B.y(), base_z}, EdgeUse::Kind::kHorizontal});
    } else if (!rect) {
      // Not a rectangular structure (seed 000, 3.C): go around. A circle through the base points gives
      // the footprint; when the fit fails, a square around them.
      std::vector<Eigen::Vector2d> pts;
      for (const auto& b : base)
        for (int k = 0; k <= 4; ++k) pts.push_back(b.A + (b.B - b.A) * (k / 4.0));
      Eigen::Vector2d c;
      double r = 0;
      Eigen::Vector2d lo = pts.front(), hi = pts.front();
      for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      // The footprint is limited to what is seen: a circle much larger than the seen base points (a
      // nearly straight chain) is no cylinder; then a square as wide as the points, behind them as the
      // camera sees them. The floor in front of a base edge was seen free: a square centred on a
      // staircase's first riser had put a wall 0.6 m before it, on the path to its first tread.
      const double seen = (hi - lo).norm();
      double yaw = 0.0;
      if (!FitCircle(pts, c, r) || r > o.max_length_m || r > seen) {
        Eigen::Vector2d away = 0.5 * (lo + hi) - view.c_F.head<2>();
        away = away.norm() > 1e-9 ? away.normalized() : Eigen::Vector2d(1, 0);
        const Eigen::Vector2d across(-away.y(), away.x());
        double a0 = 1e18, a1 = -1e18, c0 = 1e18, c1 = -1e18;
        for (const auto& p : pts) {
          a0 = std::min(a0, away.dot(p)), a1 = std::max(a1, away.dot(p));
          c0 = std::min(c0, across.dot(p)), c1 = std::max(c1, across.dot(p));
        }
        r = 0.5 * std::max(a1 - a0, c1 - c0);
        c = (a0 + r) * away + 0.5 * (c0 + c1) * across;
        yaw = std::atan2(away.y(), away.x());
        ob.fully_visible = false;  // a bound of what was seen, not a measured size
      }
      ob.cls = ObstacleClass::kGoAround;
      ob.pose = {c.x(), c.y(), yaw};
      ob.length = ob.width = 2 * r;
      ob.height = vert_top > 0 ? vert_top : o.unknown_height_m;
      height_known = vert_top > 0;
      model.rectangular = false;
      model.note = "not rectangular: base edges neither parallel nor orthogonal, or a side's pieces off one line";
      for (const auto& b : base)
        model.support.push_back({b.seg, {b.A.x(), b.A.y(), 0}, {b.B.x(), b.B.y(), 0}, EdgeUse::Kind::kBase});
      model.support.insert(model.support.end(), verticals.begin(), verticals.end());
    } else {
      model.rectangular = true;
      if (g1.empty()) continue;
      std::optional<Profile> P1, P2;
      if (!g1.empty()) P1 = BuildProfile(view, S, g1, edges, o, vertical, base_z, gray);
      if (!g2.empty()) P2 = BuildProfile(view, S, g2, edges, o, vertical, base_z, gray);
      // The primary side: more steps, then the longer base.
      Profile* P = &*P1;
      Profile* Q = P2 ? &*P2 : nullptr;
      if (Q && (Q->Steps() > P->Steps() || (Q->Steps() == P->Steps() && Q->complete && !P->complete))) std::swap(P, Q);
      // Extent along P's side: the other side's base line bounds it (line-based, most accurate).
      double lo = P->lo, hi = P->hi;
      if (P->ext_lo < P->ext_hi && (P->ext_hi - P->ext_lo) > (hi - lo) + 0.01) lo = std::min(lo, P->ext_lo), hi = std::max(hi, P->ext_hi);
      bool extent_known = true;
      if (Q) {
        const double side = Q->off * Q->nrm.dot(P->d);  // d . p on Q's base line (nrm_Q = +-d)
        const double sgn = Q->nrm.dot(P->d) > 0 ? 1.0 : -1.0;
        const double far = Q->complete ? side + sgn * Q->t.back() : (sgn > 0 ? hi : lo);
        lo = std::min(side, far), hi = std::max(side, far);
      }
      double T = 0.0;
      if (P->complete) {
        T = P->t.back();
      } else if (Q) {
        double tmax = 0;
        for (const auto& b : (P == &*P1 ? g2 : g1)) tmax = std::max({tmax, P->nrm.dot(b.A) - P->off, P->nrm.dot(b.B) - P->off});
        T = tmax;
      } else {
        extent_known = false;
        for (const auto& u : P->uses) T = std::max({T, P->nrm.dot(u.p0_F.head<2>()) - P->off, P->nrm.dot(u.p1_F.head<2>()) - P->off});
        for (const auto& u : verticals) T = std::max(T, P->nrm.dot(u.p0_F.head<2>()) - P->off);
      }
      double Hgt = P->Height();
      if (Q && Q->Steps() == 1 && P->Steps() == 1 && Q->complete) Hgt = 0.5 * (Hgt + Q->Height());
      if (P->Steps() == 0) {
        Hgt = vert_top > 0 ? vert_top : o.unknown_height_m;
        height_known = vert_top > 0;
        extent_known = false;
      }
      if (!extent_known || !P->complete) ob.fully_visible = false;
      if (!P->complete && so.touches_border) T = std::max(T, std::min(hi - lo, o.unseen_depth_m));
      T = std::max(T, o.min_depth_m);
      // Two risers or more and no edge above the last tread's front: a staircase whose top tread runs
      // on out of the image, not a box (a box's face has no tread fronts across it). The tread is as
      // deep as the image shows it, at most unseen_depth_m: a lower bound, the view partly seen.
      bool cut_top = false;
      if (!P->complete && !P->interrupted && P->Steps() >= 2 && near_z <= base_z) {
        const double seen = SeenTreadDepth(view, *P, 0.5 * (lo + hi), o.unseen_depth_m);
        if (seen >= o.min_depth_m) {
          cut_top = true;
          T = std::max(T, P->t.back() + seen);
          ob.fully_visible = false;
        }
      }
      double off = P->off;
      if (near_z > base_z) {
        // Unmeasured hidden foot: the face may stand anywhere from here to where its top is at near_z.
        const double c = P->nrm.dot(view.c_F.head<2>());
        const double f = (cam_h - near_z) / (cam_h - base_z);
        const double delta = (1.0 - f) * (off - c);
        off -= delta;
        T += delta;
        Hgt = std::max(Hgt, near_z);
        height_known = false;
        extent_known = false;
        ob.fully_visible = false;
      }
      const int steps = P->Steps();
      const double width = hi - lo;
      const Eigen::Vector2d centre = 0.5 * (lo + hi) * P->d + (off + 0.5 * T) * P->nrm;
      const auto& lim = robot.limits;
      bool rises_ok = true;
      for (int k = 0; k < steps; ++k)
        rises_ok = rises_ok && (P->z[k] - (k ? P->z[k - 1] : 0.0)) <= lim.max_rise;
      const bool is_stairs = (P->complete || cut_top) && rises_ok && (steps >= 2 || (steps == 1 && T >= robot.foot.length));
      if (is_stairs && (steps >= 2 || Hgt > lim.max_step_over_height || std::min(T, width) > lim.max_step_over_length)) {
        ob.cls = ObstacleClass::kStairs;
        ob.pose = {centre.x(), centre.y(), std::atan2(P->nrm.y(), P->nrm.x())};
        ob.length = T;
        ob.width = width;
        for (int k = 0; k < steps; ++k) {
          const double t_end = (k + 1 < steps) ? P->t[k + 1] : T;
          ob.steps.push_back({t_end - P->t[k], P->z[k] - (k ? P->z[k - 1] : 0.0)});
        }
      } else {
        // Box: its x axis is the one of +-side, +-normal closest to the walking direction (S_F x).
        const std::array<Eigen::Vector2d, 4> axes{P->nrm, -P->nrm, P->d, -P->d};
        int best = 0;
        for (int k = 1; k < 4; ++k)
          if (axes[k].x() > axes[best].x()) best = k;
        ob.pose = {centre.x(), centre.y(), std::atan2(axes[best].y(), axes[best].x())};
        ob.length = best < 2 ? T : width;
        ob.width = best < 2 ? width : T;
        const bool over = P->complete && steps == 1 && Hgt <= lim.max_step_over_height &&
                          std::min(T, width) <= lim.max_step_over_length;
        ob.cls = over ? ObstacleClass::kStepOver : ObstacleClass::kGoAround;
      }
      ob.height = Hgt;
      model.support = P->uses;
      if (Q) model.support.insert(model.support.end(), Q->uses.begin(), Q->uses.end());
      model.support.insert(model.support.end(), verticals.begin(), verticals.end());
      model.note = std::string(Q ? "two base sides" : "one base side") + ", " + std::to_string(steps) + " step(s), " +
                   (P->complete ? "top closed" : "top not seen");
    }
    if (so.base_hidden) {
      model.note += so.chain_z ? "; foot below the image, chain at " + std::to_string(base_z) + " m (stereo)"
                               : std::string("; foot below the image, height not measured");
      // The hanging verticals stand below the chain: stereo checks them with the rest.
      for (int j : so.hanging) {
        const Segment& s = S[j];
        const auto top = view.OnFloor(s.Upper(), base_z);
        if (!top) continue;
        const auto bottom = OnVertical(view, s.Lower(), *top);
        if (!bottom) continue;
        EdgeUse u{j, *top, *bottom, EdgeUse::Kind::kVertical};
        if (&s.Upper() == &s.b) std::swap(u.p0_F, u.p1_F);
        model.support.push_back(u);
      }
    }
    // Plausibility: a go_around hypothesis needs a footprint like an object's. Longer or thinner ones
    // are the floor's or the room's edge, or a sliver beside another object's edge: no obstacle.
    const double side_max = std::max(ob.length, ob.width), side_min = std::min(ob.length, ob.width);
    // A thin hypothesis whose height was measured is a real edge with its depth unseen (a barrier whose
    // back edge is lost): kept, flagged partly seen. Without a measured height it is a sliver or a wall.
    // Seed 000, 3.B: an object is a closed chain inside the walking area; one reaching the image edge
    // without any measured height cannot be told from the floor's edge.
    const double range = (ob.pose.p() - view.c_F.head<2>()).norm() - 0.5 * side_min;
    // A staircase's profile is its own evidence along the climb: four treads and a landing run past 2 m.
    // Across, it is as wide as anything else (a base run on along the floor's edge had made one 2.1 m).
    const bool too_large = ob.cls == ObstacleClass::kStairs ? ob.length > o.max_length_m || ob.width > o.max_footprint_m
                                                            : side_max > o.max_footprint_m;
    const bool edge_like = too_large || (so.touches_border && !height_known && !so.base_hidden);
    // Both sides short: a speck of some other object's edge, whatever height it was given.
    const bool speck = side_max < o.min_object_side_m;
    if (edge_like || speck || (side_min < o.min_footprint_m && !height_known) || range > o.max_range_m) {
      model.plausible = false;
      model.edge_like = edge_like && model.rectangular && ob.cls == ObstacleClass::kGoAround && range <= o.max_range_m;
      model.note += "; rejected: footprint " + std::to_string(ob.length) + " x " + std::to_string(ob.width) + " m";
    }
    // Uncertainty: floor back-projection error from the camera orientation and the line fit.
    model.nearest_distance = BaseDistance(ob);
    const double dc = std::max(0.1, (ob.pose.p() - view.c_F.head<2>()).norm() - 0.5 * std::min(ob.length, ob.width));
    const double g = (dc * dc + cam_h * cam_h) / std::max(cam_h, 0.1);
    ob.sigma_pos = std::hypot(o.pose_sigma_rad * g, o.pixel_sigma * g / K.fy);
    // A chain on a measured plane: its height error moves it along the rays.
    if (so.base_hidden && so.chain_z) ob.sigma_pos = std::hypot(ob.sigma_pos, so.chain_z_sigma * dc / std::max(cam_h - base_z, 0.1));
    ob.sigma_size = std::hypot(std::sqrt(2.0) * o.pixel_sigma * g / K.fy, o.pose_sigma_rad * g * 0.2);
    if (!height_known) ob.sigma_size = std::max(ob.sigma_size, o.unknown_sigma_m);
    ob.sigma_yaw = std::sqrt(2.0) * o.pixel_sigma * g / K.fy / std::max(0.05, std::max(ob.length, ob.width));
    model.wireframe = Wireframe(ob, model.rectangular);
    out.push_back(std::move(model));
  }
  return out;
}

}  // namespace guidance::perception
