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
  return {};
}

namespace {
double UAt(const Segment& s, double v) {
  const double t = (v - s.a.y()) / (s.b.y() - s.a.y());
  return s.a.x() + t * (s.b.x() - s.a.x());
}
}  // namespace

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
