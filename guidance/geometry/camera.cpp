#include "guidance/geometry/camera.h"

#include <cmath>

namespace guidance {

CameraIntrinsics CameraIntrinsics::FromFov(int width, int height, double hfov, double vfov) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = 0.5 * width / std::tan(0.5 * hfov);
  k.fy = 0.5 * height / std::tan(0.5 * vfov);
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

std::string CameraIntrinsics::Validate() const {
  if (width < 16 || width > 8192) return "width: must be in [16, 8192]";
  if (height < 16 || height > 8192) return "height: must be in [16, 8192]";
  if (!(std::isfinite(fx) && fx > 0)) return "fx: must be > 0";
  if (!(std::isfinite(fy) && fy > 0)) return "fy: must be > 0";
  if (!(std::isfinite(cx) && cx >= 0 && cx <= width)) return "cx: must be inside the image";
  if (!(std::isfinite(cy) && cy >= 0 && cy <= height)) return "cy: must be inside the image";
  return {};
}

std::optional<Eigen::Vector2d> Project(const CameraIntrinsics& K, const Eigen::Vector3d& p_C) {
  if (!(p_C.z() > 1e-9)) return std::nullopt;
  return Eigen::Vector2d(K.fx * p_C.x() / p_C.z() + K.cx, K.fy * p_C.y() / p_C.z() + K.cy);
}

Eigen::Vector3d PixelRay(const CameraIntrinsics& K, const Eigen::Vector2d& uv) {
  return Eigen::Vector3d((uv.x() - K.cx) / K.fx, (uv.y() - K.cy) / K.fy, 1.0).normalized();
}

std::optional<Eigen::Vector3d> BackProjectToPlane(const CameraIntrinsics& K, const Eigen::Isometry3d& X_FC,
                                                  const Eigen::Vector2d& uv, double floor_z) {
  // Eq. (2) moves the ray into S_F; eq. (3), g^T x = -floor_z, fixes the scale s of eq. (1).
  const Eigen::Vector3d d_F = X_FC.linear() * PixelRay(K, uv);
  const Eigen::Vector3d o_F = X_FC.translation();
  if (d_F.z() > -1e-9) return std::nullopt;  // parallel to the floor or looking up
  const double s = (floor_z - o_F.z()) / d_F.z();
  if (!(s > 0)) return std::nullopt;
  return o_F + s * d_F;
}

}  // namespace guidance
