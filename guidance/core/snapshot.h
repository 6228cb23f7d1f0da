#pragma once
// An immutable picture of the whole loop after one camera frame: what the server streams as `state`
// (CONTRACT.md section 4). The guidance fills what it believes; the driver (sim::Runner) adds the
// truth. Everything in the world frame S_0 unless named otherwise; angles in rad here, degrees on the wire.
#include "guidance/core/types.h"

#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace guidance {

enum class Mode { kIdle, kWalking, kStopped, kBlocked, kReached, kFailed };
inline const char* Name(Mode m) {
  switch (m) {
    case Mode::kIdle: return "idle";
    case Mode::kWalking: return "walking";
    case Mode::kStopped: return "stopped";
    case Mode::kBlocked: return "blocked";
    case Mode::kReached: return "reached";
    case Mode::kFailed: return "failed";
  }
  return "?";
}

enum class SegmentLabel { kBoundary, kBase, kObject, kOther };
inline const char* Name(SegmentLabel l) {
  switch (l) {
    case SegmentLabel::kBoundary: return "boundary";
    case SegmentLabel::kBase: return "base";
    case SegmentLabel::kObject: return "object";
    case SegmentLabel::kOther: return "other";
  }
  return "?";
}

struct LabelledSegment {
  Eigen::Vector2d a, b;  // pixels
  SegmentLabel label = SegmentLabel::kOther;
};

struct Goal {
  double x = 0.0, y = 0.0, tolerance = 0.15;  // S_0, m
};

struct PlannedFoothold {
  Foot foot = Foot::kLeft;
  Pose2 pose;        // S_0
  double z = 0.0;
  std::string primitive;
};

struct PlanSummary {
  std::string status;            // found, deadline, blocked, nominal, invalid_input, none
  std::vector<PlannedFoothold> footholds;
  double cost = 0.0;
  long nodes_expanded = 0;
  double planning_ms = 0.0;
  bool within_deadline = true;
  std::string refusal;           // why the planner refused, for a person: obstacle, primitive, swing/stance
  // The map changed after planning and footholds from this index on no longer check against it (the next
  // step's plan replaces them); -1: all still do.
  int outdated_from = -1;
};

struct RobotView {
  Foot stance = Foot::kLeft;
  Pose2 stance_pose;             // S_0
  double stance_z = 0.0;
  Eigen::Vector3d swing = Eigen::Vector3d::Zero();  // swing foot sole centre, S_0
  double swing_yaw = 0.0;
  double pan = 0.0, tilt = 0.0;  // rad
  Eigen::Vector3d camera = Eigen::Vector3d::Zero(); // left camera centre, S_0
  std::string gaze_reason;       // why the head looks where it looks
};

struct TruthView {
  std::vector<Obstacle> obstacles;  // S_0; cylinders have cls go_around, length = width = diameter
  std::vector<std::string> kinds;   // "box", "cylinder", "stairs", parallel to obstacles
  RobotView robot;
};

struct Snapshot {
  unsigned long seq = 0;
  double t = 0.0;
  int step = 0;
  double phase = 0.0;   // [0, 1] within the current step
  bool steady = false;  // the latest image was taken in the steady phase
  Mode mode = Mode::kIdle;
  std::string scenario;
  RobotView robot;
  std::optional<Goal> goal;
  std::vector<Obstacle> map;          // S_0
  Polygon2 boundary_seen;             // S_0, the walking area's boundary as last seen
  PlanSummary plan;
  std::vector<LabelledSegment> lines; // latest analysed left image
  Polygon2 free_region;               // S_0
  std::optional<TruthView> truth;
  std::string outcome;                // when the run has ended: walk-result/1 outcome
  // Latest images (grayscale), shared, never copied per client.
  std::shared_ptr<const cv::Mat> left, right;
  unsigned long image_seq = 0;
  // The measured left camera pose in the stance foot frame when the latest images were taken.
  Eigen::Isometry3d image_X_FC = Eigen::Isometry3d::Identity();
  StereoCamera camera;
};

}  // namespace guidance
