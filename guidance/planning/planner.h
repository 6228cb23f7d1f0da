#pragma once
// The reactive step-sequence planner (seed 001 section 4): searches the walking-primitive graph for a
// sequence that passes the next obstacle (straight walking, objective eq. (5)) or reaches the goal through
// the waypoints (a robot that side-steps and turns), checking every foothold and every swing against the
// map. Only the first step is meant to be executed; the caller replans after every step.
#include "guidance/core/robot.h"
#include "guidance/core/types.h"
#include "guidance/geometry/polygon.h"
#include "guidance/planning/guide_field.h"
#include "guidance/planning/step_checker.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace guidance {

struct PlannerOptions {
  CheckOptions check;
  int max_steps = 14;                    // straight search: longest sequence considered (steps)
  int horizon_steps = 12;                // goal search: sequences end here, scored by cost + heuristic
  double nominal_distance_factor = 3.0;  // D_s = factor * l_n: nominal steps while no obstacle is closer
  int nominal_steps = 3;                 // steps returned in nominal mode (only the first is executed)
  double corridor_margin = 0.05;         // m, lateral slack of the straight walking lane
  int deadline_check_interval = 16;      // node expansions between clock reads
  long max_nodes = 2'000'000;            // expansions before the search gives up like at a deadline
  double key_quantum = 1e-6;             // m and rad: states closer than this are the same state
  double ratio_tolerance = 1e-12;        // Dinkelbach iterations stop when F(rho) > -tolerance
  int max_ratio_iterations = 60;
  // Goal search: weighted A* passes (anytime, like ARA*); each weight >= 1, non-increasing. A last weight
  // of 1 proves the optimum; a deadline returns the best sequence of the passes completed so far.
  std::vector<double> heuristic_weights = {1.5, 1.0};
  // Goal search, passes with a weight above 1: ordered by g + w * guide instead of g + w * h when on.
  // The guide is the bound's cost per metre (2 rho) along the centre's path to the target around the
  // obstacles too tall to swing over (GuideField), plus guide_turn_cost per radian the heading is off
  // that path. It is no bound: pruning stays admissible and a pass of weight 1 still proves the optimum;
  // a plan cut by the node budget or the deadline comes from these passes. Under a budget h alone ranks
  // walking straight at a box and turning away from it early alike, and johnnie, which cannot step back,
  // is trapped by the first (measured over the generated scenes: docs/planning.md, "Guided passes").
  bool guided_passes = true;
  GuideFieldOptions guide;
  double guide_turn_cost = 1.2;   // per rad, in units of k (johnnie's turning steps cost about this more)
  double guide_turn_fade = 0.5;   // m, nearer the target than this (beyond its tolerance) the heading counts less
  // Goal search: the travel tables behind its lower bound (they are per robot, shared by the calls).
  double heuristic_grid = 0.01;          // m, travel grid step (a finer grid is tighter and slower to build)
  int heuristic_max_cells = 4000;        // grid cells at most (beyond them the bound stays admissible, flat)
  // A current foot overlapping an obstacle by more than this (m, in the plane and in height) stands
  // inside it: the call returns kBlocked naming it.
  double inside_tolerance = 0.002;
  // A current sole more than this (m) above or below the surface the map has under it: the map
  // contradicts the feet (a staircase read a riser short while standing on it), and any step planned on
  // it lands at a height that is not there. The call returns kBlocked.
  double surface_tolerance = 0.03;
  // Goal search: a foothold nearer the walking area's edge than border_clearance (m) costs up to
  // border_cost (in units of the primitives' k) more, linearly across that band. The pose is known to a
  // few cm only: around an obstacle the robot takes the open side rather than squeeze along the edge.
  double border_clearance = 0.35;
  double border_cost = 1.0;              // 0: off
  // m: the swings of the steps after the first meet each obstacle to step over grown by about this much
  // (its sigma_pos raised by step_over_slack / k_sigma). The stance a plan leads to in front of a barrier
  // is seen again before the step over it is taken; without slack that step had none, and the next view
  // (5 mm nearer) or a foot landing 3 mm long left the robot before the barrier with no step allowed.
  // The step taken is checked with the plain margins. 0: off.
  double step_over_slack = 0.02;
  // Goal search, a climb: when the target stands on a staircase's tread and the stance foot heads within
  // climb_max_yaw (rad) of the staircase's axis, the straight search of seed 001 (forward primitives
  // only) looks for a sequence ending with both feet on that tread, in at most climb_max_nodes of the
  // call's max_nodes. It is taken when the goal search, cut by the budget or the deadline, reaches no
  // target: that search's partial sequences, ranked by a bound blind to treads, had set both feet at the
  // front of a tread from which no step reaches the next. At 0.15 rad a stance foot turned 8.6 deg
  // (a zigzag of turning steps before the first riser) left only the goal search, which shuffled there
  // until it stood blocked. 0 nodes: off.
  double climb_max_yaw = 0.3;
  long climb_max_nodes = 1500;
  std::string Validate() const;
};

struct PlanRequest {
  Foot stance = Foot::kLeft;             // the foot standing at the origin of S_F
  double previous_step_length = 0.0;     // l_0 (m): length of the primitive that put the stance foot here
  std::optional<Pose2> swing_pose;       // current swing foot in S_F; default (-l_0, -+stance_width, 0)
  std::optional<double> swing_z;         // default: the surface under the swing foot
  std::optional<Eigen::Vector2d> goal;   // S_F; required for a robot that side-steps and turns
  double goal_tolerance = 0.15;          // m, the feet's midpoint within this of a target reaches it
  std::vector<Eigen::Vector2d> waypoints;  // S_F, visited in order before the goal
  std::vector<Obstacle> obstacles;       // the map, S_F
  Polygon2 area_F;                       // walking area, S_F; empty = unknown (no area check)
  double deadline_ms = 0.0;              // wall time for this call; <= 0: none
  // Goal search: the previous call's plan after its executed first step, as indices into the robot's
  // primitives. Checked again from this stance; if every step passes and it still reaches the target, it
  // is the incumbent: the search must beat it, and a deadline returns it rather than a partial sequence.
  std::vector<int> continuation;
};

struct PlannedStep {
  Foot foot = Foot::kLeft;  // the foot that swings
  Pose2 pose;               // its new foothold in the request's S_F
  double z = 0.0;           // m, surface it lands on, in S_F
  std::string primitive;
  int primitive_index = -1;
  double clearance = 0.0;   // m, c of the primitive
  double apex_z = 0.0;      // m, sole height at the top of the swing (SwingProfile)
  int surface = -1;         // -1 floor, else 1000 * staircase id + tread index
  bool vertical_lift = false;  // the swing lifts straight up (SwingResult::vertical_lift)
};

struct PlanResult {
  enum class Status { kFound, kNominal, kDeadline, kBlocked, kInvalidInput };
  Status status = Status::kInvalidInput;
  std::vector<PlannedStep> steps;  // in order; empty when none
  double cost = 0.0;       // straight and a climb: eq. (5) cost per distance; goal search: sum of k (+ heuristic at the horizon)
  long nodes_expanded = 0;
  long edges_checked = 0;  // collision checks made (stance + swing), cached ones not counted
  double planning_ms = 0.0;
  bool reaches_target = false;  // the sequence passes the obstacle / reaches the goal (not cut by the horizon)
  Refusal refusal;         // blocked (or deadline): the most advanced refusal, for a person
  std::string message;     // invalid input: what is wrong
};
const char* Name(PlanResult::Status s);

// What is wrong with a request (empty = valid).
std::string ValidateRequest(const PlanRequest& request, const RobotModel& robot);

// The planner: the straight search's state graph with Dinkelbach iterations of eq. (5), or A* with lazy
// collision checks and lazy travel-table bounds (goal search); both return the enumeration's optimum.
// Thread-safe across threads (each thread reuses its own workspace); not re-entrant within one thread.
PlanResult PlanSteps(const PlanRequest& request, const RobotModel& robot, const PlannerOptions& options);
// The same problems by plain exhaustive enumeration of the primitive tree (no memo, no bounds, no cache):
// the reference the fast search is tested against. Ignores the deadline.
PlanResult PlanStepsExhaustive(const PlanRequest& request, const RobotModel& robot, const PlannerOptions& options);

// The first step as a command (kStand with the reason when there is none).
StepCommand ToStepCommand(const PlanResult& result);

}  // namespace guidance
