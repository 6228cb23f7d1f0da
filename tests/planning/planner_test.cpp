// The planner on the seeds' situations, closed loop (plan, execute the first step exactly, replan) with
// perfect knowledge; every executed step is checked by the independent geometric test.
#include "guidance/planning/planner.h"
#include "guidance/planning/primitives.h"
#include "guidance/map/local_map.h"
#include "sim/files/files.h"
#include "independent_check.h"
#include "test_robots.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace guidance {
namespace {

using testing::Bart;
using testing::Box;
using testing::Johnnie;
using testing::Stairs;

struct Walker {
  RobotModel robot;
  PlannerOptions options;
  std::vector<Obstacle> world;      // S_0
  Polygon2 area_W;                  // S_0
  std::vector<Eigen::Vector2d> waypoints_W;
  std::optional<Eigen::Vector2d> goal_W;
  // Robot state in the world.
  Pose2 X_WF;                       // stance foot
  double stance_z = 0.0;
  Foot stance = Foot::kLeft;
  Pose2 swing_W;
  double swing_z = 0.0;
  double last_length = 0.0;
  std::vector<PlanResult> results;
  std::vector<PlannedStep> executed_W;  // poses in S_0
  std::string failure;

  void Init() { swing_W = X_WF.Compose({-last_length, -robot.stance_width, 0.0}); }

  PlanRequest Request() const {
    PlanRequest req;
    const Pose2 X_FW = X_WF.Inverse();
    req.stance = stance;
    req.previous_step_length = last_length;
    req.swing_pose = X_FW.Compose(swing_W);
    req.swing_z = swing_z - stance_z;
    for (const Obstacle& o : world) req.obstacles.push_back(TransformObstacle(o, X_FW, -stance_z));
    for (const auto& p : area_W) req.area_F.push_back(X_FW.Apply(p));
    for (const auto& w : waypoints_W) req.waypoints.push_back(X_FW.Apply(w));
    if (goal_W) req.goal = X_FW.Apply(*goal_W);
    return req;
  }

  // One cycle; false when the robot stands (blocked, deadline or nothing to do).
  bool Step() {
    const PlanRequest req = Request();
    PlanResult res = PlanSteps(req, robot, options);
    results.push_back(res);
    if (res.steps.empty()) return false;
    const PlannedStep& s = res.steps.front();
    // Check the executed step independently, in S_F.
    const auto solids = testing::RawSolids(req.obstacles);
    const double floor_z = -stance_z;
    const auto st = testing::CheckStanceIndependent(s.pose, s.z, floor_z, solids, robot.foot);
    const auto sw = testing::CheckSwingIndependent(*req.swing_pose, *req.swing_z, s.pose, s.z, s.apex_z, solids,
                                                   testing::AsSwung(robot, s.vertical_lift));
    if (st.any || sw.any) {
      failure = st.what + sw.what;
      return false;
    }
    const Pose2 new_W = X_WF.Compose(s.pose);
    PlannedStep w = s;
    w.pose = new_W;
    w.z = stance_z + s.z;
    executed_W.push_back(w);
    swing_W = X_WF;
    swing_z = stance_z;
    X_WF = new_W;
    stance_z = w.z;
    stance = Other(stance);
    last_length = robot.primitives[static_cast<size_t>(s.primitive_index)].length;
    return true;
  }

  Eigen::Vector2d Midpoint() const { return 0.5 * (X_WF.p() + swing_W.p()); }
};

Polygon2 Rect(double x0, double x1, double y0, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

TEST(PrimitiveGraph, BartHasSeed001Primitives) {
  const RobotModel bart = Bart();
  ASSERT_EQ(bart.primitives.size(), 15u);  // 0.08..0.12 and 0.29..0.38 by 0.01
  const PrimitiveGraph g = BuildPrimitiveGraph(bart);
  ASSERT_EQ(g.nodes.size(), 15u);
  // From l_I = 0.38 every short step changes the length by more than 0.25: only 0.29..0.38 follow.
  const auto& out = g.Successors(0.38);
  for (int i : out) EXPECT_LE(std::abs(bart.primitives[static_cast<size_t>(i)].length - 0.38), 0.25 + 1e-9);
  EXPECT_EQ(out.size(), 10u);
  EXPECT_EQ(g.Successors(0.32).size(), 15u);  // 0.32 - 0.08 = 0.24
  EXPECT_EQ(g.Successors(0.08).size(), 10u);  // 0.08..0.12 and 0.29..0.33
}

TEST(Planner, BartNominalFarFromObstacles) {
  Walker w{Bart()};
  w.world = {Box(1, ObstacleClass::kStepOver, 5.0, 0.0, 0.0, 0.05, 0.8, 0.02)};
  w.last_length = 0.30;
  w.Init();
  const PlanResult r = PlanSteps(w.Request(), w.robot, w.options);
  EXPECT_EQ(r.status, PlanResult::Status::kNominal);
  ASSERT_FALSE(r.steps.empty());
  EXPECT_NEAR(r.steps[0].pose.x, 0.32, 1e-12);           // l_n
  EXPECT_NEAR(r.steps[0].pose.y, -0.16, 1e-12);          // right foot swings (stance left)
  EXPECT_EQ(r.steps[0].foot, Foot::kRight);
}

TEST(Planner, BartStepsOverRibbonClosedLoop) {
  Walker w{Bart()};
  const double x0 = 2.0;
  w.world = {Box(1, ObstacleClass::kStepOver, x0 + 0.025, 0.08, 0.0, 0.05, 0.8, 0.02)};
  w.last_length = 0.32;
  w.Init();
  int found = 0;
  for (int i = 0; i < 20 && w.X_WF.x < x0 + 1.0; ++i) {
    ASSERT_TRUE(w.Step()) << "cycle " << i << ": " << Name(w.results.back().status) << " "
                          << w.results.back().refusal.detail << w.failure;
    found += w.results.back().status == PlanResult::Status::kFound;
  }
  EXPECT_GT(found, 0);  // the search (not only nominal steps) was used in front of the ribbon
  // Both feet ended beyond the ribbon, and one step strode over it.
  EXPECT_GT(w.X_WF.x - 0.1, x0 + 0.05);
  EXPECT_GT(w.swing_W.x - 0.1, x0 + 0.05);
  bool strode = false;
  for (size_t i = 2; i < w.executed_W.size(); ++i)
    strode = strode || (w.executed_W[i - 2].pose.x + 0.1 < x0 && w.executed_W[i].pose.x - 0.1 > x0 + 0.05);
  EXPECT_TRUE(strode);
}

TEST(Planner, BartBlockedByHighBoxAndGoesOnWhenRemoved) {
  Walker w{Bart()};
  w.world = {Box(7, ObstacleClass::kGoAround, 1.5, 0.08, 0.0, 0.4, 0.5, 0.3)};
  w.last_length = 0.32;
  w.Init();
  bool blocked = false;
  for (int i = 0; i < 20; ++i)
    if (!w.Step()) {
      blocked = true;
      break;
    }
  ASSERT_TRUE(blocked);
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  const PlanResult& r = w.results.back();
  EXPECT_EQ(r.status, PlanResult::Status::kBlocked);
  EXPECT_EQ(r.refusal.obstacle_id, 7);
  EXPECT_FALSE(r.refusal.primitive.empty());
  EXPECT_LT(w.X_WF.x + 0.1, 1.3);  // stopped in front of it
  // The same box classed step_over is refused by the robot's limit, naming it.
  w.world[0].cls = ObstacleClass::kStepOver;
  const PlanResult r2 = PlanSteps(w.Request(), w.robot, w.options);
  EXPECT_EQ(r2.status, PlanResult::Status::kBlocked);
  EXPECT_EQ(r2.refusal.obstacle_id, 7);
  // Removed: walks on.
  w.world.clear();
  EXPECT_TRUE(w.Step());
  EXPECT_EQ(w.results.back().status, PlanResult::Status::kNominal);
}

// Plans and takes one step at a time until the feet's midpoint is within 0.15 m of the goal.
void WalkToGoal(Walker& w, int max_cycles) {
  for (int i = 0; i < max_cycles; ++i) {
    if ((w.Midpoint() - *w.goal_W).norm() <= 0.15) break;
    ASSERT_TRUE(w.Step()) << "cycle " << i << ": " << Name(w.results.back().status) << " "
                          << w.results.back().refusal.detail << w.failure;
  }
  EXPECT_LE((w.Midpoint() - *w.goal_W).norm(), 0.15);
}

TEST(Planner, JohnnieStepsOverBarrierClosedLoop) {
  Walker w{Johnnie()};
  const double x0 = 1.6;
  w.world = {Box(3, ObstacleClass::kStepOver, x0 + 0.02, 0.1, 0.0, 0.04, 0.8, 0.08)};
  w.goal_W = Eigen::Vector2d(3.2, 0.1);
  w.area_W = Rect(-1, 5, -1.5, 1.5);
  w.last_length = 0.0;
  w.Init();
  ASSERT_NO_FATAL_FAILURE(WalkToGoal(w, 30));
  bool strode = false;
  for (size_t i = 2; i < w.executed_W.size(); ++i)
    strode = strode || (w.executed_W[i].pose.x - 0.11 > x0 + 0.04 && w.executed_W[i - 2].pose.x + 0.11 < x0);
  EXPECT_TRUE(strode);
  for (const auto& s : w.executed_W) EXPECT_NEAR(s.z, 0.0, 1e-12);
}

TEST(Planner, JohnnieWalksAroundBoxClosedLoop) {
  Walker w{Johnnie()};
  w.world = {Box(4, ObstacleClass::kGoAround, 1.5, 0.1, 0.0, 0.4, 0.5, 0.45)};
  w.goal_W = Eigen::Vector2d(3.0, 0.1);
  w.area_W = Rect(-1, 5, -1.5, 1.5);
  w.Init();
  double max_dev = 0;
  for (int i = 0; i < 40; ++i) {
    if ((w.Midpoint() - *w.goal_W).norm() <= 0.15) break;
    ASSERT_TRUE(w.Step()) << "cycle " << i << ": " << Name(w.results.back().status) << " "
                          << w.results.back().refusal.detail << w.failure;
    max_dev = std::max(max_dev, std::abs(w.X_WF.y - 0.1));
  }
  EXPECT_LE((w.Midpoint() - *w.goal_W).norm(), 0.15);
  EXPECT_GT(max_dev, 0.25 + 0.06);  // it went around the 0.5 m wide box, not through it
}

// The box stands a little toward the open side, so that squeezing between it and the area's edge is
// the shorter way. The pose is known to a few cm only: with the edge's cost (PlannerOptions::border_cost)
// the robot goes round on the open side; without it, along the edge.
double LeastEdgeClearanceAroundBox(double border_cost) {
  Walker w{Johnnie()};
  w.options.border_cost = border_cost;
  w.world = {Box(4, ObstacleClass::kGoAround, 1.5, 0.02, 0.0, 0.4, 0.5, 0.45)};
  w.goal_W = Eigen::Vector2d(3.0, 0.0);
  w.area_W = Rect(-1, 5, -0.62, 1.5);
  w.Init();
  double least = 1e9;
  for (int i = 0; i < 40; ++i) {
    if ((w.Midpoint() - *w.goal_W).norm() <= 0.15) break;
    if (!w.Step()) return -1.0;
    least = std::min(least, w.X_WF.y + 0.62);
  }
  EXPECT_LE((w.Midpoint() - *w.goal_W).norm(), 0.15);
  return least;
}

TEST(Planner, JohnnieGoesRoundABoxOnTheOpenSideRatherThanAlongTheAreasEdge) {
  const double with_cost = LeastEdgeClearanceAroundBox(PlannerOptions{}.border_cost);
  const double without = LeastEdgeClearanceAroundBox(0.0);
  EXPECT_GT(with_cost, 0.35) << "without the edge's cost: " << without;
  EXPECT_LT(without, 0.2);
}

TEST(Planner, JohnnieClimbsThreeStepStaircaseClosedLoop) {
  Walker w{Johnnie()};
  w.world = {Stairs(5, 1.2, 0.1, 1.0, {{0.30, 0.06}, {0.30, 0.06}, {0.60, 0.06}})};
  w.goal_W = Eigen::Vector2d(1.2 + 0.6 + 0.3, 0.1);
  w.area_W = Rect(-1, 3.0, -1.5, 1.5);
  w.Init();
  ASSERT_NO_FATAL_FAILURE(WalkToGoal(w, 30));
  EXPECT_NEAR(w.stance_z, 0.18, 1e-9);
  EXPECT_NEAR(w.swing_z, 0.18, 1e-9);
  // Every rise it made was one tread (0.06) or none.
  double prev = 0.0;
  bool on_tread[3] = {false, false, false};
  for (const auto& s : w.executed_W) {
    EXPECT_TRUE(std::abs(s.z - prev) < 1e-9 || std::abs(std::abs(s.z - prev) - 0.06) < 1e-9 ||
                std::abs(std::abs(s.z - prev) - 0.12) < 1e-9);
    for (int k = 0; k < 3; ++k) on_tread[k] = on_tread[k] || std::abs(s.z - 0.06 * (k + 1)) < 1e-9;
    prev = s.z;
  }
  EXPECT_TRUE(on_tread[2]);
}

// A generated scene's staircase: two shallow steps and a high one to a deep landing (0.05, 0.06, then
// 0.11 m); on the second tread a foot has 0.026 m to spare between the margins, less when turned. The
// robot comes at it turned by 15 deg, with the node budget the headless runs plan under.
TEST(Planner, JohnnieClimbsStairsOfUnequalRisesUnderANodeBudgetClosedLoop) {
  Walker w{Johnnie()};
  w.options.max_nodes = 4000;
  const Pose2 turned{0.0, 0.0, 0.27};
  w.world = {Stairs(5, 1.2, 0.0, 1.38, {{0.314, 0.050}, {0.306, 0.061}, {0.849, 0.108}})};
  w.world[0].pose = turned.Compose(w.world[0].pose);
  w.goal_W = turned.Apply(Eigen::Vector2d(1.2 + 0.314 + 0.306 + 0.4, 0.0));
  w.area_W = Rect(-1, 3.5, -1.7, 1.7);
  w.Init();
  ASSERT_NO_FATAL_FAILURE(WalkToGoal(w, 30));
  EXPECT_NEAR(w.stance_z, 0.219, 1e-9);
}

// Generated scene 26's staircase, with the map's uncertainty: the second tread leaves a foot 0.036 m
// between the margins, too little for both feet on it (a step after a step of length 0 is at most
// max_length_change = 0.25 m long, one to the next tread needs 0.27 m), so each foot goes one tread
// past the other. The rises of two treads (0.095 + 0.109 m) exceed max_rise (0.15 m); the feet never
// stand more than one rise apart. Under the headless node budget, from 2 m before the first riser.
TEST(Planner, JohnnieClimbsStepOverStepWhereTwoRisesExceedMaxRiseClosedLoop) {
  const auto robot = sim::LoadRobotModel("johnnie");
  ASSERT_TRUE(robot) << robot.error;
  Walker w{*robot.value};
  w.options.max_nodes = 4000;
  w.world = {Stairs(5, 2.0, 0.0, 1.162, {{0.332, 0.050}, {0.304, 0.095}, {0.334, 0.109}, {0.750, 0.057}})};
  w.world[0].sigma_pos = 0.004, w.world[0].sigma_size = 0.002, w.world[0].sigma_yaw = 0.003;
  w.goal_W = Eigen::Vector2d(2.0 + 0.332 + 0.304 + 0.334 + 0.375, 0.0);
  w.area_W = Rect(-0.6, 4.0, -1.7, 1.7);
  w.Init();
  ASSERT_NO_FATAL_FAILURE(WalkToGoal(w, 30));
  EXPECT_NEAR(w.stance_z, 0.311, 1e-9);
  double most_apart = 0.0, longest_swing_rise = 0.0, prev_z = 0.0, prev_prev_z = 0.0;
  for (const auto& s : w.executed_W) {
    most_apart = std::max(most_apart, std::abs(s.z - prev_z));
    longest_swing_rise = std::max(longest_swing_rise, s.z - prev_prev_z);
    prev_prev_z = prev_z, prev_z = s.z;
  }
  EXPECT_LE(most_apart, robot.value->limits.max_rise);
  EXPECT_GT(longest_swing_rise, robot.value->limits.max_rise);  // a swing from one tread past the next
}

// A tall box 0.8 m wide, 1.6 m ahead, the goal 6.5 m away, under the node budget of the headless runs
// with johnnie's shipped primitives. Unguided, no pass completes and the call returns the partial
// sequence that got closest by the bound: straight at the box, ending in front of it, where johnnie, with
// no step back, has been seen to end with no step left. The guided pass's partial sequence has turned
// to pass the box.
PlanResult BudgetPlanTowardABox(bool guided, double box_y) {
  const auto robot = sim::LoadRobotModel("johnnie");
  EXPECT_TRUE(robot) << robot.error;
  if (!robot) return {};
  PlannerOptions o;
  o.max_nodes = 4000;
  o.guided_passes = guided;
  PlanRequest req;
  req.stance = Foot::kRight;
  req.swing_pose = Pose2{0.0, 0.2, 0.0};
  req.goal = Eigen::Vector2d(6.5, 0.1);
  req.goal_tolerance = 0.075;
  req.obstacles = {Box(1, ObstacleClass::kGoAround, 1.8, box_y, 0.0, 0.4, 0.8, 0.5)};
  req.obstacles[0].sigma_pos = req.obstacles[0].sigma_size = 0.004;
  req.area_F = Rect(-0.6, 7.5, -1.85, 2.05);
  return PlanSteps(req, *robot.value, o);
}

TEST(Planner, UnderANodeBudgetTheGuidedPassTurnsAwayFromATallBoxInTime) {
  for (const double box_y : {0.0, 0.15}) {
    const PlanResult guided = BudgetPlanTowardABox(true, box_y), unguided = BudgetPlanTowardABox(false, box_y);
    ASSERT_FALSE(guided.steps.empty());
    ASSERT_FALSE(unguided.steps.empty());
    EXPECT_EQ(guided.status, PlanResult::Status::kDeadline);  // the pass of weight 1 did not finish
    EXPECT_LT(unguided.steps.size(), static_cast<size_t>(PlannerOptions{}.horizon_steps)) << box_y;
    // Where the last foothold stands across the box's line (its half width is 0.4 m).
    EXPECT_GT(std::abs(guided.steps.back().pose.y - box_y), 0.4) << box_y;
    EXPECT_LT(std::abs(unguided.steps.back().pose.y - box_y), 0.4) << box_y;
    EXPECT_GT(unguided.steps.back().pose.x, 1.2) << box_y;  // right in front of it
  }
}

// A barrier 0.2 to 0.4 m ahead: the plan's steps toward it end at a stance from which a later step
// strides over it. That stance is seen again before the stride is taken, and a view 5 mm nearer or a
// foot landing 3 mm long has left johnnie or bart in front of a barrier with no step allowed.
// StrideRoom: how far the barrier may move toward the robot (in 2.5 mm steps up to 3 cm) with the
// planned stride still passing it; negative when the stride is the first step or there is none.
double StrideRoom(double barrier_x, double slack) {
  const RobotModel robot = Johnnie();
  PlannerOptions o;
  o.step_over_slack = slack;
  PlanRequest req;
  req.stance = Foot::kLeft;
  req.swing_pose = Pose2{0.0, -robot.stance_width, 0.0};
  req.goal = Eigen::Vector2d(barrier_x + 1.2, 0.0);
  req.area_F = Rect(-1, barrier_x + 2.5, -1.5, 1.5);
  Obstacle barrier = Box(1, ObstacleClass::kStepOver, barrier_x, 0.0, 0.0, 0.04, 0.8, 0.08);
  barrier.sigma_pos = barrier.sigma_size = 0.002;
  req.obstacles = {barrier};
  const PlanResult res = PlanSteps(req, robot, o);
  EXPECT_FALSE(res.steps.empty()) << barrier_x;
  std::vector<Foothold> feet{{*req.swing_pose, 0.0, -1}, {Pose2{}, 0.0, -1}};
  for (const auto& st : res.steps) feet.push_back({st.pose, st.z, st.surface});
  for (size_t i = 1; i < res.steps.size(); ++i) {
    const Foothold &from = feet[i], &to = feet[i + 2];
    if (!(from.pose.x < barrier_x - 0.02 && to.pose.x > barrier_x + 0.02)) continue;
    double room = -1.0;
    for (double shift = 0.0; shift <= 0.03 + 1e-9; shift += 0.0025) {
      Obstacle nearer = barrier;
      nearer.pose.x -= shift;
      if (!StepChecker({nearer}, req.area_F, robot, o.check).CheckSwing(from, to, res.steps[i].clearance).ok) break;
      room = shift;
    }
    return room;
  }
  return -1.0;
}

TEST(Planner, APlannedStrideOverABarrierKeepsSlackForTheNextView) {
  int strides = 0, tight = 0;
  for (double x = 0.20; x <= 0.40 + 1e-9; x += 0.01) {
    const double with = StrideRoom(x, PlannerOptions{}.step_over_slack), without = StrideRoom(x, 0.0);
    if (with >= 0) {
      ++strides;
      EXPECT_GE(with, 0.015) << x;
    }
    tight += without >= 0 && without < 0.011;
  }
  EXPECT_GE(strides, 15);
  EXPECT_GE(tight, 3);  // without the slack, 0 to 1 cm at 0.24, 0.25 and 0.30 m
}

// Where no sequence keeps the slack (bart's fixed step lengths, a ribbon grown 10 cm on each side), the
// plain margins decide, as they do for the step taken: the call plans what it plans without slack
// rather than stopping the robot.
TEST(Planner, WhereNoSequenceKeepsTheSlackThePlainMarginsDecide) {
  int planned = 0;
  for (double x = 0.30; x <= 0.80 + 1e-9; x += 0.02) {
    PlanRequest req;
    req.stance = Foot::kLeft;
    req.previous_step_length = 0.32;
    req.obstacles = {Box(1, ObstacleClass::kStepOver, x, 0.0, 0.0, 0.05, 0.8, 0.02)};
    PlannerOptions plain, wide;
    plain.step_over_slack = 0.0;
    wide.step_over_slack = 0.1;
    const PlanResult a = PlanSteps(req, Bart(), plain), b = PlanSteps(req, Bart(), wide);
    if (a.steps.empty()) continue;
    ++planned;
    ASSERT_FALSE(b.steps.empty()) << x << " " << Name(b.status) << " " << b.refusal.detail;
  }
  EXPECT_GE(planned, 10);
}

// The previous plan, continued after its first step, is the incumbent: with the budget spent at once
// the call returns it whole (it still reaches the goal), not a partial sequence; if the map now puts an
// obstacle in its way it is dropped.
TEST(Planner, TheContinuedPlanIsTheIncumbent) {
  Walker w{Johnnie()};
  w.world = {Box(4, ObstacleClass::kGoAround, 1.5, 0.1, 0.0, 0.4, 0.5, 0.45)};
  w.goal_W = Eigen::Vector2d(3.0, 0.1);
  w.Init();
  ASSERT_TRUE(w.Step());
  const PlanResult first = w.results.back();
  ASSERT_EQ(first.status, PlanResult::Status::kFound);
  ASSERT_TRUE(first.reaches_target);
  const Pose2 X_old_new = first.steps[0].pose;  // the new stance frame in the old one (executed exactly)
  std::vector<int> rest;
  for (size_t i = 1; i < first.steps.size(); ++i) rest.push_back(first.steps[i].primitive_index);
  PlanRequest req = w.Request();
  PlannerOptions o = w.options;
  o.max_nodes = 1;
  EXPECT_FALSE(PlanSteps(req, w.robot, o).reaches_target);
  req.continuation = rest;
  const PlanResult kept = PlanSteps(req, w.robot, o);
  EXPECT_EQ(kept.status, PlanResult::Status::kDeadline);
  EXPECT_TRUE(kept.reaches_target);
  ASSERT_EQ(kept.steps.size(), rest.size());
  for (size_t i = 0; i < rest.size(); ++i) {
    EXPECT_EQ(kept.steps[i].primitive_index, rest[i]);
    EXPECT_LT((kept.steps[i].pose.p() - X_old_new.Inverse().Compose(first.steps[i + 1].pose).p()).norm(), 1e-9);
  }
  // With time the search still proves the optimum: the same cost as without the continuation.
  const PlanResult full = PlanSteps(req, w.robot, w.options);
  EXPECT_EQ(full.status, PlanResult::Status::kFound);
  PlanRequest fresh = req;
  fresh.continuation.clear();
  EXPECT_NEAR(full.cost, PlanSteps(fresh, w.robot, w.options).cost, 1e-9);
  // A box dropped onto its third foothold: the continuation no longer checks and is not returned.
  req.obstacles.push_back(Box(9, ObstacleClass::kGoAround, 0, 0, 0.0, 0.3, 0.3, 0.3));
  req.obstacles.back().pose = X_old_new.Inverse().Compose(first.steps[3].pose);
  EXPECT_FALSE(PlanSteps(req, w.robot, o).reaches_target);
  // A continuation naming no primitive is invalid input.
  req.continuation = {static_cast<int>(w.robot.primitives.size())};
  const PlanResult bad = PlanSteps(req, w.robot, o);
  EXPECT_EQ(bad.status, PlanResult::Status::kInvalidInput);
  EXPECT_NE(bad.message.find("continuation 0"), std::string::npos) << bad.message;
}

TEST(Planner, InvalidInputIsAValue) {
  const RobotModel bart = Bart();
  PlanRequest req;
  req.previous_step_length = std::numeric_limits<double>::quiet_NaN();
  PlanResult r = PlanSteps(req, bart, {});
  EXPECT_EQ(r.status, PlanResult::Status::kInvalidInput);
  EXPECT_NE(r.message.find("previous_step_length"), std::string::npos);
  req.previous_step_length = 0.3;
  req.obstacles = {Box(1, ObstacleClass::kGoAround, 1, 0, 0, -0.2, 0.3, 0.2)};
  r = PlanSteps(req, bart, {});
  EXPECT_EQ(r.status, PlanResult::Status::kInvalidInput);
  EXPECT_NE(r.message.find("obstacle 0"), std::string::npos);
  req.obstacles.clear();
  req.area_F = {{0, 0}, {1, 1}};
  EXPECT_EQ(PlanSteps(req, bart, {}).status, PlanResult::Status::kInvalidInput);
  RobotModel broken = bart;
  broken.primitives.clear();
  req.area_F.clear();
  EXPECT_EQ(PlanSteps(req, broken, {}).status, PlanResult::Status::kInvalidInput);
  PlannerOptions bad;
  bad.max_steps = 0;
  r = PlanSteps(req, bart, bad);
  EXPECT_EQ(r.status, PlanResult::Status::kInvalidInput);
  EXPECT_NE(r.message.find("max_steps"), std::string::npos);
}

TEST(Planner, DeadlineReturnsBestSoFarOrNothing) {
  Walker w{Johnnie()};
  w.world = {Box(4, ObstacleClass::kGoAround, 1.5, 0.1, 0.0, 0.4, 0.5, 0.45)};
  w.goal_W = Eigen::Vector2d(3.0, 0.1);
  w.Init();
  PlanRequest req = w.Request();
  req.deadline_ms = 1e-6;  // expires at the first clock read
  PlannerOptions o;
  o.deadline_check_interval = 1;
  const PlanResult r = PlanSteps(req, w.robot, o);
  EXPECT_EQ(r.status, PlanResult::Status::kDeadline);
  EXPECT_TRUE(r.steps.empty());
  EXPECT_EQ(ToStepCommand(r).kind, StepCommand::Kind::kStand);
  // With a little time it returns a safe partial sequence or the full one.
  req.deadline_ms = 0.5;
  o.deadline_check_interval = 4;
  const PlanResult r2 = PlanSteps(req, w.robot, o);
  EXPECT_TRUE(r2.status == PlanResult::Status::kDeadline || r2.status == PlanResult::Status::kFound);
  EXPECT_LT(r2.planning_ms, 50.0);
  // bart: deadline before the first complete Dinkelbach pass -> nothing.
  Walker b{Bart()};
  b.world = {Box(1, ObstacleClass::kStepOver, 0.6, 0.08, 0.0, 0.05, 0.8, 0.02)};
  b.last_length = 0.32;
  b.Init();
  PlanRequest rb = b.Request();
  rb.deadline_ms = 1e-6;
  const PlanResult r3 = PlanSteps(rb, b.robot, o);
  EXPECT_EQ(r3.status, PlanResult::Status::kDeadline);
  EXPECT_TRUE(r3.steps.empty());
}

TEST(Planner, StaysInsideWalkingArea) {
  Walker w{Bart()};
  w.area_W = Rect(-1, 1.0, -0.5, 0.5);
  w.last_length = 0.32;
  w.Init();
  const PlanResult r = PlanSteps(w.Request(), w.robot, w.options);
  ASSERT_EQ(r.status, PlanResult::Status::kNominal);
  for (const auto& s : r.steps) EXPECT_LE(s.pose.x + 0.1, 1.0 - w.options.check.area_margin + 1e-12);
  // Facing the area's edge at once: nothing fits, blocked by the area.
  w.area_W = Rect(-1, 0.2, -0.5, 0.5);
  const PlanResult r2 = PlanSteps(w.Request(), w.robot, w.options);
  EXPECT_EQ(r2.status, PlanResult::Status::kBlocked);
  EXPECT_EQ(r2.refusal.kind, RefusalKind::kArea);
}

}  // namespace
}  // namespace guidance

namespace guidance {
namespace {

// A map as perception leaves it in a live run: the box seen three times (duplicates a few cm and degrees
// apart), thin go_around slivers from edge fragments, and clutter at the sides; 15 obstacles in all.
std::vector<Obstacle> ImperfectMap(double box_x, double box_y) {
  std::vector<Obstacle> m;
  m.push_back(Box(4, ObstacleClass::kGoAround, box_x, box_y, 0.0, 0.4, 0.5, 0.45));
  m.push_back(Box(5, ObstacleClass::kGoAround, box_x + 0.03, box_y - 0.02, 0.04, 0.42, 0.48, 0.45));
  m.push_back(Box(6, ObstacleClass::kGoAround, box_x - 0.02, box_y + 0.03, -0.05, 0.38, 0.52, 0.44));
  for (int i = 0; i < 4; ++i)  // slivers along the box's faces and in the open
    m.push_back(Box(20 + i, ObstacleClass::kGoAround, box_x - 0.25 + 0.5 * (i % 2), box_y + (i < 2 ? 0.0 : 0.6),
                    0.1 * i, 0.02, 0.3, 0.2));
  for (int i = 0; i < 8; ++i)  // clutter beside the path
    m.push_back(Box(40 + i, i % 2 ? ObstacleClass::kStepOver : ObstacleClass::kGoAround, 0.6 + 0.45 * i,
                    (i % 2 ? 1.0 : -1.0) * (0.9 + 0.05 * i), 0.3 * i, 0.2, 0.25, i % 2 ? 0.03 : 0.3));
  for (auto& o : m) o.sigma_pos = 0.01, o.sigma_size = 0.01, o.sigma_yaw = 0.01;
  return m;
}

// Under a deadline every call returns a step (the anytime passes). How long a call takes against the
// deadline is measured in planning_bench (BM_JohnnieImperfectMap), not here: a shared machine's scheduler
// would decide a wall-clock assertion.
TEST(Planner, ImperfectMapAlwaysHasAStepUnderADeadlineClosedLoop) {
  Walker w{Johnnie()};
  w.world = ImperfectMap(1.5, 0.1);
  w.goal_W = Eigen::Vector2d(3.0, 0.1);
  w.area_W = Rect(-1, 5, -1.6, 1.6);
  w.Init();
  const double deadline = 50.0;  // ms, as the guidance cycle gives
  double worst_ms = 0.0;
  int found = 0;
  for (int i = 0; i < 40; ++i) {
    if ((w.Midpoint() - *w.goal_W).norm() <= 0.15) break;
    PlanRequest req = w.Request();
    req.deadline_ms = deadline;
    const PlanResult r = PlanSteps(req, w.robot, w.options);
    ASSERT_FALSE(r.steps.empty()) << "cycle " << i << ": " << Name(r.status) << " " << r.refusal.detail;
    worst_ms = std::max(worst_ms, r.planning_ms);
    found += r.status == PlanResult::Status::kFound;
    ASSERT_TRUE(w.Step()) << "cycle " << i << ": " << w.failure;
  }
  EXPECT_LE((w.Midpoint() - *w.goal_W).norm(), 0.15);
  EXPECT_GT(found, 0);
  std::printf("imperfect map: worst planning call %.1f ms, %d of %zu proven optimal\n", worst_ms, found,
              w.results.size());
}

TEST(Planner, BlockedByDuplicatesNamesTheBlockingObstacle) {
  // bart before a 0.3 m box that perception reports twice, with slivers and clutter around.
  Walker w{Bart()};
  w.world = ImperfectMap(1.2, 0.08);
  w.world.erase(w.world.begin() + 2);  // two copies of the box: ids 4 and 5
  w.last_length = 0.32;
  w.Init();
  PlanResult r;
  for (int i = 0; i < 20; ++i) {
    if (!w.Step()) break;
  }
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  r = w.results.back();
  ASSERT_EQ(r.status, PlanResult::Status::kBlocked);
  EXPECT_TRUE(r.refusal.obstacle_id == 4 || r.refusal.obstacle_id == 5 || r.refusal.obstacle_id == 20 ||
              r.refusal.obstacle_id == 21)
      << r.refusal.obstacle_id << ": " << r.refusal.detail;  // the box or a sliver on its near face
  EXPECT_FALSE(r.refusal.primitive.empty());
  EXPECT_LT(w.X_WF.x + 0.1, 1.2 - 0.2);
  // johnnie walled in: a row of duplicated boxes across the whole walking area.
  Walker j{Johnnie()};
  for (int i = 0; i < 7; ++i)
    j.world.push_back(Box(60 + i, ObstacleClass::kGoAround, 1.0 + 0.01 * (i % 2), -1.2 + 0.4 * i, 0.0, 0.3, 0.45, 0.5));
  j.goal_W = Eigen::Vector2d(2.5, 0.0);
  j.area_W = Rect(-1, 4, -1.3, 1.3);
  j.Init();
  PlanRequest req = j.Request();
  req.deadline_ms = 50.0;
  const PlanResult rj = PlanSteps(req, j.robot, j.options);
  // Within the deadline the search either proves it blocked or returns safe partial steps short of the
  // wall; either way the refusal names a wall box.
  EXPECT_TRUE(rj.status == PlanResult::Status::kBlocked || rj.status == PlanResult::Status::kDeadline) << Name(rj.status);
  EXPECT_GE(rj.refusal.obstacle_id, 60) << rj.refusal.detail;
  EXPECT_LE(rj.refusal.obstacle_id, 66) << rj.refusal.detail;
  const auto solids = testing::RawSolids(req.obstacles);
  for (const auto& s : rj.steps) {
    EXPECT_FALSE(testing::CheckStanceIndependent(s.pose, s.z, 0.0, solids, j.robot.foot).any);
    for (const auto& c : testing::FootRect(s.pose, j.robot.foot)) EXPECT_LT(c.x, 1.0 - 0.15);
  }
  EXPECT_LT(rj.planning_ms, 60.0);
}

TEST(Planner, CurrentFootInsideAnObstacleIsANamedRefusal) {
  for (const bool goal : {false, true}) {
    Walker w{goal ? Johnnie() : Bart()};
    w.last_length = 0.3;
    w.Init();
    if (goal) w.goal_W = Eigen::Vector2d(2.0, 0.0);
    // A box drawn over the stance foot, then one over the swing foot, then a staircase riser through it.
    for (int k = 0; k < 3; ++k) {
      const double x = k == 1 ? -0.3 : 0.0, y = k == 1 ? -w.robot.stance_width : 0.0;
      w.world = {k < 2 ? Box(9, ObstacleClass::kGoAround, x, y, 0.3, 0.3, 0.2, 0.3)
                       : Stairs(9, -0.05, 0.0, 0.6, {{0.3, 0.1}})};
      const PlanResult r = PlanSteps(w.Request(), w.robot, w.options);
      EXPECT_EQ(r.status, PlanResult::Status::kBlocked) << k;
      EXPECT_EQ(r.refusal.obstacle_id, 9) << k;
      EXPECT_EQ(r.refusal.kind, RefusalKind::kStance) << k;
      EXPECT_NE(r.refusal.detail.find("inside obstacle 9"), std::string::npos) << r.refusal.detail;
      EXPECT_TRUE(r.steps.empty());
      EXPECT_EQ(ToStepCommand(r).kind, StepCommand::Kind::kStand);
      // The reference gives the same answer.
      EXPECT_EQ(PlanStepsExhaustive(w.Request(), w.robot, w.options).status, PlanResult::Status::kBlocked);
    }
    // Standing on a tread is not inside the staircase.
    w.world = {Stairs(9, -0.2, 0.0, 0.8, {{0.5, 0.0}})};
    EXPECT_NE(PlanSteps(w.Request(), w.robot, w.options).refusal.detail.find("inside"), 0u);
  }
}

// Standing on a staircase's landing that the map has lower than the soles (a view taken on the stairs
// read it a riser short): a step planned there would land at a height that is not there (in
// generated-johnnie-2188 a foot swung into the landing so). Beyond surface_tolerance (0.03) it stands,
// naming the staircase; within it, it plans.
TEST(Planner, ASoleAboveTheMappedSurfaceIsANamedRefusal) {
  for (const double rise : {0.06, 0.08}) {
    Walker w{Johnnie()};
    w.last_length = 0.3;
    w.Init();
    w.goal_W = Eigen::Vector2d(0.8, 0.0);
    w.stance_z = w.swing_z = 0.10;
    w.world = {Stairs(9, -0.8, 0.0, 1.2, {{2.0, rise}})};
    const PlanResult r = PlanSteps(w.Request(), w.robot, w.options);
    const bool refused = r.refusal.detail.find("contradicts the feet") != std::string::npos;
    if (rise == 0.06) {
      EXPECT_EQ(r.status, PlanResult::Status::kBlocked);
      EXPECT_TRUE(refused) << r.refusal.detail;
      EXPECT_EQ(r.refusal.obstacle_id, 9);
      EXPECT_NE(r.refusal.detail.find("0.040 m above"), std::string::npos) << r.refusal.detail;
      EXPECT_EQ(PlanStepsExhaustive(w.Request(), w.robot, w.options).status, PlanResult::Status::kBlocked);
    } else {
      EXPECT_FALSE(refused) << r.refusal.detail;
      EXPECT_FALSE(r.steps.empty()) << Name(r.status) << " " << r.refusal.detail;
    }
  }
}

}  // namespace
}  // namespace guidance
