#include "sim/render/render.h"
#include "tests/sim/render/scenes.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace sim {
namespace {

using test::CameraAt;
using test::LookAt;
using test::MakeBox;

guidance::CameraIntrinsics Johnnie() {
  return guidance::CameraIntrinsics::FromFov(640, 480, guidance::DegToRad(55), guidance::DegToRad(42));
}

int CountDifferent(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

std::uint8_t At(const cv::Mat& img, const Eigen::Vector2d& uv) {
  return img.at<std::uint8_t>(static_cast<int>(std::lround(uv.y())), static_cast<int>(std::lround(uv.x())));
}

// The gray seen at the projection of the world point p_W.
int GrayAt(const cv::Mat& img, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
           const Eigen::Vector3d& p_W) {
  const auto uv = guidance::Project(K, X_WC.inverse() * p_W);
  EXPECT_TRUE(uv.has_value());
  if (!uv || uv->x() < 0 || uv->y() < 0 || uv->x() > img.cols - 1 || uv->y() > img.rows - 1) return -1;
  return At(img, *uv);
}

TEST(Render, ImageHasTheCameraSizeAndType) {
  const auto K = Johnnie();
  const cv::Mat img = RenderView(test::JohnnieScene(), K, CameraAt({0, 0, 1.7}, 0, guidance::DegToRad(35)), 2);
  ASSERT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
}

TEST(Render, FloorBorderAndRoomHaveTheirGrays) {
  const auto K = Johnnie();
  const SceneGeometry g = test::JohnnieScene();
  const SceneLook look;
  // Standing near the right-hand edge of the area, looking across the border.
  const Eigen::Isometry3d X_WC = CameraAt({1.0, -0.2, 1.7}, -guidance::kPi / 2, guidance::DegToRad(40));
  const cv::Mat img = RenderView(g, K, X_WC, 2);
  EXPECT_EQ(GrayAt(img, K, X_WC, {1.0, -1.7, 0.0}), g.floor_gray);
  EXPECT_EQ(GrayAt(img, K, X_WC, {1.0, -2.05, 0.0}), g.border_gray);  // middle of the 0.10 m band
  EXPECT_EQ(GrayAt(img, K, X_WC, {1.0, -2.4, 0.0}), look.room_floor_gray);
  // The band is 0.10 m wide: just inside and just outside it are not black.
  EXPECT_EQ(GrayAt(img, K, X_WC, {1.0, -1.97, 0.0}), g.floor_gray);
  EXPECT_EQ(GrayAt(img, K, X_WC, {1.0, -2.13, 0.0}), look.room_floor_gray);
}

TEST(Render, NearerBoxHidesTheOneBehind) {
  const auto K = Johnnie();
  const Eigen::Isometry3d X_WC = CameraAt({0, 0, 0.6}, 0, guidance::DegToRad(10));
  SceneGeometry floor = test::BigFloor();
  SceneGeometry near_only = floor, far_only = floor, both = floor, both_reversed = floor;
  const Box3 near_box = MakeBox("near", 2.0, 0.0, 0.0, {0.4, 1.0, 0.5}, 90);
  // Behind it, wider and taller: hidden in the middle, visible above and at the sides.
  const Box3 far_box = MakeBox("far", 3.0, 0.0, 0.3, {0.4, 2.0, 0.9}, 180);
  near_only.boxes = {near_box};
  far_only.boxes = {far_box};
  both.boxes = {near_box, far_box};
  both_reversed.boxes = {far_box, near_box};
  const cv::Mat empty = RenderView(floor, K, X_WC, 2), img_near = RenderView(near_only, K, X_WC, 2),
                img_far = RenderView(far_only, K, X_WC, 2), img_both = RenderView(both, K, X_WC, 2),
                img_rev = RenderView(both_reversed, K, X_WC, 2);
  // Pixels fully covered by the near box (eroded past the anti-aliased rim).
  cv::Mat near_mask = img_near != empty, far_mask = img_far != empty;
  cv::erode(near_mask, near_mask, cv::Mat());
  cv::erode(far_mask, far_mask, cv::Mat());
  cv::Mat overlap = near_mask & far_mask;
  ASSERT_GT(cv::countNonZero(overlap), 5000);  // the far box really is behind the near one
  cv::Mat diff_near;
  cv::absdiff(img_both, img_near, diff_near);
  EXPECT_EQ(cv::countNonZero(diff_near & near_mask), 0) << "the near box must win wherever it is";
  cv::Mat only_far = far_mask & ~near_mask;
  cv::dilate(near_mask, near_mask, cv::Mat(), cv::Point(-1, -1), 2);
  only_far &= ~near_mask;
  ASSERT_GT(cv::countNonZero(only_far), 2000);
  cv::Mat diff_far;
  cv::absdiff(img_both, img_far, diff_far);
  EXPECT_EQ(cv::countNonZero(diff_far & only_far), 0) << "the far box shows where the near one is not";
  EXPECT_EQ(CountDifferent(img_both, img_rev), 0) << "occlusion must not depend on the order of the boxes";
}

TEST(Render, StairBlocksOccludeByDepthNotOrder) {
  const auto K = Johnnie();
  SceneGeometry g = test::JohnnieScene();
  SceneGeometry reversed = g;
  std::reverse(reversed.boxes.begin(), reversed.boxes.end());
  for (const auto& X_WC : {CameraAt({5.0, 0.2, 1.7}, 0, guidance::DegToRad(35)),
                           CameraAt({6.8, -1.5, 1.2}, guidance::DegToRad(80), guidance::DegToRad(30))}) {
    const cv::Mat a = RenderView(g, K, X_WC, 2), b = RenderView(reversed, K, X_WC, 2);
    EXPECT_EQ(CountDifferent(a, b), 0);
    // Seen from the front, each tread is top-lit (the staircase's gray) and each riser darker.
    if (X_WC.translation().x() < 6.0) {
      for (double x : {6.35, 6.65, 7.1}) {
        const double top = 0.06 * (x < 6.5 ? 1 : x < 6.8 ? 2 : 3);
        EXPECT_EQ(GrayAt(a, K, X_WC, {x, 0.0, top}), 120) << "tread at x " << x;
      }
      const int riser = GrayAt(a, K, X_WC, {6.5, 0.0, 0.09});
      EXPECT_EQ(riser, ShadeGray(SceneLook{}, 120, -Eigen::Vector3d::UnitX()));
      EXPECT_LT(riser, 120 - 15);
    }
  }
}

TEST(Render, NeighbouringFacesDifferAndObjectsStandOutFromTheFloor) {
  const auto K = Johnnie();
  SceneGeometry g = test::BigFloor();
  const Box3 box = MakeBox("box", 4.0, 0.0, guidance::DegToRad(10), {0.40, 0.50, 0.45}, 90);
  g.boxes = {box};
  const Eigen::Isometry3d X_WC = LookAt({2.2, -0.7, 1.7}, {4.0, 0.0, 0.2});
  const cv::Mat img = RenderView(g, K, X_WC, 2);
  const Eigen::Matrix3d R = box.X_WB.linear();
  const Eigen::Vector3d c = box.X_WB.translation();
  const int top = GrayAt(img, K, X_WC, c + Eigen::Vector3d(0, 0, 0.225));
  const int front = GrayAt(img, K, X_WC, c - 0.2 * R.col(0));  // faces the camera (-x)
  const int side = GrayAt(img, K, X_WC, c - 0.25 * R.col(1));  // faces -y, toward the camera
  const int floor = GrayAt(img, K, X_WC, {4.0, -0.6, 0.0});
  EXPECT_EQ(top, 90);
  EXPECT_GE(std::abs(top - front), 15);
  EXPECT_GE(std::abs(top - side), 15);
  EXPECT_GE(std::abs(front - side), 15);
  EXPECT_EQ(floor, 200);
  EXPECT_GE(floor - std::max({top, front, side}), 60);  // seed 000 assumption 4
}

TEST(Render, CylinderIsRoundAndShaded) {
  const auto K = Johnnie();
  SceneGeometry g = test::BigFloor();
  Cylinder3 drum;
  drum.id = "drum";
  drum.base_centre = {3.0, 0.0, 0.0};
  drum.radius = 0.2;
  drum.height = 0.5;
  drum.gray = 70;
  g.cylinders = {drum};
  const Eigen::Isometry3d X_WC = LookAt({1.0, 0.0, 1.7}, {3.0, 0.0, 0.25});
  const cv::Mat img = RenderView(g, K, X_WC, 2);
  EXPECT_EQ(GrayAt(img, K, X_WC, {3.0, 0.0, 0.5}), 70);  // top face
  const int front = GrayAt(img, K, X_WC, {2.8, 0.0, 0.25});
  // The facet facing the camera is within half a facet's angle of -x.
  EXPECT_NEAR(front, ShadeGray(SceneLook{}, 70, -Eigen::Vector3d::UnitX()), 1.0);
  EXPECT_LT(front, 70 - 10);
  // The silhouette's half-width at mid-height matches the projected radius within a pixel.
  const auto uv = guidance::Project(K, X_WC.inverse() * Eigen::Vector3d(3.0, 0.0, 0.25)).value();
  const int row = static_cast<int>(std::lround(uv.y()));
  int inside = 0;
  for (int x = 0; x < img.cols; ++x) inside += img.at<std::uint8_t>(row, x) < 150;
  const Eigen::Vector3d p_C = X_WC.inverse() * Eigen::Vector3d(3.0, 0.0, 0.25);
  const double expected = 2.0 * K.fx * 0.2 / std::sqrt(p_C.squaredNorm() - 0.04) * p_C.norm() / p_C.z();
  EXPECT_NEAR(inside, expected, 1.5);
}

TEST(Render, SameSeedSameBytesOtherSeedOtherNoise) {
  const SceneGeometry g = test::JohnnieScene();
  const guidance::StereoCamera cam{Johnnie(), 0.24};
  const Eigen::Isometry3d X_WC = CameraAt({0.5, 0.0, 1.7}, 0, guidance::DegToRad(35));
  const RenderOptions o;
  const StereoImages a = RenderStereo(g, cam, X_WC, o, 42), b = RenderStereo(g, cam, X_WC, o, 42);
  const StereoImages c = RenderStereo(g, cam, X_WC, o, 43);
  EXPECT_EQ(CountDifferent(a.left, b.left), 0);
  EXPECT_EQ(CountDifferent(a.right, b.right), 0);
  EXPECT_GT(CountDifferent(a.left, c.left), 640 * 480 / 2);
  EXPECT_GT(CountDifferent(a.right, c.right), 640 * 480 / 2);

  // The noise is Gaussian with the asked sigma, independent between seeds and between the two cameras.
  RenderOptions clean = o;
  clean.image_sigma = 0.0;
  const StereoImages n = RenderStereo(g, cam, X_WC, clean, 42);
  cv::Mat d1, d2, dr;
  cv::subtract(a.left, n.left, d1, cv::noArray(), CV_32F);
  cv::subtract(c.left, n.left, d2, cv::noArray(), CV_32F);
  cv::subtract(a.right, n.right, dr, cv::noArray(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(d1, mean, sd);
  EXPECT_NEAR(mean[0], 0.0, 0.05);
  EXPECT_NEAR(sd[0], 2.0, 0.1);
  auto correlation = [](const cv::Mat& x, const cv::Mat& y) {
    cv::Scalar mx, sx, my, sy;
    cv::meanStdDev(x, mx, sx);
    cv::meanStdDev(y, my, sy);
    return (cv::mean(x.mul(y))[0] - mx[0] * my[0]) / (sx[0] * sy[0]);
  };
  EXPECT_LT(std::abs(correlation(d1, d2)), 0.02);
  EXPECT_LT(std::abs(correlation(d1, dr)), 0.02);
}

TEST(Render, BlurSoftensEdgesAndExtraBlurAddsToIt) {
  const SceneGeometry g = test::JohnnieScene();
  const guidance::StereoCamera cam{Johnnie(), 0.24};
  const Eigen::Isometry3d X_WC = CameraAt({0.5, 0.0, 1.7}, 0, guidance::DegToRad(35));
  auto sharpness = [&](double blur, double extra) {
    RenderOptions o;
    o.image_sigma = 0.0;
    o.blur_sigma = blur;
    o.extra_blur = extra;
    const cv::Mat img = RenderStereo(g, cam, X_WC, o, 1).left;
    cv::Mat lap;
    cv::Laplacian(img, lap, CV_32F);
    cv::Scalar m, s;
    cv::meanStdDev(lap, m, s);
    return s[0];
  };
  const double none = sharpness(0.0, 0.0), steady = sharpness(0.7, 0.0), shaken = sharpness(0.7, 1.5);
  EXPECT_GT(none, 1.3 * steady);
  EXPECT_GT(steady, 1.3 * shaken);
  EXPECT_NEAR(sharpness(0.0, 0.7), steady, 1e-9);  // sqrt(b^2 + e^2) is symmetric
}

TEST(Render, StereoPairIsShiftedByTheDisparity) {
  const SceneGeometry g = test::JohnnieScene();
  const auto K = Johnnie();
  const guidance::StereoCamera cam{K, 0.24};
  const Eigen::Isometry3d X_WC = CameraAt({0.5, 0.0, 1.7}, 0, guidance::DegToRad(35));
  RenderOptions o;
  o.image_sigma = 0.0;
  const StereoImages st = RenderStereo(g, cam, X_WC, o, 1);
  EXPECT_EQ(CountDifferent(st.right, RenderStereo(g, cam, X_WC * Eigen::Translation3d(0.24, 0, 0),
                                                  o, 1).left),
            0);
  const guidance::StereoCamera mono{K, 0.0};
  const StereoImages same = RenderStereo(g, mono, X_WC, o, 1);
  EXPECT_EQ(CountDifferent(same.left, same.right), 0);
  EXPECT_GT(CountDifferent(st.left, st.right), 1000);
}

TEST(Render, LookingUpOrBackwardsDoesNotCrash) {
  const auto K = Johnnie();
  const SceneGeometry g = test::JohnnieScene();
  const SceneLook look;
  // Straight up at the ceiling: nothing but the far walls.
  const cv::Mat up = RenderView(g, K, CameraAt({1.0, 0.0, 1.7}, 0, -guidance::kPi / 2 + 0.01), 2);
  ASSERT_FALSE(up.empty());
  EXPECT_EQ(cv::countNonZero(up != look.wall_gray), 0);
  // Horizontal: walls above the horizon, floor below it.
  const cv::Mat level = RenderView(g, K, CameraAt({1.0, 0.0, 1.7}, 0, 0.0), 2);
  EXPECT_EQ(level.at<std::uint8_t>(10, 320), look.wall_gray);
  EXPECT_EQ(level.at<std::uint8_t>(470, 320), g.floor_gray);
  // Close to a box with the near plane cutting through it, and with the camera inside a box.
  EXPECT_FALSE(RenderView(g, K, CameraAt({3.79, 0.0, 0.3}, 0, 0.2), 2).empty());
  const cv::Mat inside = RenderView(g, K, CameraAt({4.0, 0.0, 0.2}, 0, 0.3), 2);
  EXPECT_FALSE(inside.empty());
}

TEST(Render, InvalidPoseGivesEmptyImages) {
  const SceneGeometry g = test::JohnnieScene();
  const guidance::StereoCamera cam{Johnnie(), 0.24};
  Eigen::Isometry3d nan_pose = CameraAt({0, 0, 1.7}, 0, 0.5);
  nan_pose.translation().x() = std::nan("");
  EXPECT_TRUE(RenderView(g, cam.intrinsics, nan_pose, 2).empty());
  EXPECT_TRUE(RenderStereo(g, cam, nan_pose, RenderOptions{}, 1).empty());
  Eigen::Isometry3d below = CameraAt({0, 0, -0.1}, 0, 0.5);
  EXPECT_TRUE(RenderStereo(g, cam, below, RenderOptions{}, 1).empty());
  Eigen::Isometry3d scaled = CameraAt({0, 0, 1.7}, 0, 0.5);
  scaled.linear() *= 1.1;
  EXPECT_TRUE(RenderView(g, cam.intrinsics, scaled, 2).empty());
}

TEST(Render, BadOptionsAndScenesAreNamed) {
  const SceneGeometry g = test::JohnnieScene();
  const guidance::StereoCamera cam{Johnnie(), 0.24};
  const Eigen::Isometry3d X_WC = CameraAt({0, 0, 1.7}, 0, 0.5);
  auto message = [&](const SceneGeometry& scene, const RenderOptions& o) -> std::string {
    try {
      RenderStereo(scene, cam, X_WC, o, 1);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return {};
  };
  RenderOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.image_sigma = -1.0;
  EXPECT_NE(message(g, o).find("image_sigma"), std::string::npos);
  o = {};
  o.supersample = 0;
  EXPECT_NE(message(g, o).find("supersample"), std::string::npos);
  o = {};
  o.look.lights[1].elevation_deg = -5.0;
  EXPECT_NE(message(g, o).find("look.lights[1].elevation_deg"), std::string::npos);
  SceneGeometry bad = g;
  bad.boxes[1].size.z() = -0.2;
  EXPECT_NE(message(bad, RenderOptions{}).find("boxes[1] ('box')"), std::string::npos);
  bad = g;
  bad.area.resize(2);
  EXPECT_NE(message(bad, RenderOptions{}).find("area"), std::string::npos);
  bad = g;
  bad.floor_gray = 300;
  EXPECT_NE(message(bad, RenderOptions{}).find("floor_gray"), std::string::npos);
}

TEST(Render, ConcaveAreaKeepsItsBorderOutside) {
  // An L-shaped walking area: the band follows both the convex and the reflex corners.
  const auto K = Johnnie();
  SceneGeometry g;
  g.area = {{0, -2}, {4, -2}, {4, 0}, {2, 0}, {2, 2}, {0, 2}};
  const Eigen::Isometry3d X_WC = LookAt({1.0, -1.0, 3.0}, {2.2, 0.2, 0.0});
  const cv::Mat img = RenderView(g, K, X_WC, 2);
  EXPECT_EQ(GrayAt(img, K, X_WC, {1.9, -0.1, 0}), g.floor_gray);     // inside, near the reflex corner
  EXPECT_EQ(GrayAt(img, K, X_WC, {2.05, 0.5, 0}), g.border_gray);    // band beside the inner edge
  EXPECT_EQ(GrayAt(img, K, X_WC, {3.0, 0.05, 0}), g.border_gray);    // band above the lower arm
  EXPECT_EQ(GrayAt(img, K, X_WC, {2.05, 0.05, 0}), g.border_gray);   // both bands meet at the reflex corner
  EXPECT_EQ(GrayAt(img, K, X_WC, {3.0, 0.5, 0}), SceneLook{}.room_floor_gray);
}

// Writes the stereo pair of seed 000's scene to the artifact directory for a look by eye, and
// checks the PNG round trip.
TEST(Render, WritesPngArtifacts) {
  const SceneGeometry g = test::JohnnieScene();
  const guidance::StereoCamera cam{Johnnie(), 0.24};
  const std::filesystem::path dir = WALKGUIDE_ARTIFACT_DIR;
  std::filesystem::create_directories(dir);
  struct View {
    const char* name;
    Eigen::Isometry3d X_WC;
  };
  for (const View& v : {View{"render_start", CameraAt({0.0, 0.0, 1.7}, 0, guidance::DegToRad(35))},
                        View{"render_box", CameraAt({2.6, 0.3, 1.7}, guidance::DegToRad(-10), guidance::DegToRad(35))},
                        View{"render_stairs", CameraAt({4.8, -0.4, 1.7}, guidance::DegToRad(10), guidance::DegToRad(30))},
                        View{"render_overview", LookAt({-1.5, -2.5, 3.0}, {3.5, 0.0, 0.0})}}) {
    const StereoImages st = RenderStereo(g, cam, v.X_WC, RenderOptions{}, 1);
    for (const auto& [side, img] : {std::pair{"left", st.left}, std::pair{"right", st.right}}) {
      const auto file = dir / (std::string(v.name) + "_" + side + ".png");
      ASSERT_TRUE(cv::imwrite(file.string(), img));
      const cv::Mat back = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(back.type(), CV_8UC1);
      EXPECT_EQ(CountDifferent(back, img), 0);
    }
  }
}

}  // namespace
}  // namespace sim
