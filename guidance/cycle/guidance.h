#pragma once
// The guidance cycle of seed 000 Fig. 1 (and seed 001 Fig. 1): scene analysis on steady-phase images,
// local map update, view direction control, step-sequence planning, the next step's command.
// It knows the robot model, the walking area's layout and the targets, never the obstacles.
#include "guidance/core/robot.h"
#include "guidance/core/step_source.h"
#include "guidance/gaze/gaze.h"
#include "guidance/map/local_map.h"
#include "guidance/perception/perception.h"
#include "guidance/planning/planner.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace guidance {

struct GuidanceOptions {
  PerceptionOptions perception;
  MapOptions map;
  PlannerOptions planner;
  GazeOptions gaze;
  double deadline_ms = 50.0;        // planning time per step before the robot must be told (seed 001 section 4)
  double max_deadline_ms = 800.0;   // after a missed deadline the robot stands and searches again, doubling up to this
  // > 0: the planning limit per step is this many node expansions instead of deadline_ms, doubled after a
  // miss like the deadline (by at most max_deadline_ms / deadline_ms). Headless runs use it so that a run
  // is the same on a loaded machine as on an idle one; a robot uses the wall-clock deadline.
  long budget_nodes = 0;
  int max_untrusted_steps = 3;      // steps in a row without a trusted frame before it stops (perception_failure)
  double boundary_gain = 0.5;       // share of the seen-boundary pose correction applied per step (0: odometry only)
  double boundary_max_offset = 0.15;  // m, larger disagreements with the known area are not corrections
  double boundary_max_yaw = 0.08;     // rad
  // A seen edge corrects the pose only when it agrees with the known one within what the odometry can
  // have drifted since the last correction: this much (m) plus boundary_gate_per_m per metre walked.
  // A larger disagreement is a misread edge (far, during a turn), not drift.
  double boundary_gate = 0.03;
  double boundary_gate_per_m = 0.03;
  // The gate never opens wider than this (m): under half a boundary band's width (0.10 in the simulated
  // scenes), so that the band's outer edge is not taken for the area's edge after a long walk.
  double boundary_gate_max = 0.05;
  double max_view_range = 5.0;      // m, the floor seen beyond this is not "seen empty" (map removal)
  // An edge perception took for the walking area's boundary or rejected as edge-like, but farther than
  // this from every known edge of the area, is the near face of something wider than the view (a wall
  // across it): it enters the map as a partly seen obstacle to go around, this deep and high (m).
  double boundary_explained_distance = 0.3;
  double unexplained_depth = 0.3;
  double unexplained_height = 1.0;
  // m, shorter pieces are more likely a box cut by the image edge, which perception reports itself once
  // it sees it whole, than a wall across the view (whose seen face spans the image: 1-2 m)
  double unexplained_min_length = 0.5;
  double unexplained_track_distance = 0.5;  // m, an edge this near a barrier, staircase or fully seen box is a view of it
  // A robot that has taken this many steps without coming progress_min (m) nearer its target than it
  // ever was is shuffling, not walking around something: it stands (`no_progress`) until a plan reaches
  // the target again. Standing steps do not count. Walking round a box gains a step's length (0.2-0.3 m)
  // within 20 steps; sidestepping along a wall whose ends are out of view gains a few cm by its angle to
  // the goal, which with 5 cm reset the count until the scenario's time ran out (johnnie-wide-wall).
  int max_steps_without_progress = 20;
  double progress_min = 0.15;  // m
  // After this many steps without progress, a sequence cut by the limit before it reaches the target
  // still gets walked, but the next search gets twice as long (up to the longest after a miss): in front
  // of a staircase with 0.30 m treads such cut searches had kept the robot stepping on the spot for 30
  // steps; with the staircase mapped from its partial views, 40 000 nodes found the climb there
  // (generated-johnnie-23). While it progresses, cut searches are the rule far from the goal and keep
  // the planning limit.
  int cut_search_patience = 3;
  double arrival_fraction = 0.5;    // aim within this share of the goal tolerance: dead reckoning drifts
  std::string Validate() const;
};

// What the guidance starts from: its pose, the area's layout, the targets (all in S_0).
struct Mission {
  Pose2 start;                            // the robot's centre between the feet, heading
  Foot first_stance = Foot::kRight;       // the foot that stands during the first step
  Polygon2 area;                          // the walking area; empty: unknown
  std::vector<Eigen::Vector2d> waypoints;
  Goal goal;
};

class Guidance final : public StepSource {
 public:
  Guidance(RobotModel robot, Mission mission, GuidanceOptions options = {});

  bool WantsFrame(bool steady) const override { return steady; }
  CycleTiming OnFrame(const Frame& frame) override;
  StepCommand NextStep(Foot stance, CycleTiming* timing) override;
  void OnStepDone(const Odometry& odometry) override;
  void SetGoal(const Goal& goal) override;
  std::vector<Obstacle> MapInFoot() const override { return map_.obstacles(); }
  void FillSnapshot(Snapshot& snapshot) const override;

  const Pose2& X_WF() const { return X_WF_; }
  const PlanResult& last_plan() const { return plan_; }

 private:
  void CorrectFromBoundary(const Observation& obs);
  // What the odometry can have drifted since the last correction (m), at most boundary_gate_max.
  double BoundaryGate() const;
  MapObservation Plausible(const std::vector<Obstacle>& observed) const;
  std::vector<Obstacle> UnexplainedBoundary(const Observation& obs) const;
  std::array<Polygon2, 2> Feet() const;  // stance and swing foot soles in S_F
  int OutdatedFrom() const;  // plan_'s first foothold the current map refuses, -1: none
  Polygon2 ToFoot(const Polygon2& poly_W) const;
  Polygon2 VisibleFloor(const Frame& frame) const;

  RobotModel robot_;
  Mission mission_;
  GuidanceOptions options_;
  LocalMap map_;
  Pose2 X_WF_;                  // believed stance foot pose in S_0 (odometry, corrected by the boundary)
  double stance_z_W_ = 0.0;     // believed height of the stance sole
  Foot stance_ = Foot::kRight;
  Pose2 swing_F_;               // where the swing foot stands, in S_F
  double swing_z_F_ = 0.0;
  double previous_length_ = 0.0;  // l_0 of the primitive that put the stance foot down
  double planned_length_ = 0.0;
  double last_fy_ = 0.0;
  int last_height_ = 0;            // focal length of the latest frame (px), for the gaze's field of view
  size_t next_waypoint_ = 0;
  PlanResult plan_;
  std::vector<int> continuation_;  // plan_ after its first step (primitive indices), for the next call
  int plan_outdated_from_ = -1;    // first foothold of plan_ the map as it now is refuses (-1: none)
  Pose2 plan_X_WF_;                // the stance frame plan_ is in, and its sole's height, in S_0
  double plan_stance_z_W_ = 0.0;
  StepCommand last_command_;
  Gaze gaze_;
  double walked_since_correction_ = 0.0;  // m, odometry since the last boundary correction
  double limit_scale_ = 1.0;  // the deadline (or node budget) grows by this after missed deadlines
  int untrusted_steps_ = 0;
  double best_target_distance_ = 1e300;  // m, nearest the robot's centre has come to the current target
  int steps_without_progress_ = 0;
  size_t progress_target_ = static_cast<size_t>(-1);  // next_waypoint_ the two above belong to
  bool trusted_this_step_ = false;
  // Latest analysed frame, for the snapshot.
  std::vector<LabelledSegment> lines_;
  Polygon2 free_region_F_;
  Eigen::Isometry3d last_X_FC_ = Eigen::Isometry3d::Identity();
};

}  // namespace guidance
