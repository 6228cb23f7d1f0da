#pragma once
// Renders what the stereo cameras see of the true scene: 8-bit grayscale, perspective with
// occlusion, faces shaded by orientation under ceiling lights, anti-aliased edges, blur and noise.
// Details and the choices behind them: docs/renderer.md.
#include "guidance/geometry/camera.h"
#include "sim/geometry.h"

#include <opencv2/core.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace sim {

// How the lab looks: the lights that shade the faces (seed 000 assumption 3: several lights
// above the scene, no cast shadows) and what lies around the walking area.
struct SceneLook {
  struct Light {
    double azimuth_deg = 0.0;    // direction toward the light, about world z from +x
    double elevation_deg = 45.0; // above the horizontal, (0, 90]
    double intensity = 1.0;      // >= 0, relative
  };
  double ambient = 0.3;  // >= 0, relative to the lights' intensity
  // Unequal lights so that the faces of a box differ (seed 000 assumption 4): a main row of
  // lamps behind the start (toward -x) and two weaker rows along the sides.
  std::vector<Light> lights = {{180.0, 35.0, 1.0}, {90.0, 35.0, 0.5}, {270.0, 35.0, 0.5}};
  int room_floor_gray = 140;    // the lab floor outside the black border band
  int wall_gray = 160;          // the distant walls, everything above the room floor's far edge
  double room_margin = 25.0;    // m, the room floor extends this far beyond the walking area
  double near_plane = 0.02;     // m, geometry closer to the camera than this is clipped
  int cylinder_segments = 64;   // facets of a cylinder's side
  std::string Validate() const;
};

struct RenderOptions {
  double image_sigma = 2.0;   // gray levels, additive Gaussian noise
  double blur_sigma = 0.7;    // px, Gaussian blur (motion and focus)
  double extra_blur = 0.0;    // px, added outside the steady phase (vibration); combined with
                              // blur_sigma as a second blur in sequence: sqrt(b^2 + e^2)
  int supersample = 3;        // edge anti-aliasing factor (1 = none), 1..8; 3 keeps edges within
                              // 0.3 px (docs/renderer.md)
  SceneLook look;
  std::string Validate() const;
};

struct StereoImages {
  cv::Mat left, right;  // CV_8UC1, camera.intrinsics size; both empty when the pose is invalid
  bool empty() const { return left.empty() || right.empty(); }
};

// X_WC: the left camera's pose in S_0 (OpenCV optical frame). The right camera is at +baseline
// along the left camera's x. The same inputs and seed give byte-identical images.
// An invalid pose (not finite, not a rotation, or the camera not above the floor) gives empty
// images; invalid options, intrinsics or scene geometry throw std::invalid_argument naming the field.
StereoImages RenderStereo(const SceneGeometry& scene, const guidance::StereoCamera& camera,
                          const Eigen::Isometry3d& X_WC, const RenderOptions& options, std::uint64_t seed);

// One camera, no noise and no blur (for tests and debugging). Empty cv::Mat on an invalid pose.
cv::Mat RenderView(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                   int supersample);
cv::Mat RenderView(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                   int supersample, const SceneLook& look);

// The gray a face with world normal n_W of an object of base gray `gray` gets: Lambert plus
// ambient, scaled so that a face looking straight up shows exactly `gray` (0..255).
int ShadeGray(const SceneLook& look, int gray, const Eigen::Vector3d& n_W);

}  // namespace sim
