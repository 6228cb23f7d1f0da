// Property: on random obstacle situations no returned step sequence collides with, or stands on the edge
// of, the raw obstacle geometry, checked by the independent test (no Bullet, no planner geometry).
#include "guidance/planning/planner.h"
#include "independent_check.h"
#include "test_robots.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

namespace guidance {
namespace {

using testing::Box;

TEST(Property, NoReturnedSequenceCollidesOrStraddles) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(0, 1);
  const RobotModel bart = testing::Bart(), johnnie = testing::Johnnie();
  PlannerOptions ob;
  PlannerOptions oj;
  oj.horizon_steps = 4;
  oj.heuristic_weights = {3.0};  // one quick pass: the property is about safety, not optimality
  oj.max_nodes = 1500;
  const int n = 12000;
  long steps_checked = 0;
  int with_steps = 0, blocked = 0, stairs_cases = 0, skipped = 0, inside_refused = 0;
  double bart_ms = 0, johnnie_ms = 0;
  for (int i = 0; i < n; ++i) {
    const bool is_bart = u(rng) < 0.5;
    const RobotModel& r = is_bart ? bart : johnnie;
    PlanRequest req;
    req.stance = u(rng) < 0.5 ? Foot::kLeft : Foot::kRight;
    req.previous_step_length = r.primitives[static_cast<size_t>(u(rng) * static_cast<double>(r.primitives.size()))].length;
    const int k = 1 + static_cast<int>(u(rng) * 3);
    for (int j = 0; j < k; ++j) {
      const ObstacleClass cls = u(rng) < 0.5 ? ObstacleClass::kStepOver : ObstacleClass::kGoAround;
      Obstacle o = Box(j, cls, 0.2 + 1.2 * u(rng), 0.8 * (u(rng) - 0.5), 1.2 * (u(rng) - 0.5), 0.02 + 0.4 * u(rng),
                       0.05 + 0.8 * u(rng), cls == ObstacleClass::kStepOver ? 0.1 * u(rng) : 0.05 + 0.5 * u(rng));
      o.sigma_pos = 0.02 * u(rng), o.sigma_size = 0.01 * u(rng), o.sigma_yaw = 0.02 * u(rng);
      req.obstacles.push_back(o);
    }
    if (!is_bart && u(rng) < 0.3) {
      ++stairs_cases;
      std::vector<StairStep> st;
      const int ns = 1 + static_cast<int>(u(rng) * 3);
      for (int s = 0; s < ns; ++s) st.push_back({0.25 + 0.3 * u(rng), 0.03 + 0.1 * u(rng)});
      Obstacle s = testing::Stairs(9, 0.3 + 0.8 * u(rng), 0.4 * (u(rng) - 0.5), 0.6 + 0.6 * u(rng), st);
      s.pose.yaw = 0.4 * (u(rng) - 0.5);
      req.obstacles.push_back(s);
    }
    if (!is_bart) req.goal = Eigen::Vector2d(1.0 + 2.0 * u(rng), 1.0 * (u(rng) - 0.5));
    if (u(rng) < 0.5) req.area_F = {{-1, -1}, {4, -1}, {4, 1}, {-1, 1}};
    {  // a current foot inside an obstacle: the map contradicts the feet, so no sequence is checked from
       // there; the planner must still answer with a value (a named refusal, or steps that stand safely)
      const auto solids0 = testing::RawSolids(req.obstacles);
      const double sd = Other(req.stance) == Foot::kLeft ? 1.0 : -1.0;
      if (testing::CheckStanceIndependent({}, 0.0, 0.0, solids0, r.foot).any ||
          testing::CheckStanceIndependent({-req.previous_step_length, sd * r.stance_width, 0.0}, 0.0, 0.0, solids0, r.foot).any) {
        ++skipped;
        const PlanResult res = PlanSteps(req, r, is_bart ? ob : oj);
        ASSERT_NE(res.status, PlanResult::Status::kInvalidInput) << res.message;
        if (res.steps.empty()) {
          inside_refused += res.status == PlanResult::Status::kBlocked && res.refusal.obstacle_id >= 0;
        } else {
          for (const PlannedStep& st : res.steps)
            ASSERT_FALSE(testing::CheckStanceIndependent(st.pose, st.z, 0.0, solids0, r.foot).any) << "case " << i;
        }
        continue;
      }
    }
    const PlanResult res = PlanSteps(req, r, is_bart ? ob : oj);
    (is_bart ? bart_ms : johnnie_ms) += res.planning_ms;
    ASSERT_NE(res.status, PlanResult::Status::kInvalidInput) << res.message;
    blocked += res.status == PlanResult::Status::kBlocked;
    if (res.steps.empty()) continue;
    ++with_steps;
    // Replay the whole sequence from the current feet with the independent check.
    const auto solids = testing::RawSolids(req.obstacles);
    const double side = Other(req.stance) == Foot::kLeft ? 1.0 : -1.0;
    Pose2 swing{-req.previous_step_length, side * r.stance_width, 0.0}, stance{};
    double swing_z = 0.0, stance_z = 0.0;
    for (const PlannedStep& s : res.steps) {
      const auto st = testing::CheckStanceIndependent(s.pose, s.z, 0.0, solids, r.foot);
      ASSERT_FALSE(st.any) << "case " << i << " (" << r.name << ") step " << s.primitive << ": " << st.what;
      const auto sw = testing::CheckSwingIndependent(swing, swing_z, s.pose, s.z, s.apex_z, solids, testing::AsSwung(r, s.vertical_lift), 120);
      ASSERT_FALSE(sw.any) << "case " << i << " (" << r.name << ") step " << s.primitive << ": " << sw.what;
      for (const auto& c : testing::FootRect(s.pose, r.foot)) {
        if (!req.area_F.empty()) {
          ASSERT_TRUE(c.x > -1 && c.x < 4 && c.y > -1 && c.y < 1) << "case " << i;
        }
      }
      swing = stance, swing_z = stance_z;
      stance = s.pose, stance_z = s.z;
      ++steps_checked;
    }
  }
  std::printf("property: %d situations (and %d with a current foot inside an obstacle, %d of them refused naming "
              "it), %d with steps, %d blocked, %d with stairs, %ld steps checked; planning %.0f ms (bart) + %.0f ms "
              "(johnnie)\n", n - skipped, skipped, inside_refused, with_steps, blocked, stairs_cases, steps_checked,
              bart_ms, johnnie_ms);
  EXPECT_GE(n - skipped, 10000);
  EXPECT_GT(inside_refused, skipped / 2);
  EXPECT_GT(with_steps, n / 3);
  EXPECT_GT(steps_checked, 10000);
}

}  // namespace
}  // namespace guidance
