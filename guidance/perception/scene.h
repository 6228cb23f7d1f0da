#pragma once
// Scene analysis of seed 000 sections 3.A and 3.B: the set E of segments closest to the image bottom,
// contour B, the obstacle-free floor region D (eqs. (1)-(3)), the walking area's boundary, one convex
// chain E*_i per object, the image region G_i of its bounding prism and the object's edges E_i.
#include "guidance/core/snapshot.h"
#include "guidance/geometry/camera.h"
#include "guidance/geometry/polygon.h"
#include "guidance/perception/lines.h"

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace guidance::perception {

struct SceneOptions {
  int column_step_px = 2;          // columns sampled when looking for the lowest segment
  int min_e_columns = 2;           // a segment joins E when it is the lowest in at least this many columns
  double coterm_px = 6.0;          // endpoints closer than this: co-terminating
  double border_margin_px = 3.0;   // endpoints this close to the image edge touch the border
  double max_range_m = 8.0;        // the free region is cut at this floor distance from the camera
  double free_simplify_m = 0.004;  // Douglas-Peucker tolerance of the free-region polygon
  double boundary_max_gray = 70.0; // beyond a walking-area edge lies the black band: mean gray below this
  double boundary_probe_px = 2.5;  // how far beyond the edge the band is sampled
  double g_margin_px = 8.0;        // tolerance of the "inside G_i" test
  // A chain lying above another by at most upper_edge_band_px, within its columns but for at most
  // upper_edge_overhang_px at its ends, is that object's upper edge (a low riser's top), not a base.
  double upper_edge_band_px = 40.0;
  double upper_edge_overhang_px = 12.0;
  double join_px = 10.0;           // an edge inside G_i joins E_i when it ends this close to a member (corner or T-junction)
  // Length limit of the edge chains grown into E_i (seed 000, 3.B). A staircase's top far edge lies two
  // corners per step above its base (a riser's side, a tread's): nine for four steps.
  int max_chain_depth = 16;
  double vertical_probe_m = 0.05;  // height step used to find the image direction of the vertical
  double vertical_angle_rad = 0.05;  // segments this close to the image vertical (eq. (4)) never enter E
  CornerOptions corners;
  std::string Validate() const;
};

// One object: E*_i (base chain), E_i (its other edges) and G_i.
struct SceneObject {
  std::vector<int> base;                // indices into SceneAnalysis::segments, left to right
  std::vector<int> edges;               // the other edges of the object inside G_i
  std::vector<Eigen::Vector2d> region;  // G_i in the image
  bool touches_border = false;          // a base edge reaches the image edge: partly outside
  // Image verticals hanging from the chain down to the image's bottom edge: the chain is then the top
  // of a face whose foot lies below the image (an object nearer than the lowest image row sees), not
  // a base on the floor.
  std::vector<int> hanging;
  bool base_hidden = false;
  bool cut_bottom = false;              // a chain segment reaches the image's bottom edge (stereo tells floor from top face)
  std::optional<double> chain_z;        // m, height of the chain's plane when measured (stereo); else unknown
  double chain_z_sigma = 0.0;           // m, its 1-sigma
};

struct SceneAnalysis {
  Segments segments;                     // input segments after corner refinement
  std::vector<Corner> corners;
  std::vector<int> set_e;                // E
  std::vector<Eigen::Vector2d> contour_b;  // B, image polyline from left to right
  Polygon2 free_region;                  // D on the floor, S_F
  std::vector<std::vector<int>> boundary_chains;
  std::vector<std::array<Eigen::Vector2d, 2>> boundary_F;  // boundary edges seen, on the floor in S_F
  std::vector<SceneObject> objects;
  std::vector<SegmentLabel> labels;      // per segment
  bool floor_visible = true;             // false: the image bottom does not see the floor
};

// gray (optional, CV_8UC1) is used to tell the black border band from an object partly outside.
SceneAnalysis AnalyseScene(const Segments& segments, const CameraIntrinsics& K, const Eigen::Isometry3d& X_FC,
                           const SceneOptions& options, const cv::Mat& gray = cv::Mat());

std::vector<LabelledSegment> Labelled(const SceneAnalysis& scene);

}  // namespace guidance::perception
