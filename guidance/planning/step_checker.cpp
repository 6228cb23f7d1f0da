#include "guidance/planning/step_checker.h"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace guidance {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

using V2 = Eigen::Vector2d;

// A convex polygon of at most 8 vertices on the stack (the inner loops allocate nothing).
struct SmallPoly {
  std::array<V2, 8> v;
  size_t n = 0;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // bounds
  void Bounds() {
    x0 = y0 = std::numeric_limits<double>::infinity();
    x1 = y1 = -x0;
    for (size_t i = 0; i < n; ++i)
      x0 = std::min(x0, v[i].x()), x1 = std::max(x1, v[i].x()), y0 = std::min(y0, v[i].y()), y1 = std::max(y1, v[i].y());
  }
};

// The same corners as RectangleCorners (counter-clockwise), for a yaw with cosine c and sine s.
SmallPoly RectCS(const V2& centre, double c, double s, double length, double width) {
  const V2 ex(c, s);
  const V2 ey(-ex.y(), ex.x());
  const double hl = 0.5 * length, hw = 0.5 * width;
  SmallPoly p;
  p.n = 4;
  p.v = {centre - hl * ex - hw * ey, centre + hl * ex - hw * ey, centre + hl * ex + hw * ey, centre - hl * ex + hw * ey};
  p.Bounds();
  return p;
}

SmallPoly Rect(const V2& centre, double yaw, double length, double width) {
  return RectCS(centre, std::cos(yaw), std::sin(yaw), length, width);
}

SmallPoly FootRect(const Pose2& p, const FootGeometry& foot) { return Rect(p.p(), p.yaw, foot.length, foot.width); }

double SignedAreaN(const V2* p, size_t n) {
  double a = 0;
  for (size_t i = 0; i < n; ++i) a += Cross(p[i], p[(i + 1) % n]);
  return 0.5 * a;
}

// Separating axis test over the edges of both (touching counts as overlap), as ConvexOverlap.
bool OverlapN(const V2* a, size_t na, const V2* b, size_t nb) {
  auto separated = [](const V2* p, size_t n, const V2* q, size_t m) {
    const double orient = SignedAreaN(p, n) >= 0 ? 1.0 : -1.0;
    for (size_t i = 0; i < n; ++i) {
      const V2 e = p[(i + 1) % n] - p[i];
      bool all_out = true;
      for (size_t j = 0; j < m; ++j)
        if (orient * Cross(e, q[j] - p[i]) >= 0) {
          all_out = false;
          break;
        }
      if (all_out) return true;
    }
    return false;
  };
  return !separated(a, na, b, nb) && !separated(b, nb, a, na);
}

// Bounds apart by more than a hair: the polygons cannot overlap (and the exact test agrees).
bool BoundsApart(const SmallPoly& p, const StepChecker::Solid& s) {
  constexpr double kHair = 1e-9;
  return p.x1 < s.ax0 - kHair || p.x0 > s.ax1 + kHair || p.y1 < s.ay0 - kHair || p.y0 > s.ay1 + kHair;
}

bool Touches(const SmallPoly& p, const StepChecker::Solid& s) {
  return !BoundsApart(p, s) && OverlapN(p.v.data(), p.n, s.enlarged.data(), s.enlarged.size());
}

// Andrew's monotone chain (counter-clockwise) of two rectangles' corners, as ConvexHull.
SmallPoly HullOf(const SmallPoly& a, const SmallPoly& b) {
  std::array<V2, 16> pts;
  size_t m = 0;
  for (size_t i = 0; i < a.n && i < 8; ++i) pts[m++] = a.v[i];
  for (size_t i = 0; i < b.n && i < 8; ++i) pts[m++] = b.v[i];
  std::sort(pts.begin(), pts.begin() + static_cast<long>(m), [](const V2& p, const V2& q) {
    return p.x() < q.x() || (p.x() == q.x() && p.y() < q.y());
  });
  std::array<V2, 34> h;
  size_t k = 0;
  for (size_t i = 0; i < m; ++i) {
    while (k >= 2 && Cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = m - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 1] - h[k - 2], pts[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  SmallPoly out;
  out.n = std::min<size_t>(k - 1, 8);
  for (size_t i = 0; i < out.n; ++i) out.v[i] = h[i];
  out.Bounds();
  return out;
}

// Corners of an extent [xmin, xmax] x [ymin, ymax] given in `frame`, counter-clockwise.
Polygon2 ExtentCorners(const Pose2& frame, double xmin, double xmax, double ymin, double ymax) {
  return {frame.Apply({xmin, ymin}), frame.Apply({xmax, ymin}), frame.Apply({xmax, ymax}), frame.Apply({xmin, ymax})};
}

std::string Fmt(double v) {  // 3 significant digits, as a person reads them
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace

const char* Name(RefusalKind k) {
  switch (k) {
    case RefusalKind::kNone: return "none";
    case RefusalKind::kSwing: return "swing";
    case RefusalKind::kStance: return "stance";
    case RefusalKind::kArea: return "area";
    case RefusalKind::kLimit: return "limit";
    case RefusalKind::kLengthChange: return "length_change";
  }
  return "?";
}

std::string CheckOptions::Validate() const {
  auto bad = [](double v) { return !std::isfinite(v) || v < 0; };
  if (bad(k_sigma)) return "planner: k_sigma must be finite and >= 0";
  if (bad(support_margin)) return "planner: support_margin must be finite and >= 0 m";
  if (bad(riser_margin)) return "planner: riser_margin must be finite and >= 0 m";
  if (bad(tread_end_margin)) return "planner: tread_end_margin must be finite and >= 0 m";
  if (bad(stairs_floor_margin)) return "planner: stairs_floor_margin must be finite and >= 0 m";
  if (bad(beyond_stairs_top)) return "planner: beyond_stairs_top must be finite and >= 0 m";
  if (bad(area_margin)) return "planner: area_margin must be finite and >= 0 m";
  if (bad(sweep_skin) || sweep_skin > 0.01) return "planner: sweep_skin must be in [0, 0.01] m";
  if (!(max_sweep_yaw_step > 0) || !std::isfinite(max_sweep_yaw_step)) return "planner: max_sweep_yaw_step must be > 0 rad";
  if (bad(limit_tolerance)) return "planner: limit_tolerance must be >= 0 m";
  if (!(bullet_margin > 0) || bullet_margin > 0.01) return "planner: bullet_margin must be in (0, 0.01] m";
  if (!(prefilter_slack >= 0.002) || prefilter_slack > 0.1) return "planner: prefilter_slack must be in [0.002, 0.1] m";
  return {};
}

bool ConvexOverlap(const Polygon2& a, const Polygon2& b) {
  auto separated = [](const Polygon2& p, const Polygon2& q) {
    const double orient = SignedArea(p) >= 0 ? 1.0 : -1.0;
    for (size_t i = 0, n = p.size(); i < n; ++i) {
      const Eigen::Vector2d e = p[(i + 1) % n] - p[i];
      // q entirely on the outer side of edge i of p.
      bool all_out = true;
      for (const auto& v : q)
        if (orient * Cross(e, v - p[i]) >= 0) { all_out = false; break; }
      if (all_out) return true;
    }
    return false;
  };
  return !separated(a, b) && !separated(b, a);
}

Polygon2 ConvexHull(Polygon2 pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (pts.size() < 3) return pts;
  Polygon2 h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 1] - h[k - 2], pts[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

std::vector<SweepPose> SwingProfile(const Foothold& from, const Foothold& to, double apex_z,
                                    const SecurityMargins& m, bool vertical_lift) {
  const double L = (to.pose.p() - from.pose.p()).norm();
  const double db = vertical_lift ? 0.0 : std::max(m.delta_b, 0.0), da = std::max(m.delta_a, 0.0);
  double ub = 0.5, ua = 0.5;  // fractions of the travel where the rise ends and the descent begins
  if (L > 1e-9 && db + da > 0) {
    const double scale = std::min(1.0, L / (db + da));
    ub = db * scale / L;
    ua = 1.0 - da * scale / L;
  }
  const double dyaw = WrapAngle(to.pose.yaw - from.pose.yaw);
  auto at = [&](double u, double z) {
    return SweepPose{from.pose.x + u * (to.pose.x - from.pose.x), from.pose.y + u * (to.pose.y - from.pose.y), z,
                     from.pose.yaw + u * dyaw};
  };
  std::vector<SweepPose> path{at(0, from.z), at(ub, apex_z)};
  if (ua > ub + 1e-12) path.push_back(at(ua, apex_z));
  path.push_back(at(1, to.z));
  return path;
}

StepChecker::StepChecker(const std::vector<Obstacle>& obstacles, const Polygon2& area_F, const RobotModel& robot,
                         const CheckOptions& options, const Eigen::Vector2d& viewpoint_F)
    : robot_(robot), options_(options), area_F_(area_F) {
  const SecurityMargins& mg = robot.margins;
  std::vector<CollisionBox> boxes, raw_boxes;
  for (const Obstacle& o : obstacles) {
    // 1-sigma uncertainty of a face along its normal: the base position, half the size, and the yaw
    // times the farthest point of the face from the centre (half the width for the faces across x, half
    // the length for those along it).
    const double hl = 0.5 * o.length, hw = 0.5 * o.width;
    auto face_grow = [&](double lever) {
      return options.k_sigma * std::sqrt(o.sigma_pos * o.sigma_pos + 0.25 * o.sigma_size * o.sigma_size +
                                         (lever * o.sigma_yaw) * (lever * o.sigma_yaw));
    };
    const double grow_x = face_grow(hw), grow_y = face_grow(hl);
    const Eigen::Vector2d v = o.pose.Inverse().Apply(viewpoint_F);  // viewpoint in the obstacle frame
    auto add = [&](int part, double xmin, double xmax, double ymin, double ymax, double z_top, double z_top_enl) {
      Solid s;
      s.id = o.id;
      s.part = part;
      s.cls = o.cls;
      s.frame = o.pose;
      s.xmin = xmin, s.xmax = xmax, s.ymin = ymin, s.ymax = ymax;
      // Seed 001 Fig. 3: eps1 on the faces the robot approaches (those it sees), eps2 behind. A riser is
      // stepped up to, not avoided: it keeps the tread's own margin from a swing (and riser_margin from a
      // toe standing before it, in the stance check), its uncertainty still grows it.
      const double near_x = o.cls == ObstacleClass::kStairs ? options.support_margin : (v.x() < xmin ? mg.eps1 : mg.eps2);
      s.exmin = xmin - (near_x + grow_x);
      s.exmax = xmax + ((v.x() > xmax ? mg.eps1 : mg.eps2) + grow_x);
      const double side_min = o.cls == ObstacleClass::kStairs ? options.stairs_floor_margin : 0.0;
      s.eymin = ymin - (std::max(side_min, v.y() < ymin ? mg.eps1 : mg.eps2) + grow_y);
      s.eymax = ymax + (std::max(side_min, v.y() > ymax ? mg.eps1 : mg.eps2) + grow_y);
      s.z_base = o.z;
      s.z_top = z_top;
      s.z_top_enlarged = z_top_enl;
      s.length_along = std::min(o.length, o.width);
      s.grow_x = grow_x, s.grow_y = grow_y;
      s.footprint = ExtentCorners(o.pose, xmin, xmax, ymin, ymax);
      s.enlarged = ExtentCorners(o.pose, s.exmin, s.exmax, s.eymin, s.eymax);
      if (o.cls == ObstacleClass::kStairs)
        s.toe_guard = ExtentCorners(
            o.pose, xmin - ((part == 0 ? std::max(options.riser_margin, options.stairs_floor_margin) : options.riser_margin) + grow_x),
            s.exmax, s.eymin, s.eymax);
      s.ax0 = s.ay0 = std::numeric_limits<double>::infinity();
      s.ax1 = s.ay1 = -s.ax0;
      for (const auto& c : s.enlarged)
        s.ax0 = std::min(s.ax0, c.x()), s.ax1 = std::max(s.ax1, c.x()), s.ay0 = std::min(s.ay0, c.y()),
        s.ay1 = std::max(s.ay1, c.y());
      CollisionBox b;
      b.id = o.id;
      b.part = part;
      const Eigen::Vector2d c = o.pose.Apply({0.5 * (s.exmin + s.exmax), 0.5 * (s.eymin + s.eymax)});
      b.x = c.x(), b.y = c.y(), b.yaw = o.pose.yaw;
      b.half_length = 0.5 * (s.exmax - s.exmin);
      b.half_width = 0.5 * (s.eymax - s.eymin);
      b.z_min = o.z - 0.05;  // reaches below the floor so that nothing slips under it
      b.z_max = z_top_enl;
      CollisionBox raw = b;
      const Eigen::Vector2d rc = o.pose.Apply({0.5 * (xmin + xmax), 0.5 * (ymin + ymax)});
      raw.x = rc.x(), raw.y = rc.y();
      raw.half_length = 0.5 * (xmax - xmin), raw.half_width = 0.5 * (ymax - ymin);
      raw.z_max = z_top;
      solids_.push_back(std::move(s));
      boxes.push_back(b);
      raw_boxes.push_back(raw);
    };
    if (o.cls == ObstacleClass::kStairs) {
      // Staircase: block i spans from the start of tread i to the staircase's end (x climbing).
      double x0 = -hl, z = o.z;
      if (o.steps.empty()) {
        add(0, -hl, hl, -hw, hw, o.z + o.height, o.z + o.height);
      } else {
        for (size_t i = 0; i < o.steps.size(); ++i) {
          z += o.steps[i].rise;
          if (x0 < hl - 1e-9) add(static_cast<int>(i), x0, hl, -hw, hw, z, z);  // tread tops: not raised
          x0 += o.steps[i].depth;
        }
        if (options.beyond_stairs_top > 0) {
          add(static_cast<int>(o.steps.size()), hl, hl + options.beyond_stairs_top, -hw, hw, z + 0.5, z + 0.5);
          solids_.back().cls = ObstacleClass::kGoAround;  // not a tread: never stood on
        }
      }
      // Standing on this staircase: its base is the floor.
      if (std::abs(v.x()) <= hl && std::abs(v.y()) <= hw) floor_z_ = o.z;
    } else {
      add(0, -hl, hl, -hw, hw, o.z + o.height, o.z + o.height + options.k_sigma * o.sigma_size);
    }
  }
  world_ = std::make_unique<CollisionWorld>(boxes, options.bullet_margin, options.prefilter_slack);
  raw_world_ = std::make_unique<CollisionWorld>(raw_boxes, options.bullet_margin, options.prefilter_slack);
}

Foothold StepChecker::SurfaceAt(const Pose2& pose) const {
  Foothold f{pose, floor_z_, -1};
  for (const Solid& s : solids_) {
    if (s.cls != ObstacleClass::kStairs) continue;
    const Eigen::Vector2d q = s.frame.Inverse().Apply(pose.p());
    if (q.x() >= s.xmin && q.x() <= s.xmax && q.y() >= s.ymin && q.y() <= s.ymax && s.z_top > f.z)
      f.z = s.z_top, f.surface = 1000 * s.id + s.part;
  }
  return f;
}

int StepChecker::InsideSolid(const Foothold& f, double tolerance) const {
  // Shrunk by the tolerance too: a foot that only touches a face is not inside.
  const SmallPoly foot = Rect(f.pose.p(), f.pose.yaw, std::max(robot_.foot.length - 2 * tolerance, 1e-6),
                              std::max(robot_.foot.width - 2 * tolerance, 1e-6));
  for (size_t i = 0; i < solids_.size(); ++i) {
    const Solid& s = solids_[i];
    if (s.z_top <= f.z + tolerance || BoundsApart(foot, s)) continue;
    const Polygon2 raw = ExtentCorners(s.frame, s.xmin, s.xmax, s.ymin, s.ymax);
    if (OverlapN(foot.v.data(), foot.n, raw.data(), raw.size())) return static_cast<int>(i);
  }
  return -1;
}

std::optional<Refusal> StepChecker::CheckRise(const Foothold& stance, const Foothold& landing) const {
  const double rise = std::abs(landing.z - stance.z);
  if (rise > robot_.limits.max_rise + options_.limit_tolerance)
    return Refusal{RefusalKind::kLimit, -1, "",
                   "feet " + Fmt(rise) + " m apart in height, over max_rise " + Fmt(robot_.limits.max_rise) + " m"};
  return std::nullopt;
}

StanceResult StepChecker::CheckStance(const Pose2& pose) const {
  StanceResult r;
  r.foothold = {pose, floor_z_, -1};
  const SmallPoly foot = FootRect(pose, robot_.foot);
  if (area_F_.size() >= 3) {
    for (size_t i = 0; i < foot.n; ++i)
      if (const V2& c = foot.v[i]; !PointInPolygon(area_F_, c) || DistanceToBoundary(area_F_, c) < options_.area_margin) {
        r.refusal = {RefusalKind::kArea, -1, "", "foot outside the walking area (margin " + Fmt(options_.area_margin) + " m)"};
        return r;
      }
  }
  // The highest staircase block whose enlarged footprint the foot touches is its only possible support.
  const Solid* support = nullptr;
  for (const Solid& s : solids_) {
    if (!Touches(foot, s)) continue;
    if (s.cls != ObstacleClass::kStairs) {
      r.refusal = {RefusalKind::kStance, s.id, "", "foot on obstacle " + std::to_string(s.id) + " or its margin"};
      return r;
    }
    if (support != nullptr && support->id != s.id) {
      r.refusal = {RefusalKind::kStance, s.id, "", "foot across two staircases"};
      return r;
    }
    if (support == nullptr || s.z_top > support->z_top) support = &s;
  }
  if (support != nullptr) {
    // Fully on this tread: inside the block shrunk by the support margin (never straddling a riser).
    const double mx = options_.support_margin + support->grow_x, my = options_.tread_end_margin + support->grow_y;
    const Pose2 inv = support->frame.Inverse();
    for (size_t i = 0; i < foot.n; ++i) {
      const Eigen::Vector2d q = inv.Apply(foot.v[i]);
      if (q.x() < support->xmin + mx || q.x() > support->xmax - mx || q.y() < support->ymin + my ||
          q.y() > support->ymax - my) {
        r.refusal = {RefusalKind::kStance, support->id, "",
                     "foot straddles the edge of step " + std::to_string(support->part + 1) + " of staircase " +
                         std::to_string(support->id)};
        return r;
      }
    }
    r.foothold.z = support->z_top;
    r.foothold.surface = 1000 * support->id + support->part;
  }
  // The riser ahead, if any: the toe keeps riser_margin from it (a toe set down against a riser mapped
  // a few mm off touches it), stairs_floor_margin from the first.
  for (const Solid& s : solids_) {
    if (s.cls != ObstacleClass::kStairs || s.z_top <= r.foothold.z + 1e-9) continue;
    if (OverlapN(foot.v.data(), foot.n, s.toe_guard.data(), s.toe_guard.size())) {
      const double margin = s.part == 0 ? std::max(options_.riser_margin, options_.stairs_floor_margin) : options_.riser_margin;
      r.refusal = {RefusalKind::kStance, s.id, "",
                   "toe within " + Fmt(margin) + " m of the riser of step " + std::to_string(s.part + 1) +
                       " of staircase " + std::to_string(s.id)};
      return r;
    }
  }
  r.ok = true;
  return r;
}

SwingResult StepChecker::CheckSwing(const Foothold& from, const Foothold& to, double clearance, bool from_placed) const {
  SwingResult r;
  const RobotLimits& lim = robot_.limits;
  // A staircase is known from its front only (side views move none of its faces): a foot enters it
  // from in front of its first riser, never over its side, where a tread mapped short hides a higher one.
  if (to.surface >= 0 && (from.surface < 0 || from.surface / 1000 != to.surface / 1000)) {
    for (const Solid& s : solids_) {
      if (s.cls != ObstacleClass::kStairs || s.id != to.surface / 1000 || s.part != 0) continue;
      const Eigen::Vector2d q = s.frame.Inverse().Apply(from.pose.p());
      if (q.x() >= s.xmin || q.y() < s.ymin || q.y() > s.ymax) {
        r.refusal = {RefusalKind::kSwing, s.id, "", "foot enters staircase " + std::to_string(s.id) + " over its side"};
        return r;
      }
    }
  }
  const double ca = std::cos(from.pose.yaw), sa = std::sin(from.pose.yaw);
  const double cb = std::cos(to.pose.yaw), sb = std::sin(to.pose.yaw);
  const SmallPoly corridor = HullOf(RectCS(from.pose.p(), ca, sa, robot_.foot.length, robot_.foot.width),
                                    RectCS(to.pose.p(), cb, sb, robot_.foot.length, robot_.foot.width));
  if (area_F_.size() >= 3) {
    for (size_t i = 0; i < corridor.n; ++i)
      if (!PointInPolygon(area_F_, corridor.v[i])) {
        r.refusal = {RefusalKind::kArea, -1, "", "swing leaves the walking area"};
        return r;
      }
  }
  // Seed 001 Fig. 3: the swing clears the highest obstacle under its path by c.
  const double ground = std::max(from.z, to.z);
  double top = ground;
  const SmallPoly start_sole = RectCS(from.pose.p(), ca, sa, robot_.foot.length, robot_.foot.width);
  for (const Solid& s : solids_) {
    if (!Touches(corridor, s)) continue;
    // A go_around obstacle is walked around, never over, however low it was measured: its depth or
    // height may be a lower bound (a barrier whose top face was not seen reads as a thin go_around),
    // and a swing that clears the part seen may come down on the rest. A sole already over it (the
    // map moved after it was set down) may still lift out of it.
    if (s.cls == ObstacleClass::kGoAround && s.z_top > ground + options_.limit_tolerance &&
        OverlapN(corridor.v.data(), corridor.n, s.footprint.data(), s.footprint.size()) &&
        !OverlapN(start_sole.v.data(), start_sole.n, s.footprint.data(), s.footprint.size())) {
      r.refusal = {RefusalKind::kSwing, s.id, "", "swing passes over go_around obstacle " + std::to_string(s.id)};
      return r;
    }
    if (s.cls == ObstacleClass::kStepOver) {
      const double h = s.z_top - s.z_base;
      if (h > lim.max_step_over_height + options_.limit_tolerance ||
          s.length_along > lim.max_step_over_length + options_.limit_tolerance) {
        r.refusal = {RefusalKind::kLimit, s.id, "",
                     "obstacle " + std::to_string(s.id) + " (" + Fmt(s.length_along) + " x " + Fmt(h) +
                         " m) exceeds the step-over limit " + Fmt(lim.max_step_over_length) + " x " +
                         Fmt(lim.max_step_over_height) + " m"};
        return r;
      }
      top = std::max(top, s.z_top_enlarged);
    } else if (s.cls == ObstacleClass::kStairs) {
      top = std::max(top, s.z_top);
    }
    // go_around obstacles are never lifted over: if the sweep meets one, it collides.
  }
  r.apex_z = top + clearance;
  // The swept box: constant yaw per piece, grown by what the turn of that piece could add at a corner.
  const double dyaw = std::abs(WrapAngle(to.pose.yaw - from.pose.yaw));
  const int pieces = std::max(1, static_cast<int>(std::ceil(dyaw / options_.max_sweep_yaw_step)));
  const double piece_turn = dyaw / pieces;
  const double grow = 0.5 * std::hypot(robot_.foot.length, robot_.foot.width) * piece_turn * 0.5;
  // Nothing near the swept area: Bullet could not hit anything. A turning foot's corners stay within the
  // sagitta r (1 - cos(turn / 2)) of the hull of its end poses; the pieces add `grow`.
  bool near = false;
  if (!solids_.empty()) {
    const double sagitta = 0.5 * std::hypot(robot_.foot.length, robot_.foot.width) * (1 - std::cos(0.5 * dyaw));
    const double g2 = 2 * (grow + sagitta) + 1e-6;
    const SmallPoly hull = HullOf(RectCS(from.pose.p(), ca, sa, robot_.foot.length + g2, robot_.foot.width + g2),
                                  RectCS(to.pose.p(), cb, sb, robot_.foot.length + g2, robot_.foot.width + g2));
    for (const Solid& s : solids_) near = near || Touches(hull, s);
  }
  if (!near) {
    r.ok = true;
    return r;
  }
  // A foot already within an obstacle's margin (the map moved after it was set down) may lift out of
  // it: its lift is checked against the raw solids, the rest of the swing with the margins as ever.
  bool start_in_margin = false;
  for (const Solid& s : solids_) start_in_margin = start_in_margin || (s.z_top > from.z + options_.limit_tolerance && Touches(start_sole, s));
  // Sweeps one profile; the refusal of its first hit (empty when none) and whether that hit was the lift
  // of a foot already placed, which may go straight up (a planned foot keeps Delta_b, seed 001 Fig. 3:
  // plans that counted on lifting straight up set toes at risers and barriers, and the next map, a few
  // mm off, left those feet inside them).
  auto sweep = [&](bool vertical_lift) -> std::pair<Refusal, bool> {
    const std::vector<SweepPose> profile = SwingProfile(from, to, r.apex_z, robot_.margins, vertical_lift);
    const double skin = options_.sweep_skin;
    for (size_t i = 0; i + 1 < profile.size(); ++i) {
      for (int k = 0; k < pieces; ++k) {
        auto lerp = [&](double u) {
          const SweepPose &a = profile[i], &c = profile[i + 1];
          return SweepPose{a.x + u * (c.x - a.x), a.y + u * (c.y - a.y), a.z + u * (c.z - a.z) + skin,
                           a.yaw + u * (c.yaw - a.yaw)};
        };
        SweepPose p0 = lerp(static_cast<double>(k) / pieces), p1 = lerp(static_cast<double>(k + 1) / pieces);
        const double mid_yaw = 0.5 * (p0.yaw + p1.yaw);
        p0.yaw = p1.yaw = mid_yaw;
        // A lift straight up moves toward nothing: only an obstacle over the sole itself can meet it, so
        // it is checked against the raw solids (the margins' 3D collision skin had kept a trailing foot
        // a few mm from a barrier's margin on the floor: no step left, straddling it).
        const CollisionWorld& world = i == 0 && (start_in_margin || vertical_lift) ? *raw_world_ : *world_;
        const SweepHit hit = world.SweepSegment(p0, p1, 0.5 * robot_.foot.length + grow,
                                                  0.5 * robot_.foot.width + grow, robot_.foot.height);
        if (hit.hit)
          return {Refusal{RefusalKind::kSwing, hit.id, "",
                          "swing foot hits obstacle " + std::to_string(hit.id) +
                              (hit.part > 0 ? " (step " + std::to_string(hit.part + 1) + ")" : std::string()) +
                              " in phase " + (i == 0 ? "lift" : (i + 2 == profile.size() ? "set-down" : "transfer"))},
                  i == 0 && from_placed};
      }
    }
    return {Refusal{}, false};
  };
  // The lift over Delta_b; when a placed foot's lift hits, straight up (nothing stands over the sole itself).
  auto [refusal, retry_straight_up] = sweep(false);
  if (retry_straight_up && sweep(true).first.detail.empty()) {
    refusal = {};
    r.vertical_lift = true;
  }
  r.ok = refusal.detail.empty();
  r.refusal = std::move(refusal);
  return r;
}

}  // namespace guidance
