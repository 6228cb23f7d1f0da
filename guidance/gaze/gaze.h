#pragma once
// View direction control (seed 000 section 2 and assumption 5; seed 001 section 2): pan and tilt
// within the head's limits so that the next obstacle's base edges and the path ahead stay in view.
#include "guidance/core/robot.h"
#include "guidance/core/types.h"

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace guidance {

struct GazeOptions {
  double look_ahead = 1.8;        // m, floor distance looked at when nothing is near (johnnie: ~3 D_s/2)
  double min_look = 0.45;         // m, never look closer than this (the own feet fill the image)
  double near_edge_fraction = 0.35;  // where the obstacle's near edge sits in the image: 0 bottom, 1 top
  double obstacle_range = 4.0;    // m, obstacles farther than this do not steer the gaze
  double path_width = 0.8;        // m, obstacles this far beside the path still matter
  std::string Validate() const;
};

struct Gaze {
  double pan = 0.0, tilt = 0.0;  // rad
  int obstacle = -1;             // map id the gaze follows, -1: the path ahead
  std::string reason;            // for the snapshot: what is being looked at and why
};

// The point to look at: toward the next target (waypoint or goal) and the nearest obstacle near the
// path. All in the current stance foot frame; camera_F is the head's position at mid-step.
Gaze ChooseGaze(const std::vector<Obstacle>& map_F, const std::optional<Eigen::Vector2d>& target_F,
                const Eigen::Vector3d& camera_F, double vfov, const HeadGeometry& head, const GazeOptions& options);

}  // namespace guidance
