#pragma once
// Model-based obstacle classification (seed 000 section 3.C, seed 001 section 3.1): vertical and
// horizontal hypotheses for every segment of E_i, grouping of orthogonal co-terminating edges into
// rectangular structures, reconstruction with the base on the floor, and the class from the robot's
// limits. Anything that is not rectangular (a cylinder) is go_around.
#include "guidance/core/robot.h"
#include "guidance/core/types.h"
#include "guidance/perception/scene.h"

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace guidance::perception {

struct ClassifyOptions {
  double vertical_angle_rad = 0.05;  // eq. (4): max angle between a segment and the image vertical there
  double side_angle_rad = 0.10;      // a base piece (not the longest) this close to the image vertical is a side, not a base
  double parallel_angle_rad = 0.04;  // eq. (5): max angle between a segment and the image direction of a base edge
  double rect_angle_rad = 0.12;      // base edges this close to parallel or orthogonal form a rectangle
  double collinear_offset_m = 0.02;  // base pieces of one side lie this close to one line
  double same_edge_px = 1.5;         // parallel lines closer than this (along the profile) are one edge
  // A riser's top edge spans the width its base (or the riser below) spans: along the side it overlaps
  // the one below by at least this fraction of the shorter. A staircase's side face has its treads'
  // edges one after the other along the base instead.
  double riser_overlap = 0.5;        // 1
  // A riser whose top edge lies closer than min_riser_px (along the profile) to the edge below it is
  // seen nearly edge-on: the blur and the edge detector's smoothing pull the two lines up to a pixel
  // together. When a pixel there is worth more than max_rise_error_m of height (seen from above, close
  // by: an 8 cm barrier 0.2 m ahead, its face 3 px tall, read 10.8 cm), the riser's height is not
  // measured and the profile ends below it. A low barrier farther off (2.3 cm in 4 px) keeps its height.
  double min_riser_px = 5.0;
  double max_rise_error_m = 0.01;
  double min_rise_m = 0.01;          // smaller height steps are not steps
  double min_depth_m = 0.012;        // smaller depth steps are not treads
  double max_length_m = 3.0;         // larger reconstructions are rejected
  double max_height_m = 2.5;
  double min_base_length_m = 0.02;   // shorter base pieces carry no orientation
  // A base piece at an odd angle this short (on the floor, or in the image: a chamfer of a few pixels
  // is 7 cm on the floor at 4 m), with all such pieces together at most corner_share of the base, is a
  // corner cut off by the edge detector, not a sign of a round object.
  double corner_piece_m = 0.04;
  double corner_piece_px = 8.0;
  double corner_share = 0.1;
  // Depth assumed behind a face whose top is not seen of an object cut by the image's edge: at least as
  // deep as the seen side is wide, up to this; a thin sliver would let the map take the floor just
  // behind the face for free.
  double unseen_depth_m = 0.3;
  double unseen_gap_m = 0.1;         // m, the top of a face whose foot is below the image is at least this far below the camera
  double unknown_height_m = 1.0;     // height reported when no edge shows it (go_around only); sigma_size says it is unknown
  double unknown_sigma_m = 0.5;      // m, sigma_size of an obstacle whose height was not measured
  double max_footprint_m = 2.0;      // a hypothesis whose footprint side exceeds this is no object (floor/room edge)
  double max_range_m = 6.0;          // m, hypotheses whose base is farther from the camera are noise at the range cap
  double min_footprint_m = 0.02;     // a hypothesis thinner than this is no object (sliver of another edge)
  double min_object_side_m = 0.1;    // one whose longer side is shorter than this is a speck of another edge
  // A riser's top edge too faint for the edge detector (the top and the front of a dark barrier differ
  // by a few gray levels, below Canny's thresholds in the noise) is searched for in the image where
  // the profile needs it, between the base and the outline's top: a step of at least faint_step_gray
  // in the gray levels averaged along the edge, at least faint_clear_px from both outline edges, with
  // at least faint_min_face_px of flat face on each side, on a face seen within faint_max_obliquity_rad
  // of head-on (its normal against the line of sight, on the floor).
  double faint_step_gray = 3.0;      // gray levels
  double faint_clear_px = 2.0;       // px
  double faint_min_face_px = 1.0;    // px
  double faint_max_obliquity_rad = 1.22;  // 70 deg
  double pose_sigma_rad = 0.0009;    // 1-sigma error of the measured camera orientation
  double pixel_sigma = 0.2;          // px, 1-sigma error of a fitted line
  std::string Validate() const;
};

// The 3D interpretation of one image segment under the accepted hypothesis (S_F).
struct EdgeUse {
  int segment = -1;
  Eigen::Vector3d p0_F, p1_F;  // 3D points on the rays of the segment's endpoints a, b
  enum class Kind { kBase, kVertical, kHorizontal } kind = Kind::kBase;
};

struct ObjectModel {
  Obstacle obstacle;                                     // S_F
  int scene_object = -1;                                 // index into SceneAnalysis::objects
  bool rectangular = false;
  std::vector<EdgeUse> support;                          // segments explained by the model
  std::vector<std::array<Eigen::Vector3d, 2>> wireframe; // model edges in S_F, for drawing
  std::string note;                                      // how it was reconstructed, or why not
  double nearest_distance = 0.0;                         // m, floor distance from the foot origin to the base
  bool plausible = true;  // false: footprint unlike an object's (floor/room edge, sliver); never reported as an obstacle
  // Not plausible because it looks like the floor's or the room's edge (wider than max_footprint_m, or
  // cut by the image's edge with no height), yet a rectangle too high to step over: only who knows the
  // area can tell it from a wall.
  bool edge_like = false;
};

// gray: the image the segments came from (8-bit, K's size), for the faint edges; empty: not searched.
std::vector<ObjectModel> ClassifyObjects(const SceneAnalysis& scene, const CameraIntrinsics& K,
                                         const Eigen::Isometry3d& X_FC, const RobotModel& robot,
                                         const ClassifyOptions& options, const cv::Mat& gray = cv::Mat());

// Wireframe of an obstacle (box, staircase) in S_F, or a 16-gon prism for a go_around without rectangle.
std::vector<std::array<Eigen::Vector3d, 2>> Wireframe(const Obstacle& o, bool rectangular);
// Shortest floor distance from the S_F origin to the obstacle's base rectangle (0 when inside).
double BaseDistance(const Obstacle& o);

}  // namespace guidance::perception
