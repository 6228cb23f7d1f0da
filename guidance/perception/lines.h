#pragma once
// Straight line segments from one grayscale image (seed 000 section 3): Canny edges, edge contours,
// split-and-merge into collinear point sets (seed 000 ref. [12]) and a least-squares refit of each
// set's sub-pixel edge points.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace guidance::perception {

struct LineOptions {
  double canny_low = 20.0;        // L2 Sobel magnitude (3x3 kernel, x8 gray/px), hysteresis low threshold
  double canny_high = 50.0;      // hysteresis high threshold
  double split_tolerance_px = 0.9;  // max distance of a contour point from its segment's chord
  int min_points = 8;             // fewer edge points: no segment
  double min_length_px = 8.0;     // shorter segments are dropped
  double merge_angle_rad = 0.035; // collinear merge: max angle between the two lines
  double merge_offset_px = 0.9;   // collinear merge: max distance of each endpoint from the other line
  double merge_gap_px = 10.0;     // collinear merge: max gap between the two segments along the line
  double merge_rms_px = 0.45;     // collinear merge: the merged fit's residual must stay below this
  bool subpixel = true;           // parabolic fit of the gradient magnitude across the edge
  std::string Validate() const;
};

// Sums that define a least-squares line fit; adding two gives the fit of the union of their points.
struct LineMoments {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  void Add(const Eigen::Vector2d& p);
  void Add(const LineMoments& m);
  Eigen::Vector2d Centroid() const { return {sx / n, sy / n}; }
  // Unit direction of the best-fit line and the RMS distance of the points from it.
  Eigen::Vector2d Direction(double* rms = nullptr) const;
};

struct Segment {
  Eigen::Vector2d a, b;  // pixels, endpoints on the fitted line
  double rms = 0.0;      // px, RMS distance of the edge points from the line
  LineMoments moments;
  double Length() const { return (b - a).norm(); }
  Eigen::Vector2d Dir() const { return (b - a).normalized(); }
  // The endpoint higher in the image (smaller v) and the lower one.
  const Eigen::Vector2d& Upper() const { return a.y() < b.y() ? a : b; }
  const Eigen::Vector2d& Lower() const { return a.y() < b.y() ? b : a; }
  // Homogeneous image line l with l . [u v 1] = 0 and (l0, l1) a unit normal.
  Eigen::Vector3d Line() const;
  double DistanceToLine(const Eigen::Vector2d& p) const;
};
using Segments = std::vector<Segment>;

Segments ExtractLines(const cv::Mat& gray, const LineOptions& options);

// Edge points of one connected Canny contour, sub-pixel when asked (exposed for the blur estimate).
struct EdgeContour {
  std::vector<Eigen::Vector2d> points;
};
std::vector<EdgeContour> ExtractContours(const cv::Mat& gray, const LineOptions& options, cv::Mat* dx = nullptr,
                                         cv::Mat* dy = nullptr);
// Split-and-merge of contours into segments.
Segments SegmentContours(const std::vector<EdgeContour>& contours, const LineOptions& options);

}  // namespace guidance::perception

namespace guidance::perception {

// A corner: two segments whose endpoints meet (within a tolerance) at a clear angle. Both endpoints
// are moved onto the intersection of the two fitted lines (sub-pixel corner).
struct Corner {
  Eigen::Vector2d p;
  int seg_a = -1, end_a = 0;  // end 0 = a, 1 = b
  int seg_b = -1, end_b = 0;
};

struct CornerOptions {
  double max_gap_px = 6.0;        // endpoints this close may form a corner
  double min_angle_rad = 0.35;    // lines closer to parallel than this never form a corner
  std::string Validate() const;
};

std::vector<Corner> RefineCorners(Segments& segments, const CornerOptions& options);

}  // namespace guidance::perception
