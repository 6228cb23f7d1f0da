// The fast search against plain exhaustive enumeration of the primitive tree on random small problems:
// the same optimal cost every time; the speed-up in nodes and time is recorded.
#include "guidance/planning/planner.h"
#include "test_robots.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

namespace guidance {
namespace {

using testing::Box;

struct Totals {
  long fast_nodes = 0, slow_nodes = 0, fast_checks = 0, slow_checks = 0;
  double fast_ms = 0, slow_ms = 0;
  int found = 0, blocked = 0, nominal = 0;
};

void Compare(const PlanRequest& req, const RobotModel& robot, const PlannerOptions& o, Totals* t, int i) {
  const PlanResult fast = PlanSteps(req, robot, o);
  const PlanResult slow = PlanStepsExhaustive(req, robot, o);
  ASSERT_EQ(fast.status, slow.status) << "problem " << i << ": " << Name(fast.status) << " vs " << Name(slow.status);
  if (fast.status == PlanResult::Status::kFound || fast.status == PlanResult::Status::kNominal) {
    ASSERT_NEAR(fast.cost, slow.cost, 1e-9 * std::max(1.0, slow.cost)) << "problem " << i;
    ASSERT_FALSE(fast.steps.empty());
  }
  t->found += fast.status == PlanResult::Status::kFound;
  t->blocked += fast.status == PlanResult::Status::kBlocked;
  t->nominal += fast.status == PlanResult::Status::kNominal;
  t->fast_nodes += fast.nodes_expanded, t->slow_nodes += slow.nodes_expanded;
  t->fast_checks += fast.edges_checked, t->slow_checks += slow.edges_checked;
  t->fast_ms += fast.planning_ms, t->slow_ms += slow.planning_ms;
}

void Report(const char* name, const Totals& t) {
  std::printf("%s: found %d blocked %d nominal %d | nodes %ld vs %ld (x%.1f) | checks %ld vs %ld (x%.1f) | "
              "time %.1f ms vs %.1f ms (x%.1f)\n",
              name, t.found, t.blocked, t.nominal, t.fast_nodes, t.slow_nodes,
              static_cast<double>(t.slow_nodes) / std::max(1L, t.fast_nodes), t.fast_checks, t.slow_checks,
              static_cast<double>(t.slow_checks) / std::max(1L, t.fast_checks), t.fast_ms, t.slow_ms,
              t.slow_ms / std::max(1e-9, t.fast_ms));
}

// Straight walking (seed 001, eq. (5)): bart with a random subset of its primitives before a random obstacle.
TEST(Equivalence, StraightSearchMatchesEnumeration) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  const RobotModel full = testing::Bart();
  PlannerOptions o;
  o.max_steps = 7;
  Totals t;
  const int n = 600;
  for (int i = 0; i < n; ++i) {
    RobotModel r = full;
    std::shuffle(r.primitives.begin(), r.primitives.end(), rng);
    r.primitives.resize(4 + static_cast<size_t>(u(rng) * 3));  // 4..6 primitives
    PlanRequest req;
    req.stance = u(rng) < 0.5 ? Foot::kLeft : Foot::kRight;
    req.previous_step_length = r.primitives[static_cast<size_t>(u(rng) * static_cast<double>(r.primitives.size()))].length;
    const double h = 0.005 + 0.06 * u(rng);
    req.obstacles = {Box(1, u(rng) < 0.8 ? ObstacleClass::kStepOver : ObstacleClass::kGoAround, 0.25 + 0.6 * u(rng),
                         0.3 * (u(rng) - 0.5), 0.2 * (u(rng) - 0.5), 0.02 + 0.08 * u(rng), 0.6, h)};
    req.obstacles[0].sigma_pos = 0.01 * u(rng);
    Compare(req, r, o, &t, i);
    if (HasFatalFailure()) return;
  }
  Report("straight", t);
  // Both searches found a plan in a seventh of the cases at least (the go-around fifth of the obstacles
  // are never swung over, so only the step-over ones in the path are crossed).
  EXPECT_GT(t.found, n / 7);
  EXPECT_GT(t.blocked, 0);
  EXPECT_LT(t.fast_nodes, t.slow_nodes);
  EXPECT_LT(t.fast_checks * 3, t.slow_checks);
  RecordProperty("straight_node_speedup", std::to_string(static_cast<double>(t.slow_nodes) / t.fast_nodes));
  RecordProperty("straight_time_speedup", std::to_string(t.slow_ms / t.fast_ms));
}

// Goal search: johnnie with a random subset of forward, turning and side primitives, a goal and a box,
// or a staircase with the goal on its landing.
TEST(Equivalence, GoalSearchMatchesEnumeration) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0, 1);
  const RobotModel full = testing::Johnnie();
  PlannerOptions o;
  o.horizon_steps = 5;
  Totals t;
  const int n = 600;
  int stairs_problems = 0, stairs_found = 0;
  for (int i = 0; i < n; ++i) {
    RobotModel r = full;
    std::shuffle(r.primitives.begin(), r.primitives.end(), rng);
    r.primitives.resize(5 + static_cast<size_t>(u(rng) * 3));  // 5..7 primitives
    PlanRequest req;
    req.stance = u(rng) < 0.5 ? Foot::kLeft : Foot::kRight;
    req.previous_step_length = r.primitives[0].length;
    req.goal = Eigen::Vector2d(0.4 + 1.0 * u(rng), 0.6 * (u(rng) - 0.5));
    req.goal_tolerance = 0.1 + 0.1 * u(rng);
    if (u(rng) < 0.3) req.waypoints = {Eigen::Vector2d(0.3 + 0.3 * u(rng), 0.4 * (u(rng) - 0.5))};
    const ObstacleClass cls = u(rng) < 0.5 ? ObstacleClass::kGoAround : ObstacleClass::kStepOver;
    req.obstacles = {Box(2, cls, 0.3 + 0.8 * u(rng), 0.6 * (u(rng) - 0.5), u(rng), 0.04 + 0.3 * u(rng),
                         0.1 + 0.4 * u(rng), cls == ObstacleClass::kStepOver ? 0.08 * u(rng) : 0.45)};
    if (u(rng) < 0.5) req.area_F = {{-0.8, -0.6}, {2.0, -0.6}, {2.0, 0.6}, {-0.8, 0.6}};
    const bool stairs = u(rng) < 0.25;
    if (stairs) {  // a staircase with the goal on its landing
      const double x0 = 0.2 + 0.4 * u(rng), y = 0.4 * (u(rng) - 0.5);
      req.obstacles = {testing::Stairs(3, x0, y, 0.5 + 0.6 * u(rng), {{0.30, 0.06}, {0.60, 0.06}})};
      req.goal = Eigen::Vector2d(x0 + 0.3 + 0.2 + 0.2 * u(rng), y);
      req.waypoints.clear();
    }
    const int found_before = t.found;
    Compare(req, r, o, &t, i);
    if (HasFatalFailure()) return;
    stairs_problems += stairs;
    stairs_found += stairs && t.found > found_before;
  }
  Report("goal", t);
  EXPECT_GT(t.found, n / 2);
  EXPECT_GT(stairs_problems, n / 8);
  EXPECT_GT(stairs_found, stairs_problems / 2);  // the staircase problems are mostly solved, not refused
  EXPECT_LT(t.fast_nodes, t.slow_nodes);
  EXPECT_LT(t.fast_checks * 3, t.slow_checks);
  RecordProperty("goal_node_speedup", std::to_string(static_cast<double>(t.slow_nodes) / t.fast_nodes));
  RecordProperty("goal_time_speedup", std::to_string(t.slow_ms / t.fast_ms));
}

}  // namespace
}  // namespace guidance
