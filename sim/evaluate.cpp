#include "sim/evaluate.h"

#include <algorithm>
#include <cmath>

namespace sim {

using guidance::Polygon2;
using guidance::Pose2;

std::string EvaluationOptions::Validate() const {
  if (!(swing_sample > 0 && swing_sample <= 0.05)) return "swing_sample: must be in (0, 0.05] m";
  if (!(support_tolerance >= 0)) return "support_tolerance: must be >= 0";
  if (support_grid < 2) return "support_grid: must be >= 2";
  return {};
}

static Polygon2 Sole(const guidance::FootGeometry& f, const Pose2& p) {
  return guidance::RectangleCorners(p.p(), p.yaw, f.length, f.width);
}

static bool OverlapsCircle(const Polygon2& rect, const Eigen::Vector2d& c, double r) {
  return guidance::PointInPolygon(rect, c) || guidance::DistanceToBoundary(rect, c) < r;
}

// Footprint overlap with positive area (touching edges do not count).
static bool Overlaps(const Polygon2& a, const Polygon2& b) {
  // Separating axis test on two convex quadrilaterals; shrink by a micrometre so touching is no overlap.
  auto axes = [](const Polygon2& p, std::vector<Eigen::Vector2d>& out) {
    for (size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector2d e = p[(i + 1) % p.size()] - p[i];
      out.emplace_back(-e.y(), e.x());
    }
  };
  std::vector<Eigen::Vector2d> ax;
  axes(a, ax);
  axes(b, ax);
  for (auto n : ax) {
    if (n.norm() < 1e-12) continue;
    n.normalize();
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (const auto& p : a) amin = std::min(amin, n.dot(p)), amax = std::max(amax, n.dot(p));
    for (const auto& p : b) bmin = std::min(bmin, n.dot(p)), bmax = std::max(bmax, n.dot(p));
    if (amax <= bmin + 1e-6 || bmax <= amin + 1e-6) return false;
  }
  return true;
}

static Polygon2 BoxFootprint(const Box3& b) {
  return guidance::RectangleCorners(b.X_WB.translation().head<2>(), Pose2::From3d(b.X_WB).yaw, b.size.x(), b.size.y());
}

std::optional<Violation> CheckSwing(const SceneGeometry& g, const guidance::FootGeometry& foot, const FootPlacement& from,
                                    const FootPlacement& to, double top, double lift_run, double lower_run,
                                    const EvaluationOptions& o) {
  const double length = (to.pose.p() - from.pose.p()).norm();
  const int n = std::max(2, static_cast<int>(std::ceil(length / o.swing_sample)) + 1);
  const double dyaw = guidance::WrapAngle(to.pose.yaw - from.pose.yaw);
  for (int i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / (n - 1);
    const Pose2 p{from.pose.x + s * (to.pose.x - from.pose.x), from.pose.y + s * (to.pose.y - from.pose.y),
                  from.pose.yaw + s * dyaw};
    const double z = guidance::SwingHeightAt(s * length, length, from.z, to.z, top, lift_run, lower_run);
    const Polygon2 sole = Sole(foot, p);
    for (const auto& b : g.boxes)
      if (z < b.size.z() - 1e-6 && Overlaps(sole, BoxFootprint(b))) return Violation{"swing", b.id};
    for (const auto& c : g.cylinders)
      if (z < c.height - 1e-6 && OverlapsCircle(sole, c.base_centre.head<2>(), c.radius)) return Violation{"swing", c.id};
  }
  return std::nullopt;
}

std::optional<Violation> CheckStance(const SceneGeometry& g, const guidance::FootGeometry& foot, const Pose2& at, double* z,
                                     const EvaluationOptions& o) {
  double lo = 1e300, hi = -1e300;
  std::string id_hi;
  const int n = o.support_grid;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d q((i / (n - 1.0) - 0.5) * foot.length, (j / (n - 1.0) - 0.5) * foot.width);
      std::string id;
      const double h = SurfaceHeight(g, at.Apply(q), &id);
      lo = std::min(lo, h);
      if (h > hi) hi = h, id_hi = id;
    }
  if (hi - lo > o.support_tolerance) return Violation{"stance", id_hi};
  if (!id_hi.empty() && hi > 0) {
    // Only stair treads are surfaces to stand on; the top of a box or a cylinder is not.
    const bool tread = std::any_of(g.boxes.begin(), g.boxes.end(),
                                   [&](const Box3& b) { return b.id == id_hi && b.stair; });
    if (!tread) return Violation{"stance", id_hi};
  }
  if (z) *z = hi;
  return std::nullopt;
}

bool FootInsideArea(const Polygon2& area, const guidance::FootGeometry& foot, const Pose2& at) {
  for (const auto& c : Sole(foot, at))
    if (!guidance::PointInPolygon(area, c)) return false;
  return true;
}

Polygon2 BaseFootprint(const SimObstacle& o) {
  switch (o.kind) {
    case SimObstacle::Kind::kBox: return guidance::RectangleCorners({o.x, o.y}, o.yaw, o.length, o.width);
    case SimObstacle::Kind::kStairs: {
      double total = 0;
      for (const auto& s : o.steps) total += s.depth;
      const Eigen::Vector2d c = Eigen::Vector2d(o.x, o.y) + 0.5 * total * Eigen::Vector2d(std::cos(o.yaw), std::sin(o.yaw));
      return guidance::RectangleCorners(c, o.yaw, total, o.width);
    }
    case SimObstacle::Kind::kCylinder: {
      Polygon2 p;
      for (int i = 0; i < 16; ++i) {
        const double a = 2 * guidance::kPi * i / 16;
        p.emplace_back(o.x + o.radius * std::cos(a), o.y + o.radius * std::sin(a));
      }
      return p;
    }
  }
  return {};
}

double DistanceToBase(const SimObstacle& o, const Eigen::Vector2d& p) {
  if (o.kind == SimObstacle::Kind::kCylinder) return std::max(0.0, (p - Eigen::Vector2d(o.x, o.y)).norm() - o.radius);
  const Polygon2 poly = BaseFootprint(o);
  return guidance::PointInPolygon(poly, p) ? 0.0 : guidance::DistanceToBoundary(poly, p);
}

guidance::Obstacle TrueObstacle(const SimObstacle& o, const guidance::RobotModel& robot) {
  guidance::Obstacle t;
  t.source_id = o.id;
  switch (o.kind) {
    case SimObstacle::Kind::kBox: {
      t.pose = {o.x, o.y, o.yaw};
      t.length = o.length, t.width = o.width, t.height = o.height;
      const bool over = o.height <= robot.limits.max_step_over_height && o.length <= robot.limits.max_step_over_length;
      t.cls = over ? guidance::ObstacleClass::kStepOver : guidance::ObstacleClass::kGoAround;
      break;
    }
    case SimObstacle::Kind::kCylinder:
      t.pose = {o.x, o.y, 0.0};
      t.length = t.width = 2 * o.radius, t.height = o.height;
      t.cls = guidance::ObstacleClass::kGoAround;
      break;
    case SimObstacle::Kind::kStairs: {
      double total = 0, h = 0;
      for (const auto& s : o.steps) total += s.depth, h += s.rise;
      const Eigen::Vector2d c = Eigen::Vector2d(o.x, o.y) + 0.5 * total * Eigen::Vector2d(std::cos(o.yaw), std::sin(o.yaw));
      t.pose = {c.x(), c.y(), o.yaw};
      t.length = total, t.width = o.width, t.height = h;
      t.steps = o.steps;
      t.cls = guidance::ObstacleClass::kStairs;
      break;
    }
  }
  return t;
}

}  // namespace sim
