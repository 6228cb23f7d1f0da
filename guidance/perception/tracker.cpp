#include "guidance/perception/tracker.h"

#include "guidance/perception/sample.h"
#include "guidance/perception/view.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace guidance::perception {

std::string TrackerOptions::Validate() const {
  if (samples_per_edge < 3) return "samples_per_edge: must be >= 3";
  if (!(search_px >= 1)) return "search_px: must be >= 1";
  if (!(min_gradient > 0)) return "min_gradient: must be > 0";
  if (!(end_margin >= 0 && end_margin < 0.5)) return "end_margin: must be in [0, 0.5)";
  if (!(max_residual_px > 0)) return "max_residual_px: must be > 0";
  if (min_inliers < 2) return "min_inliers: must be >= 2";
  if (!(associate_m > 0)) return "associate_m: must be > 0";
  if (!(min_sigma_m >= 0 && pose_sigma_rad >= 0)) return "sigmas: must be >= 0";
  return {};
}

Tracker::Tracker(TrackerOptions options) : o_(options) {
  if (const std::string e = o_.Validate(); !e.empty()) throw std::invalid_argument("TrackerOptions." + e);
}

void Tracker::Start(int step, const std::vector<Obstacle>& obstacles) {
  step_ = step;
  frames_ = 0;
  tracks_.clear();
  for (const auto& ob : obstacles) tracks_.push_back(NewTrack(ob));
}

Tracker::Track Tracker::NewTrack(const Obstacle& ob) {
  Track t;
  t.current = ob;
  t.poses.push_back({ob.pose.x, ob.pose.y, ob.pose.yaw});
  t.length = ob.length, t.width = ob.width, t.height = ob.height, t.steps = ob.steps;
  t.votes[ob.cls] = 1;
  if (ob.fully_visible) t.full_votes[ob.cls] = 1, t.size_n = 1;
  return t;
}

TrackUpdate Tracker::Update(const Frame& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  TrackUpdate up;
  const CameraIntrinsics& K = frame.camera.intrinsics;
  if (frame.step != step_ || (o_.steady_only && !frame.steady) || frame.left.empty() || frame.left.type() != CV_8UC1 ||
      !IsFinite(frame.X_FC) || !K.Validate().empty() || frame.left.cols != K.width || frame.left.rows != K.height)
    return up;
  const View view(K, frame.X_FC);
  const cv::Mat& g = frame.left;
  const int ns = static_cast<int>(std::ceil(o_.search_px));
  std::vector<double> prof(2 * ns + 3);
  for (Track& tr : tracks_) {
    const Obstacle& ob = tr.current;
    const Polygon2 c = RectangleCorners(ob.pose.p(), ob.pose.yaw, ob.length, ob.width);  // CCW
    struct Meas {
      Eigen::Vector2d n;   // outward normal (floor)
      double dist;         // measured - predicted offset along n
      double dyaw;
      double weight;       // of dyaw: a line's direction error falls with its length in the image squared
    };
    std::vector<Meas> meas;
    for (size_t i = 0; i < 4; ++i) {
      const Eigen::Vector2d A = c[i], B = c[(i + 1) % 4];
      const Eigen::Vector2d e = (B - A).normalized(), n(e.y(), -e.x());
      if (n.dot(view.c_F.head<2>() - 0.5 * (A + B)) <= 0) continue;  // faces away: hidden
      const auto a = view.ProjectF({A.x(), A.y(), 0}), b = view.ProjectF({B.x(), B.y(), 0});
      if (!a || !b) continue;
      const Eigen::Vector2d dir = (*b - *a).normalized();
      Eigen::Vector2d nimg(-dir.y(), dir.x());
      // Orient the image normal outward (towards the floor side of the edge).
      if (const auto out = view.ProjectF({0.5 * (A + B).x() + 0.05 * n.x(), 0.5 * (A + B).y() + 0.05 * n.y(), 0}))
        if (nimg.dot(*out - 0.5 * (*a + *b)) < 0) nimg = -nimg;
      LineMoments m;
      std::vector<Eigen::Vector2d> pts;
      for (int k = 0; k < o_.samples_per_edge; ++k) {
        const double f = o_.end_margin + (1 - 2 * o_.end_margin) * (k + 0.5) / o_.samples_per_edge;
        const Eigen::Vector2d p = *a + f * (*b - *a);
        const Eigen::Vector2d lo = p - (ns + 1) * nimg, hi = p + (ns + 1) * nimg;
        if (lo.x() < 1 || lo.y() < 1 || hi.x() < 1 || hi.y() < 1 || lo.x() > g.cols - 2 || hi.x() > g.cols - 2 ||
            lo.y() > g.rows - 2 || hi.y() > g.rows - 2)
          continue;
        for (int s = -ns - 1; s <= ns + 1; ++s) prof[s + ns + 1] = Bilinear(g, p.x() + s * nimg.x(), p.y() + s * nimg.y());
        // Derivative outward; the local maximum nearest to the prediction with the right polarity.
        int best = 0;
        double bestd = 1e9;
        auto der = [&](int s) { return 0.5 * (prof[s + ns + 2] - prof[s + ns]); };
        const double sgn = o_.obstacle_darker ? 1.0 : -1.0;
        for (int s = -ns; s <= ns; ++s) {
          const double d0 = sgn * der(s);
          if (d0 < o_.min_gradient) continue;
          if (s > -ns && sgn * der(s - 1) > d0) continue;
          if (s < ns && sgn * der(s + 1) >= d0) continue;
          if (std::abs(s) < bestd) bestd = std::abs(s), best = s;
        }
        if (bestd > ns) continue;
        double off = best;
        if (best > -ns && best < ns) {
          const double dm = der(best - 1), d0 = der(best), dp = der(best + 1);
          const double den = dm - 2 * d0 + dp;
          if (std::abs(den) > 1e-9) off += std::clamp(0.5 * (dm - dp) / den, -0.5, 0.5);
        }
        pts.push_back(p + off * nimg);
      }
      if (static_cast<int>(pts.size()) < o_.min_inliers) continue;
      // Fit, drop outliers, refit.
      Eigen::Vector2d ld, lc;
      for (int pass = 0; pass < 2; ++pass) {
        LineMoments mm;
        for (const auto& q : pts) mm.Add(q);
        ld = mm.Direction();
        lc = mm.Centroid();
        std::vector<Eigen::Vector2d> keep;
        for (const auto& q : pts) {
          const Eigen::Vector2d w = q - lc;
          if (std::abs(w.x() * ld.y() - w.y() * ld.x()) <= o_.max_residual_px) keep.push_back(q);
        }
        pts.swap(keep);
        if (static_cast<int>(pts.size()) < o_.min_inliers) break;
      }
      if (static_cast<int>(pts.size()) < o_.min_inliers) continue;
      // Eqs. (1)-(3): back-project the measured line at the predicted endpoints' positions.
      const Eigen::Vector2d ma = lc + ld * ld.dot(*a - lc), mb = lc + ld * ld.dot(*b - lc);
      const auto MA = view.OnFloor(ma), MB = view.OnFloor(mb);
      if (!MA || !MB) continue;
      const Eigen::Vector2d Ma = MA->head<2>(), Mb = MB->head<2>();
      Eigen::Vector2d me = (Mb - Ma).normalized();
      if (me.dot(e) < 0) me = -me;
      const double dyaw = std::atan2(e.x() * me.y() - e.y() * me.x(), e.dot(me));
      const double dist = n.dot(0.5 * (Ma + Mb)) - n.dot(0.5 * (A + B));
      meas.push_back({n, dist, dyaw, (*b - *a).squaredNorm()});
    }
    if (meas.empty()) continue;
    ++up.tracks_measured;
    up.edges_measured += static_cast<int>(meas.size());
    // One pose per frame: yaw from the mean edge rotation, position moved along each edge's normal.
    // A barrier's short sides, a few pixels long far off, would turn it by tens of degrees.
    double dyaw = 0, wsum = 0;
    Eigen::Vector2d shift(0, 0);
    for (const auto& me : meas) dyaw += me.weight * me.dyaw, wsum += me.weight;
    dyaw = wsum > 0 ? dyaw / wsum : 0.0;
    for (const auto& me : meas) shift += me.dist * me.n;
    if (meas.size() > 2) shift /= 0.5 * meas.size();
    tr.poses.push_back({ob.pose.x + shift.x(), ob.pose.y + shift.y(), ob.pose.yaw + dyaw});
    Refresh(tr);
  }
  ++frames_;
  up.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return up;
}

void Tracker::Refresh(Track& t) const {
  // Average of all measured poses (yaw by its mean direction), sigma from their scatter.
  Eigen::Vector2d mean(0, 0);
  double sx = 0, sy = 0;
  for (const auto& p : t.poses) {
    mean += p.head<2>();
    sx += std::cos(p.z()), sy += std::sin(p.z());
  }
  const double n = static_cast<double>(t.poses.size());
  mean /= n;
  double var = 0;
  for (const auto& p : t.poses) var += (p.head<2>() - mean).squaredNorm();
  Obstacle& o = t.current;
  const double first_sigma = t.poses.size() == 1 ? o.sigma_pos : 0.0;
  o.pose.x = mean.x();
  o.pose.y = mean.y();
  o.pose.yaw = std::atan2(sy, sx);
  o.length = t.length, o.width = t.width, o.height = t.height, o.steps = t.steps;
  int best = 0;
  for (const auto& [cls, v] : t.full_votes.empty() ? t.votes : t.full_votes)
    if (v > best) best = v, o.cls = cls;
  if (n >= 3) {
    o.sigma_pos = std::max(o_.min_sigma_m, std::sqrt(var / (n - 1)) / std::sqrt(n));
  } else if (first_sigma > 0) {
    o.sigma_pos = std::max(o_.min_sigma_m, first_sigma / std::sqrt(n));
  }
}

void Tracker::AddObservation(const Observation& obs) {
  if (obs.step != step_ || !obs.flags.Trusted()) return;
  for (const auto& ob : obs.obstacles) {
    Track* best = nullptr;
    double bd = o_.associate_m;
    for (auto& t : tracks_) {
      const double d = (t.current.pose.p() - ob.pose.p()).norm();
      if (d < bd) bd = d, best = &t;
    }
    if (!best) {
      tracks_.push_back(NewTrack(ob));
      continue;
    }
    Track& t = *best;
    ++t.votes[ob.cls];
    if (!ob.fully_visible) {
      Refresh(t);
      continue;
    }
    ++t.full_votes[ob.cls];
    // Running means of the size; the box's axes may come swapped: match them first (not for the first
    // full view, whose pose the track takes).
    const double dyaw = std::abs(WrapAngle(ob.pose.yaw - t.current.pose.yaw));
    const bool swapped = t.size_n > 0 && dyaw > 0.25 * kPi && dyaw < 0.75 * kPi;
    const double L = swapped ? ob.width : ob.length, Wd = swapped ? ob.length : ob.width;
    const double k = 1.0 / (t.size_n + 1);  // the first full view replaces a partial bound (size_n 0)
    if (t.size_n == 0) {
      // The poses so far place a cut outline's centre: measured against this view's size, they start anew.
      t.steps = ob.steps;
      t.poses.assign(1, {ob.pose.x, ob.pose.y, ob.pose.yaw});
      t.current.sigma_pos = ob.sigma_pos;
    }
    t.current.fully_visible = true;
    t.length += k * (L - t.length);
    t.width += k * (Wd - t.width);
    t.height += k * (ob.height - t.height);
    if (ob.steps.size() == t.steps.size())
      for (size_t i = 0; i < t.steps.size(); ++i) {
        t.steps[i].depth += k * (ob.steps[i].depth - t.steps[i].depth);
        t.steps[i].rise += k * (ob.steps[i].rise - t.steps[i].rise);
      }
    ++t.size_n;
    t.current.sigma_size = ob.sigma_size / std::sqrt(static_cast<double>(t.size_n));
    Refresh(t);
  }
}

std::vector<Obstacle> Tracker::Estimates() const {
  std::vector<Obstacle> out;
  for (const auto& t : tracks_) out.push_back(t.current);
  return out;
}

}  // namespace guidance::perception
