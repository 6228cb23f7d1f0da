// Benchmarks of the planner (CONTRACT timing targets: bart < 2 ms, johnnie around a box < 20 ms median).
#include "guidance/map/local_map.h"
#include "guidance/planning/guide_field.h"
#include "guidance/planning/planner.h"
#include "guidance/planning/step_checker.h"
#include "test_robots.h"

#include <benchmark/benchmark.h>

namespace guidance {
namespace {

using testing::Bart;
using testing::Box;
using testing::Johnnie;

PlanRequest BartBarrier() {
  PlanRequest r;
  r.stance = Foot::kLeft;
  r.previous_step_length = 0.32;
  r.obstacles = {Box(1, ObstacleClass::kStepOver, 0.75, 0.08, 0.0, 0.05, 0.8, 0.02)};
  r.obstacles[0].sigma_pos = 0.01, r.obstacles[0].sigma_size = 0.005;
  return r;
}

PlanRequest JohnnieBox() {
  PlanRequest r;
  r.stance = Foot::kLeft;
  r.previous_step_length = 0.0;
  r.obstacles = {Box(4, ObstacleClass::kGoAround, 1.5, 0.1, 0.0, 0.4, 0.5, 0.45)};
  r.obstacles[0].sigma_pos = 0.01, r.obstacles[0].sigma_size = 0.01;
  r.goal = Eigen::Vector2d(3.0, 0.1);
  r.area_F = {{-1, -1.5}, {5, -1.5}, {5, 1.5}, {-1, 1.5}};
  return r;
}

// Arg 1: the default options; 0: without step_over_slack (no second checker for the later swings).
void BM_BartPlanBeforeBarrier(benchmark::State& state) {
  const RobotModel bart = Bart();
  const PlanRequest req = BartBarrier();
  PlannerOptions o;
  if (state.range(0) == 0) o.step_over_slack = 0.0;
  PlanResult r;
  for (auto _ : state) {
    r = PlanSteps(req, bart, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(r.nodes_expanded);
  state.counters["checks"] = static_cast<double>(r.edges_checked);
  state.counters["found"] = r.status == PlanResult::Status::kFound;
}
BENCHMARK(BM_BartPlanBeforeBarrier)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// Blocked by a 0.3 m high box 1 m ahead: the whole reachable state graph is explored to prove it (and the
// closed loop repeats this every step until the box is gone).
void BM_BartBlockedByBox(benchmark::State& state) {
  const RobotModel bart = Bart();
  PlanRequest req = BartBarrier();
  req.obstacles = {Box(7, ObstacleClass::kGoAround, 1.0, 0.08, 0.0, 0.4, 0.5, 0.3)};
  PlanResult r;
  for (auto _ : state) {
    r = PlanSteps(req, bart, {});
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(r.nodes_expanded);
  state.counters["checks"] = static_cast<double>(r.edges_checked);
  state.counters["blocked"] = r.status == PlanResult::Status::kBlocked;
}
BENCHMARK(BM_BartBlockedByBox)->Unit(benchmark::kMillisecond);

void BM_JohnnieAroundBoxTo3m(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  const PlanRequest req = JohnnieBox();
  PlanResult r;
  for (auto _ : state) {
    r = PlanSteps(req, johnnie, {});
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(r.nodes_expanded);
  state.counters["checks"] = static_cast<double>(r.edges_checked);
  state.counters["steps"] = static_cast<double>(r.steps.size());
  state.counters["reaches"] = r.reaches_target;
  state.counters["cost"] = r.cost;
}
BENCHMARK(BM_JohnnieAroundBoxTo3m)->Unit(benchmark::kMillisecond);

// A live map: the box seen three times, slivers and clutter (15 obstacles), with the guidance cycle's
// 50 ms deadline.
void BM_JohnnieImperfectMap(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  PlanRequest req = JohnnieBox();
  const double bx = 1.5, by = 0.1;
  req.obstacles.clear();
  req.obstacles.push_back(Box(4, ObstacleClass::kGoAround, bx, by, 0.0, 0.4, 0.5, 0.45));
  req.obstacles.push_back(Box(5, ObstacleClass::kGoAround, bx + 0.03, by - 0.02, 0.04, 0.42, 0.48, 0.45));
  req.obstacles.push_back(Box(6, ObstacleClass::kGoAround, bx - 0.02, by + 0.03, -0.05, 0.38, 0.52, 0.44));
  for (int i = 0; i < 4; ++i)
    req.obstacles.push_back(Box(20 + i, ObstacleClass::kGoAround, bx - 0.25 + 0.5 * (i % 2), by + (i < 2 ? 0.0 : 0.6),
                                0.1 * i, 0.02, 0.3, 0.2));
  for (int i = 0; i < 8; ++i)
    req.obstacles.push_back(Box(40 + i, i % 2 ? ObstacleClass::kStepOver : ObstacleClass::kGoAround, 0.6 + 0.45 * i,
                                (i % 2 ? 1.0 : -1.0) * (0.9 + 0.05 * i), 0.3 * i, 0.2, 0.25, i % 2 ? 0.03 : 0.3));
  for (auto& o : req.obstacles) o.sigma_pos = 0.01, o.sigma_size = 0.01, o.sigma_yaw = 0.01;
  req.area_F = {{-1, -1.6}, {5, -1.6}, {5, 1.6}, {-1, 1.6}};
  req.deadline_ms = 50.0;
  PlanResult r;
  for (auto _ : state) {
    r = PlanSteps(req, johnnie, {});
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(r.nodes_expanded);
  state.counters["checks"] = static_cast<double>(r.edges_checked);
  state.counters["found"] = r.status == PlanResult::Status::kFound;
}
BENCHMARK(BM_JohnnieImperfectMap)->Unit(benchmark::kMillisecond);

// The anytime search's first pass alone (weight 1.5): what a tight deadline returns; argument 1: ordered
// by the guide (PlannerOptions::guided_passes), 0: by the bound (the default).
void BM_JohnnieAroundBoxTo3mFirstPass(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  const PlanRequest req = JohnnieBox();
  PlannerOptions o;
  o.heuristic_weights = {1.5};
  o.guided_passes = state.range(0) != 0;
  PlanResult r;
  for (auto _ : state) {
    r = PlanSteps(req, johnnie, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(r.nodes_expanded);
  state.counters["cost"] = r.cost;
  state.counters["reaches"] = r.reaches_target;
}
BENCHMARK(BM_JohnnieAroundBoxTo3mFirstPass)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// One call under the headless node budget (4000) 1.0 m before generated scene 26's staircase, the goal on
// its landing: argument 1 with the climb search (PlannerOptions::climb_max_nodes), 0 without.
void BM_JohnnieBeforeStairsUnderTheBudget(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  PlanRequest req;
  req.stance = Foot::kLeft;
  req.previous_step_length = 0.3;
  req.obstacles = {testing::Stairs(5, 1.0, 0.0, 1.162, {{0.332, 0.050}, {0.304, 0.095}, {0.334, 0.109}, {0.750, 0.057}})};
  req.obstacles[0].sigma_pos = 0.004, req.obstacles[0].sigma_size = 0.002, req.obstacles[0].sigma_yaw = 0.003;
  req.goal = Eigen::Vector2d(1.0 + 0.332 + 0.304 + 0.334 + 0.375, 0.1);
  req.goal_tolerance = 0.075;
  req.area_F = {{-1, -1.7}, {3.5, -1.7}, {3.5, 1.7}, {-1, 1.7}};
  PlannerOptions o;
  o.max_nodes = 4000;
  if (state.range(0) == 0) o.climb_max_nodes = 0;
  PlanResult r;
  for (auto _ : state) {
    r = PlanSteps(req, johnnie, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(r.nodes_expanded);
  state.counters["steps"] = static_cast<double>(r.steps.size());
  state.counters["top_z"] = r.steps.empty() ? 0.0 : r.steps.back().z;
  state.counters["finished"] = r.status == PlanResult::Status::kFound;
}
BENCHMARK(BM_JohnnieBeforeStairsUnderTheBudget)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The guide field a goal search builds per target: a generated scene's area (8.4 x 3.9 m) with two tall
// boxes, at the default grid step.
void BM_GuideField(benchmark::State& state) {
  const Polygon2 area = {{-0.6, -1.95}, {7.8, -1.95}, {7.8, 1.95}, {-0.6, 1.95}};
  const std::vector<Polygon2> boxes = {RectangleCorners({2.0, 0.3}, 0.4, 0.55, 0.45),
                                       RectangleCorners({3.5, 0.0}, -0.2, 0.45, 0.45)};
  double d = 0.0;
  for (auto _ : state) {
    const GuideField f(boxes, area, {7.0, 0.0}, {{0.0, 0.0}});
    d = f.Distance({0.0, 0.0});
    benchmark::DoNotOptimize(d);
  }
  state.counters["distance"] = d;
}
BENCHMARK(BM_GuideField)->Unit(benchmark::kMicrosecond);

// One swing-foot check (limits, corridor, Bullet sweep) of a step over a barrier.
void BM_SwingCheckOverBarrier(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  std::vector<Obstacle> obs = {Box(3, ObstacleClass::kStepOver, 0.25, 0.1, 0.0, 0.04, 0.8, 0.08)};
  for (int i = 0; i < state.range(0); ++i)
    obs.push_back(Box(10 + i, ObstacleClass::kGoAround, 1.0 + 0.7 * i, 1.0, 0.3, 0.4, 0.5, 0.45));
  const StepChecker checker(obs, {}, johnnie, {});
  const Foothold from{{-0.2, 0.2, 0.0}, 0.0, -1}, to{{0.45, 0.2, 0.0}, 0.0, -1};
  SwingResult r;
  for (auto _ : state) {
    r = checker.CheckSwing(from, to, 0.05);
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok"] = r.ok;
  state.SetLabel(std::to_string(obs.size()) + " obstacles");
}
BENCHMARK(BM_SwingCheckOverBarrier)->Arg(0)->Arg(9)->Unit(benchmark::kMicrosecond);

void BM_SwingCheckTurning(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  const std::vector<Obstacle> obs = {Box(4, ObstacleClass::kGoAround, 0.6, 0.4, 0.0, 0.4, 0.5, 0.45)};
  const StepChecker checker(obs, {}, johnnie, {});
  const Foothold from{{-0.3, 0.2, 0.0}, 0.0, -1}, to{{0.3, 0.2, 0.44}, 0.0, -1};
  SwingResult r;
  for (auto _ : state) {
    r = checker.CheckSwing(from, to, 0.05);
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok"] = r.ok;
}
BENCHMARK(BM_SwingCheckTurning)->Unit(benchmark::kMicrosecond);

void BM_StanceCheck(benchmark::State& state) {
  const RobotModel johnnie = Johnnie();
  const std::vector<Obstacle> obs = {testing::Stairs(5, 0.5, 0.0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}})};
  const StepChecker checker(obs, {}, johnnie, {});
  StanceResult r;
  for (auto _ : state) {
    r = checker.CheckStance({0.65, 0.1, 0.0});
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok"] = r.ok;
}
BENCHMARK(BM_StanceCheck)->Unit(benchmark::kMicrosecond);

void BM_MapMoveToNextFoot(benchmark::State& state) {
  LocalMap map;
  MapObservation obs;
  for (int i = 0; i < 20; ++i) obs.obstacles.push_back(Box(-1, ObstacleClass::kGoAround, 1.0 + i, 0.5 * i, 0.1 * i, 0.3, 0.4, 0.2));
  map.Update(obs);
  const Odometry odo{{0.3, 0.02, 0.05}, 0.0};
  for (auto _ : state) {
    map.MoveToNextFoot(odo);
    benchmark::DoNotOptimize(map.obstacles().data());
  }
}
BENCHMARK(BM_MapMoveToNextFoot)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace guidance

BENCHMARK_MAIN();
