#include "guidance/geometry/camera.h"
#include "guidance/geometry/polygon.h"
#include "guidance/geometry/pose.h"

#include <gtest/gtest.h>

#include <random>

namespace guidance {
namespace {

TEST(Pose2, ComposeWithInverseIsIdentity) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int i = 0; i < 1000; ++i) {
    const Pose2 a{u(rng), u(rng), u(rng)};
    const Pose2 id = a.Compose(a.Inverse());
    EXPECT_NEAR(id.x, 0, 1e-12);
    EXPECT_NEAR(id.y, 0, 1e-12);
    EXPECT_NEAR(id.yaw, 0, 1e-12);
    const Pose2 b{u(rng), u(rng), u(rng)};
    const Eigen::Vector2d q(u(rng), u(rng));
    EXPECT_LT((a.Compose(b).Apply(q) - a.Apply(b.Apply(q))).norm(), 1e-12);
    EXPECT_LT((Pose2::From3d(a.To3d()).p() - a.p()).norm(), 1e-12);
  }
}

TEST(Camera, OpticalAxisLooksAlongBodyXAndTiltLooksDown) {
  const Eigen::Isometry3d X = CameraPoseInFoot({0, 0, 1.5}, 0.0, 0.0, 0.0);
  EXPECT_LT((X.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((X.linear() * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitY()).norm(), 1e-12);  // right = -y
  const Eigen::Isometry3d T = CameraPoseInFoot({0, 0, 1.5}, 0.0, 0.0, 0.5);
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitZ()).z(), -0.4);
}

TEST(Camera, BackProjectionInvertsProjectionOnTheFloor) {
  // Seed 000 eqs. (1)-(3): a floor point projected and back-projected comes back.
  const auto K = CameraIntrinsics::FromFov(640, 480, DegToRad(55), DegToRad(42));
  const Eigen::Isometry3d X_FC = CameraPoseInFoot({0.1, 0.05, 1.7}, 0.1, 0.2, 0.6);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(1.0, 5.0), uy(-1.5, 1.5);
  int tested = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p_F(ux(rng), uy(rng), 0.0);
    const auto uv = Project(K, X_FC.inverse() * p_F);
    if (!uv || uv->x() < 0 || uv->y() < 0 || uv->x() > 639 || uv->y() > 479) continue;
    const auto back = BackProjectToPlane(K, X_FC, *uv, 0.0);
    ASSERT_TRUE(back);
    EXPECT_LT((*back - p_F).norm(), 1e-9);
    ++tested;
  }
  EXPECT_GT(tested, 100);
  // A pixel above the horizon does not hit the floor.
  EXPECT_FALSE(BackProjectToPlane(K, CameraPoseInFoot({0, 0, 1.7}, 0, 0, 0.0), {320, 10}, 0.0));
  EXPECT_TRUE(K.Validate().empty());
  CameraIntrinsics bad = K;
  bad.fx = -1;
  EXPECT_EQ(bad.Validate(), "fx: must be > 0");
}

TEST(Polygon, AreaContainmentAndDistances) {
  const Polygon2 sq = RectangleCorners({0, 0}, 0.0, 2.0, 1.0);
  EXPECT_NEAR(SignedArea(sq), 2.0, 1e-12);
  EXPECT_TRUE(PointInPolygon(sq, {0.9, 0.4}));
  EXPECT_FALSE(PointInPolygon(sq, {1.1, 0.0}));
  EXPECT_NEAR(DistanceToBoundary(sq, {0, 0}), 0.5, 1e-12);
  const Polygon2 other = RectangleCorners({3, 0}, kPi / 4, 1.0, 1.0);
  EXPECT_NEAR(ConvexDistance(sq, other), 3 - 1 - std::sqrt(0.5), 1e-9);
  EXPECT_EQ(ConvexDistance(sq, RectangleCorners({0.5, 0}, 0.3, 1.0, 1.0)), 0.0);
}

// The gap from a toe to the edge straight ahead of it: a riser turned 10 deg to the foot is 1 m ahead
// on the foot's line, while its nearest corner, 0.6 m to the side, is 0.104 m nearer.
TEST(Polygon, DistanceAheadIsTakenOnTheLineOfTheDirection) {
  const double yaw = DegToRad(10.0);
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-u.y(), u.x());
  const Eigen::Vector2d centre = Eigen::Vector2d(1.0, 0.0) + 0.3 * u;
  const Polygon2 riser = RectangleCorners(centre, yaw, 0.6, 1.2);
  const Eigen::Vector2d ahead(1, 0);
  bool hits = false;
  EXPECT_NEAR(DistanceAhead(riser, {0, 0}, ahead, &hits), 1.0, 1e-9);
  EXPECT_TRUE(hits);
  double corner = 1e9;
  for (const auto& c : riser) corner = std::min(corner, c.x());
  EXPECT_NEAR(corner, 1.0 - 0.6 * std::sin(yaw), 1e-9);
  // Either orientation of the polygon.
  EXPECT_NEAR(DistanceAhead(Polygon2(riser.rbegin(), riser.rend()), {0, 0}, ahead), 1.0, 1e-9);
  // From inside, the edge lies behind.
  EXPECT_NEAR(DistanceAhead(riser, {1.1, 0}, ahead, &hits), -0.1, 1e-9);
  EXPECT_TRUE(hits);
  // A line passing it by crosses the line of its upper side last: where (q - centre).v = 0.6 on y = 2.
  const double t = centre.x() + ((2.0 - centre.y()) * v.y() - 0.6) / -v.x();
  EXPECT_NEAR(DistanceAhead(riser, {0, 2}, ahead, &hits), t, 1e-9);
  EXPECT_FALSE(hits);
}

}  // namespace
}  // namespace guidance
