#pragma once
// Value types exchanged between the guidance and whatever drives it (the sim or a real robot).
#include "guidance/core/robot.h"
#include "guidance/geometry/camera.h"
#include "guidance/geometry/polygon.h"
#include "guidance/geometry/pose.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace guidance {

enum class ObstacleClass { kStepOver, kGoAround, kStairs };
inline const char* Name(ObstacleClass c) {
  switch (c) {
    case ObstacleClass::kStepOver: return "step_over";
    case ObstacleClass::kGoAround: return "go_around";
    case ObstacleClass::kStairs: return "stairs";
  }
  return "?";
}

struct StairStep {
  double depth = 0.0;  // m, tread length along the staircase's x
  double rise = 0.0;   // m, height added by this step
};

// A rectangular obstacle (or a staircase) on the floor. pose: centre of the base and the yaw of its
// own x axis; for stairs the base is the whole staircase's footprint, x climbing.
struct Obstacle {
  int id = -1;                 // track id, stable while the map keeps the obstacle
  ObstacleClass cls = ObstacleClass::kGoAround;
  Pose2 pose;                  // in the frame named by the container (S_F or S_0)
  double z = 0.0;              // m, height of the base in that frame
  double length = 0.0, width = 0.0, height = 0.0;  // m
  std::vector<StairStep> steps;  // stairs only
  double sigma_pos = 0.0;      // m, 1-sigma uncertainty of the base edges' position
  double sigma_size = 0.0;     // m, 1-sigma uncertainty of the size
  double sigma_yaw = 0.0;      // rad
  bool fully_visible = true;   // false: part of it lay outside the image
  std::string source_id;       // the sim's id when known (evaluation only), else empty
};

// Every number of the obstacle is finite (pose, size, sigmas, steps).
inline bool FiniteObstacle(const Obstacle& o) {
  bool ok = std::isfinite(o.pose.x) && std::isfinite(o.pose.y) && std::isfinite(o.pose.yaw) && std::isfinite(o.z) &&
            std::isfinite(o.length) && std::isfinite(o.width) && std::isfinite(o.height) &&
            std::isfinite(o.sigma_pos) && std::isfinite(o.sigma_size) && std::isfinite(o.sigma_yaw);
  for (const auto& s : o.steps) ok = ok && std::isfinite(s.depth) && std::isfinite(s.rise);
  return ok;
}

// One camera frame with the measured pose of the left camera in the current stance foot frame.
struct Frame {
  double t = 0.0;            // s, sim or robot clock
  int step = 0;              // index of the step being executed
  double phase = 0.0;        // [0, 1] within the step
  bool steady = false;       // inside the step cycle's steady phase
  cv::Mat left, right;       // CV_8UC1
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();  // measured (encoders + inclination)
  StereoCamera camera;
};

// What the guidance asks the robot to do next.
struct StepCommand {
  enum class Kind { kStep, kStand };
  Kind kind = Kind::kStand;
  Foot swing = Foot::kLeft;    // the foot that moves
  Pose2 target;                // new foothold in the current stance foot frame S_F
  double target_z = 0.0;       // m, height of the surface it lands on, in S_F
  double clearance = 0.05;     // m, planned sole height over the highest obstacle below the swing path
  // The swing trajectory the locomotion controller executes (see SwingProfile): the sole rises from
  // its start height to swing_height over the first lift_run metres of horizontal travel, holds it,
  // and sets down over the last lower_run metres (seed 001 Fig. 3: c, Delta_b, Delta_a).
  double swing_height = 0.05;  // m, sole height at the top of the swing, in S_F
  double lift_run = 0.05;      // m
  double lower_run = 0.05;     // m
  // Set on the last step before an obstacle to be stepped over or climbed: which map obstacle, and the
  // planned gap (m, along the walking direction) between the new foot's toe and its near edge.
  int approach_obstacle = -1;
  double approach_gap = 0.0;
  std::string primitive;       // e.g. "fwd_0.30"
  double pan = 0.0, tilt = 0.0;  // rad, head angles to hold during the step
  std::string reason;          // kStand: why (no_feasible_sequence, stopped, reached_goal, ...)
  int blocking_obstacle = -1;  // kStand: the map obstacle that refused every sequence, -1: none
};

// Sole height (S_F) of a swing that has travelled `run` metres of its horizontal length `length`,
// from start height z0 to end height z1 (the executed profile of StepCommand).
inline double SwingHeightAt(double run, double length, double z0, double z1, double top, double lift_run,
                            double lower_run) {
  const double lr = std::min(lift_run, 0.5 * length), dr = std::min(lower_run, 0.5 * length);
  if (run <= lr) return lr > 0 ? z0 + (top - z0) * run / lr : top;
  if (run >= length - dr) return dr > 0 ? z1 + (top - z1) * (length - run) / dr : top;
  return top;
}

// Dead reckoning after a step: the new stance foot's pose in the old stance foot frame, as measured.
struct Odometry {
  Pose2 X_F0F1;
  double dz = 0.0;  // m, height change of the stance sole
};

}  // namespace guidance
