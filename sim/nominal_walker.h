#pragma once
// The baseline walker: blind, straight nominal steps toward the goal, turning toward it within the
// robot's turn limit. It sees nothing; a box in its way ends the run in a collision.
#include "guidance/core/step_source.h"

namespace sim {

class NominalWalker final : public guidance::StepSource {
 public:
  NominalWalker(guidance::RobotModel robot, guidance::Pose2 start_W);
  bool WantsFrame(bool) const override { return false; }
  guidance::CycleTiming OnFrame(const guidance::Frame&) override { return {}; }
  guidance::StepCommand NextStep(guidance::Foot stance, guidance::CycleTiming* timing) override;
  void OnStepDone(const guidance::Odometry& odometry) override;
  void SetGoal(const guidance::Goal& goal) override { goal_ = goal; }
  std::vector<guidance::Obstacle> MapInFoot() const override { return {}; }
  void FillSnapshot(guidance::Snapshot& snapshot) const override;

 private:
  guidance::RobotModel robot_;
  guidance::Pose2 X_WF_;  // believed stance foot pose (dead reckoning)
  guidance::Goal goal_;
  guidance::Foot stance_ = guidance::Foot::kRight;
  guidance::StepCommand last_;
  guidance::Pose2 last_target_W_;  // where the last step was meant to land
  guidance::Pose2 swing_F_;        // the other foot, in the stance foot frame
};

}  // namespace sim
