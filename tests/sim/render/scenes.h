#pragma once
// Scenes and camera poses shared by the renderer's tests and benchmark.
#include "guidance/geometry/pose.h"
#include "sim/geometry.h"

#include <cmath>

namespace sim::test {

inline Box3 MakeBox(const std::string& id, double x, double y, double yaw, Eigen::Vector3d size, int gray) {
  Box3 b;
  b.id = id;
  b.X_WB = guidance::Pose2{x, y, yaw}.To3d(0.5 * size.z());
  b.size = size;
  b.gray = gray;
  return b;
}

// A floor large enough that nothing but the walking area's floor is in view.
inline SceneGeometry BigFloor() {
  SceneGeometry g;
  g.area = {{-30.0, -30.0}, {30.0, -30.0}, {30.0, 30.0}, {-30.0, 30.0}};
  return g;
}

// Seed 000 Fig. 4 (CONTRACT.md section 1): 8 x 4 m area, a barrier, a box too large to step
// over and a 3-step staircase at the end.
inline SceneGeometry JohnnieScene() {
  SceneGeometry g;
  g.area = {{-0.5, -2.0}, {7.5, -2.0}, {7.5, 2.0}, {-0.5, 2.0}};
  g.border_width = 0.10;
  g.boxes.push_back(MakeBox("barrier", 2.0, 0.0, 0.0, {0.04, 0.80, 0.08}, 60));
  g.boxes.push_back(MakeBox("box", 4.0, 0.0, guidance::DegToRad(10.0), {0.40, 0.50, 0.45}, 90));
  SimObstacle stairs;
  stairs.id = "stairs";
  stairs.kind = SimObstacle::Kind::kStairs;
  stairs.x = 6.2;
  stairs.width = 1.0;
  stairs.gray = 120;
  stairs.steps = {{0.30, 0.06}, {0.30, 0.06}, {0.60, 0.06}};
  for (const auto& b : StairBoxes(stairs)) g.boxes.push_back(b);
  return g;
}

// A camera at p_W looking along world yaw `yaw`, tilted down by `tilt` (rad).
inline Eigen::Isometry3d CameraAt(const Eigen::Vector3d& p_W, double yaw, double tilt) {
  return guidance::CameraPoseInFoot(p_W, yaw, 0.0, tilt);
}

// A camera at p_W looking at the point target_W.
inline Eigen::Isometry3d LookAt(const Eigen::Vector3d& p_W, const Eigen::Vector3d& target_W) {
  const Eigen::Vector3d d = target_W - p_W;
  return CameraAt(p_W, std::atan2(d.y(), d.x()), std::atan2(-d.z(), d.head<2>().norm()));
}

}  // namespace sim::test
