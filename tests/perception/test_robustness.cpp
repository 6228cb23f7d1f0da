// Bad input gives a flagged empty result, never a made-up obstacle and never a crash.
#include "guidance/perception/perception.h"
#include "scenes.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>
#include <limits>
#include <random>

using namespace perception_test;
namespace gp = guidance::perception;

namespace {
guidance::Frame BoxFrame() {
  auto g = EmptyArea();
  Add(g, Box(2.0, 0.0, 0, 0.4, 0.5, 0.45));
  return Render(g, CameraPose(1.7, 35), 9);
}
}  // namespace

TEST(Robustness, NanPose) {
  guidance::Frame f = BoxFrame();
  f.X_FC.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const auto obs = gp::Perceive(f, Johnnie(), {});
  EXPECT_TRUE(obs.flags.bad_pose);
  EXPECT_TRUE(obs.obstacles.empty());
  EXPECT_FALSE(obs.messages.empty());
}

TEST(Robustness, CameraBelowTheFloor) {
  guidance::Frame f = BoxFrame();
  f.X_FC.translation().z() = -0.2;
  const auto obs = gp::Perceive(f, Johnnie(), {});
  EXPECT_TRUE(obs.flags.bad_pose);
  EXPECT_TRUE(obs.obstacles.empty());
}

TEST(Robustness, CameraLookingUp) {
  guidance::Frame f = BoxFrame();
  f.X_FC = CameraPose(1.7, -40);
  const auto obs = gp::Perceive(f, Johnnie(), {});
  EXPECT_TRUE(obs.flags.bad_pose);
  EXPECT_TRUE(obs.obstacles.empty());
}

TEST(Robustness, EmptyAndWrongTypeImages) {
  guidance::Frame f = BoxFrame();
  f.left = cv::Mat();
  EXPECT_TRUE(gp::Perceive(f, Johnnie(), {}).flags.bad_input);
  f.left = cv::Mat(480, 640, CV_8UC3, cv::Scalar(100, 100, 100));
  EXPECT_TRUE(gp::Perceive(f, Johnnie(), {}).flags.bad_input);
  f = BoxFrame();
  f.right = cv::Mat(10, 10, CV_8UC1);
  EXPECT_TRUE(gp::Perceive(f, Johnnie(), {}).flags.bad_input);
}

TEST(Robustness, TooDark) {
  guidance::Frame f = BoxFrame();
  f.left = f.left * 0.1;
  const auto obs = gp::Perceive(f, Johnnie(), {});
  EXPECT_TRUE(obs.flags.too_dark);
  EXPECT_TRUE(obs.obstacles.empty());
}

TEST(Robustness, TooBlurred) {
  auto g = EmptyArea();
  Add(g, Box(2.0, 0.0, 0, 0.4, 0.5, 0.45));
  const auto obs = gp::Perceive(Render(g, CameraPose(1.7, 35), 9, 2.0, 4.0), Johnnie(), {});
  EXPECT_TRUE(obs.flags.too_blurred);
  EXPECT_TRUE(obs.obstacles.empty());
  const auto sharp = gp::Perceive(BoxFrame(), Johnnie(), {});
  EXPECT_FALSE(sharp.flags.too_blurred);
  EXPECT_LT(sharp.blur_sigma_px, 1.5);
}

TEST(Robustness, ObstacleCutByTheImageEdgeIsFlagged) {
  auto g = EmptyArea();
  Add(g, Box(2.0, 1.3, 0, 0.4, 0.8, 0.45));  // sticks out of the left image edge
  const auto obs = gp::Perceive(Render(g, CameraPose(1.7, 35), 9), Johnnie(), {});
  EXPECT_TRUE(obs.flags.partly_outside);
  ASSERT_FALSE(obs.obstacles.empty());
  bool partial = false;
  for (const auto& o : obs.obstacles) partial = partial || !o.fully_visible;
  EXPECT_TRUE(partial);
}

TEST(Robustness, NoObstacleOnAnEmptyFloorIn1000NoisyFrames) {
  const auto g = EmptyArea();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int reported = 0;
  for (int i = 0; i < 1000; ++i) {
    // Vary where the robot stands and how it looks; the measured pose is slightly wrong as well.
    const auto X = CameraPose(1.7 + 0.05 * u(rng), 35 + 8 * u(rng), 15 * u(rng), 2.0 * u(rng), 0.8 * u(rng));
    const Eigen::Isometry3d measured = Perturb(X, guidance::DegToRad(0.05), rng);
    guidance::Frame f = Render(g, X, 1000 + i, 2.0, 0.7, &measured);
    f.right = cv::Mat();
    const auto obs = gp::Perceive(f, Johnnie(), {});
    reported += static_cast<int>(obs.obstacles.size());
  }
  EXPECT_EQ(reported, 0);
}
