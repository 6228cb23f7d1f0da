// Seed 000 section 2: the walking direction is corrected from the seen boundary of the walking area.
// A real frame of the area's edge is rendered and analysed; the guidance's known map of the area is
// moved against the world by a small or a large amount.
#include "../perception/scenes.h"
#include "guidance/cycle/guidance.h"
#include "sim/files/files.h"

#include <gtest/gtest.h>

namespace {

using namespace perception_test;

// The believed stance pose after one frame of the area's right edge (y = -0.9), the known map
// disagreeing with the world by dy along y.
guidance::Pose2 BelievedAfterOneFrame(double dy, const guidance::GuidanceOptions& options = {}) {
  auto g = EmptyArea();
  g.area = {{-0.5, -0.9}, {7.5, -0.9}, {7.5, 3.1}, {-0.5, 3.1}};
  const auto robot = sim::LoadRobotModel("johnnie");
  EXPECT_TRUE(robot) << robot.error;
  guidance::Mission m;
  m.first_stance = guidance::Foot::kRight;
  m.start = {0.0, 0.5 * robot.value->stance_width, 0.0};  // the stance foot at the world's origin
  for (const auto& p : g.area) m.area.push_back(p + Eigen::Vector2d(0.0, dy));
  m.goal.x = 6.0, m.goal.y = 1.0;
  guidance::Guidance guidance(*robot.value, m, options);
  EXPECT_NEAR(guidance.X_WF().y, 0.0, 1e-12);
  guidance.OnFrame(Render(g, CameraPose(1.7, 35, -25), 3));
  return guidance.X_WF();
}

TEST(BoundaryCorrection, ASmallDisagreementMovesTheBelievedPoseByTheGainsShare) {
  const guidance::GuidanceOptions o;
  const auto p = BelievedAfterOneFrame(0.02);
  EXPECT_NEAR(p.y, o.boundary_gain * 0.02, 0.004);
  EXPECT_NEAR(p.x, 0.0, 0.004);
}

TEST(BoundaryCorrection, ADisagreementBeyondWhatOdometryCanDriftIsNoCorrection) {
  // 8 cm: inside boundary_max_offset (a known edge matched) but far beyond boundary_gate for a robot
  // that has not walked yet: a misread edge, the pose stays.
  const auto p = BelievedAfterOneFrame(0.08);
  EXPECT_NEAR(p.y, 0.0, 1e-9);
  EXPECT_NEAR(p.x, 0.0, 1e-9);
}

// However long the walk since the last correction, the gate opens at most boundary_gate_max (0.05 m):
// a border band's outer edge lies its width (0.10 m) beyond the area's edge, and taken for it after a
// 2 m walk (gate 0.03 + 0.03 per m) it moved the believed pose 4 cm outward (generated-johnnie-2128).
TEST(BoundaryCorrection, TheGateNeverOpensToABordersOuterEdge) {
  guidance::GuidanceOptions walked;
  walked.boundary_gate = 0.09;  // as after 2 m without a correction
  const auto capped = BelievedAfterOneFrame(0.08, walked);
  EXPECT_NEAR(capped.y, 0.0, 1e-9);
  walked.boundary_gate_max = 1.0;  // no cap: the 8 cm is taken for drift
  const auto open = BelievedAfterOneFrame(0.08, walked);
  EXPECT_NEAR(open.y, walked.boundary_gain * 0.08, 0.006);
  walked.boundary_gate_max = -1.0;
  EXPECT_NE(walked.Validate().find("boundary_gate_max"), std::string::npos);
}

}  // namespace
