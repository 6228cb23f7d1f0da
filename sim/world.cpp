#include "sim/world.h"

#include <algorithm>
#include <cmath>

namespace sim {

using guidance::Foot;
using guidance::Pose2;

World::World(Scenario scenario, guidance::RobotModel robot)
    : scenario_(std::move(scenario)), robot_(std::move(robot)), obstacles_(scenario_.obstacles), rng_(scenario_.noise.seed) {
  const Pose2 start{scenario_.start_x, scenario_.start_y, scenario_.start_yaw};
  const double h = 0.5 * robot_.stance_width;
  feet_[Index(Foot::kLeft)] = {start.Compose({0, h, 0}), 0.0};
  feet_[Index(Foot::kRight)] = {start.Compose({0, -h, 0}), 0.0};
  stance_ = Foot::kRight;  // the left foot makes the first step
  tilt_ = robot_.head.tilt_default;
  Rebuild();
  for (auto& f : feet_) f.z = SurfaceHeight(geometry_, f.pose.p());
}

void World::Rebuild() { geometry_ = BuildGeometry(scenario_, obstacles_); }

void World::AddObstacle(const SimObstacle& o) {
  RemoveObstacle(o.id);
  obstacles_.push_back(o);
  Rebuild();
}

bool World::RemoveObstacle(const std::string& id) {
  const auto it = std::remove_if(obstacles_.begin(), obstacles_.end(), [&](const SimObstacle& o) { return o.id == id; });
  const bool found = it != obstacles_.end();
  obstacles_.erase(it, obstacles_.end());
  if (found) Rebuild();
  return found;
}

Eigen::Vector2d World::Centre() const { return 0.5 * (feet_[0].pose.p() + feet_[1].pose.p()); }

Eigen::Vector3d World::SwingPosition(double phase, double* yaw) const {
  if (!stepping_) {
    const auto& s = swing_foot();
    if (yaw) *yaw = s.pose.yaw;
    return {s.pose.x, s.pose.y, s.z};
  }
  const double length = (swing_to_planned_.pose.p() - swing_from_.pose.p()).norm();
  const Eigen::Vector2d xy = swing_from_.pose.p() + phase * (swing_to_planned_.pose.p() - swing_from_.pose.p());
  if (yaw) *yaw = swing_from_.pose.yaw + phase * guidance::WrapAngle(swing_to_planned_.pose.yaw - swing_from_.pose.yaw);
  const double top = stance_foot().z + command_.swing_height;
  const double z = guidance::SwingHeightAt(phase * length, length, swing_from_.z, swing_to_planned_.z, top,
                                           command_.lift_run, command_.lower_run);
  return {xy.x(), xy.y(), z};
}

void World::BeginStep(const guidance::StepCommand& command) {
  command_ = command;
  swing_from_ = swing_foot();
  swing_to_planned_ = {stance_foot().pose.Compose(command.target), stance_foot().z + command.target_z};
  SetHead(command.pan, command.tilt);
  stepping_ = true;
}

StepOutcome World::EndStep() {
  StepOutcome out;
  out.planned = swing_to_planned_;
  const auto& n = scenario_.noise;
  std::normal_distribution<double> unit(0.0, 1.0);
  Pose2 landed = swing_to_planned_.pose;
  landed.x += n.foot_sigma * unit(rng_);
  landed.y += n.foot_sigma * unit(rng_);
  landed.yaw += 0.5 * n.foot_sigma / robot_.foot.length * unit(rng_);  // a toe-heel error of foot_sigma/2

  const double top = stance_foot().z + command_.swing_height;
  FootPlacement landed_at{landed, swing_to_planned_.z};
  // A sole that meets its surface a little before the planned height has simply landed (contact);
  // only a surface well above the plan (a misjudged height) counts against the swing.
  constexpr double kContactTolerance = 0.005;  // m
  if (const double surface = SurfaceHeight(geometry_, landed.p());
      surface > landed_at.z && surface - landed_at.z <= kContactTolerance)
    landed_at.z = surface;
  double z = 0.0;
  out.violation = CheckSwing(geometry_, robot_.foot, swing_from_, landed_at, top, command_.lift_run, command_.lower_run);
  if (!out.violation) out.violation = CheckStance(geometry_, robot_.foot, landed, &z);
  if (!out.violation && !FootInsideArea(scenario_.area, robot_.foot, landed)) out.violation = Violation{"area", ""};
  if (out.violation && out.violation->part != "area") z = SurfaceHeight(geometry_, landed.p());
  landed_at.z = z;
  out.landed = landed_at;

  // Odometry: the new stance foot in the old one, with dead-reckoning noise.
  const Pose2 truth = stance_foot().pose.Inverse().Compose(landed);
  out.odometry.X_F0F1 = {truth.x + n.odometry_sigma * unit(rng_), truth.y + n.odometry_sigma * unit(rng_),
                         guidance::WrapAngle(truth.yaw + n.odometry_yaw_sigma * unit(rng_))};
  out.odometry.dz = z - stance_foot().z;

  const Foot swing = guidance::Other(stance_);
  feet_[Index(swing)] = landed_at;
  stance_ = swing;
  stepping_ = false;
  return out;
}

void World::SetHead(double pan, double tilt) {
  const auto& h = robot_.head;
  pan_ = std::isfinite(pan) ? std::clamp(pan, h.pan_min, h.pan_max) : 0.0;
  tilt_ = std::isfinite(tilt) ? std::clamp(tilt, h.tilt_min, h.tilt_max) : h.tilt_default;
}

bool World::Steady(double phase) const {
  return phase >= robot_.cycle.steady_begin && phase <= robot_.cycle.steady_end;
}

Eigen::Isometry3d World::StanceFootWorld() const { return stance_foot().pose.To3d(stance_foot().z); }

Eigen::Isometry3d World::CameraAt(double phase) const {
  // The body sits over the middle of both feet and moves with the swing foot; the head is
  // `forward` ahead of it and `height` above the soles.
  const auto& s = stance_foot();
  double swing_yaw = 0.0;
  const Eigen::Vector3d w = SwingPosition(stepping_ ? phase : 0.0, &swing_yaw);
  const double ground_z = stepping_ ? swing_from_.z + phase * (swing_to_planned_.z - swing_from_.z) : swing_foot().z;
  const double yaw = s.pose.yaw + 0.5 * guidance::WrapAngle(swing_yaw - s.pose.yaw);
  const Eigen::Vector2d body = 0.5 * (s.pose.p() + w.head<2>()) +
                               robot_.head.forward * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector3d p_W(body.x(), body.y(), 0.5 * (s.z + ground_z) + robot_.head.height);
  return guidance::CameraPoseInFoot(p_W, yaw, pan_, tilt_);
}

static Eigen::Matrix3d SmallRotation(const Eigen::Vector3d& r) {
  const double a = r.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, r / a).toRotationMatrix();
}

World::CameraPoses World::FrameCameras(double phase) {
  // Vibration after touch-down is real head motion the encoders do not see; the steady phase has
  // only the small encoder and inclination errors.
  const auto& n = scenario_.noise;
  std::normal_distribution<double> unit(0.0, 1.0);
  const bool steady = !stepping_ || Steady(phase);
  const double vib = steady ? 0.0 : n.head_rot_sigma;
  const Eigen::Vector3d shake = vib * Eigen::Vector3d(unit(rng_), unit(rng_), unit(rng_));
  const Eigen::Vector3d err = n.head_rot_sigma_steady * Eigen::Vector3d(unit(rng_), unit(rng_), unit(rng_));
  const Eigen::Isometry3d nominal = CameraAt(phase);
  CameraPoses poses{nominal, StanceFootWorld().inverse() * nominal};
  poses.X_WC.linear() = nominal.linear() * SmallRotation(shake);
  poses.X_FC.linear() = poses.X_FC.linear() * SmallRotation(err);
  return poses;
}

guidance::StereoCamera World::Camera() const { return {scenario_.camera.Intrinsics(), scenario_.camera.baseline}; }

}  // namespace sim
