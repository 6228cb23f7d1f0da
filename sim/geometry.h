#pragma once
// The sim's true solid geometry in the world frame S_0, built from scenario obstacles: what the
// renderer draws and what the evaluation checks footholds and swing paths against.
#include "guidance/geometry/polygon.h"
#include "sim/files/scenario.h"

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace sim {

// An oriented box: centre pose in S_0 (yaw only) and full extents along its own axes.
struct Box3 {
  std::string id;      // the scenario obstacle it belongs to
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // m
  int gray = 90;
  bool stair = false;  // a staircase's step block: its top is a tread to stand on
};

struct Cylinder3 {
  std::string id;
  Eigen::Vector3d base_centre = Eigen::Vector3d::Zero();  // S_0
  double radius = 0.0, height = 0.0;  // m
  int gray = 70;
};

struct SceneGeometry {
  guidance::Polygon2 area;
  double border_width = 0.10;
  int floor_gray = 200, border_gray = 25;
  std::vector<Box3> boxes;          // boxes, and every staircase as one box per step
  std::vector<Cylinder3> cylinders;
};

// Boxes of one staircase: step i is a solid block from the start of tread i to the end of the
// staircase, its top at the sum of the rises up to i (CONTRACT.md section 1).
std::vector<Box3> StairBoxes(const SimObstacle& stairs);
SceneGeometry BuildGeometry(const Scenario& scenario, const std::vector<SimObstacle>& obstacles);
// Height of the highest surface at floor point p (0 = floor), and which obstacle it belongs to.
double SurfaceHeight(const SceneGeometry& g, const Eigen::Vector2d& p_W, std::string* id = nullptr);

}  // namespace sim
