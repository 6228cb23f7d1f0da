#pragma once
// Judges executed steps against the sim's true geometry: swing trajectories, stance support and
// the walking area. Independent of the guidance's own collision model.
#include "guidance/core/types.h"
#include "sim/geometry.h"

#include <optional>
#include <string>

namespace sim {

struct EvaluationOptions {
  double swing_sample = 0.01;     // m, horizontal spacing of swing trajectory samples
  double support_tolerance = 0.001;  // m, largest height difference under one sole
  int support_grid = 5;           // samples per side of the sole when checking support
  std::string Validate() const;
};

struct FootPlacement {
  guidance::Pose2 pose;  // S_0
  double z = 0.0;        // sole height
};

struct Violation {
  std::string part;      // swing, stance, area
  std::string obstacle;  // sim id, empty for the area
};

// The swing foot box (sole at the profile's height) swept from `from` to `to`.
std::optional<Violation> CheckSwing(const SceneGeometry& g, const guidance::FootGeometry& foot, const FootPlacement& from,
                                    const FootPlacement& to, double swing_height_W, double lift_run, double lower_run,
                                    const EvaluationOptions& o = {});
// The foot at `at` is fully supported by one surface (floor or one stair tread) and not on top of a
// non-stair obstacle. Returns the true sole height through *z when supported.
std::optional<Violation> CheckStance(const SceneGeometry& g, const guidance::FootGeometry& foot, const guidance::Pose2& at,
                                     double* z, const EvaluationOptions& o = {});
bool FootInsideArea(const guidance::Polygon2& area, const guidance::FootGeometry& foot, const guidance::Pose2& at);

// Footprint of an obstacle's base in S_0 (boxes, staircases as a whole, cylinders as a 16-gon).
guidance::Polygon2 BaseFootprint(const SimObstacle& o);
// Shortest floor-plane distance from p to the obstacle's base (0 inside).
double DistanceToBase(const SimObstacle& o, const Eigen::Vector2d& p_W);
// The obstacle as the guidance would describe it (S_0), for estimates and the truth view.
guidance::Obstacle TrueObstacle(const SimObstacle& o, const guidance::RobotModel& robot);

}  // namespace sim
