#include "sim/nominal_walker.h"

#include <algorithm>
#include <cmath>

namespace sim {

using guidance::Foot;
using guidance::Pose2;
using guidance::StepCommand;

NominalWalker::NominalWalker(guidance::RobotModel robot, Pose2 start_W)
    : robot_(std::move(robot)),
      X_WF_(start_W.Compose({0, -0.5 * robot_.stance_width, 0})),
      swing_F_{0, robot_.stance_width, 0} {}

StepCommand NominalWalker::NextStep(Foot stance, guidance::CycleTiming* timing) {
  stance_ = stance;
  if (timing) *timing = {};
  StepCommand c;
  c.pan = 0.0;
  c.tilt = robot_.head.tilt_default;
  const double side = stance == Foot::kRight ? 1.0 : -1.0;  // the swing foot goes to this side
  // Arrived when the point between the feet is at the goal; steps aim the new centre at it.
  const Eigen::Vector2d goal_F = X_WF_.Inverse().Apply({goal_.x, goal_.y});
  // Half the tolerance: dead reckoning drifts, and the truth judges arrival with the full one.
  if ((goal_F - 0.5 * swing_F_.p()).norm() <= 0.5 * goal_.tolerance) {
    c.kind = StepCommand::Kind::kStand;
    c.reason = "reached_goal";
    return c;
  }
  double max_turn = 0.0, max_len = 0.0;
  for (const auto& p : robot_.primitives) max_turn = std::max(max_turn, std::abs(p.turn)), max_len = std::max(max_len, p.length);
  const Eigen::Vector2d to_goal = goal_F - Eigen::Vector2d(0.0, 0.5 * side * robot_.stance_width);
  const double turn = std::clamp(std::atan2(to_goal.y(), to_goal.x()), -max_turn, max_turn);
  // The new centre lies length/2 ahead of the stance foot: a full step puts it on the goal.
  const double length = std::min({robot_.nominal_step_length, 2.0 * std::max(0.0, to_goal.x()), max_len});
  c.kind = StepCommand::Kind::kStep;
  c.swing = guidance::Other(stance);
  c.target = {length, side * robot_.stance_width, turn};
  c.clearance = 0.05;
  c.swing_height = 0.05;
  c.lift_run = robot_.margins.delta_b;
  c.lower_run = robot_.margins.delta_a;
  char name[32];
  std::snprintf(name, sizeof name, "fwd_%.2f", length);
  c.primitive = name;
  last_ = c;
  last_target_W_ = X_WF_.Compose(c.target);
  return c;
}

void NominalWalker::OnStepDone(const guidance::Odometry& odometry) {
  X_WF_ = X_WF_.Compose(odometry.X_F0F1);
  swing_F_ = odometry.X_F0F1.Inverse();
  stance_ = guidance::Other(stance_);
}

void NominalWalker::FillSnapshot(guidance::Snapshot& s) const {
  s.robot.stance = stance_;
  s.robot.stance_pose = X_WF_;
  s.goal = goal_;
  s.plan.status = last_.kind == StepCommand::Kind::kStep ? "nominal" : "none";
  s.plan.footholds.clear();
  if (last_.kind == StepCommand::Kind::kStep)
    s.plan.footholds.push_back({last_.swing, last_target_W_, last_.target_z, last_.primitive});
}

}  // namespace sim
