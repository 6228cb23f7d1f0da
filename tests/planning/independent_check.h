#pragma once
// An independent check of planned steps against the raw obstacle geometry, written without Bullet and
// without the planner's own geometry code: rectangles as corner lists, overlap by corner containment and
// edge crossings, the swing by dense sampling of the documented trajectory (rise over Delta_b, set down
// over Delta_a, apex_z in between).
#include "guidance/core/robot.h"
#include "guidance/core/types.h"

#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace guidance::testing {

struct Pt {
  double x, y;
};
using Rect = std::array<Pt, 4>;

inline Rect MakeRect(double cx, double cy, double yaw, double x0, double x1, double y0, double y1) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  auto at = [&](double u, double v) { return Pt{cx + c * u - s * v, cy + s * u + c * v}; };
  return {at(x0, y0), at(x1, y0), at(x1, y1), at(x0, y1)};
}

inline Rect FootRect(const Pose2& p, const FootGeometry& f) {
  return MakeRect(p.x, p.y, p.yaw, -f.length / 2, f.length / 2, -f.width / 2, f.width / 2);
}

inline double Orient(Pt a, Pt b, Pt c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

inline bool Inside(const Rect& r, Pt p) {  // r counter-clockwise; boundary counts as inside
  for (int i = 0; i < 4; ++i)
    if (Orient(r[static_cast<size_t>(i)], r[static_cast<size_t>((i + 1) % 4)], p) < -1e-12) return false;
  return true;
}

inline bool Cross(Pt a, Pt b, Pt c, Pt d) {
  const double o1 = Orient(a, b, c), o2 = Orient(a, b, d), o3 = Orient(c, d, a), o4 = Orient(c, d, b);
  return ((o1 > 0) != (o2 > 0)) && ((o3 > 0) != (o4 > 0));
}

inline bool Overlap(const Rect& a, const Rect& b) {
  for (const Pt& p : a)
    if (Inside(b, p)) return true;
  for (const Pt& p : b)
    if (Inside(a, p)) return true;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (Cross(a[static_cast<size_t>(i)], a[static_cast<size_t>((i + 1) % 4)], b[static_cast<size_t>(j)],
                b[static_cast<size_t>((j + 1) % 4)]))
        return true;
  return false;
}

// A raw solid: footprint rectangle and top height. Staircases give one solid per tread region (the part of
// the staircase where that tread is the top surface), boxes one.
struct RawSolid {
  int id;
  bool tread;
  int index;
  Rect rect;
  double top;
};

inline std::vector<RawSolid> RawSolids(const std::vector<Obstacle>& obstacles) {
  std::vector<RawSolid> out;
  for (const Obstacle& o : obstacles) {
    const double hl = o.length / 2, hw = o.width / 2;
    if (o.cls == ObstacleClass::kStairs && !o.steps.empty()) {
      double x = -hl, z = o.z;
      for (size_t i = 0; i < o.steps.size(); ++i) {
        z += o.steps[i].rise;
        const double x_end = i + 1 == o.steps.size() ? hl : std::min(hl, x + o.steps[i].depth);
        out.push_back({o.id, true, static_cast<int>(i), MakeRect(o.pose.x, o.pose.y, o.pose.yaw, x, x_end, -hw, hw), z});
        x += o.steps[i].depth;
      }
    } else {
      out.push_back({o.id, false, 0, MakeRect(o.pose.x, o.pose.y, o.pose.yaw, -hl, hl, -hw, hw), o.z + o.height});
    }
  }
  return out;
}

struct Violation {
  bool any = false;
  std::string what;
};

// A foot standing at `pose` with its sole at z: on the floor touching nothing, or entirely on one tread.
inline Violation CheckStanceIndependent(const Pose2& pose, double z, double floor_z,
                                        const std::vector<RawSolid>& solids, const FootGeometry& foot) {
  const Rect f = FootRect(pose, foot);
  std::vector<const RawSolid*> touched;
  for (const RawSolid& s : solids)
    if (Overlap(f, s.rect)) touched.push_back(&s);
  std::ostringstream m;
  if (touched.empty()) {
    if (std::abs(z - floor_z) > 1e-6) m << "foot on the floor at z " << z << " instead of " << floor_z;
  } else if (touched.size() > 1) {
    m << "foot touches " << touched.size() << " surfaces (first: obstacle " << touched[0]->id << ")";
  } else {
    const RawSolid& s = *touched[0];
    bool all_in = true;
    for (const Pt& p : f) all_in = all_in && Inside(s.rect, p);
    if (!s.tread) m << "foot on obstacle " << s.id;
    else if (!all_in) m << "foot straddles the edge of tread " << s.index << " of obstacle " << s.id;
    else if (std::abs(z - s.top) > 1e-6) m << "foot on tread at z " << z << " instead of " << s.top;
  }
  return {!m.str().empty(), m.str()};
}

// The sole height along the swing at travel fraction u (the documented profile, re-derived here).
inline double ProfileZ(double u, double L, double z0, double z1, double apex, const SecurityMargins& mg) {
  double ub = 0.5, ua = 0.5;
  if (L > 1e-9 && mg.delta_b + mg.delta_a > 0) {
    const double scale = std::min(1.0, L / (mg.delta_b + mg.delta_a));
    ub = mg.delta_b * scale / L;
    ua = 1.0 - mg.delta_a * scale / L;
  }
  if (u < ub) return z0 + (apex - z0) * (ub > 0 ? u / ub : 1.0);
  if (u > ua) return apex + (z1 - apex) * (ua < 1 ? (u - ua) / (1 - ua) : 1.0);
  return apex;
}

// The robot as a planned step swings it: a vertical lift has no lift run (Delta_b = 0).
inline RobotModel AsSwung(RobotModel r, bool vertical_lift) {
  if (vertical_lift) r.margins.delta_b = 0.0;
  return r;
}

inline Violation CheckSwingIndependent(const Pose2& a, double za, const Pose2& b, double zb, double apex,
                                       const std::vector<RawSolid>& solids, const RobotModel& robot,
                                       int samples = 400) {
  const double L = std::hypot(b.x - a.x, b.y - a.y);
  const double dyaw = std::remainder(b.yaw - a.yaw, 2 * M_PI);
  for (int i = 0; i <= samples; ++i) {
    const double u = static_cast<double>(i) / samples;
    const Pose2 p{a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.yaw + u * dyaw};
    const double z = ProfileZ(u, L, za, zb, apex, robot.margins);
    const Rect f = FootRect(p, robot.foot);
    for (const RawSolid& s : solids) {
      if (z >= s.top - 1e-9) continue;  // sole above it
      if (Overlap(f, s.rect)) {
        std::ostringstream m;
        m << "swing at u=" << u << " (sole z " << z << ") hits obstacle " << s.id << " part " << s.index
          << " (top " << s.top << ")";
        return {true, m.str()};
      }
    }
  }
  return {};
}

}  // namespace guidance::testing
