#include "guidance/perception/stereo.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace guidance::perception {

std::string StereoOptions::Validate() const {
  if (!(min_dv_px > 0)) return "min_dv_px: must be > 0";
  if (!(max_angle_rad > 0 && max_angle_rad < 0.5)) return "max_angle_rad: must be in (0, 0.5)";
  if (!(min_overlap > 0 && min_overlap <= 1)) return "min_overlap: must be in (0, 1]";
  if (!(max_disparity_px > 0)) return "max_disparity_px: must be > 0";
  if (!(disparity_window > 0 && disparity_window < 1)) return "disparity_window: must be in (0, 1)";
  if (!(disparity_sigma_px > 0)) return "disparity_sigma_px: must be > 0";
  if (min_points < 1) return "min_points: must be >= 1";
  if (!(side_gray_px > 0) || !(max_side_gray_diff > 0)) return "side_gray_px, max_side_gray_diff: must be > 0";
  if (!(max_line_offset_px > 0)) return "max_line_offset_px: must be > 0";
  return {};
}

namespace {
double UAt(const Segment& s, double v) {
  const double t = (v - s.a.y()) / (s.b.y() - s.a.y());
  return s.a.x() + t * (s.b.x() - s.a.x());
}
// Mean grays at +-offset px across a segment (left of its direction, right of it), over its middle.
Eigen::Vector2d SideGrays(const cv::Mat& g, const Segment& s, double offset) {
  const Eigen::Vector2d d = s.Dir(), n(-d.y(), d.x());
  Eigen::Vector2d sum(0, 0);
  int cnt = 0;
  for (int k = 2; k <= 8; ++k) {
    const Eigen::Vector2d p = s.a + (s.b - s.a) * (k / 10.0);
    const Eigen::Vector2d q0 = p + offset * n, q1 = p - offset * n;
    const int x0 = static_cast<int>(std::lround(q0.x())), y0 = static_cast<int>(std::lround(q0.y()));
    const int x1 = static_cast<int>(std::lround(q1.x())), y1 = static_cast<int>(std::lround(q1.y()));
    if (x0 < 0 || y0 < 0 || x1 < 0 || y1 < 0 || x0 >= g.cols || x1 >= g.cols || y0 >= g.rows || y1 >= g.rows) continue;
    sum += Eigen::Vector2d(g.at<uchar>(y0, x0), g.at<uchar>(y1, x1));
    ++cnt;
  }
  return cnt ? Eigen::Vector2d(sum / cnt) : Eigen::Vector2d(-1e3, -1e3);
}
}  // namespace

std::optional<ChainHeight> HangingChainHeight(const SceneObject& so, const Segments& left, const Segments& right,
                                              const cv::Mat& lg, const cv::Mat& rg, const StereoCamera& cam,
                                              const Eigen::Isometry3d& X_FC, const StereoOptions& o) {
  if (const std::string e = o.Validate(); !e.empty()) throw std::invalid_argument("StereoOptions." + e);
  if (lg.empty() || rg.empty() || lg.type() != CV_8UC1 || rg.type() != CV_8UC1) return std::nullopt;
  const View view(cam.intrinsics, X_FC);
  const Eigen::Isometry3d X_CF = X_FC.inverse();
  const double fb = cam.intrinsics.fx * cam.baseline;
  const double sin_max = std::sin(o.max_angle_rad);
  // A pixel's point on the floor is the farthest the chain can be: the least disparity it may have.
  auto least_disparity = [&](const Eigen::Vector2d& m) -> std::optional<double> {
    const auto floor = view.OnFloor(m);
    if (!floor) return std::nullopt;
    const double z_floor = (X_CF * *floor).z();
    if (!(z_floor > 0)) return std::nullopt;
    return fb / z_floor * (1.0 - o.disparity_window);
  };
  // A stereo height of the chain at pixel m with depth Z, weighted by its error along the ray
  // (dz/dZ times sigma_Z = Z^2 / (f b) sigma_d).
  std::vector<double> zs;
  double info = 0;
  auto add = [&](const Eigen::Vector2d& m, double Z) {
    const Eigen::Vector3d ray_C = PixelRay(cam.intrinsics, m);
    zs.push_back((X_FC * (ray_C * (Z / ray_C.z()))).z());
    const double dz = std::abs(view.Ray(m).z() / ray_C.z()) * Z * Z / fb * o.disparity_sigma_px;
    info += 1.0 / std::max(dz * dz, 1e-12);
  };
  for (int j : so.hanging) {
    if (j < 0 || j >= static_cast<int>(left.size())) continue;
    const Segment& L = left[j];
    const double v0 = std::min(L.a.y(), L.b.y()), v1 = std::max(L.a.y(), L.b.y());
    if (v1 - v0 < o.min_dv_px) continue;
    const Eigen::Vector2d& upper = L.Upper();
    const auto d_min = least_disparity(upper);
    if (!d_min) continue;
    // Edges are oriented alike in both images only when both run the same way.
    Segment Lu = L;
    if (Lu.a.y() > Lu.b.y()) std::swap(Lu.a, Lu.b);
    const Eigen::Vector2d gl = SideGrays(lg, Lu, o.side_gray_px);
    int best = -1;
    double best_cost = 1e18;
    for (size_t k = 0; k < right.size(); ++k) {
      Segment R = right[k];
      if (std::abs(R.b.y() - R.a.y()) < 1.0) continue;
      if (R.a.y() > R.b.y()) std::swap(R.a, R.b);
      // Both cameras share one orientation, so the right image's verticals run toward the same
      // vanishing point: a vertical there, not a line parallel to the left one.
      if (SinAngle(R.Dir(), view.ImageDirection(Eigen::Vector3d::UnitZ(), 0.5 * (R.a + R.b))) > sin_max) continue;
      const double r0 = std::max(v0, R.a.y()), r1 = std::min(v1, R.b.y());
      if (r1 - r0 < o.min_overlap * (v1 - v0)) continue;
      const double vm = 0.5 * (r0 + r1), disp = UAt(Lu, vm) - UAt(R, vm);
      if (!(disp > *d_min && disp < o.max_disparity_px)) continue;
      const Eigen::Vector2d gr = SideGrays(rg, R, o.side_gray_px);
      const double cost = (gl - gr).cwiseAbs().maxCoeff();
      if (cost > o.max_side_gray_diff) continue;
      if (cost < best_cost) best_cost = cost, best = static_cast<int>(k);
    }
    if (best < 0) continue;
    Segment R = right[best];
    if (R.a.y() > R.b.y()) std::swap(R.a, R.b);
    const double disp = upper.x() - UAt(R, upper.y());
    if (disp > 0) add(upper, fb / disp);  // the chain's point: the upper end's ray at the stereo depth
  }
  // The chain's own segments that run down the image: horizontal lines at one height z.
  for (int i : so.base) {
    if (i < 0 || i >= static_cast<int>(left.size())) continue;
    Segment L = left[i];
    if (L.a.y() > L.b.y()) std::swap(L.a, L.b);
    if (L.b.y() - L.a.y() < o.min_dv_px) continue;
    const Eigen::Vector2d mid = 0.5 * (L.a + L.b);
    const auto d_min = least_disparity(mid);
    if (!d_min) continue;
    const Eigen::Vector2d gl = SideGrays(lg, L, o.side_gray_px);
    const Eigen::Vector3d ray_C = PixelRay(cam.intrinsics, mid);
    double best_res = 1e18, best_Z = 0;
    for (const Segment& r : right) {
      Segment R = r;
      if (R.a.y() > R.b.y()) std::swap(R.a, R.b);
      if (R.b.y() - R.a.y() < 1.0 || mid.y() < R.a.y() || mid.y() > R.b.y()) continue;
      const double disp = mid.x() - UAt(R, mid.y());
      if (!(disp > *d_min && disp < o.max_disparity_px)) continue;
      const double Z = fb / disp;
      const double z = (X_FC * (ray_C * (Z / ray_C.z()))).z();
      if (!(z > 0 && z < view.c_F.z())) continue;
      // The left segment lifted to z, seen from the right camera, must lie on R.
      const auto A = view.OnFloor(L.a, z), B = view.OnFloor(L.b, z);
      if (!A || !B) continue;
      const Eigen::Vector3d shift(cam.baseline, 0, 0);
      const auto a = Project(cam.intrinsics, X_CF * *A - shift), b = Project(cam.intrinsics, X_CF * *B - shift);
      if (!a || !b) continue;
      const double res = std::max(R.DistanceToLine(*a), R.DistanceToLine(*b));
      if (res > o.max_line_offset_px || res >= best_res) continue;
      if ((gl - SideGrays(rg, R, o.side_gray_px)).cwiseAbs().maxCoeff() > o.max_side_gray_diff) continue;
      best_res = res, best_Z = Z;
    }
    if (best_res <= o.max_line_offset_px) add(mid, best_Z);
  }
  if (zs.empty()) return std::nullopt;
  std::sort(zs.begin(), zs.end());
  ChainHeight h;
  h.z = zs[zs.size() / 2];
  h.sigma = 1.0 / std::sqrt(info);
  return h;
}

StereoResult MatchStereo(const ObjectModel& model, const Segments& left, const Segments& right,
                         const StereoCamera& cam, const Eigen::Isometry3d& X_FC, const StereoOptions& o) {
  if (const std::string e = o.Validate(); !e.empty()) throw std::invalid_argument("StereoOptions." + e);
  StereoResult res;
  const CameraIntrinsics& K = cam.intrinsics;
  const Eigen::Isometry3d X_CF = X_FC.inverse();
  const double fb = K.fx * cam.baseline;
  const double sin_max = std::sin(o.max_angle_rad);
  for (const EdgeUse& use : model.support) {
    if (use.segment < 0 || use.segment >= static_cast<int>(left.size())) continue;
    const Segment& L = left[use.segment];
    const double v0 = std::min(L.a.y(), L.b.y()), v1 = std::max(L.a.y(), L.b.y());
    if (v1 - v0 < o.min_dv_px) continue;
    // Predicted disparity of the model's edge at its middle: a search window, not the answer.
    const Eigen::Vector3d mid_C = X_CF * (0.5 * (use.p0_F + use.p1_F));
    if (!(mid_C.z() > 0)) continue;
    const double d_pred = fb / mid_C.z();
    int best = -1;
    double best_err = 1e18;
    for (size_t j = 0; j < right.size(); ++j) {
      const Segment& R = right[j];
      if (std::abs(R.b.y() - R.a.y()) < 1.0) continue;
      Eigen::Vector2d dl = L.Dir(), dr = R.Dir();
      if (std::abs(dl.x() * dr.y() - dl.y() * dr.x()) > sin_max) continue;
      const double r0 = std::max(v0, std::min(R.a.y(), R.b.y())), r1 = std::min(v1, std::max(R.a.y(), R.b.y()));
      if (r1 - r0 < o.min_overlap * (v1 - v0)) continue;
      const double vm = 0.5 * (r0 + r1);
      const double disp = UAt(L, vm) - UAt(R, vm);
      if (!(disp > 0 && disp < o.max_disparity_px)) continue;
      const double err = std::abs(disp - d_pred);
      if (err > o.disparity_window * d_pred) continue;
      if (err < best_err) best_err = err, best = static_cast<int>(j);
    }
    if (best < 0) continue;
    const Segment& R = right[best];
    const double r0 = std::max(v0, std::min(R.a.y(), R.b.y())), r1 = std::min(v1, std::max(R.a.y(), R.b.y()));
    // Two points per correspondence, at the ends of the common rows.
    const Eigen::Vector3d p0_C = X_CF * use.p0_F, p1_C = X_CF * use.p1_F;
    for (double v : {r0, r1}) {
      const double uL = UAt(L, v), disp = uL - UAt(R, v);
      if (!(disp > 0)) continue;
      const double Z = fb / disp;
      const Eigen::Vector3d xs((uL - K.cx) * Z / K.fx, (v - K.cy) * Z / K.fy, Z);
      // The model's point on the same left ray: the model edge p0-p1 met by the ray (closest point).
      const Eigen::Vector3d r = xs.normalized(), e = (p1_C - p0_C);
      const double a = 1.0, b = r.dot(e), c = e.dot(e), d = r.dot(-p0_C), f = e.dot(-p0_C);
      const double den = a * c - b * b;
      if (std::abs(den) < 1e-12) continue;
      const double sr = (b * f - c * d) / den;
      if (!(sr > 0)) continue;
      res.points.push_back({use.segment, best, xs, sr * r});
    }
  }
  // Eq. (4): s0 = argmin sum |x_hat_i - s0 x_i|^2 = sum x_i . x_hat_i / sum |x_i|^2.
  double num = 0, den = 0, info = 0;
  for (const auto& p : res.points) {
    num += p.x_C_model.dot(p.x_C_stereo);
    den += p.x_C_model.squaredNorm();
    // Depth error of a stereo point: Z^2 / (f b) sigma_d; relative error on s0: sigma_Z / Z.
    const double rel = p.x_C_stereo.z() / fb * o.disparity_sigma_px;
    info += 1.0 / (rel * rel);
  }
  if (static_cast<int>(res.points.size()) >= o.min_points && den > 0) {
    res.s0 = num / den;
    res.sigma_s0 = 1.0 / std::sqrt(info);
    res.valid = std::isfinite(res.s0) && res.s0 > 0.5 && res.s0 < 2.0;
  }
  return res;
}

Obstacle ScaleAboutCamera(const Obstacle& o, const Eigen::Vector3d& c_F, double s) {
  Obstacle r = o;
  const Eigen::Vector2d c = c_F.head<2>();
  const Eigen::Vector2d p = c + s * (o.pose.p() - c);
  r.pose.x = p.x();
  r.pose.y = p.y();
  r.length *= s;
  r.width *= s;
  r.height *= s;
  for (auto& st : r.steps) st.depth *= s, st.rise *= s;
  return r;
}

}  // namespace guidance::perception
