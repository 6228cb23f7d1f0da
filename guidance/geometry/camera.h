#pragma once
// Pinhole camera model (distortion already removed) and the floor back-projection of
// seed 000, equations (1) to (3).
#include "guidance/geometry/pose.h"

#include <Eigen/Core>
#include <optional>
#include <string>

namespace guidance {

// Intrinsics in pixels. Pixel (0,0) is the centre of the top-left pixel.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;

  // From field-of-view angles (rad), as the scenario's camera block gives them.
  static CameraIntrinsics FromFov(int width, int height, double hfov, double vfov);
  Eigen::Matrix3d K() const;
  // Empty string when valid, else what is wrong.
  std::string Validate() const;
};

// A rectified stereo pair: the right camera sits at +baseline along the left camera's x axis.
struct StereoCamera {
  CameraIntrinsics intrinsics;
  double baseline = 0.24;  // m
};

// Eq. (1): s [u v 1]^T = P [x_C 1]^T with P = K [I | 0]. Empty when the point is behind the camera.
std::optional<Eigen::Vector2d> Project(const CameraIntrinsics& K, const Eigen::Vector3d& p_C);

// The viewing ray through pixel (u, v) in S_C (unit length).
Eigen::Vector3d PixelRay(const CameraIntrinsics& K, const Eigen::Vector2d& uv);

// Eqs. (1)-(3): the floor point (z = floor_z in S_F) seen at pixel uv by a camera at X_FC.
// Empty when the ray does not hit the floor in front of the camera.
std::optional<Eigen::Vector3d> BackProjectToPlane(const CameraIntrinsics& K, const Eigen::Isometry3d& X_FC,
                                                  const Eigen::Vector2d& uv, double floor_z = 0.0);

}  // namespace guidance
