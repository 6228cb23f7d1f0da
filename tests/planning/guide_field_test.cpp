// The guide field of the goal search's weighted passes: path lengths and directions on open floor,
// around an obstacle, out of the clearance band, beyond the grid.
#include "guidance/planning/guide_field.h"

#include <gtest/gtest.h>

#include <cmath>

namespace guidance {
namespace {

Polygon2 Rect(double x0, double x1, double y0, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }
double AngleBetween(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b)));
}

TEST(GuideField, OnOpenFloorItIsTheStraightDistanceAndPointsAtTheTarget) {
  const Eigen::Vector2d target(4.0, 0.5);
  const GuideField f({}, Rect(-1, 5, -2, 2), target, {{0, 0}});
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(1.0, -1.2), Eigen::Vector2d(3.0, 1.4)}) {
    const double straight = (target - p).norm();
    EXPECT_GE(f.Distance(p), straight - 0.01) << p.transpose();
    EXPECT_LE(f.Distance(p), 1.03 * straight + 0.01) << p.transpose();  // first-order fast marching: within 3 %
    EXPECT_LT(AngleBetween(f.Direction(p), target - p), 0.06) << p.transpose();
  }
}

TEST(GuideField, AroundABoxItIsThePathKeepingTheClearanceAndTurnsAwayEarly) {
  // A 0.5 m box across the straight line; the clearance keeps the centre 0.2 m off it.
  const Polygon2 box = Rect(1.75, 2.25, -0.25, 0.25);
  const Eigen::Vector2d target(4.0, 0.0), start(0.0, 0.0);
  GuideFieldOptions o;
  const GuideField f({box}, Rect(-1, 5, -2, 2), target, {start}, o);
  // The shortest way round the box grown by the clearance (its corners at +-0.45): tangent, edge, tangent.
  const double half = 0.25 + o.clearance;
  const double around = 2 * std::hypot(1.75 - o.clearance, half) + (0.5 + 2 * o.clearance);
  EXPECT_GT(f.Distance(start), around - 0.05);
  EXPECT_LT(f.Distance(start), 1.03 * around + 0.05);
  // From in front of the box the path leaves sideways, from far away it already bends off the line.
  EXPECT_GT(AngleBetween(f.Direction({1.4, 0.02}), {1, 0}), 0.6);
  EXPECT_GT(AngleBetween(f.Direction(start), {1, 0}), 0.15);
  // Beyond the box, straight on.
  EXPECT_LT(AngleBetween(f.Direction({3.0, 0.0}), {1, 0}), 0.06);
}

TEST(GuideField, InTheClearanceBandItIsFiniteAndPointsOutOfIt) {
  const Polygon2 box = Rect(1.0, 2.0, -0.3, 0.3);
  const GuideField f({box}, Rect(-1, 5, -2, 2), {1.5, 1.5}, {{0, 0}});
  const Eigen::Vector2d near(1.5, 0.35);  // 0.05 m off the box's face toward the target
  EXPECT_TRUE(std::isfinite(f.Distance(near)));
  EXPECT_LT(AngleBetween(f.Direction(near), {0, 1}), 0.3);
  // Costlier than its straight distance, which it would be on open floor.
  EXPECT_GT(f.Distance(near), (Eigen::Vector2d(1.5, 1.5) - near).norm() + 0.1);
}

TEST(GuideField, BeyondTheGridTheDistanceToItIsAdded) {
  const GuideField f({}, Rect(0, 2, 0, 2), {1, 1}, {});
  const double edge = f.Distance({-1.0, 1.0});  // beyond the grid, which ends 0.3 m beyond the area
  EXPECT_NEAR(f.Distance({-3.0, 1.0}), edge + 2.0, 1e-9);
}

}  // namespace
}  // namespace guidance
