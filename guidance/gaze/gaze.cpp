#include "guidance/gaze/gaze.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace guidance {

std::string GazeOptions::Validate() const {
  if (!(look_ahead > 0)) return "look_ahead: must be > 0";
  if (!(min_look > 0 && min_look < look_ahead)) return "min_look: must be in (0, look_ahead)";
  if (!(near_edge_fraction >= 0 && near_edge_fraction <= 1)) return "near_edge_fraction: must be in [0, 1]";
  if (!(obstacle_range > 0)) return "obstacle_range: must be > 0";
  if (!(path_width >= 0)) return "path_width: must be >= 0";
  return {};
}

Gaze ChooseGaze(const std::vector<Obstacle>& map_F, const std::optional<Eigen::Vector2d>& target_F,
                const Eigen::Vector3d& camera_F, double vfov, const HeadGeometry& head, const GazeOptions& o) {
  Gaze g;
  const Eigen::Vector2d c = camera_F.head<2>();
  Eigen::Vector2d dir(1.0, 0.0);
  if (target_F && (*target_F - c).norm() > 1e-6) dir = (*target_F - c).normalized();

  // The nearest obstacle ahead near the path: its near edge goes low in the image, the rest above it.
  double best = o.obstacle_range;
  const double h = std::max(0.05, camera_F.z());
  double tilt = std::atan2(h, o.look_ahead);
  for (const auto& ob : map_F) {
    const Eigen::Vector2d rel = ob.pose.p() - c;
    const double along = rel.dot(dir);
    const double across = std::abs(rel.x() * dir.y() - rel.y() * dir.x());
    const double half = 0.5 * std::max(ob.length, ob.width);
    if (along + half < o.min_look || across > o.path_width + half) continue;
    const double near = std::max(o.min_look, along - half);
    if (near < best) {
      best = near;
      g.obstacle = ob.id;
      // Put the near edge at near_edge_fraction of the image height: tilt so the optical axis meets
      // the floor a little beyond it.
      // The image spans depressions tilt -+ vfov/2; fraction f from the bottom is tilt + (0.5 - f) vfov.
      const double a_near = std::atan2(std::max(0.05, camera_F.z() - ob.z), near);
      tilt = a_near - (0.5 - o.near_edge_fraction) * vfov;
    }
  }
  tilt = std::min(tilt, std::atan2(h, o.min_look));
  g.tilt = std::clamp(tilt, head.tilt_min, head.tilt_max);
  const double look = h / std::tan(std::max(1e-3, g.tilt));
  g.pan = std::clamp(std::atan2(dir.y(), dir.x()), head.pan_min, head.pan_max);
  char buf[160];
  if (g.obstacle >= 0)
    std::snprintf(buf, sizeof buf, "obstacle %d: near edge %.2f m ahead kept low in view", g.obstacle, best);
  else
    std::snprintf(buf, sizeof buf, "path ahead: floor at %.2f m toward the next target", look);
  g.reason = buf;
  return g;
}

}  // namespace guidance
