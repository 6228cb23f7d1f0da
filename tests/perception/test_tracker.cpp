// Tracking of the base edges during a step: the averaged estimate beats a single frame.
#include "guidance/perception/tracker.h"
#include "scenes.h"

#include <gtest/gtest.h>
#include <random>

using namespace perception_test;
namespace gp = guidance::perception;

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
