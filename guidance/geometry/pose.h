#pragma once
// Poses named by their frames (X_AB: pose of frame B in frame A, p_A: a point in frame A).
// Frames: S_0 world (z up), S_F stance-foot frame, S_C camera frame (OpenCV: x right, y down, z forward).
#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace guidance {

inline constexpr double kPi = std::numbers::pi;
inline double DegToRad(double deg) { return deg * kPi / 180.0; }
inline double RadToDeg(double rad) { return rad * 180.0 / kPi; }
// Wraps an angle to (-pi, pi].
inline double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

// A planar pose on the floor: position (m) and heading yaw (rad) about z.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;

  Eigen::Vector2d p() const { return {x, y}; }
  // Maps a point given in this pose's frame into the parent frame.
  Eigen::Vector2d Apply(const Eigen::Vector2d& q) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * q.x() - s * q.y(), y + s * q.x() + c * q.y()};
  }
  Pose2 Compose(const Pose2& b) const {  // this * b
    const Eigen::Vector2d q = Apply(b.p());
    return {q.x(), q.y(), WrapAngle(yaw + b.yaw)};
  }
  Pose2 Inverse() const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {-(c * x + s * y), -(-s * x + c * y), WrapAngle(-yaw)};
  }
  Eigen::Isometry3d To3d(double z = 0.0) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(x, y, z);
    return X;
  }
  static Pose2 From3d(const Eigen::Isometry3d& X) {
    const Eigen::Vector3d ex = X.linear().col(0);
    return {X.translation().x(), X.translation().y(), std::atan2(ex.y(), ex.x())};
  }
};

// The optical frame's fixed rotation from a body frame with x forward, y left, z up:
// camera z (optical axis) = body x, camera x (right) = -body y, camera y (down) = -body z.
inline Eigen::Matrix3d R_BodyOptical() {
  Eigen::Matrix3d R;
  R << 0, 0, 1,  //
      -1, 0, 0,  //
      0, -1, 0;
  return R;
}

// Pose of a pan/tilt camera in S_F: head position p_F, heading yaw (body), pan about z, then
// tilt about the new y axis (positive tilt looks down), then the optical rotation.
inline Eigen::Isometry3d CameraPoseInFoot(const Eigen::Vector3d& p_F, double body_yaw, double pan,
                                          double tilt) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Matrix3d R_yaw = Eigen::AngleAxisd(body_yaw + pan, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X.linear() = R_yaw * R_tilt * R_BodyOptical();
  X.translation() = p_F;
  return X;
}

inline bool IsFinite(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

}  // namespace guidance
