#pragma once
// Feasibility of single footholds and swings against the map (seed 001 section 4, Fig. 3): obstacles
// enlarged by the security margins eps1 (faces the robot sees) and eps2 (the others) and by k sigma of
// their uncertainty; staircases as one block per step; every stance foot on exactly one surface; every
// foot inside the walking area; the swing foot's box swept along its trajectory in Bullet.
#include "guidance/core/robot.h"
#include "guidance/core/types.h"
#include "guidance/geometry/polygon.h"
#include "guidance/planning/collision_world.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace guidance {

struct CheckOptions {
  double k_sigma = 2.0;            // obstacles grow by k_sigma times their 1-sigma edge uncertainty (1)
  double support_margin = 0.01;    // m, a stance foot keeps this far inside its tread's edges
  // m, a toe keeps this far from the riser ahead of it: setting down, a toe 1 cm from a riser mapped
  // 5 mm off (what a close view and the odometry leave) touched it.
  double riser_margin = 0.02;
  // m, a stance foot keeps this far inside a tread's ends (the staircase's sides). Its depth leaves the
  // foot a few cm, its width a metre: there the margin costs nothing, and a staircase mapped 3 cm off
  // sideways (after a row of side steps along it) had a foot hang over its side with 1 cm.
  double tread_end_margin = 0.04;
  // m, a foot on the floor keeps this far from a staircase's first riser and its sides (plus k sigma).
  // Its place there rests on views from one standpoint (while blocked in front of it, a first riser's
  // track drifted 4 cm from views that all agreed) and on side views that move none of its faces.
  double stairs_floor_margin = 0.06;
  double area_margin = 0.02;       // m, feet keep this far inside the walking area
  // m: behind a staircase's last tread lies what was never seen from below it (often more staircase
  // than the map knows). A solid this deep and half a metre above the top closes it: no foot steps
  // down there, none swings through it.
  double beyond_stairs_top = 0.4;
  double sweep_skin = 0.001;       // m, the swept sole starts and ends this far above its surface
  double max_sweep_yaw_step = 0.05;  // rad, a turning swing is cut into pieces of at most this turn
  double limit_tolerance = 1e-6;   // m, slack on the robot's step-over and rise limits
  double bullet_margin = 0.0005;   // m, Bullet's collision margin (rounds box edges by this radius)
  // m, the separating-axis prefilter grows every box by this before it decides which boxes Bullet is asked
  // about; more than Bullet's 1 mm convex-cast tolerance, so the verdicts stay Bullet's.
  double prefilter_slack = 0.005;
  std::string Validate() const;
};

enum class RefusalKind { kNone, kSwing, kStance, kArea, kLimit, kLengthChange };
const char* Name(RefusalKind k);

struct Refusal {
  RefusalKind kind = RefusalKind::kNone;
  int obstacle_id = -1;   // the obstacle that refused it, -1: none (area, limits)
  std::string primitive;  // the primitive refused
  std::string detail;     // for a person: "swing hits obstacle 3 (step 2)", "stance straddles tread edge"
};

// Where a foot stands: pose in S_F, z of the surface, surface = -1 floor, else 1000*obstacle id + tread.
struct Foothold {
  Pose2 pose;
  double z = 0.0;
  int surface = -1;
};

struct StanceResult {
  bool ok = false;
  Foothold foothold;
  Refusal refusal;
};

struct SwingResult {
  bool ok = false;
  double apex_z = 0.0;  // m, sole height at the top of the swing (highest obstacle under the path + c)
  // The lift rises straight up (lift run 0): the foot is placed, and the lift over Delta_b hit what it
  // stands close to (a toe near the riser it is to climb, set there before the map moved that riser).
  bool vertical_lift = false;
  Refusal refusal;
};

// The swing trajectory (seed 001 Fig. 3): the sole moves along the straight line between the footholds,
// rises linearly from z_start to apex_z over the first Delta_b of horizontal travel, stays at apex_z, and
// sets down over the last Delta_a (both scaled down together when the step is shorter than their sum);
// yaw turns in proportion to the travel. Returns the profile's corner points (sole centre poses).
// vertical_lift: the rise takes no travel (Delta_b = 0); the set-down is as before.
std::vector<SweepPose> SwingProfile(const Foothold& from, const Foothold& to, double apex_z,
                                    const SecurityMargins& margins, bool vertical_lift = false);

class StepChecker {
 public:
  // obstacles and area in S_F; viewpoint_F decides which faces get eps1 (those it sees) or eps2.
  StepChecker(const std::vector<Obstacle>& obstacles, const Polygon2& area_F, const RobotModel& robot,
              const CheckOptions& options, const Eigen::Vector2d& viewpoint_F = Eigen::Vector2d::Zero());

  // A stance foot at pose: fully on one surface (floor or one tread), not on an enlarged obstacle, inside
  // the area.
  StanceResult CheckStance(const Pose2& pose) const;
  // The swing from `from` to `to` with clearance c: step-over and rise limits, then the Bullet sweep (its
  // lift against the raw solids when `from` already lies within a margin). from_placed: the foot stands
  // there now (not a planned foothold), and may lift straight up out of an obstacle's Delta_b (the map
  // moved after it was set down). Planned footholds keep the seed's Delta_b.
  SwingResult CheckSwing(const Foothold& from, const Foothold& to, double clearance, bool from_placed = false) const;
  // max_rise (the largest stair rise the robot climbs) bounds the height between its feet once the swing
  // foot is down: stepping from one tread past the next, the swing itself travels two rises.
  std::optional<Refusal> CheckRise(const Foothold& stance, const Foothold& landing) const;
  // The surface under a point without margins (for the current feet, which stand wherever they stand).
  Foothold SurfaceAt(const Pose2& pose) const;
  // A foot whose rectangle overlaps the raw footprint of a solid that rises above its sole by more than
  // `tolerance` (m), by more than `tolerance` in the plane, is inside that obstacle: the map contradicts where the foot stands. Returns the solid's
  // index in solids(), or -1.
  int InsideSolid(const Foothold& foot, double tolerance) const;

  double floor_z() const { return floor_z_; }
  const CollisionWorld& world() const { return *world_; }

  // One solid: an enlarged obstacle box or staircase block, in 2D plus its height.
  struct Solid {
    int id = -1, part = 0;
    ObstacleClass cls = ObstacleClass::kGoAround;
    Pose2 frame;                                     // the obstacle's pose
    double xmin = 0, xmax = 0, ymin = 0, ymax = 0;   // raw extent in the obstacle frame
    double exmin = 0, exmax = 0, eymin = 0, eymax = 0;  // enlarged extent
    double z_base = 0, z_top = 0;                    // raw
    double z_top_enlarged = 0;                       // for the swing's apex (boxes only)
    double length_along = 0;                         // the obstacle's own length (step-over limit)
    double grow_x = 0, grow_y = 0;                   // k sigma of the faces across x, along x (m)
    Polygon2 footprint;                              // raw footprint corners in S_F
    Polygon2 enlarged;                               // enlarged footprint corners in S_F
    Polygon2 toe_guard;                              // stairs: `enlarged` reaching riser_margin before the riser
    double ax0 = 0, ax1 = 0, ay0 = 0, ay1 = 0;       // axis-aligned bounds of `enlarged` in S_F
  };
  const std::vector<Solid>& solids() const { return solids_; }

 private:
  RobotModel robot_;
  CheckOptions options_;
  Polygon2 area_F_;
  std::vector<Solid> solids_;
  double floor_z_ = 0.0;
  std::unique_ptr<CollisionWorld> world_;
  std::unique_ptr<CollisionWorld> raw_world_;  // the solids without margins (a lift out of a margin)
};

// Convex polygons overlap (separating axis theorem; touching counts as overlap).
bool ConvexOverlap(const Polygon2& a, const Polygon2& b);
// Convex hull (counter-clockwise) of a point set.
Polygon2 ConvexHull(Polygon2 points);

}  // namespace guidance
