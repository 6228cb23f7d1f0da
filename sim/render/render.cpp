#include "sim/render/render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

// How it works (docs/renderer.md): every surface is a planar polygon in S_0. Each one is moved into
// the camera frame, clipped at the near plane, projected with the pinhole model of seed 000
// eq. (1) onto a supersampled grid and scan-converted by sample centres. The floor layers (room
// floor, border band, walking area) are painted in that order; the solids go through an
// inverse-depth buffer, so interpenetrating stair blocks and any arrangement of boxes occlude
// exactly. The sample grid is then box-filtered down (area anti-aliasing), blurred, and noise is added.

namespace sim {

namespace {

constexpr int kMaxSupersample = 8;

using Poly2 = std::vector<Eigen::Vector2d>;
using Poly3 = std::vector<Eigen::Vector3d>;

bool IsGray(int g) { return g >= 0 && g <= 255; }
std::uint8_t ToGray(double g) { return static_cast<std::uint8_t>(std::clamp(std::lround(g), 0L, 255L)); }

// SplitMix64 finaliser: decorrelates the left and right noise streams of one seed.
std::uint64_t MixSeed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

Eigen::Vector3d LightDirection(const SceneLook::Light& l) {
  const double az = guidance::DegToRad(l.azimuth_deg), el = guidance::DegToRad(l.elevation_deg);
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

double Irradiance(const SceneLook& look, const Eigen::Vector3d& n_W) {
  double e = look.ambient;
  for (const auto& l : look.lights) e += l.intensity * std::max(0.0, n_W.dot(LightDirection(l)));
  return e;
}

// Calls span(y, x0, x1) for every row y of samples whose centres (x, y), x0 <= x <= x1, lie inside
// the polygon (even-odd rule). Samples exactly on an edge belong to the polygon on their right and
// below, so two faces that share an edge never both cover a sample and never both miss it.
template <class Span>
void ScanPolygon(const Poly2& P, int W, int H, Span&& span) {
  const std::size_t n = P.size();
  if (n < 3) return;
  double ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
  double xmin = ymin, xmax = -ymin;
  for (const auto& p : P) {
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
  }
  if (xmax < 0.0 || xmin > W || ymax < 0.0 || ymin > H) return;
  const int y0 = static_cast<int>(std::ceil(std::max(ymin, 0.0)));
  const int y1 = static_cast<int>(std::ceil(std::min(ymax, static_cast<double>(H)))) - 1;
  static thread_local std::vector<double> xs;
  for (int y = y0; y <= y1 && y < H; ++y) {
    xs.clear();
    const double yc = y;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = P[i];
      const Eigen::Vector2d& b = P[(i + 1) % n];
      if ((a.y() <= yc) != (b.y() <= yc)) xs.push_back(a.x() + (yc - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    }
    std::sort(xs.begin(), xs.end());
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      const double xl = std::max(xs[k], -1.0), xr = std::min(xs[k + 1], static_cast<double>(W));
      const int x0 = std::max(0, static_cast<int>(std::ceil(xl)));
      const int x1 = std::min(W - 1, static_cast<int>(std::ceil(xr)) - 1);
      if (x0 <= x1) span(y, x0, x1);
    }
  }
}

// Sutherland-Hodgman against the plane z_C = near (keeps z_C >= near), so that nothing behind the
// camera is ever projected.
void ClipNear(const Poly3& in, double near, Poly3& out) {
  out.clear();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % n];
    const bool a_in = a.z() >= near, b_in = b.z() >= near;
    if (a_in) out.push_back(a);
    if (a_in != b_in) out.push_back(a + (near - a.z()) / (b.z() - a.z()) * (b - a));
  }
}

// The supersampled target: colour and inverse depth (1/z_C, 0 = empty) of the solids.
struct Target {
  guidance::CameraIntrinsics K;  // intrinsics of the sample grid
  cv::Mat color;                 // CV_8UC1
  cv::Mat inv_depth;             // CV_32FC1
};

// Intrinsics of the s-times finer sample grid. Output pixel i covers u in [i - 1/2, i + 1/2] and
// holds the samples s*i .. s*i + s - 1 at u = (j + 1/2)/s - 1/2, hence U = s*u + (s - 1)/2.
guidance::CameraIntrinsics SampleGrid(const guidance::CameraIntrinsics& K, int s) {
  guidance::CameraIntrinsics G = K;
  G.width = K.width * s;
  G.height = K.height * s;
  G.fx = K.fx * s;
  G.fy = K.fy * s;
  G.cx = K.cx * s + 0.5 * (s - 1);
  G.cy = K.cy * s + 0.5 * (s - 1);
  return G;
}

class Rasterizer {
 public:
  Rasterizer(Target& t, const Eigen::Isometry3d& X_WC, double near)
      : t_(t), X_CW_(X_WC.inverse()), p_WC_(X_WC.translation()), near_(near) {}

  // A polygon on the floor plane, painted over what is there (the floor never hides a solid).
  void PaintFloor(const guidance::Polygon2& poly_W, std::uint8_t gray) {
    poly_C_.clear();
    for (const auto& p : poly_W) poly_C_.push_back(X_CW_ * Eigen::Vector3d(p.x(), p.y(), 0.0));
    if (!ProjectClipped()) return;
    cv::Mat& img = t_.color;
    ScanPolygon(uv_, t_.K.width, t_.K.height, [&](int y, int x0, int x1) {
      std::memset(img.ptr<std::uint8_t>(y) + x0, gray, static_cast<std::size_t>(x1 - x0 + 1));
    });
  }

  // A planar face of a solid with outward normal n_W; only the side facing the camera is kept.
  // Faces are queued and drawn by DrawSolids().
  void AddFace(const Poly3& poly_W, const Eigen::Vector3d& n_W, std::uint8_t gray) {
    if (n_W.dot(p_WC_ - poly_W.front()) <= 0.0) return;  // back face
    poly_C_.clear();
    for (const auto& p : poly_W) poly_C_.push_back(X_CW_ * p);
    if (!ProjectClipped()) return;
    // On the face's plane n.p = d, the point seen at sample (U, V) has 1/z = n.r / d with
    // r = ((U - cx)/fx, (V - cy)/fy, 1): linear in U and V.
    const Eigen::Vector3d n_C = X_CW_.linear() * n_W;
    const double d = n_C.dot(poly_C_.front());
    if (!(d < 0.0)) return;
    const auto& K = t_.K;
    Face f;
    f.uv = uv_;
    f.a = n_C.x() / (K.fx * d);
    f.b = n_C.y() / (K.fy * d);
    f.c = (n_C.z() - n_C.x() * K.cx / K.fx - n_C.y() * K.cy / K.fy) / d;
    f.gray = gray;
    for (const auto& p : uv_) {
      box_min_ = box_min_.cwiseMin(p);
      box_max_ = box_max_.cwiseMax(p);
    }
    faces_.push_back(std::move(f));
  }

  // Draws the queued faces through the inverse-depth buffer, cleared only where they can land.
  void DrawSolids() {
    if (faces_.empty()) return;
    const int W = t_.K.width, H = t_.K.height;
    const int x0 = std::clamp(static_cast<int>(std::floor(box_min_.x())), 0, W - 1);
    const int x1 = std::clamp(static_cast<int>(std::ceil(box_max_.x())), 0, W - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(box_min_.y())), 0, H - 1);
    const int y1 = std::clamp(static_cast<int>(std::ceil(box_max_.y())), 0, H - 1);
    t_.inv_depth(cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1)).setTo(0.0f);
    cv::Mat& img = t_.color;
    cv::Mat& depth = t_.inv_depth;
    for (const Face& f : faces_) {
      ScanPolygon(f.uv, W, H, [&](int y, int xa, int xb) {
        std::uint8_t* c = img.ptr<std::uint8_t>(y);
        float* z = depth.ptr<float>(y);
        const double row = f.b * y + f.c;
        for (int x = xa; x <= xb; ++x) {
          const float iz = static_cast<float>(f.a * x + row);
          if (iz > z[x]) {
            z[x] = iz;
            c[x] = f.gray;
          }
        }
      });
    }
  }

 private:
  // Clips poly_C_ at the near plane and projects it into uv_; false when nothing is left.
  bool ProjectClipped() {
    ClipNear(poly_C_, near_, clipped_);
    if (clipped_.size() < 3) return false;
    uv_.clear();
    for (const auto& p : clipped_) {
      const auto uv = guidance::Project(t_.K, p);  // seed 000 eq. (1)
      if (!uv) return false;                       // cannot happen after clipping at near > 0
      uv_.push_back(*uv);
    }
    return true;
  }

  Target& t_;
  Eigen::Isometry3d X_CW_;
  Eigen::Vector3d p_WC_;
  double near_;
  struct Face {
    Poly2 uv;          // projected outline on the sample grid
    double a, b, c;    // 1/z = a U + b V + c
    std::uint8_t gray;
  };
  Poly3 poly_C_, clipped_;
  Poly2 uv_;
  std::vector<Face> faces_;
  Eigen::Vector2d box_min_ = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d box_max_ = -box_min_;
};

// The black band of the given width just outside the area: one quad per edge plus a mitred
// (square) piece at every convex corner, like tape laid along the boundary. The pieces overlap
// where the boundary turns inward; the walking area is painted over them afterwards.
std::vector<guidance::Polygon2> BorderPieces(const guidance::Polygon2& area, double width) {
  std::vector<guidance::Polygon2> pieces;
  const std::size_t n = area.size();
  if (n < 3 || width <= 0.0) return pieces;
  const double orient = guidance::SignedArea(area) >= 0.0 ? 1.0 : -1.0;
  auto outward = [&](std::size_t i) {  // outward unit normal of edge i -> i+1
    const Eigen::Vector2d e = area[(i + 1) % n] - area[i];
    const double len = e.norm();
    if (len <= 0.0) return Eigen::Vector2d(0.0, 0.0);
    return Eigen::Vector2d(orient * e.y() / len, -orient * e.x() / len);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = area[i];
    const Eigen::Vector2d& b = area[(i + 1) % n];
    const Eigen::Vector2d o = outward(i);
    if (o.isZero()) continue;
    pieces.push_back({a, b, b + width * o, a + width * o});
    // Corner at b between edge i and edge i+1.
    const Eigen::Vector2d o2 = outward((i + 1) % n);
    if (o2.isZero()) continue;
    const Eigen::Vector2d e1 = b - a, e2 = area[(i + 2) % n] - b;
    const double turn = orient * (e1.x() * e2.y() - e1.y() * e2.x());
    if (turn > 0.0) {  // convex corner: fill the wedge up to the mitre point
      const double c = 1.0 + o.dot(o2);
      if (c > 1e-9) pieces.push_back({b, b + width * o, b + width * (o + o2) / c, b + width * o2});
    }
  }
  return pieces;
}

std::string ValidateScene(const SceneGeometry& g) {
  if (g.area.size() < 3) return "area: needs at least 3 vertices";
  for (std::size_t i = 0; i < g.area.size(); ++i)
    if (!g.area[i].allFinite()) return "area[" + std::to_string(i) + "]: must be finite";
  if (!(std::isfinite(g.border_width) && g.border_width >= 0.0)) return "border_width: must be finite and >= 0";
  if (!IsGray(g.floor_gray)) return "floor_gray: must be in [0, 255]";
  if (!IsGray(g.border_gray)) return "border_gray: must be in [0, 255]";
  for (std::size_t i = 0; i < g.boxes.size(); ++i) {
    const Box3& b = g.boxes[i];
    const std::string where = "boxes[" + std::to_string(i) + "] ('" + b.id + "'): ";
    if (!guidance::IsFinite(b.X_WB)) return where + "pose must be finite";
    if (!(b.size.allFinite() && (b.size.array() > 0.0).all())) return where + "size must be finite and > 0";
    if (!IsGray(b.gray)) return where + "gray must be in [0, 255]";
  }
  for (std::size_t i = 0; i < g.cylinders.size(); ++i) {
    const Cylinder3& c = g.cylinders[i];
    const std::string where = "cylinders[" + std::to_string(i) + "] ('" + c.id + "'): ";
    if (!c.base_centre.allFinite()) return where + "base_centre must be finite";
    if (!(std::isfinite(c.radius) && c.radius > 0.0)) return where + "radius must be finite and > 0";
    if (!(std::isfinite(c.height) && c.height > 0.0)) return where + "height must be finite and > 0";
    if (!IsGray(c.gray)) return where + "gray must be in [0, 255]";
  }
  return {};
}

// A usable camera pose: finite, a proper rotation, and the camera above the floor (the renderer
// draws the floor without depth test, which is exact only from above).
bool ValidPose(const Eigen::Isometry3d& X_WC) {
  if (!guidance::IsFinite(X_WC)) return false;
  const Eigen::Matrix3d R = X_WC.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6) return false;
  if (R.determinant() < 0.0) return false;
  return X_WC.translation().z() > 0.0;
}

void CheckInputs(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, int supersample,
                 const SceneLook& look) {
  if (auto e = K.Validate(); !e.empty()) throw std::invalid_argument("render: intrinsics." + e);
  if (supersample < 1 || supersample > kMaxSupersample)
    throw std::invalid_argument("render: supersample: must be in [1, 8]");
  if (auto e = look.Validate(); !e.empty()) throw std::invalid_argument("render: look." + e);
  if (auto e = ValidateScene(scene); !e.empty()) throw std::invalid_argument("render: scene." + e);
}

// The exact s x s box average of the sample grid (area anti-aliasing), rounded to the nearest
// gray: rows are summed first (vectorisable), then each group of s columns.
template <int S>
void BoxDownsample(const cv::Mat& fine, cv::Mat& out) {
  static thread_local std::vector<std::uint16_t> buffer;
  const int W = out.cols, Wf = fine.cols;
  buffer.resize(static_cast<std::size_t>(Wf));
  std::uint16_t* __restrict sums = buffer.data();
  constexpr unsigned kArea = S * S;
  for (int y = 0; y < out.rows; ++y) {
    const std::uint8_t* __restrict r0 = fine.ptr<std::uint8_t>(y * S);
    for (int x = 0; x < Wf; ++x) sums[x] = r0[x];
    for (int k = 1; k < S; ++k) {
      const std::uint8_t* __restrict r = fine.ptr<std::uint8_t>(y * S + k);
      for (int x = 0; x < Wf; ++x) sums[x] = static_cast<std::uint16_t>(sums[x] + r[x]);
    }
    std::uint8_t* __restrict o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < W; ++x) {
      unsigned acc = 0;
      for (int k = 0; k < S; ++k) acc += sums[x * S + k];
      o[x] = static_cast<std::uint8_t>((acc + kArea / 2) / kArea);
    }
  }
}

void Downsample(const cv::Mat& fine, int s, cv::Mat& out) {
  switch (s) {
    case 1: fine.copyTo(out); return;
    case 2: BoxDownsample<2>(fine, out); return;
    case 3: BoxDownsample<3>(fine, out); return;
    case 4: BoxDownsample<4>(fine, out); return;
    case 5: BoxDownsample<5>(fine, out); return;
    case 6: BoxDownsample<6>(fine, out); return;
    case 7: BoxDownsample<7>(fine, out); return;
    default: BoxDownsample<8>(fine, out); return;
  }
}

// Renders into `out` (created at the camera's size if it is not already).
void RenderChecked(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                   int s, const SceneLook& look, cv::Mat& out) {
  static thread_local Target t;
  t.K = SampleGrid(K, s);
  t.color.create(t.K.height, t.K.width, CV_8UC1);
  t.color.setTo(look.wall_gray);
  Rasterizer r(t, X_WC, look.near_plane);

  // Floor layers, far to near in paint order: room floor, border band, walking area.
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const auto& p : scene.area) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const double m = look.room_margin + scene.border_width;
  r.PaintFloor({{xmin - m, ymin - m}, {xmax + m, ymin - m}, {xmax + m, ymax + m}, {xmin - m, ymax + m}},
               ToGray(look.room_floor_gray));
  const std::uint8_t border = ToGray(scene.border_gray);
  for (const auto& piece : BorderPieces(scene.area, scene.border_width)) r.PaintFloor(piece, border);
  r.PaintFloor(scene.area, ToGray(scene.floor_gray));

  // Solids through the inverse-depth buffer.
  t.inv_depth.create(t.K.height, t.K.width, CV_32FC1);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Poly3 face;
  for (const Box3& b : scene.boxes) {
    const Eigen::Matrix3d R = b.X_WB.linear();
    const Eigen::Vector3d c = b.X_WB.translation(), h = 0.5 * b.size;
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (double sign : {-1.0, 1.0}) {
        const Eigen::Vector3d n = sign * R.col(axis);
        const Eigen::Vector3d fc = c + sign * h[axis] * R.col(axis);
        const Eigen::Vector3d du = h[u] * R.col(u), dv = h[v] * R.col(v);
        face = {fc - du - dv, fc + du - dv, fc + du + dv, fc - du + dv};
        r.AddFace(face, n, static_cast<std::uint8_t>(ShadeGray(look, b.gray, n)));
      }
    }
  }
  const int nseg = look.cylinder_segments;
  for (const Cylinder3& cy : scene.cylinders) {
    Poly3 top;
    for (int i = 0; i < nseg; ++i) {
      const double a0 = 2.0 * guidance::kPi * i / nseg, a1 = 2.0 * guidance::kPi * (i + 1) / nseg;
      const Eigen::Vector3d r0(std::cos(a0), std::sin(a0), 0.0), r1(std::cos(a1), std::sin(a1), 0.0);
      const Eigen::Vector3d b0 = cy.base_centre + cy.radius * r0, b1 = cy.base_centre + cy.radius * r1;
      const Eigen::Vector3d lift = cy.height * up;
      const Eigen::Vector3d n = (r0 + r1).normalized();
      face = {b0, b1, b1 + lift, b0 + lift};
      r.AddFace(face, n, static_cast<std::uint8_t>(ShadeGray(look, cy.gray, n)));
      top.push_back(b0 + lift);
    }
    r.AddFace(top, up, static_cast<std::uint8_t>(ShadeGray(look, cy.gray, up)));
  }

  r.DrawSolids();

  out.create(K.height, K.width, CV_8UC1);
  Downsample(t.color, s, out);
}

// Standard normal quantiles at the midpoints of 2^16 equal-probability bins: drawing a uniform
// 16-bit index gives a Gaussian sample (tails cut at 4.3 sigma), four per 64-bit random number.
// Several times faster than cv::RNG's Gaussian, and fully determined by the seed.
constexpr int kNoiseBits = 16;

double NormalQuantile(double p) {
  // Acklam's rational approximation, then one Halley step on erfc: about 1e-15 relative.
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p > 1 - 0.02425) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * guidance::kPi) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

const std::vector<double>& NormalTable() {
  static const std::vector<double> table = [] {
    std::vector<double> t(std::size_t{1} << kNoiseBits);
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = NormalQuantile((i + 0.5) / static_cast<double>(t.size()));
    return t;
  }();
  return table;
}

// Adds rounded Gaussian noise of `sigma` gray levels, saturating at 0 and 255.
void AddGaussianNoise(cv::Mat& img, double sigma, std::uint64_t seed) {
  static thread_local std::vector<std::int16_t> steps;  // sigma * quantile, rounded
  static thread_local double steps_sigma = -1.0;
  if (steps_sigma != sigma) {
    const auto& q = NormalTable();
    steps.resize(q.size());
    for (std::size_t i = 0; i < q.size(); ++i)
      steps[i] = static_cast<std::int16_t>(std::clamp(std::lround(sigma * q[i]), -512L, 512L));
    steps_sigma = sigma;
  }
  std::uint64_t state = seed;
  const std::int16_t* step = steps.data();
  for (int y = 0; y < img.rows; ++y) {
    std::uint8_t* p = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; x += 4) {
      std::uint64_t r = MixSeed(state++);
      for (int k = 0; k < 4 && x + k < img.cols; ++k, r >>= kNoiseBits) {
        const int v = p[x + k] + step[r & 0xffff];
        p[x + k] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
      }
    }
  }
}

// Blur, then sensor noise (seed 000 section 5: blur from vibration; the camera adds noise after
// the optics). `out` is a fresh image for the caller.
void Degrade(const cv::Mat& img, const RenderOptions& o, std::uint64_t stream_seed, cv::Mat& out) {
  const double sigma = std::hypot(o.blur_sigma, o.extra_blur);
  if (sigma > 0.0) {
    cv::GaussianBlur(img, out, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  } else {
    img.copyTo(out);
  }
  if (o.image_sigma > 0.0) AddGaussianNoise(out, o.image_sigma, stream_seed);
}

}  // namespace

std::string SceneLook::Validate() const {
  if (!(std::isfinite(ambient) && ambient >= 0.0)) return "ambient: must be finite and >= 0";
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    const std::string where = "lights[" + std::to_string(i) + "].";
    if (!std::isfinite(l.azimuth_deg)) return where + "azimuth_deg: must be finite";
    if (!(l.elevation_deg > 0.0 && l.elevation_deg <= 90.0)) return where + "elevation_deg: must be in (0, 90]";
    if (!(std::isfinite(l.intensity) && l.intensity >= 0.0)) return where + "intensity: must be finite and >= 0";
  }
  if (!(Irradiance(*this, Eigen::Vector3d::UnitZ()) > 0.0)) return "ambient: the scene is dark (no light from above)";
  if (!IsGray(room_floor_gray)) return "room_floor_gray: must be in [0, 255]";
  if (!IsGray(wall_gray)) return "wall_gray: must be in [0, 255]";
  if (!(std::isfinite(room_margin) && room_margin >= 0.0)) return "room_margin: must be finite and >= 0";
  if (!(std::isfinite(near_plane) && near_plane > 0.0)) return "near_plane: must be finite and > 0";
  if (cylinder_segments < 8 || cylinder_segments > 1024) return "cylinder_segments: must be in [8, 1024]";
  return {};
}

std::string RenderOptions::Validate() const {
  if (!(std::isfinite(image_sigma) && image_sigma >= 0.0)) return "image_sigma: must be finite and >= 0";
  if (!(std::isfinite(blur_sigma) && blur_sigma >= 0.0 && blur_sigma <= 20.0)) return "blur_sigma: must be in [0, 20]";
  if (!(std::isfinite(extra_blur) && extra_blur >= 0.0 && extra_blur <= 20.0)) return "extra_blur: must be in [0, 20]";
  if (supersample < 1 || supersample > kMaxSupersample) return "supersample: must be in [1, 8]";
  if (auto e = look.Validate(); !e.empty()) return "look." + e;
  return {};
}

int ShadeGray(const SceneLook& look, int gray, const Eigen::Vector3d& n_W) {
  const double ratio = Irradiance(look, n_W.normalized()) / Irradiance(look, Eigen::Vector3d::UnitZ());
  return ToGray(gray * ratio);
}

cv::Mat RenderView(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                   int supersample, const SceneLook& look) {
  CheckInputs(scene, K, supersample, look);
  if (!ValidPose(X_WC)) return {};
  cv::Mat out;
  RenderChecked(scene, K, X_WC, supersample, look, out);
  return out;
}

cv::Mat RenderView(const SceneGeometry& scene, const guidance::CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                   int supersample) {
  return RenderView(scene, K, X_WC, supersample, SceneLook{});
}

StereoImages RenderStereo(const SceneGeometry& scene, const guidance::StereoCamera& camera,
                          const Eigen::Isometry3d& X_WC, const RenderOptions& options, std::uint64_t seed) {
  if (auto e = options.Validate(); !e.empty()) throw std::invalid_argument("render: options." + e);
  if (!(std::isfinite(camera.baseline) && camera.baseline >= 0.0))
    throw std::invalid_argument("render: camera.baseline: must be finite and >= 0");
  CheckInputs(scene, camera.intrinsics, options.supersample, options.look);
  StereoImages out;
  if (!ValidPose(X_WC)) return out;
  const Eigen::Isometry3d X_WR = X_WC * Eigen::Translation3d(camera.baseline, 0.0, 0.0);
  static thread_local cv::Mat sharp;
  RenderChecked(scene, camera.intrinsics, X_WC, options.supersample, options.look, sharp);
  Degrade(sharp, options, MixSeed(MixSeed(seed)), out.left);
  RenderChecked(scene, camera.intrinsics, X_WR, options.supersample, options.look, sharp);
  Degrade(sharp, options, MixSeed(MixSeed(seed) + 1), out.right);
  return out;
}

}  // namespace sim
