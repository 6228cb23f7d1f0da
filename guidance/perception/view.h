#pragma once
// The camera seen from the foot frame: rays, projections and the image directions of 3D directions
// (seed 000 eqs. (1)-(3); vanishing points for the hypotheses of eqs. (4) and (5)).
#include "guidance/geometry/camera.h"

#include <Eigen/Geometry>
#include <optional>

namespace guidance::perception {

struct View {
  CameraIntrinsics K;
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R_CF = Eigen::Matrix3d::Identity();
  Eigen::Vector3d c_F = Eigen::Vector3d::Zero();  // camera centre in S_F

  View() = default;
  View(const CameraIntrinsics& k, const Eigen::Isometry3d& x_fc)
      : K(k), X_FC(x_fc), R_CF(x_fc.linear().transpose()), c_F(x_fc.translation()) {}

  // Eqs. (1), (2): the viewing ray of a pixel in S_F (unit).
  Eigen::Vector3d Ray(const Eigen::Vector2d& m) const { return X_FC.linear() * PixelRay(K, m); }
  std::optional<Eigen::Vector2d> ProjectF(const Eigen::Vector3d& p_F) const {
    return Project(K, R_CF * (p_F - c_F));
  }
  // Image direction (unit) of a small move along dir_F at the image point m (any depth in front):
  // the direction towards the vanishing point of dir_F.
  Eigen::Vector2d ImageDirection(const Eigen::Vector3d& dir_F, const Eigen::Vector2d& m) const {
    const Eigen::Vector3d d_C = R_CF * dir_F;
    const Eigen::Vector3d U(K.fx * d_C.x() + K.cx * d_C.z(), K.fy * d_C.y() + K.cy * d_C.z(), d_C.z());
    Eigen::Vector2d v = U.head<2>() - m * U.z();
    const double n = v.norm();
    return n > 1e-12 ? Eigen::Vector2d(v / n) : Eigen::Vector2d(0, 0);
  }
  // The ray of pixel m meets the plane n . p = d (S_F); empty when parallel or behind the camera.
  std::optional<Eigen::Vector3d> IntersectPlane(const Eigen::Vector2d& m, const Eigen::Vector3d& n, double d) const {
    const Eigen::Vector3d r = Ray(m);
    const double den = n.dot(r);
    if (std::abs(den) < 1e-12) return std::nullopt;
    const double s = (d - n.dot(c_F)) / den;
    if (!(s > 0)) return std::nullopt;
    return c_F + s * r;
  }
  // Eq. (3) with the floor at height z.
  std::optional<Eigen::Vector3d> OnFloor(const Eigen::Vector2d& m, double z = 0.0) const {
    return IntersectPlane(m, Eigen::Vector3d::UnitZ(), z);
  }
};

// |sin| of the angle between two unit 2D directions (orientation ignored).
inline double SinAngle(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::abs(a.x() * b.y() - a.y() * b.x());
}

}  // namespace guidance::perception
