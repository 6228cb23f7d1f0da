#pragma once
// Renders what the stereo cameras see of the true scene: 8-bit grayscale, perspective with
// occlusion, faces shaded by orientation under ceiling lights, anti-aliased edges, blur and noise.
#include "guidance/geometry/camera.h"
#include "sim/geometry.h"

#include <opencv2/core.hpp>
#include <cstdint>

namespace sim {

struct RenderOptions {
  double image_sigma = 2.0;   // gray levels, additive Gaussian noise
  double blur_sigma = 0.7;    // px, Gaussian blur (motion and focus)
  double extra_blur = 0.0;    // px, added outside the steady phase (vibration)
  int supersample = 2;        // edge anti-aliasing factor (1 = none)
  std::string Validate() const;
};

struct StereoImages {
  cv::Mat left, right;  // CV_8UC1, camera.intrinsics size
};

// X_WC: the left camera's pose in S_0 (OpenCV optical frame). The right camera is at +baseline
// along the left camera's x. The same inputs and seed give byte-identical images.
StereoImages RenderStereo(const SceneGeometry& scene, const guidance::StereoCamera& camera,
                          const Eigen::Isometry3d& X_WC, const RenderOptions& options, std::uint64_t seed);

// One camera, no noise and no blur (for tests and debugging).
cv::Mat RenderView(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                   int supersample);

}  // namespace sim
