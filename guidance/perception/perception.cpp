#include "guidance/perception/perception.h"

#include "guidance/perception/sample.h"

#include "guidance/perception/view.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace guidance::perception {

std::string QualityOptions::Validate() const {
  if (!(min_mean_gray >= 0 && min_mean_gray < 255)) return "min_mean_gray: must be in [0, 255)";
  if (!(min_contrast >= 0)) return "min_contrast: must be >= 0";
  if (!(max_blur_sigma_px > 0)) return "max_blur_sigma_px: must be > 0";
  if (blur_sample_step < 1) return "blur_sample_step: must be >= 1";
  if (!(min_camera_height_m < max_camera_height_m)) return "camera height range: min must be < max";
  return {};
}

std::string PerceptionOptions::Validate() const {
  if (auto e = lines.Validate(); !e.empty()) return "lines." + e;
  if (auto e = scene.Validate(); !e.empty()) return "scene." + e;
  if (auto e = classify.Validate(); !e.empty()) return "classify." + e;
  if (auto e = stereo.Validate(); !e.empty()) return "stereo." + e;
  if (auto e = quality.Validate(); !e.empty()) return "quality." + e;
  if (!(stereo_gate_rel >= 0) || !(stereo_gate_sigmas >= 0)) return "stereo_gate_rel, stereo_gate_sigmas: must be >= 0";
  return {};
}

namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// The footprint's side whose middle lies nearest the camera's floor point.
std::array<Eigen::Vector2d, 2> NearFace(const Obstacle& o, const Eigen::Vector2d& camera) {
  const Polygon2 c = RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width);
  std::array<Eigen::Vector2d, 2> best{c[0], c[1]};
  double best_d = 1e300;
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector2d& a = c[i];
    const Eigen::Vector2d& b = c[(i + 1) % c.size()];
    const double d = (0.5 * (a + b) - camera).norm();
    if (d < best_d) best_d = d, best = {a, b};
  }
  return best;
}

}  // namespace

double EstimateBlur(const cv::Mat& gray, const std::vector<EdgeContour>& contours, const cv::Mat& dx, const cv::Mat& dy,
                    int step) {
  std::vector<double> sig;
  constexpr double kSobelScale = 8.0;  // 3x3 Sobel: 4 (smoothing) x 2 (central difference)
  constexpr double kMinContrast = 40.0;
  int k = 0;
  for (const auto& c : contours) {
    for (const auto& p : c.points) {
      if (++k % step) continue;
      const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
      if (x < 5 || y < 5 || x >= gray.cols - 5 || y >= gray.rows - 5) continue;
      const double gx = dx.at<short>(y, x), gy = dy.at<short>(y, x);
      const double m = std::hypot(gx, gy);
      if (m <= 0) continue;
      const double ux = gx / m, uy = gy / m;
      const double C = std::abs(Bilinear(gray, p.x() + 4 * ux, p.y() + 4 * uy) - Bilinear(gray, p.x() - 4 * ux, p.y() - 4 * uy));
      if (C < kMinContrast) continue;
      sig.push_back(C / (std::sqrt(2 * kPi) * m / kSobelScale));
    }
  }
  if (sig.empty()) return 0.0;
  std::nth_element(sig.begin(), sig.begin() + sig.size() / 2, sig.end());
  return sig[sig.size() / 2];
}

Observation Perceive(const Frame& frame, const RobotModel& robot, const PerceptionOptions& o) {
  if (const std::string e = o.Validate(); !e.empty()) throw std::invalid_argument("PerceptionOptions." + e);
  const auto t0 = Clock::now();
  Observation obs;
  obs.t = frame.t;
  obs.step = frame.step;
  obs.steady = frame.steady;
  obs.X_FC = frame.X_FC;
  obs.K = frame.camera.intrinsics;
  const CameraIntrinsics& K = frame.camera.intrinsics;
  auto finish = [&]() {
    obs.timing.total_ms = Ms(t0, Clock::now());
    return obs;
  };
  if (const std::string e = K.Validate(); !e.empty()) {
    obs.flags.bad_input = true;
    obs.messages.push_back("camera intrinsics: " + e);
    return finish();
  }
  if (frame.left.empty() || frame.left.type() != CV_8UC1 || frame.left.cols != K.width || frame.left.rows != K.height) {
    obs.flags.bad_input = true;
    obs.messages.push_back("left image: need CV_8UC1 of " + std::to_string(K.width) + "x" + std::to_string(K.height));
    return finish();
  }
  const bool have_right = !frame.right.empty();
  if (have_right && (frame.right.type() != CV_8UC1 || frame.right.size() != frame.left.size())) {
    obs.flags.bad_input = true;
    obs.messages.push_back("right image: need CV_8UC1 of the left image's size");
    return finish();
  }
  // The measured pose must make sense: finite, a rotation, camera above the floor, floor in view.
  const Eigen::Isometry3d& X = frame.X_FC;
  const View view(K, X);
  if (!IsFinite(X)) {
    obs.flags.bad_pose = true;
    obs.messages.push_back("camera pose: not finite");
    return finish();
  }
  if ((X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || X.linear().determinant() < 0) {
    obs.flags.bad_pose = true;
    obs.messages.push_back("camera pose: rotation is not orthonormal");
    return finish();
  }
  const double h = X.translation().z();
  if (!(h >= o.quality.min_camera_height_m && h <= o.quality.max_camera_height_m)) {
    obs.flags.bad_pose = true;
    obs.messages.push_back("camera pose: height " + std::to_string(h) + " m above the floor makes no sense");
    return finish();
  }
  if (!view.OnFloor({0.5 * K.width, K.height - 1.0})) {
    obs.flags.bad_pose = true;
    obs.messages.push_back("camera pose: the image bottom does not see the floor");
    return finish();
  }
  cv::Scalar mean, sd;
  cv::meanStdDev(frame.left, mean, sd);
  obs.mean_gray = mean[0];
  // A bright, even image is an empty floor, not a fault: only a dark and even one is (lens cap, no light).
  if (mean[0] < o.quality.min_mean_gray || (sd[0] < o.quality.min_contrast && mean[0] < 2 * o.quality.min_mean_gray)) {
    obs.flags.too_dark = true;
    obs.messages.push_back("image: too dark or without contrast (mean " + std::to_string(mean[0]) + ", std " +
                           std::to_string(sd[0]) + ")");
    return finish();
  }

  const auto t1 = Clock::now();
  cv::Mat dx, dy;
  const auto contours = ExtractContours(frame.left, o.lines, &dx, &dy);
  Segments segs = SegmentContours(contours, o.lines);
  obs.blur_sigma_px = EstimateBlur(frame.left, contours, dx, dy, o.quality.blur_sample_step);
  const auto t2 = Clock::now();
  obs.timing.lines_ms = Ms(t1, t2);
  if (obs.blur_sigma_px > o.quality.max_blur_sigma_px) {
    obs.flags.too_blurred = true;
    obs.messages.push_back("image: too blurred (edge sigma " + std::to_string(obs.blur_sigma_px) + " px)");
    for (const auto& s : segs) obs.segments.push_back({s.a, s.b, SegmentLabel::kOther});
    return finish();
  }

  SceneAnalysis scene = AnalyseScene(segs, K, X, o.scene, frame.left);
  const auto t3 = Clock::now();
  obs.timing.scene_ms = Ms(t2, t3);
  const bool use_stereo = have_right && o.stereo_use != StereoUse::kOff;
  auto right_lines = [&]() -> const Segments& {
    if (obs.right_segments.empty()) obs.right_segments = ExtractLines(frame.right, o.lines);
    return obs.right_segments;
  };
  // A chain with faces hanging below it to the image's edge: its height from stereo (seed 001, 3.2).
  // A chain cut by the image's bottom is a base on the floor unless stereo lifts it clearly.
  for (auto& so : scene.objects) {
    if (!(so.base_hidden || so.cut_bottom) || !use_stereo) continue;
    const auto ch = HangingChainHeight(so, scene.segments, right_lines(), frame.left, frame.right, frame.camera, X, o.stereo);
    if (!ch) continue;
    const bool lifted = ch->z > std::max(o.classify.min_rise_m, 4.0 * ch->sigma);
    if (so.base_hidden || lifted) {
      so.base_hidden = so.touches_border = true;
      so.chain_z = std::max(ch->z, o.classify.min_rise_m);
      so.chain_z_sigma = ch->sigma;
    }
  }
  const auto t3s = Clock::now();
  std::vector<ObjectModel> models = ClassifyObjects(scene, K, X, robot, o.classify, frame.left);
  // Implausible hypotheses (no object's footprint) are never obstacles; they stay in the debug output.
  std::vector<ObjectModel> rejected;
  for (auto it = models.begin(); it != models.end();) {
    if (it->plausible) {
      ++it;
      continue;
    }
    obs.messages.push_back("hypothesis " + it->note);
    if (it->edge_like) obs.edge_like_F.push_back(NearFace(it->obstacle, view.c_F.head<2>()));
    else if (it->nearest_distance <= o.classify.max_range_m)
      obs.rejected_F.push_back(RectangleCorners(it->obstacle.pose.p(), it->obstacle.pose.yaw, it->obstacle.length, it->obstacle.width));
    rejected.push_back(std::move(*it));
    it = models.erase(it);
  }
  const auto t4 = Clock::now();
  obs.timing.classify_ms = Ms(t3s, t4);
  double stereo_ms = Ms(t3, t3s);

  if (use_stereo && !models.empty()) {
    for (auto& m : models) {
      StereoResult sr = MatchStereo(m, scene.segments, right_lines(), frame.camera, X, o.stereo);
      if (sr.valid) {
        // Seed 001 eq. (4) gives s0; the single image fixes the scale through the floor (s = 1). Keep
        // the better by inverse-variance weighting (or stereo alone when asked).
        const double range = std::max(0.1, (m.obstacle.pose.p() - view.c_F.head<2>()).norm());
        const double rel_single = std::max(1e-6, m.obstacle.sigma_pos / range);
        double s = sr.s0;
        if (o.stereo_use == StereoUse::kFuse &&
            std::abs(sr.s0 - 1.0) > o.stereo_gate_rel + o.stereo_gate_sigmas * std::hypot(rel_single, sr.sigma_s0)) {
          obs.messages.push_back("stereo scale " + std::to_string(sr.s0) + " disagrees with the floor's (1) beyond the gate: not used");
          sr.valid = false;
          s = 1.0;
        } else if (o.stereo_use == StereoUse::kFuse) {
          const double ws = 1.0 / (rel_single * rel_single), wt = 1.0 / (sr.sigma_s0 * sr.sigma_s0);
          s = (ws * 1.0 + wt * sr.s0) / (ws + wt);
          const double rel = 1.0 / std::sqrt(ws + wt);
          m.obstacle.sigma_pos = std::min(m.obstacle.sigma_pos, rel * range);
        }
        m.obstacle = ScaleAboutCamera(m.obstacle, view.c_F, s);
        m.nearest_distance = BaseDistance(m.obstacle);
      }
      obs.stereo.push_back(std::move(sr));
    }
    stereo_ms += Ms(t4, Clock::now());
  }
  obs.timing.stereo_ms = stereo_ms;

  for (const auto& m : models) {
    // Never a made-up obstacle: a reconstruction with a negative or non-finite size, uncertainty or step
    // is a fault of the analysis, named and left out (the map refuses such input).
    const Obstacle& ob = m.obstacle;
    const bool negative = ob.length < 0 || ob.width < 0 || ob.height < 0 || ob.sigma_pos < 0 || ob.sigma_size < 0 || ob.sigma_yaw < 0;
    if (!FiniteObstacle(ob) || negative) {
      obs.messages.push_back("a reconstruction with a negative or non-finite size or sigma: left out");
      continue;
    }
    obs.obstacles.push_back(m.obstacle);
    if (!m.obstacle.fully_visible) obs.flags.partly_outside = true;
  }
  if (obs.flags.partly_outside) obs.messages.push_back("an obstacle reaches the image edge: its size is a lower bound");
  obs.segments = Labelled(scene);
  obs.free_region = scene.free_region;
  obs.boundary_F = scene.boundary_F;
  if (o.keep_debug) {
    obs.scene = std::move(scene);
    obs.models = std::move(models);
    obs.models.insert(obs.models.end(), rejected.begin(), rejected.end());
  }
  return finish();
}

}  // namespace guidance::perception
