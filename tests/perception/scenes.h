#pragma once
// Rendered test scenes with known truth: the sim's renderer draws them, perception must find them.
// The stance foot frame S_F coincides with the world frame S_0 here (foot at the origin, yaw 0).
#include "guidance/core/robot.h"
#include "guidance/core/types.h"
#include "guidance/geometry/pose.h"
#include "sim/geometry.h"
#include "sim/render/render.h"

#include <cstdint>
#include <vector>

namespace perception_test {

inline guidance::StereoCamera Camera() {
  guidance::StereoCamera c;
  c.intrinsics = guidance::CameraIntrinsics::FromFov(640, 480, guidance::DegToRad(55), guidance::DegToRad(42));
  c.baseline = 0.24;
  return c;
}

inline guidance::RobotModel Johnnie() {
  guidance::RobotModel r;
  r.name = "johnnie";
  r.head.height = 1.70;
  r.limits.max_step_over_height = 0.10;
  r.limits.max_step_over_length = 0.10;
  r.limits.max_rise = 0.15;
  return r;
}

inline guidance::RobotModel Bart() {
  guidance::RobotModel r;
  r.name = "bart";
  r.head.height = 1.00;
  r.limits.max_step_over_height = 0.04;
  r.limits.max_step_over_length = 0.10;
  r.limits.max_rise = 0.0;
  return r;
}

// The walking area of the shipped scenario (x -0.5..7.5, y -2..2), black border band 0.10 m.
inline sim::SceneGeometry EmptyArea() {
  sim::SceneGeometry g;
  g.area = {{-0.5, -2.0}, {7.5, -2.0}, {7.5, 2.0}, {-0.5, 2.0}};
  g.border_width = 0.10;
  g.floor_gray = 200;
  g.border_gray = 25;
  return g;
}

inline sim::SimObstacle Box(double x, double y, double yaw_deg, double l, double w, double h, int gray = 90) {
  sim::SimObstacle o;
  o.id = "box";
  o.kind = sim::SimObstacle::Kind::kBox;
  o.x = x, o.y = y, o.yaw = guidance::DegToRad(yaw_deg);
  o.length = l, o.width = w, o.height = h;
  o.gray = gray;
  return o;
}

inline sim::SimObstacle Stairs(double x, double y, double yaw_deg, double width, std::vector<guidance::StairStep> steps,
                               int gray = 120) {
  sim::SimObstacle o;
  o.id = "stairs";
  o.kind = sim::SimObstacle::Kind::kStairs;
  o.x = x, o.y = y, o.yaw = guidance::DegToRad(yaw_deg);
  o.width = width;
  o.steps = std::move(steps);
  o.gray = gray;
  return o;
}

inline sim::SimObstacle Cylinder(double x, double y, double r, double h, int gray = 70) {
  sim::SimObstacle o;
  o.id = "drum";
  o.kind = sim::SimObstacle::Kind::kCylinder;
  o.x = x, o.y = y, o.radius = r, o.height = h;
  o.gray = gray;
  return o;
}

inline void Add(sim::SceneGeometry& g, const sim::SimObstacle& o) {
  sim::Scenario s;
  s.area = g.area;
  const sim::SceneGeometry one = sim::BuildGeometry(s, {o});
  g.boxes.insert(g.boxes.end(), one.boxes.begin(), one.boxes.end());
  g.cylinders.insert(g.cylinders.end(), one.cylinders.begin(), one.cylinders.end());
}

// Camera at height h above the foot origin, looking along +x (rotated by pan) and down by tilt.
inline Eigen::Isometry3d CameraPose(double h = 1.7, double tilt_deg = 35, double pan_deg = 0, double x = 0, double y = 0) {
  return guidance::CameraPoseInFoot({x, y, h}, 0.0, guidance::DegToRad(pan_deg), guidance::DegToRad(tilt_deg));
}

// A frame as the sim would deliver it (renderer noise and blur; the pose here is exact unless given).
inline guidance::Frame Render(const sim::SceneGeometry& g, const Eigen::Isometry3d& X_FC, std::uint64_t seed = 1,
                              double image_sigma = 2.0, double blur_sigma = 0.7,
                              const Eigen::Isometry3d* measured = nullptr) {
  guidance::Frame f;
  f.camera = Camera();
  sim::RenderOptions ro;
  ro.image_sigma = image_sigma;
  ro.blur_sigma = blur_sigma;
  const sim::StereoImages im = sim::RenderStereo(g, f.camera, X_FC, ro, seed);
  f.left = im.left;
  f.right = im.right;
  f.X_FC = measured ? *measured : X_FC;
  f.steady = true;
  return f;
}

}  // namespace perception_test

#include <array>
#include <random>

namespace perception_test {

// The 12 edges of every box of the scene, in S_F = S_0.
inline std::vector<std::array<Eigen::Vector3d, 2>> BoxEdges(const sim::SceneGeometry& g) {
  std::vector<std::array<Eigen::Vector3d, 2>> e;
  for (const auto& b : g.boxes) {
    std::array<Eigen::Vector3d, 8> c;
    for (int i = 0; i < 8; ++i)
      c[i] = b.X_WB * Eigen::Vector3d(((i & 1) ? 0.5 : -0.5) * b.size.x(), ((i & 2) ? 0.5 : -0.5) * b.size.y(),
                                      ((i & 4) ? 0.5 : -0.5) * b.size.z());
    for (int i = 0; i < 8; ++i)
      for (int k : {1, 2, 4})
        if (!(i & k)) e.push_back({c[i], c[i | k]});
  }
  return e;
}

// Footprint corner error: the largest distance from a true corner to the nearest estimated one
// (independent of which axis is called length: boxes are symmetric).
inline double FootprintError(const guidance::Obstacle& est, double x, double y, double yaw, double l, double w) {
  const auto a = guidance::RectangleCorners({x, y}, yaw, l, w);
  const auto b = guidance::RectangleCorners(est.pose.p(), est.pose.yaw, est.length, est.width);
  double worst = 0;
  for (const auto& p : a) {
    double best = 1e9;
    for (const auto& q : b) best = std::min(best, (p - q).norm());
    worst = std::max(worst, best);
  }
  return worst;
}

// The measured camera pose: the true one turned by a small random rotation (sigma rad per axis).
inline Eigen::Isometry3d Perturb(const Eigen::Isometry3d& X, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, sigma);
  Eigen::Isometry3d Y = X;
  Y.linear() = (Eigen::AngleAxisd(n(rng), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(n(rng), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(n(rng), Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix() *
               X.linear();
  return Y;
}

}  // namespace perception_test
