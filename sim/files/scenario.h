#pragma once
// A walk-scenario/1 file (CONTRACT.md section 1) as values. Lengths in m, angles in rad
// (files carry degrees), gray levels 0..255.
#include "guidance/core/types.h"
#include "guidance/geometry/camera.h"
#include "guidance/geometry/polygon.h"

#include <optional>
#include <string>
#include <vector>

namespace sim {

struct SimObstacle {
  enum class Kind { kBox, kCylinder, kStairs };
  std::string id;
  Kind kind = Kind::kBox;
  double x = 0.0, y = 0.0, yaw = 0.0;  // box/cylinder: base centre; stairs: middle of the first riser's bottom edge
  double length = 0.0, width = 0.0, height = 0.0;  // box; stairs: width only (length, height derived)
  double radius = 0.0;                 // cylinder
  std::vector<guidance::StairStep> steps;  // stairs
  int gray = 90;
};
const char* Name(SimObstacle::Kind k);

struct Event {
  std::optional<int> at_step;
  std::optional<double> at_time_s;
  std::optional<SimObstacle> add;
  std::optional<std::string> remove;
};

struct CameraSettings {
  int width = 640, height = 480;
  double hfov = guidance::DegToRad(55.0), vfov = guidance::DegToRad(42.0);
  double baseline = 0.24;  // m
  double fps = 25.0;
  guidance::CameraIntrinsics Intrinsics() const {
    return guidance::CameraIntrinsics::FromFov(width, height, hfov, vfov);
  }
};

struct NoiseSettings {
  unsigned long seed = 1;
  double image_sigma = 2.0;               // gray levels
  double blur_sigma = 0.7;                // px
  double head_rot_sigma = guidance::DegToRad(0.3);          // rad, outside the steady phase
  double head_rot_sigma_steady = guidance::DegToRad(0.05);  // rad, in the steady phase
  double odometry_sigma = 0.005;          // m per step
  double odometry_yaw_sigma = guidance::DegToRad(0.3);      // rad per step
  double foot_sigma = 0.003;              // m, foot placement error
};

struct Scenario {
  std::string name;
  std::string description;
  std::string robot_model = "johnnie";
  double start_x = 0.0, start_y = 0.0, start_yaw = 0.0;
  double goal_x = 0.0, goal_y = 0.0, goal_tolerance = 0.15;
  std::vector<Eigen::Vector2d> waypoints;
  guidance::Polygon2 area;
  double border_width = 0.10;
  int floor_gray = 200, border_gray = 25;
  std::vector<SimObstacle> obstacles;
  std::vector<Event> events;
  CameraSettings camera;
  NoiseSettings noise;
  int max_steps = 300;
  double max_time_s = 600.0;
  // "expect": {"outcome": ...}: the walk-result/1 outcome with which the run ends as the scenario
  // expects (guidance-sim's exit status 0); empty (no "expect" in the file) means reached_goal.
  std::string expect_outcome;
};

}  // namespace sim
