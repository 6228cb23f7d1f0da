#pragma once
// Stereo reconstruction of seed 001 section 3.2: line correspondences between the rectified left and
// right images, triangulation of their points, and the scale s0 of eq. (4) that best moves the
// single-image reconstruction onto the stereo points.
#include "guidance/geometry/camera.h"
#include "guidance/perception/classify.h"
#include "guidance/perception/view.h"
#include "guidance/perception/lines.h"
#include "guidance/perception/scene.h"

#include <opencv2/core.hpp>
#include <optional>

#include <string>
#include <vector>

namespace guidance::perception {

struct StereoOptions {
  double min_dv_px = 12.0;           // a segment must span this many rows (horizontal lines carry no disparity)
  double max_angle_rad = 0.05;       // corresponding lines differ in direction by less than this
  double min_overlap = 0.6;          // fraction of the left segment's rows the right segment must cover
  double max_disparity_px = 200.0;
  double disparity_window = 0.25;    // accept disparities within this fraction of the single-image prediction
  double disparity_sigma_px = 0.25;  // 1-sigma disparity error of a line pair
  int min_points = 2;                // stereo points needed for an s0 estimate
  double side_gray_px = 3.0;         // how far beside an edge its two grays are sampled
  double max_side_gray_diff = 10.0;  // corresponding edges: each side's gray differs by less than this
  double max_line_offset_px = 1.5;   // a lifted chain segment's right image lies this close to its match
  std::string Validate() const;
};

struct StereoPoint {
  int left_segment = -1, right_segment = -1;
  Eigen::Vector3d x_C_stereo;  // triangulated point, left camera frame
  Eigen::Vector3d x_C_model;   // the single-image model's point on the same left ray
};

struct StereoResult {
  std::vector<StereoPoint> points;
  double s0 = 1.0;        // eq. (4)
  double sigma_s0 = 0.0;  // 1-sigma of s0 from the disparity error
  bool valid = false;     // enough points
};

// Matches the model's supporting segments (left image) against the right image's segments.
StereoResult MatchStereo(const ObjectModel& model, const Segments& left, const Segments& right,
                         const StereoCamera& camera, const Eigen::Isometry3d& X_FC, const StereoOptions& options);

// Seed 001, 3.2, for a chain that may not lie on the floor (SceneObject::base_hidden or cut_bottom):
// its height from stereo. Two kinds of evidence: the verticals hanging from the chain, and the chain's
// own segments that run down the image (a top face's sides cut by the image's bottom), taken as
// horizontal lines. A right-image segment matches when it lies nearer than the floor premise allows,
// is the left one's image at the height its disparity gives (a vertical for a vertical) and has the
// same grays on both sides (which tells a face's left edge from its right one).
struct ChainHeight {
  double z = 0.0;      // m above the floor
  double sigma = 0.0;  // m, 1-sigma from the disparity error
};
std::optional<ChainHeight> HangingChainHeight(const SceneObject& object, const Segments& left, const Segments& right,
                                              const cv::Mat& left_gray, const cv::Mat& right_gray,
                                              const StereoCamera& camera, const Eigen::Isometry3d& X_FC,
                                              const StereoOptions& options);

// Scales an obstacle about the camera centre by s (seed 001: the family of objects with one projection),
// keeping its base on the floor plane of S_F.
Obstacle ScaleAboutCamera(const Obstacle& o, const Eigen::Vector3d& c_F, double s);

}  // namespace guidance::perception
