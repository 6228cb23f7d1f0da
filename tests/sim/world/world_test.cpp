// The simulated world against its own truth: step execution, collision judgement, events,
// determinism, camera pose noise. Uses the shipped robot files and real rendered frames.
#include "sim/evaluate.h"
#include "sim/files/files.h"
#include "sim/render/render.h"
#include "sim/runner.h"
#include "sim/world.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sim {
namespace {

using guidance::Foot;
using guidance::StepCommand;

Scenario EmptyScenario() {
  auto s = LoadShippedScenario("empty-floor");
  EXPECT_TRUE(s) << s.error;
  return *s.value;
}

guidance::RobotModel Robot(const std::string& name) {
  auto r = LoadRobotModel(name);
  EXPECT_TRUE(r) << r.error;
  return *r.value;
}

SimObstacle Box(const std::string& id, double x, double y, double l, double w, double h) {
  SimObstacle o;
  o.id = id, o.kind = SimObstacle::Kind::kBox, o.x = x, o.y = y, o.length = l, o.width = w, o.height = h;
  return o;
}

StepCommand Step(double length, double side, double swing_height) {
  StepCommand c;
  c.kind = StepCommand::Kind::kStep;
  c.target = {length, side, 0.0};
  c.swing_height = swing_height;
  c.lift_run = c.lower_run = 0.05;
  return c;
}

RunnerOptions Headless() {
  RunnerOptions o;
  o.images_in_snapshot = false;
  return o;
}

TEST(World, StepLandsWhereCommandedWithinFootNoise) {
  Scenario s = EmptyScenario();
  s.noise.foot_sigma = 0.003;
  const auto robot = Robot("johnnie");
  World w(s, robot);
  const auto stance0 = w.stance_foot().pose;
  w.BeginStep(Step(0.3, robot.stance_width, 0.05));
  const auto out = w.EndStep();
  EXPECT_FALSE(out.violation);
  const auto expected = stance0.Compose({0.3, robot.stance_width, 0});
  EXPECT_LT((out.landed.pose.p() - expected.p()).norm(), 5 * 0.003 * std::sqrt(2.0));
  EXPECT_EQ(w.stance(), Foot::kLeft);
  // Odometry is the true displacement plus noise of odometry_sigma.
  EXPECT_NEAR(out.odometry.X_F0F1.x, 0.3, 5 * (s.noise.odometry_sigma + s.noise.foot_sigma));
}

TEST(World, LowSwingOverBarrierCollidesHighSwingClears) {
  Scenario s = EmptyScenario();
  s.noise.foot_sigma = 0.0;
  const auto robot = Robot("johnnie");
  const auto start = guidance::Pose2{s.start_x, s.start_y, s.start_yaw};
  // A barrier 0.2 m ahead of the right (stance) foot, across the left foot's path.
  const Eigen::Vector2d p = start.Apply({0.2, 0.0});
  for (const double apex : {0.05, 0.12}) {
    World w(s, robot);
    auto barrier = Box("barrier", p.x(), p.y(), 0.04, 0.8, 0.08);
    barrier.yaw = s.start_yaw;
    w.AddObstacle(barrier);
    w.BeginStep(Step(0.45, robot.stance_width, apex));
    const auto out = w.EndStep();
    if (apex < 0.08) {
      ASSERT_TRUE(out.violation);
      EXPECT_EQ(out.violation->part, "swing");
      EXPECT_EQ(out.violation->obstacle, "barrier");
    } else {
      EXPECT_FALSE(out.violation) << out.violation->part;
    }
  }
}

// Onto a tread whose height the plan has 0.1 mm low the sole just lands (contact); 2 cm low is a
// misjudged height, and the swing runs into the step.
TEST(World, LandingOnATreadALittleBelowPlanIsContactFarBelowIsCollision) {
  Scenario s = EmptyScenario();
  s.noise.foot_sigma = 0.0;
  const auto robot = Robot("johnnie");
  const auto start = guidance::Pose2{s.start_x, s.start_y, s.start_yaw};
  // The left foot lands on the first tread (0.30 m deep, 0.06 m high) 0.45 m ahead of the right foot.
  const Eigen::Vector2d riser = start.Apply({0.30, 0.0});
  for (const double planned_z : {0.0599, 0.04}) {
    World w(s, robot);
    SimObstacle st;
    st.id = "stairs", st.kind = SimObstacle::Kind::kStairs, st.x = riser.x(), st.y = riser.y(), st.width = 1.0;
    st.yaw = s.start_yaw;
    st.steps = {{0.3, 0.06}, {0.3, 0.06}};
    w.AddObstacle(st);
    StepCommand c = Step(0.45, robot.stance_width, 0.14);
    c.target_z = planned_z;
    w.BeginStep(c);
    const auto out = w.EndStep();
    if (planned_z > 0.055) {
      EXPECT_FALSE(out.violation) << out.violation->part;
      EXPECT_NEAR(out.landed.z, 0.06, 1e-9);
    } else {
      ASSERT_TRUE(out.violation);
      EXPECT_EQ(out.violation->part, "swing");
    }
  }
}

TEST(World, FootStraddlingAStairEdgeIsAStanceViolation) {
  Scenario s = EmptyScenario();
  SimObstacle st;
  st.id = "stairs", st.kind = SimObstacle::Kind::kStairs, st.x = 1.0, st.y = 0.0, st.width = 1.0;
  st.steps = {{0.3, 0.06}, {0.3, 0.06}};
  const auto g = BuildGeometry(s, {st});
  const auto robot = Robot("johnnie");
  double z = -1;
  // Fully on the first tread: supported at 0.06 m.
  EXPECT_FALSE(CheckStance(g, robot.foot, {1.15, 0.0, 0.0}, &z));
  EXPECT_NEAR(z, 0.06, 1e-12);
  // Across the riser of the first step.
  const auto v = CheckStance(g, robot.foot, {1.0, 0.0, 0.0}, &z);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->part, "stance");
  EXPECT_EQ(v->obstacle, "stairs");
  // On top of a box: not a surface to stand on.
  const auto g2 = BuildGeometry(s, {Box("box", 1.0, 0.0, 0.6, 0.6, 0.1)});
  EXPECT_TRUE(CheckStance(g2, robot.foot, {1.0, 0.0, 0.0}, &z));
}

TEST(World, FootOutsideTheAreaIsDetected) {
  const Scenario s = EmptyScenario();
  const auto robot = Robot("johnnie");
  const Eigen::Vector2d corner = s.area[0];
  EXPECT_FALSE(FootInsideArea(s.area, robot.foot, {corner.x(), corner.y(), 0.0}));
  const Eigen::Vector2d inside = 0.5 * (s.area[0] + s.area[2]);
  EXPECT_TRUE(FootInsideArea(s.area, robot.foot, {inside.x(), inside.y(), 0.0}));
}

TEST(World, MeasuredCameraPoseErrorIsLargerOutsideTheSteadyPhase) {
  Scenario s = EmptyScenario();
  const auto robot = Robot("johnnie");
  World w(s, robot);
  w.BeginStep(Step(0.3, robot.stance_width, 0.05));
  auto angle_error = [&](double phase) {
    const auto cams = w.FrameCameras(phase);
    const Eigen::Matrix3d R_true = (w.StanceFootWorld().inverse() * cams.X_WC).linear();
    return Eigen::AngleAxisd(R_true.transpose() * cams.X_FC.linear()).angle();
  };
  double steady = 0, impact = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) steady += angle_error(0.5), impact += angle_error(0.05);
  steady /= n, impact /= n;
  // Mean angle of a 3D Gaussian rotation error is about 1.6 sigma.
  EXPECT_NEAR(steady, 1.6 * s.noise.head_rot_sigma_steady, 0.6 * s.noise.head_rot_sigma_steady);
  EXPECT_GT(impact, 3 * steady);
}

TEST(Runner, BlindWalkerIntoABoxEndsInCollision) {
  Scenario s = EmptyScenario();
  const auto start = guidance::Pose2{s.start_x, s.start_y, s.start_yaw};
  const Eigen::Vector2d p = start.Apply({1.5, 0.0});
  s.obstacles.push_back(Box("box", p.x(), p.y(), 0.4, 0.5, 0.45));
  Runner r(s, Robot("johnnie"), Headless());  // no factory: the nominal walker
  while (r.Tick()) {
  }
  const auto res = r.Result();
  EXPECT_EQ(res.outcome, "collision");
  ASSERT_EQ(res.collisions.size(), 1u);
  EXPECT_EQ(res.collisions[0].obstacle, "box");
  EXPECT_EQ(res.footholds.size(), static_cast<size_t>(res.steps));
}

TEST(Runner, NominalWalkerReachesTheGoalOnAnEmptyFloor) {
  Runner r(EmptyScenario(), Robot("johnnie"), Headless());
  while (r.Tick()) {
  }
  const auto res = r.Result();
  EXPECT_EQ(res.outcome, "reached_goal");
  EXPECT_TRUE(res.collisions.empty());
  // Every foothold records where it was meant to land; the error is of the order of foot_sigma.
  for (const auto& f : res.footholds) EXPECT_LT(std::hypot(f.x - f.planned_x, f.y - f.planned_y), 0.02);
}

TEST(Runner, EventsAddAndRemoveObstaclesAtAStepAndATime) {
  Scenario s = EmptyScenario();
  Event add;
  add.at_step = 2;
  add.add = Box("late", 50.0, 50.0, 0.1, 0.1, 0.1);  // far away: only its presence matters
  Event remove;
  remove.at_time_s = 3.0;
  remove.remove = "late";
  s.events = {add, remove};
  Runner r(s, Robot("johnnie"), Headless());
  bool seen = false, gone_after = false;
  while (r.Tick()) {
    const auto snap = r.Latest();
    const bool present = snap->truth && !snap->truth->obstacles.empty();
    if (snap->step < 2 && snap->t < 0.9 * s.events[1].at_time_s.value()) {
      EXPECT_FALSE(present) << snap->t;
    }
    if (present) seen = true;
    if (snap->t > 3.0 + 1e-9) gone_after = !present;
  }
  EXPECT_TRUE(seen);
  EXPECT_TRUE(gone_after);
}

TEST(Runner, SameSeedSameRunAndImagesOtherSeedOtherNoise) {
  auto scenario = LoadShippedScenario(kDefaultScenario);
  ASSERT_TRUE(scenario) << scenario.error;
  const auto robot = Robot(scenario.value->robot_model);
  auto run = [&](unsigned long seed, cv::Mat* first_image) {
    Scenario s = *scenario.value;
    s.noise.seed = seed;
    s.max_steps = 6;
    RunnerOptions o;
    o.images_in_snapshot = true;
    Runner r(s, robot, o);
    while (r.Tick())
      if (first_image->empty() && r.Latest()->left) *first_image = r.Latest()->left->clone();
    auto j = ToJson(r.Result());
    j.erase("wall_time_s");
    j.erase("timing_ms");
    return j.dump();
  };
  cv::Mat a, b, c;
  const std::string ra = run(7, &a), rb = run(7, &b), rc = run(8, &c);
  EXPECT_EQ(ra, rb);
  EXPECT_NE(ra, rc);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
}

TEST(Runner, StopIsHonouredAtTheNextStepBoundaryAndStartWalksOn) {
  RunnerOptions o;
  o.autostart = false;
  o.end_when_done = false;
  Runner r(EmptyScenario(), Robot("johnnie"), o);
  for (int i = 0; i < 50; ++i) r.Tick();
  EXPECT_EQ(r.Latest()->mode, guidance::Mode::kIdle);
  EXPECT_EQ(r.Latest()->step, 0);
  r.Push(Start{});
  while (r.Latest()->step < 3) r.Tick();
  r.Push(Stop{});
  const int at_stop = r.Latest()->step;
  for (int i = 0; i < 200; ++i) r.Tick();
  EXPECT_EQ(r.Latest()->mode, guidance::Mode::kStopped);
  EXPECT_LE(r.Latest()->step, at_stop + 1);  // at most the step in progress is finished
  r.Push(Stop{});                            // idempotent
  for (int i = 0; i < 50; ++i) r.Tick();
  EXPECT_EQ(r.Latest()->mode, guidance::Mode::kStopped);
  r.Push(Start{});
  for (int i = 0; i < 100; ++i) r.Tick();
  EXPECT_EQ(r.Latest()->mode, guidance::Mode::kWalking);
  EXPECT_GT(r.Latest()->step, at_stop + 1);
}

}  // namespace
}  // namespace sim
