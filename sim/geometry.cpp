#include "sim/geometry.h"

#include <algorithm>
#include <cmath>

namespace sim {

const char* Name(SimObstacle::Kind k) {
  switch (k) {
    case SimObstacle::Kind::kBox: return "box";
    case SimObstacle::Kind::kCylinder: return "cylinder";
    case SimObstacle::Kind::kStairs: return "stairs";
  }
  return "?";
}

static Eigen::Isometry3d BoxPose(double x, double y, double yaw, double centre_z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, centre_z);
  return X;
}

std::vector<Box3> StairBoxes(const SimObstacle& s) {
  double total = 0.0;
  for (const auto& st : s.steps) total += st.depth;
  std::vector<Box3> boxes;
  const Eigen::Vector2d ex(std::cos(s.yaw), std::sin(s.yaw));
  double start = 0.0, top = 0.0;
  for (const auto& st : s.steps) {
    top += st.rise;
    const double len = total - start;  // block from the start of this tread to the staircase's end
    const Eigen::Vector2d c = Eigen::Vector2d(s.x, s.y) + (start + 0.5 * len) * ex;
    boxes.push_back({s.id, BoxPose(c.x(), c.y(), s.yaw, 0.5 * top), Eigen::Vector3d(len, s.width, top), s.gray, true});
    start += st.depth;
  }
  return boxes;
}

SceneGeometry BuildGeometry(const Scenario& scenario, const std::vector<SimObstacle>& obstacles) {
  SceneGeometry g;
  g.area = scenario.area;
  g.border_width = scenario.border_width;
  g.floor_gray = scenario.floor_gray;
  g.border_gray = scenario.border_gray;
  for (const auto& o : obstacles) {
    switch (o.kind) {
      case SimObstacle::Kind::kBox:
        g.boxes.push_back({o.id, BoxPose(o.x, o.y, o.yaw, 0.5 * o.height), Eigen::Vector3d(o.length, o.width, o.height),
                           o.gray});
        break;
      case SimObstacle::Kind::kCylinder:
        g.cylinders.push_back({o.id, Eigen::Vector3d(o.x, o.y, 0.0), o.radius, o.height, o.gray});
        break;
      case SimObstacle::Kind::kStairs: {
        auto b = StairBoxes(o);
        g.boxes.insert(g.boxes.end(), b.begin(), b.end());
        break;
      }
    }
  }
  return g;
}

double SurfaceHeight(const SceneGeometry& g, const Eigen::Vector2d& p, std::string* id) {
  double h = 0.0;
  if (id) id->clear();
  for (const auto& b : g.boxes) {
    const Eigen::Vector3d q = b.X_WB.inverse() * Eigen::Vector3d(p.x(), p.y(), b.X_WB.translation().z());
    if (std::abs(q.x()) <= 0.5 * b.size.x() && std::abs(q.y()) <= 0.5 * b.size.y() && b.size.z() > h) {
      h = b.size.z();
      if (id) *id = b.id;
    }
  }
  for (const auto& c : g.cylinders) {
    if ((p - c.base_centre.head<2>()).norm() <= c.radius && c.height > h) {
      h = c.height;
      if (id) *id = c.id;
    }
  }
  return h;
}

}  // namespace sim
