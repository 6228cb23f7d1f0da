// The corners of a rendered box, found in the image by image processing alone (face regions,
// sub-pixel edge crossings, least-squares lines, line intersections), against guidance::Project of
// the true 3D corners. Acceptance: within 0.5 px.
#include "sim/render/render.h"
#include "tests/sim/render/scenes.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <map>
#include <optional>

namespace sim {
namespace {

double Bilinear(const cv::Mat& img, const Eigen::Vector2d& p) {
  const double x = std::clamp(p.x(), 0.0, img.cols - 1.001), y = std::clamp(p.y(), 0.0, img.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int yy, int xx) { return static_cast<double>(img.at<std::uint8_t>(yy, xx)); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) + fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

// Gray levels that cover large uniform regions (the faces and the floor).
std::vector<int> UniformLevels(const cv::Mat& img, int min_pixels) {
  std::array<int, 256> hist{};
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) ++hist[img.at<std::uint8_t>(y, x)];
  std::vector<int> levels;
  for (int g = 0; g < 256; ++g)
    if (hist[g] >= min_pixels) levels.push_back(g);
  return levels;
}

struct Line {  // n . p = c, |n| = 1
  Eigen::Vector2d n;
  double c;
};

Eigen::Vector2d Intersect(const Line& a, const Line& b) {
  Eigen::Matrix2d M;
  M << a.n.transpose(), b.n.transpose();
  return M.colPivHouseholderQr().solve(Eigen::Vector2d(a.c, b.c));
}

// The corners of the uniform region of gray `level`: a quadrilateral from its contour, each side
// refined by the half-way crossings between the face's gray and the gray beyond the edge, sampled
// along the side's normal, then fitted with a least-squares line.
std::vector<Eigen::Vector2d> FaceCorners(const cv::Mat& img, int level) {
  cv::Mat mask = img == level;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) return {};
  const auto& c = *std::max_element(contours.begin(), contours.end(), [](const auto& a, const auto& b) {
    return cv::contourArea(a) < cv::contourArea(b);
  });
  if (cv::contourArea(c) < 400.0) return {};
  std::vector<cv::Point> hull, quad;
  cv::convexHull(c, hull);
  for (double eps = 2.0; eps <= 12.0 && quad.size() != 4; eps += 1.0) cv::approxPolyDP(hull, quad, eps, true);
  if (quad.size() != 4) return {};
  Eigen::Vector2d centre(0, 0);
  for (const auto& q : quad) centre += Eigen::Vector2d(q.x, q.y) / 4.0;

  // Faces seen at a grazing angle are too thin for clean edge profiles: left out.
  std::vector<cv::Point> quad_hull;
  cv::convexHull(quad, quad_hull);
  double longest = 0.0;
  for (int i = 0; i < 4; ++i) longest = std::max(longest, cv::norm(quad[(i + 1) % 4] - quad[i]));
  if (quad_hull.size() != 4 || cv::contourArea(quad) / longest < 20.0) return {};
  std::vector<Line> lines;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a(quad[i].x, quad[i].y), b(quad[(i + 1) % 4].x, quad[(i + 1) % 4].y);
    const Eigen::Vector2d d = (b - a).normalized();
    Eigen::Vector2d n(d.y(), -d.x());
    if (n.dot(0.5 * (a + b) - centre) < 0) n = -n;
    std::vector<cv::Point2f> pts;
    const double len = (b - a).norm();
    constexpr double kStep = 0.05;
    // First crossing of `half` going outward along n, after the profile has been on the face;
    // the ramp from the face to the crossing must be short and monotone (no third region between).
    auto crossing = [&](const Eigen::Vector2d& q, double half) -> std::optional<double> {
      std::optional<double> last_on_face;
      const double dir = half > level ? 1.0 : -1.0;
      double prev = 0.0;
      for (double s = -10.0; s <= 8.0; s += kStep) {
        const double cur = Bilinear(img, q + s * n);
        if (std::abs(cur - level) < 0.5) {
          last_on_face = s;
        } else if (last_on_face) {
          if ((cur - prev) * dir < -1e-9) return std::nullopt;
          if ((prev - half) * (cur - half) <= 0.0 && prev != cur) {
            const double x = s - kStep + kStep * (half - prev) / (cur - prev);
            if (x - *last_on_face > 3.0) return std::nullopt;
            return x;
          }
        }
        prev = cur;
      }
      return std::nullopt;
    };
    // Edge points by the area method: across the edge, along the pixel row (or column) nearest
    // to the edge's normal, the coverage (v - outer) / (level - outer) summed over the ramp is
    // the length of the row that lies on the face. Exact for area-sampled edges and unchanged by
    // a blur, unlike a threshold crossing.
    const bool along_rows = std::abs(n.x()) >= std::abs(n.y());
    const int sgn = along_rows ? (n.x() > 0 ? 1 : -1) : (n.y() > 0 ? 1 : -1);
    std::map<int, bool> done;
    for (double t = 0.15 * len; t <= 0.85 * len; t += 0.5) {
      const Eigen::Vector2d q = a + t * d;
      double outer = Bilinear(img, q + 6.0 * n);
      if (std::abs(outer - level) < 8.0) continue;  // nothing distinct beyond this edge here
      auto s0 = crossing(q, 0.5 * (level + outer));
      if (!s0) continue;
      const Eigen::Vector2d e = q + *s0 * n;  // rough edge point
      const int line_index = static_cast<int>(std::lround(along_rows ? e.y() : e.x()));
      if (done[line_index]) continue;
      done[line_index] = true;
      // Where the edge crosses this row (column), from the rough point and the side's direction.
      const double across = along_rows ? e.x() + (line_index - e.y()) * d.x() / d.y()
                                       : e.y() + (line_index - e.x()) * d.y() / d.x();
      auto pixel = [&](int k) {
        const int x = along_rows ? k : line_index, y = along_rows ? line_index : k;
        if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) return -1000.0;
        return static_cast<double>(img.at<std::uint8_t>(y, x));
      };
      const int first = static_cast<int>(std::lround(across)) - 5 * sgn;
      const int last = static_cast<int>(std::lround(across)) + 5 * sgn;
      outer = pixel(last);
      if (std::abs(pixel(first) - level) > 0.5 || std::abs(outer - level) < 8.0) continue;
      if (std::abs(pixel(last - sgn) - outer) > 0.5) continue;  // the ramp has not ended: another edge
      double inside = 0.0;
      bool monotone = true;
      for (int k = first; k != last + sgn; k += sgn) {
        inside += (pixel(k) - outer) / (level - outer);
        if (k != first && (pixel(k) - pixel(k - sgn)) * (outer - level) < -1e-9) monotone = false;
      }
      if (!monotone) continue;
      const double edge = first - 0.5 * sgn + sgn * inside;
      const Eigen::Vector2d p = along_rows ? Eigen::Vector2d(edge, line_index) : Eigen::Vector2d(line_index, edge);
      pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    }
    if (pts.size() < 10) return {};
    cv::Vec4f l;
    cv::fitLine(pts, l, cv::DIST_L2, 0, 1e-6, 1e-6);
    const Eigen::Vector2d ln(-l[1], l[0]);
    lines.push_back({ln, ln.dot(Eigen::Vector2d(l[2], l[3]))});
  }
  std::vector<Eigen::Vector2d> corners;
  for (int i = 0; i < 4; ++i) corners.push_back(Intersect(lines[(i + 3) % 4], lines[i]));
  return corners;
}

struct Result {
  double max_error = 0.0;
  int corners = 0;        // detected face corners matched
  int distinct_true = 0;  // distinct true corners they matched
};

Result CheckBoxCorners(const cv::Mat& img, const Box3& box, const guidance::CameraIntrinsics& K,
                       const Eigen::Isometry3d& X_WC, int floor_gray) {
  std::vector<Eigen::Vector2d> truth;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_B(((i & 1) ? 0.5 : -0.5) * box.size.x(), ((i & 2) ? 0.5 : -0.5) * box.size.y(),
                              ((i & 4) ? 0.5 : -0.5) * box.size.z());
    const auto uv = guidance::Project(K, X_WC.inverse() * (box.X_WB * p_B));
    EXPECT_TRUE(uv.has_value());
    truth.push_back(uv.value_or(Eigen::Vector2d(-1e9, -1e9)));
  }
  Result r;
  std::map<int, bool> hit;
  for (int level : UniformLevels(img, 800)) {
    if (level == floor_gray) continue;
    for (const auto& c : FaceCorners(img, level)) {
      int best = 0;
      for (int i = 1; i < 8; ++i)
        if ((truth[i] - c).norm() < (truth[best] - c).norm()) best = i;
      r.max_error = std::max(r.max_error, (truth[best] - c).norm());
      ++r.corners;
      hit[best] = true;
    }
  }
  r.distinct_true = static_cast<int>(hit.size());
  return r;
}

struct Case {
  double box_yaw_deg, view_azimuth_deg, distance, height;
};

const Case kCases[] = {
    {10.0, 0.0, 2.2, 1.7},  {0.0, 25.0, 2.0, 1.5},  {30.0, -35.0, 2.5, 1.6},
    {-20.0, 50.0, 1.8, 1.2}, {75.0, 160.0, 2.4, 1.7}, {45.0, -110.0, 2.0, 1.4},
};

class Projection : public ::testing::TestWithParam<int> {};

TEST_P(Projection, BoxCornersLandWithinHalfAPixel) {
  const int supersample = GetParam();
  const auto K = guidance::CameraIntrinsics::FromFov(640, 480, guidance::DegToRad(55), guidance::DegToRad(42));
  double worst = 0.0;
  for (const Case& c : kCases) {
    SceneGeometry g = test::BigFloor();
    g.boxes.push_back(test::MakeBox("box", 0.3, -0.2, guidance::DegToRad(c.box_yaw_deg), {0.5, 0.4, 0.45}, 110));
    const double az = guidance::DegToRad(c.view_azimuth_deg);
    const Eigen::Vector3d eye(0.3 - c.distance * std::cos(az), -0.2 - c.distance * std::sin(az), c.height);
    const Eigen::Isometry3d X_WC = test::LookAt(eye, Eigen::Vector3d(0.3, -0.2, 0.2));

    // Noise-free view with and without the default blur, left and right camera of the pair.
    const cv::Mat sharp = RenderView(g, K, X_WC, supersample);
    ASSERT_FALSE(sharp.empty());
    const Result a = CheckBoxCorners(sharp, g.boxes[0], K, X_WC, g.floor_gray);

    RenderOptions o;
    o.image_sigma = 0.0;
    o.supersample = supersample;
    const guidance::StereoCamera cam{K, 0.24};
    const StereoImages st = RenderStereo(g, cam, X_WC, o, 7);
    const Eigen::Isometry3d X_WR = X_WC * Eigen::Translation3d(0.24, 0.0, 0.0);
    const Result b = CheckBoxCorners(st.right, g.boxes[0], K, X_WR, g.floor_gray);

    for (const Result& r : {a, b}) {
      // Two or three faces in view: at least 6 distinct corners, each found on two or three faces.
      EXPECT_GE(r.distinct_true, 6) << "yaw " << c.box_yaw_deg << " azimuth " << c.view_azimuth_deg;
      EXPECT_GE(r.corners, 8);
      EXPECT_LT(r.max_error, 0.5) << "yaw " << c.box_yaw_deg << " azimuth " << c.view_azimuth_deg;
      worst = std::max(worst, r.max_error);
    }
  }
  if (supersample >= 8) {
    EXPECT_LT(worst, 0.2);
  }
  std::cout << "supersample " << supersample << ": worst corner error " << worst << " px\n";
  RecordProperty("worst_corner_error_px", std::to_string(worst));
}

// The default factor and finer ones; the error shrinks with the factor (the detector itself is
// good to about 0.05 px), so the finest must do clearly better than the bound.
INSTANTIATE_TEST_SUITE_P(Supersample, Projection, ::testing::Values(RenderOptions{}.supersample, 4, 8));

}  // namespace
}  // namespace sim

namespace sim {
namespace {

// Without supersampling every pixel shows the box exactly when its centre (u, v) lies inside the
// projected silhouette (the convex hull of the projected corners): the half-pixel convention.
TEST(Projection, PixelCentresDecideCoverageWithoutSupersampling) {
  const auto K = guidance::CameraIntrinsics::FromFov(640, 480, guidance::DegToRad(55), guidance::DegToRad(42));
  for (const Case& c : kCases) {
    SceneGeometry g = test::BigFloor();
    g.boxes.push_back(test::MakeBox("box", 0.3, -0.2, guidance::DegToRad(c.box_yaw_deg), {0.5, 0.4, 0.45}, 110));
    const double az = guidance::DegToRad(c.view_azimuth_deg);
    const Eigen::Vector3d eye(0.3 - c.distance * std::cos(az), -0.2 - c.distance * std::sin(az), c.height);
    for (const Eigen::Isometry3d& X_WC : {test::LookAt(eye, Eigen::Vector3d(0.3, -0.2, 0.2)),
                                          test::LookAt(eye, Eigen::Vector3d(0.3, -0.2, 0.2)) *
                                              Eigen::Translation3d(0.24, 0, 0)}) {
      const cv::Mat img = RenderView(g, K, X_WC, 1);
      std::vector<cv::Point2f> uv;
      for (int i = 0; i < 8; ++i) {
        const Box3& b = g.boxes[0];
        const Eigen::Vector3d p_B(((i & 1) ? 0.5 : -0.5) * b.size.x(), ((i & 2) ? 0.5 : -0.5) * b.size.y(),
                                  ((i & 4) ? 0.5 : -0.5) * b.size.z());
        const auto p = guidance::Project(K, X_WC.inverse() * (b.X_WB * p_B)).value();
        uv.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      }
      std::vector<cv::Point2f> hullf;
      cv::convexHull(uv, hullf);
      // Only pixels near the silhouette can be anything but floor: check that, then look closely there.
      const cv::Rect near = (cv::boundingRect(hullf) + cv::Size(4, 4) - cv::Point(2, 2)) & cv::Rect(0, 0, img.cols, img.rows);
      EXPECT_EQ(cv::countNonZero(img != g.floor_gray), cv::countNonZero(img(near) != g.floor_gray));
      int wrong = 0, inside = 0;
      for (int y = near.y; y < near.br().y; ++y)
        for (int x = near.x; x < near.br().x; ++x) {
          const double d = cv::pointPolygonTest(hullf, cv::Point2f(static_cast<float>(x), static_cast<float>(y)), true);
          if (std::abs(d) < 1e-3) continue;  // on the edge itself
          const bool box = img.at<std::uint8_t>(y, x) != g.floor_gray;
          inside += d > 0;
          wrong += box != (d > 0);
        }
      // Each face that looks at the camera shows its own shade exactly inside its projection.
      const Box3& b = g.boxes[0];
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) {
          const Eigen::Vector3d n_W = sign * b.X_WB.linear().col(axis);
          const Eigen::Vector3d centre_W = b.X_WB * Eigen::Vector3d(sign * 0.5 * b.size.cwiseProduct(Eigen::Vector3d::Unit(axis)));
          if (n_W.dot(X_WC.translation() - centre_W) <= 0) continue;
          std::vector<cv::Point2f> fuv, face;
          for (int i = 0; i < 8; ++i)
            if (((i >> axis) & 1) == (sign > 0 ? 1 : 0)) fuv.push_back(uv[i]);
          cv::convexHull(fuv, face);
          const int shade = ShadeGray(SceneLook{}, b.gray, n_W);
          int face_wrong = 0, face_inside = 0;
          for (int y = near.y; y < near.br().y; ++y)
            for (int x = near.x; x < near.br().x; ++x) {
              const double d = cv::pointPolygonTest(face, cv::Point2f(static_cast<float>(x), static_cast<float>(y)), true);
              if (d < 1e-3) continue;
              ++face_inside;
              face_wrong += img.at<std::uint8_t>(y, x) != shade;
            }
          EXPECT_EQ(face_wrong, 0) << "face " << axis << " " << sign << " of " << face_inside << " yaw " << c.box_yaw_deg
                                   << " azimuth " << c.view_azimuth_deg;
        }
      EXPECT_GT(inside, 5000);
      EXPECT_EQ(wrong, 0) << "yaw " << c.box_yaw_deg << " azimuth " << c.view_azimuth_deg;
    }
  }
}

}  // namespace
}  // namespace sim
