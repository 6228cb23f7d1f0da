#pragma once
// Sub-pixel gray level of an 8-bit image for the stages' 1D profiles (tracking, faint edges, blur).
#include <opencv2/core.hpp>

#include <algorithm>

namespace guidance::perception {

// Bilinear interpolation at (x, y), px; a point outside the image takes its nearest border value.
inline double Bilinear(const cv::Mat& gray, double x, double y) {
  x = std::clamp(x, 0.0, gray.cols - 1.001);
  y = std::clamp(y, 0.0, gray.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const uchar* r0 = gray.ptr<uchar>(y0);
  const uchar* r1 = gray.ptr<uchar>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

}  // namespace guidance::perception
