#pragma once
// The perception of one guidance cycle: a frame in, obstacles, labelled segments and the free floor
// region out, each result saying what it is unsure of. Stateless; tracking lives in tracker.h.
#include "guidance/core/robot.h"
#include "guidance/core/snapshot.h"
#include "guidance/core/types.h"
#include "guidance/perception/classify.h"
#include "guidance/perception/lines.h"
#include "guidance/perception/scene.h"
#include "guidance/perception/stereo.h"

#include <array>
#include <string>
#include <vector>

namespace guidance::perception {

struct QualityOptions {
  double min_mean_gray = 35.0;       // darker frames are not analysed
  double min_contrast = 12.0;        // std of gray below this in a dim image (mean < 2 min_mean_gray): nothing to see
  double max_blur_sigma_px = 2.0;    // estimated edge blur above this: too blurred to trust
  int blur_sample_step = 7;          // every n-th edge point enters the blur estimate
  double max_camera_height_m = 5.0;  // a camera pose above this (or below min) makes no sense
  double min_camera_height_m = 0.1;
  std::string Validate() const;
};

enum class StereoUse { kOff, kFuse, kOnly };

struct PerceptionOptions {
  LineOptions lines;
  SceneOptions scene;
  ClassifyOptions classify;
  StereoOptions stereo;
  QualityOptions quality;
  StereoUse stereo_use = StereoUse::kFuse;  // fuse s0 with the single-image scale by their variances
  // kFuse: an s0 farther from the floor's scale (1) than stereo_gate_rel plus stereo_gate_sigmas
  // combined sigmas is a mismatch (a barrier's parallel edges paired with their neighbours: s0 1.08 to
  // 1.17 claiming 0.2 %), not a better measurement: not used. Both sigmas are optimistic by a few
  // times, hence the relative floor.
  double stereo_gate_rel = 0.04;     // 1
  double stereo_gate_sigmas = 4.0;   // 1
  bool keep_debug = true;                   // keep every stage's intermediate results in Observation
  std::string Validate() const;
};

// Why a result is not to be trusted (all false: trusted).
struct ObservationFlags {
  bool bad_input = false;       // empty or wrong-type image, intrinsics invalid
  bool bad_pose = false;        // NaN, camera below the floor, not looking at the floor
  bool too_dark = false;
  bool too_blurred = false;
  bool partly_outside = false;  // an obstacle reaches the image edge
  bool Trusted() const { return !bad_input && !bad_pose && !too_dark && !too_blurred; }
};

struct StageTiming {
  double lines_ms = 0, scene_ms = 0, classify_ms = 0, stereo_ms = 0, total_ms = 0;
};

struct Observation {
  double t = 0.0;
  int step = 0;
  bool steady = false;
  ObservationFlags flags;
  std::vector<std::string> messages;              // one line per flag raised, for a person
  std::vector<Obstacle> obstacles;                // S_F
  std::vector<LabelledSegment> segments;          // left image
  Polygon2 free_region;                           // S_F
  std::vector<std::array<Eigen::Vector2d, 2>> boundary_F;  // walking-area boundary edges seen, S_F
  // Near faces (on the floor, S_F) of hypotheses rejected as edge-like: the area's edge, or something
  // wider than the view. Perception cannot tell which; the guidance, knowing the area, can.
  std::vector<std::array<Eigen::Vector2d, 2>> edge_like_F;
  // Footprints (S_F) of the other rejected hypotheses within range: edges of something that is there but
  // not understood (a dark barrier whose top is not told from its front). Not an obstacle, not floor.
  std::vector<Polygon2> rejected_F;
  StageTiming timing;
  double blur_sigma_px = 0.0;                     // estimated edge blur of the left image
  double mean_gray = 0.0;
  // Intermediate results (when keep_debug): what DrawDebug draws.
  SceneAnalysis scene;
  std::vector<ObjectModel> models;                // parallel to obstacles
  std::vector<StereoResult> stereo;               // parallel to obstacles (empty without a right image)
  Segments right_segments;
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();
  CameraIntrinsics K;
};

// Estimated Gaussian blur (px) of the strongest edges: sigma = contrast / (sqrt(2 pi) peak gradient).
double EstimateBlur(const cv::Mat& gray, const std::vector<EdgeContour>& contours, const cv::Mat& dx,
                    const cv::Mat& dy, int sample_step);

Observation Perceive(const Frame& frame, const RobotModel& robot, const PerceptionOptions& options);

// Draws every stage over the image (converted to BGR when gray): all segments (thin gray), set E
// (yellow), contour B (green), each G_i (blue outline), labelled bases (red), object edges (orange),
// the free region's outline and the reconstructed obstacles projected back (magenta wireframes,
// class and distance written next to them), and the flags. bgr may be empty: then it is made from
// gray (CV_8UC1, the analysed left image).
void DrawDebug(cv::Mat& bgr, const Observation& obs, const cv::Mat& gray = cv::Mat());

}  // namespace guidance::perception

namespace guidance {
// The guidance cycle's names for the top-level perception API.
using perception::DrawDebug;
using perception::Observation;
using perception::ObservationFlags;
using perception::Perceive;
using perception::PerceptionOptions;
using perception::StageTiming;
using perception::StereoUse;
}  // namespace guidance
