#include "guidance/perception/scene.h"

#include "guidance/perception/view.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace guidance::perception {

std::string SceneOptions::Validate() const {
  if (column_step_px < 1) return "column_step_px: must be >= 1";
  if (min_e_columns < 1) return "min_e_columns: must be >= 1";
  if (!(coterm_px > 0)) return "coterm_px: must be > 0";
  if (!(border_margin_px >= 0)) return "border_margin_px: must be >= 0";
  if (!(max_range_m > 0)) return "max_range_m: must be > 0";
  if (!(free_simplify_m >= 0)) return "free_simplify_m: must be >= 0";
  if (!(boundary_probe_px > 0)) return "boundary_probe_px: must be > 0";
  if (!(g_margin_px >= 0)) return "g_margin_px: must be >= 0";
  if (!(upper_edge_band_px >= 0)) return "upper_edge_band_px: must be >= 0";
  if (!(upper_edge_overhang_px >= 0)) return "upper_edge_overhang_px: must be >= 0";
  if (!(join_px > 0)) return "join_px: must be > 0";
  if (max_chain_depth < 0) return "max_chain_depth: must be >= 0";
  if (!(vertical_probe_m > 0)) return "vertical_probe_m: must be > 0";
  if (!(vertical_angle_rad > 0 && vertical_angle_rad < 0.5)) return "vertical_angle_rad: must be in (0, 0.5)";
  if (const std::string e = corners.Validate(); !e.empty()) return "corners." + e;
  return {};
}

namespace {

struct UnionFind {
  std::vector<int> p;
  explicit UnionFind(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int Find(int i) { return p[i] == i ? i : p[i] = Find(p[i]); }
  void Join(int a, int b) { p[Find(a)] = Find(b); }
};

double EndGap(const Segment& s, const Segment& t) {
  return std::min({(s.a - t.a).norm(), (s.a - t.b).norm(), (s.b - t.a).norm(), (s.b - t.b).norm()});
}

double PointSegDist(const Eigen::Vector2d& p, const Segment& s) {
  return DistancePointSegment(p, s.a, s.b);
}

// v of segment s at column u (s not vertical).
double VAt(const Segment& s, double u) {
  const double t = (u - s.a.x()) / (s.b.x() - s.a.x());
  return s.a.y() + t * (s.b.y() - s.a.y());
}

void Simplify(const Polygon2& in, double tol, int i0, int i1, std::vector<char>& keep) {
  if (i1 <= i0 + 1) return;
  double dmax = -1;
  int imax = -1;
  for (int i = i0 + 1; i < i1; ++i) {
    const double d = DistancePointSegment(in[i], in[i0], in[i1]);
    if (d > dmax) dmax = d, imax = i;
  }
  if (dmax > tol) {
    keep[imax] = 1;
    Simplify(in, tol, i0, imax, keep);
    Simplify(in, tol, imax, i1, keep);
  }
}

}  // namespace

SceneAnalysis AnalyseScene(const Segments& segments, const CameraIntrinsics& K, const Eigen::Isometry3d& X_FC,
                           const SceneOptions& o, const cv::Mat& gray) {
  if (const std::string e = o.Validate(); !e.empty()) throw std::invalid_argument("SceneOptions." + e);
  SceneAnalysis sa;
  sa.segments = segments;
  sa.corners = RefineCorners(sa.segments, o.corners);
  const Segments& S = sa.segments;
  const int n = static_cast<int>(S.size());
  sa.labels.assign(n, SegmentLabel::kOther);
  const View view(K, X_FC);
  const int W = K.width, H = K.height;

  // Eq. (4): a segment along the image of the vertical at its middle.
  auto image_vertical = [&](const Segment& s) {
    return SinAngle(s.Dir(), view.ImageDirection(Eigen::Vector3d::UnitZ(), 0.5 * (s.a + s.b))) < std::sin(o.vertical_angle_rad);
  };

  // --- 3.A: the set E, lowest segment in each sampled column (below the horizon only).
  const int ncol = (W + o.column_step_px - 1) / o.column_step_px;
  std::vector<double> best_v(ncol, -1e9);
  std::vector<int> best_s(ncol, -1);
  std::vector<char> is_vertical(n, 0);
  for (int i = 0; i < n; ++i) {
    const Segment& s = S[i];
    if (std::abs(s.b.x() - s.a.x()) < 0.5) continue;
    if (!view.OnFloor(s.Lower())) continue;  // above the horizon: never the floor's edge
    // Image verticals (eq. (4)) are the sides of solids standing on the floor: they bound D but are
    // never floor edges, so they do not enter E.
    if (image_vertical(s)) is_vertical[i] = 1;
    const double u0 = std::min(s.a.x(), s.b.x()), u1 = std::max(s.a.x(), s.b.x());
    for (int c = std::max(0, static_cast<int>(std::ceil(u0 / o.column_step_px)));
         c < ncol && c * o.column_step_px <= u1; ++c) {
      const double v = VAt(s, c * o.column_step_px);
      if (v > best_v[c]) best_v[c] = v, best_s[c] = i;
    }
  }
  std::vector<int> hits(n, 0);
  for (int c = 0; c < ncol; ++c)
    if (best_s[c] >= 0) ++hits[best_s[c]];
  std::vector<char> in_e(n, 0);
  for (int i = 0; i < n; ++i)
    if (hits[i] >= o.min_e_columns && !is_vertical[i]) in_e[i] = 1, sa.set_e.push_back(i);

  // --- Contour B: the lowest E segment per column; exact endpoints where the lowest segment changes.
  // Every lowest segment bounds D, even one too short for E: free space is claimed conservatively.
  auto lowest_e = [&](int c) { return best_s[c]; };
  // Rows at which a column's floor distance reaches max_range (or the horizon): the cap of free space.
  auto cap_row = [&](double u) {
    double lo = 0, hi = H - 1;  // lo: beyond range (or sky), hi: inside range
    auto inside = [&](double v) {
      const auto p = view.OnFloor({u, v});
      return p && (p->head<2>() - view.c_F.head<2>()).norm() <= o.max_range_m;
    };
    if (inside(lo)) return lo;
    if (!inside(hi)) return hi;
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      (inside(mid) ? hi : lo) = mid;
    }
    return hi;
  };
  for (int c = 0; c < ncol; ++c) {
    const double u = std::min<double>(c * o.column_step_px, W - 1);
    const int s = lowest_e(c);
    const double cap = cap_row(u);
    const double v = s >= 0 ? std::max(VAt(S[s], u), cap) : cap;
    if (c > 0) {
      const int p = lowest_e(c - 1);
      if (p != s) {
        const double up = (c - 1) * o.column_step_px;
        if (p >= 0) {
          const Eigen::Vector2d e = S[p].a.x() > S[p].b.x() ? S[p].a : S[p].b;
          if (e.x() > up && e.x() < u) sa.contour_b.push_back({e.x(), std::max(e.y(), cap_row(e.x()))});
        }
        if (s >= 0) {
          const Eigen::Vector2d e = S[s].a.x() < S[s].b.x() ? S[s].a : S[s].b;
          if (e.x() > up && e.x() < u) sa.contour_b.push_back({e.x(), std::max(e.y(), cap_row(e.x()))});
        }
      }
    }
    sa.contour_b.push_back({u, v});
  }

  // --- Free region D: B and the image bottom projected onto the floor (eqs. (1)-(3)).
  const auto bl = view.OnFloor({0.0, H - 1.0}), br = view.OnFloor({W - 1.0, H - 1.0});
  sa.floor_visible = bl && br;
  if (sa.floor_visible) {
    Polygon2 poly;
    for (const auto& m : sa.contour_b) {
      const auto p = view.OnFloor({m.x(), std::min(m.y(), H - 1.0)});
      if (p) poly.push_back(p->head<2>());
    }
    poly.push_back(br->head<2>());
    poly.push_back(bl->head<2>());
    std::vector<char> keep(poly.size(), 0);
    keep.front() = keep.back() = 1;
    keep[poly.size() - 2] = 1;
    Simplify(poly, o.free_simplify_m, 0, static_cast<int>(poly.size()) - 2, keep);
    for (size_t i = 0; i < poly.size(); ++i)
      if (keep[i]) sa.free_region.push_back(poly[i]);
  }

  // --- 3.B: chains of co-terminating E segments.
  const std::vector<int>& E = sa.set_e;
  UnionFind uf(n);
  for (size_t i = 0; i < E.size(); ++i)
    for (size_t j = i + 1; j < E.size(); ++j)
      if (EndGap(S[E[i]], S[E[j]]) <= o.coterm_px) uf.Join(E[i], E[j]);
  std::vector<std::vector<int>> chains;
  {
    std::vector<int> root_to_chain(n, -1);
    for (int i : E) {
      const int r = uf.Find(i);
      if (root_to_chain[r] < 0) root_to_chain[r] = static_cast<int>(chains.size()), chains.emplace_back();
      chains[root_to_chain[r]].push_back(i);
    }
  }
  auto touches = [&](const Eigen::Vector2d& p) {
    return p.x() <= o.border_margin_px || p.y() <= o.border_margin_px || p.x() >= W - 1 - o.border_margin_px ||
           p.y() >= H - 1 - o.border_margin_px;
  };
  // Mean gray just beyond a segment (on the side away from the image bottom, i.e. away from D).
  auto beyond_gray = [&](const Segment& s) {
    if (gray.empty()) return 0.0;
    Eigen::Vector2d nrm(-s.Dir().y(), s.Dir().x());
    if (nrm.y() > 0) nrm = -nrm;
    double sum = 0;
    int cnt = 0;
    for (int k = 1; k < 10; ++k) {
      const Eigen::Vector2d p = s.a + (s.b - s.a) * (k / 10.0) + nrm * o.boundary_probe_px;
      const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
      if (x < 0 || y < 0 || x >= gray.cols || y >= gray.rows) continue;
      sum += gray.at<uchar>(y, x);
      ++cnt;
    }
    return cnt ? sum / cnt : 255.0;
  };
  // An image vertical (eq. (4)) rising from a chain: its lower end on the chain, its upper end above.
  // Nothing stands on the band, which lies flat on the floor; a solid's face does. Such a chain is the
  // base of an object, however dark its faces are.
  std::vector<char> rising(n, 0);
  for (int j = 0; j < n; ++j) {
    const Segment& s = S[j];
    if (in_e[j] || s.Length() < 2 * o.coterm_px) continue;
    rising[j] = view.OnFloor(s.Lower()) && image_vertical(s);
  }
  auto stands_on = [&](const std::vector<int>& ch) {
    for (int j = 0; j < n; ++j) {
      if (!rising[j]) continue;
      for (int i : ch)
        if (PointSegDist(S[j].Lower(), S[i]) <= o.coterm_px && PointSegDist(S[j].Upper(), S[i]) > o.coterm_px) return true;
    }
    return false;
  };
  for (auto& ch : chains) {
    std::sort(ch.begin(), ch.end(), [&](int a, int b) { return (S[a].a + S[a].b).x() < (S[b].a + S[b].b).x(); });
    bool border = false;
    double gsum = 0, len = 0;
    for (int i : ch) {
      border = border || touches(S[i].a) || touches(S[i].b);
      gsum += beyond_gray(S[i]) * S[i].Length();
      len += S[i].Length();
    }
    const bool dark = len > 0 && gsum / len <= o.boundary_max_gray;
    if (border && dark && !stands_on(ch)) {
      // Seed 000, 3.B: chains reaching the image edge are the walking area's boundary (here also: with
      // the black band beyond them and nothing standing on them, so that an object cut by the image
      // edge is not taken for it, even one as dark as the band).
      sa.boundary_chains.push_back(ch);
      for (int i : ch) {
        sa.labels[i] = SegmentLabel::kBoundary;
        const auto a = view.OnFloor(S[i].a), b = view.OnFloor(S[i].b);
        if (a && b) sa.boundary_F.push_back({a->head<2>(), b->head<2>()});
      }
      continue;
    }
    SceneObject obj;
    obj.base = ch;
    obj.touches_border = border;
    sa.objects.push_back(std::move(obj));
  }

  // A chain just above another, within its columns but for a few pixels at its ends, is no base: the
  // lowest in a column only where it pokes out past the end of the edge below, it is that object's upper
  // edge (a low riser's top, 8 px above its foot from 1.7 m). Taken for a base of its own, it was lost to
  // the object below, whose next edge then read as the riser's top, 0.37 m high.
  {
    auto span = [&](const std::vector<int>& ch) {
      double lo = 1e18, hi = -1e18;
      for (int i : ch) lo = std::min({lo, S[i].a.x(), S[i].b.x()}), hi = std::max({hi, S[i].a.x(), S[i].b.x()});
      return std::pair{lo, hi};
    };
    auto v_below = [&](const std::vector<int>& ch, double u) -> std::optional<double> {
      for (int i : ch)
        if (u >= std::min(S[i].a.x(), S[i].b.x()) && u <= std::max(S[i].a.x(), S[i].b.x()) && S[i].a.x() != S[i].b.x())
          return VAt(S[i], u);
      return std::nullopt;
    };
    std::vector<char> gone(sa.objects.size(), 0);
    for (size_t b = 0; b < sa.objects.size(); ++b) {
      const auto [blo, bhi] = span(sa.objects[b].base);
      if (bhi - blo <= 2 * o.upper_edge_overhang_px) continue;
      for (size_t a = 0; a < sa.objects.size(); ++a) {
        if (a == b || gone[a]) continue;
        const auto [alo, ahi] = span(sa.objects[a].base);
        if (std::max(0.0, alo - blo) + std::max(0.0, bhi - ahi) > o.upper_edge_overhang_px) continue;
        int inside = 0;
        bool above = true;
        for (int i : sa.objects[b].base)
          for (int k = 0; k <= 8 && above; ++k) {
            const Eigen::Vector2d p = S[i].a + (S[i].b - S[i].a) * (k / 8.0);
            const auto v = v_below(sa.objects[a].base, p.x());
            if (!v) continue;
            ++inside;
            above = p.y() < *v && *v - p.y() <= o.upper_edge_band_px;
          }
        if (!above || inside == 0) continue;
        SceneObject& below = sa.objects[a];
        below.edges.insert(below.edges.end(), sa.objects[b].base.begin(), sa.objects[b].base.end());
        below.edges.insert(below.edges.end(), sa.objects[b].edges.begin(), sa.objects[b].edges.end());
        below.touches_border = below.touches_border || sa.objects[b].touches_border;
        for (int i : sa.objects[b].base) sa.labels[i] = SegmentLabel::kObject;
        gone[b] = 1;
        break;
      }
    }
    std::vector<SceneObject> kept;
    for (size_t i = 0; i < sa.objects.size(); ++i)
      if (!gone[i]) kept.push_back(std::move(sa.objects[i]));
    sa.objects = std::move(kept);
  }

  // Faces hanging below a chain: an image vertical (eq. (4)) whose upper end lies on the chain and whose
  // lower end reaches the image bottom. Only the floor can lie below a base edge, so such a chain is the
  // top of a face cut by the image's edge.
  std::vector<char> hangs(n, 0);
  for (int j = 0; j < n; ++j) {
    const Segment& s = S[j];
    if (in_e[j] || s.Length() < 2 * o.coterm_px) continue;
    hangs[j] = view.OnFloor(0.5 * (s.a + s.b)) && image_vertical(s);
  }
  for (auto& obj : sa.objects) {
    for (int i : obj.base) obj.cut_bottom = obj.cut_bottom || std::max(S[i].a.y(), S[i].b.y()) >= H - 1 - o.border_margin_px;
    for (int j = 0; j < n; ++j) {
      if (!hangs[j]) continue;
      const Segment& s = S[j];
      if (s.Lower().y() < H - 1 - o.border_margin_px) continue;
      bool on_chain = false;
      for (int i : obj.base) on_chain = on_chain || PointSegDist(s.Upper(), S[i]) <= o.coterm_px;
      if (!on_chain) continue;
      obj.hanging.push_back(j);
      obj.base_hidden = obj.touches_border = true;
      sa.labels[j] = SegmentLabel::kObject;
    }
  }

  // --- G_i: the chain, closed upwards by the image verticals through its two outermost endpoints.
  std::vector<char> taken(n, 0);
  for (int i : E) taken[i] = 1;
  for (const auto& obj : sa.objects)
    for (int j : obj.hanging) taken[j] = 1;
  for (auto& obj : sa.objects) {
    for (int i : obj.base) sa.labels[i] = SegmentLabel::kBase;
    std::vector<Eigen::Vector2d> pts;
    for (int i : obj.base) {
      const Segment& s = S[i];
      if (s.a.x() <= s.b.x()) pts.push_back(s.a), pts.push_back(s.b);
      else pts.push_back(s.b), pts.push_back(s.a);
    }
    auto up_at = [&](const Eigen::Vector2d& m) {
      const auto p = view.OnFloor(m);
      if (!p) return Eigen::Vector2d(0, -1);
      return Eigen::Vector2d(view.ImageDirection(Eigen::Vector3d::UnitZ(), m));
    };
    const double L = 2.0 * (W + H);
    const Eigen::Vector2d left = pts.front(), right = pts.back();
    obj.region = pts;
    obj.region.push_back(right + L * up_at(right));
    obj.region.push_back(left + L * up_at(left));
    auto inside = [&](const Eigen::Vector2d& p) {
      return PointInPolygon(obj.region, p) || DistanceToBoundary(obj.region, p) <= o.g_margin_px;
    };
    // E_i: chains of other segments joined to E*_i by a common endpoint (or a T-junction) and wholly
    // inside G_i; breadth first, limited depth.
    std::vector<int> frontier = obj.base;
    frontier.insert(frontier.end(), obj.edges.begin(), obj.edges.end());  // upper edges taken from E above
    std::vector<int> members = frontier;
    for (int depth = 0; depth < o.max_chain_depth && !frontier.empty(); ++depth) {
      std::vector<int> next;
      for (int j = 0; j < n; ++j) {
        if (taken[j] || sa.labels[j] == SegmentLabel::kBoundary) continue;
        const Segment& t = S[j];
        if (!inside(t.a) || !inside(t.b)) continue;
        bool joined = false;
        for (int f : frontier) {
          const Segment& s = S[f];
          if (EndGap(s, t) <= o.join_px || PointSegDist(t.a, s) <= o.join_px || PointSegDist(t.b, s) <= o.join_px ||
              PointSegDist(s.a, t) <= o.join_px || PointSegDist(s.b, t) <= o.join_px) {
            joined = true;
            break;
          }
        }
        if (joined) {
          taken[j] = 1;
          next.push_back(j);
          obj.edges.push_back(j);
          sa.labels[j] = SegmentLabel::kObject;
          obj.touches_border = obj.touches_border || touches(t.a) || touches(t.b);
        }
      }
      members.insert(members.end(), next.begin(), next.end());
      frontier.swap(next);
    }
    // Seed 000, 3.B: E_i holds the object's other edges inside its image, also those joined to nothing.
    // A dark staircase's tread edges break into pieces under the noise, and the pieces inside its
    // outline meet no chain. Inside the outline's convex hull nothing else can show: the object hides
    // what lies behind it.
    std::vector<cv::Point2f> ends;
    for (int i : members) ends.emplace_back(S[i].a.x(), S[i].a.y()), ends.emplace_back(S[i].b.x(), S[i].b.y());
    std::vector<cv::Point2f> hull_cv;
    if (ends.size() >= 3) cv::convexHull(ends, hull_cv);
    Polygon2 hull;
    for (const auto& q : hull_cv) hull.emplace_back(q.x, q.y);
    if (hull.size() >= 3) {
      for (int j = 0; j < n; ++j) {
        if (taken[j] || sa.labels[j] == SegmentLabel::kBoundary) continue;
        if (!PointInPolygon(hull, S[j].a) || !PointInPolygon(hull, S[j].b)) continue;
        taken[j] = 1;
        obj.edges.push_back(j);
        sa.labels[j] = SegmentLabel::kObject;
      }
    }
  }
  return sa;
}

std::vector<LabelledSegment> Labelled(const SceneAnalysis& scene) {
  std::vector<LabelledSegment> out;
  out.reserve(scene.segments.size());
  for (size_t i = 0; i < scene.segments.size(); ++i)
    out.push_back({scene.segments[i].a, scene.segments[i].b, scene.labels[i]});
  return out;
}

}  // namespace guidance::perception
