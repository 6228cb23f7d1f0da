// Tracking of the base edges during a step: the averaged estimate beats a single frame.
#include "guidance/perception/tracker.h"
#include "scenes.h"

#include <gtest/gtest.h>
#include <random>

using namespace perception_test;
namespace gp = guidance::perception;

namespace {
// A barrier's outline as perception gives it when its top edge is lost: the top read as a front face,
// 1.2 cm deep and 7.9 cm high, go_around, partly seen; near face at x = 1.78.
guidance::Obstacle CutBarrierOutline() {
  guidance::Obstacle o;
  o.cls = guidance::ObstacleClass::kGoAround;
  o.fully_visible = false;
  o.pose = {1.786, 0.0, 0.0};
  o.length = 0.012, o.width = 0.8, o.height = 0.079;
  o.sigma_pos = o.sigma_size = 0.002;
  return o;
}

// The same barrier seen whole (4 x 80 x 8 cm, near face at x = 1.78), its axes named at `yaw`.
guidance::Obstacle FullBarrierView(double yaw, double length, double width) {
  guidance::Obstacle o = CutBarrierOutline();
  o.cls = guidance::ObstacleClass::kStepOver;
  o.fully_visible = true;
  o.pose = {1.80, 0.0, yaw};
  o.length = length, o.width = width, o.height = 0.08;
  return o;
}

gp::Observation Seen(int step, const guidance::Obstacle& o) {
  gp::Observation obs;
  obs.step = step;
  obs.obstacles = {o};
  return obs;
}
}  // namespace

TEST(Tracker, AveragesSteadyFramesAndShrinksSigma) {
  auto g = EmptyArea();
  const auto truth = Box(1.8, 0.0, 0, 0.04, 0.8, 0.08, 60);  // near edge at x = 1.78
  Add(g, truth);
  std::mt19937 rng(3);
  const auto X = CameraPose(1.7, 40);
  const double sigma = guidance::DegToRad(0.15);  // a shaky head: 0.15 deg per frame
  gp::Tracker tracker;
  double single_err2 = 0;
  int singles = 0;
  double last_sigma = 1e9;
  for (int k = 0; k < 12; ++k) {
    const Eigen::Isometry3d measured = Perturb(X, sigma, rng);
    guidance::Frame f = Render(g, X, 50 + k, 2.0, 0.7, &measured);
    f.step = 4;
    const gp::Observation obs = gp::Perceive(f, Johnnie(), {});
    ASSERT_EQ(obs.obstacles.size(), 1u);
    const double e = gp::BaseDistance(obs.obstacles[0]) - 1.78;
    single_err2 += e * e;
    ++singles;
    if (k == 0) {
      tracker.Start(4, obs.obstacles);
      continue;
    }
    const gp::TrackUpdate up = tracker.Update(f);
    EXPECT_EQ(up.tracks_measured, 1);
    EXPECT_LT(up.ms, 5.0);
    const auto est = tracker.Estimates();
    ASSERT_EQ(est.size(), 1u);
    if (k >= 3) {
      EXPECT_LE(est[0].sigma_pos, last_sigma * 1.5);
      last_sigma = est[0].sigma_pos;
    }
  }
  const auto est = tracker.Estimates();
  const double err = std::abs(gp::BaseDistance(est[0]) - 1.78);
  const double rms_single = std::sqrt(single_err2 / singles);
  EXPECT_LT(err, 0.01);
  EXPECT_LT(err, rms_single);
  EXPECT_LT(est[0].sigma_pos, 0.01);
}

TEST(Tracker, IgnoresFramesOutsideTheSteadyPhaseAndOtherSteps) {
  auto g = EmptyArea();
  Add(g, Box(2.0, 0.0, 0, 0.4, 0.5, 0.45));
  guidance::Frame f = Render(g, CameraPose(1.7, 35), 8);
  f.step = 2;
  const gp::Observation obs = gp::Perceive(f, Johnnie(), {});
  gp::Tracker tracker;
  tracker.Start(2, obs.obstacles);
  f.steady = false;
  EXPECT_EQ(tracker.Update(f).tracks_measured, 0);
  f.steady = true;
  f.step = 3;
  EXPECT_EQ(tracker.Update(f).tracks_measured, 0);
  f.step = 2;
  EXPECT_EQ(tracker.Update(f).tracks_measured, 1);
}

// A cut outline is a lower bound and says go_around whatever the obstacle is: the first full view
// replaces its size and the centre placed from it, and from then on only full views vote for the class.
TEST(Tracker, AFullViewReplacesThePartlySeenFirstOneAndOutvotesCutOutlines) {
  const guidance::Obstacle cut = CutBarrierOutline();
  gp::Tracker tracker;
  tracker.Start(4, {cut});
  tracker.AddObservation(Seen(4, FullBarrierView(0.0, 0.04, 0.8)));
  gp::Observation obs = Seen(4, cut);
  for (int k = 0; k < 3; ++k) tracker.AddObservation(obs);  // outvoting it 4 to 1
  const auto est = tracker.Estimates();
  ASSERT_EQ(est.size(), 1u);
  EXPECT_EQ(est[0].cls, guidance::ObstacleClass::kStepOver);
  EXPECT_TRUE(est[0].fully_visible);
  EXPECT_DOUBLE_EQ(est[0].length, 0.04);
  EXPECT_DOUBLE_EQ(est[0].height, 0.08);
  EXPECT_NEAR(gp::BaseDistance(est[0]), 1.78, 1e-9);
}

// A barrier 3.7 m off, turned 17 degrees: its sides are a few pixels long, and their directions, taken
// with the weight of its front edge, had turned the track by 9 degrees here (16 in the accuracy bench).
TEST(Tracker, ShortEdgesDoNotTurnAFarBarrier) {
  auto g = EmptyArea();
  const auto truth = Box(3.72, 0.23, -17, 0.085, 0.9, 0.052, 108);
  Add(g, truth);
  std::mt19937 rng(5);
  const auto X = CameraPose(1.7, 23.1);
  gp::Tracker tracker;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Isometry3d measured = Perturb(X, guidance::DegToRad(0.05), rng);
    guidance::Frame f = Render(g, X, 9640 + k, 2.0, 0.7, &measured);
    f.step = 1;
    if (k == 0) {
      const gp::Observation obs = gp::Perceive(f, Johnnie(), {});
      ASSERT_EQ(obs.obstacles.size(), 1u);
      tracker.Start(1, obs.obstacles);
      continue;
    }
    EXPECT_EQ(tracker.Update(f).tracks_measured, 1);
  }
  const auto est = tracker.Estimates();
  ASSERT_EQ(est.size(), 1u);
  const double dyaw = guidance::WrapAngle(est[0].pose.yaw - truth.yaw);
  EXPECT_LT(std::abs(std::remainder(dyaw, guidance::kPi)), guidance::DegToRad(2.0)) << guidance::RadToDeg(dyaw);
}

// The first full view may name the box's axes the other way round than the cut outline did (yaw 90
// degrees, length and width swapped): the track takes its pose, so it takes its length and width as
// they are, not matched to the outline's axes.
TEST(Tracker, TheFirstFullViewKeepsItsOwnAxes) {
  gp::Tracker tracker;
  tracker.Start(4, {CutBarrierOutline()});
  tracker.AddObservation(Seen(4, FullBarrierView(guidance::kPi / 2, 0.8, 0.04)));
  const auto est = tracker.Estimates();
  ASSERT_EQ(est.size(), 1u);
  EXPECT_NEAR(gp::BaseDistance(est[0]), 1.78, 1e-9);
  EXPECT_NEAR(est[0].length, 0.8, 1e-12);
  EXPECT_NEAR(est[0].width, 0.04, 1e-12);
}
