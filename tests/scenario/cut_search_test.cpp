// A search cut by the planning limit before it reaches the goal: its first step is walked. While the
// robot comes nearer the goal the next search keeps the limit (far from the goal cut searches are the
// rule); after cut_search_patience steps without progress every next search gets twice as long, up to
// max_deadline_ms / deadline_ms times the limit, until one is not cut.
#include "guidance/cycle/guidance.h"
#include "sim/files/files.h"

#include <gtest/gtest.h>

#include <optional>

namespace {

using Status = guidance::PlanResult::Status;

class OnTheSpot {
 public:
  OnTheSpot(const guidance::RobotModel& robot, const guidance::GuidanceOptions& o) : robot_(robot), g_(robot_, Mission(), o) {}
  // One step: walked, the swing foot lands where the plan put it; not, it lands where it stood, beside
  // the stance foot. Returns the nodes the step's search expanded.
  long Step(bool walk, std::optional<Status> expected = Status::kDeadline) {
    const guidance::StepCommand c = g_.NextStep(stance_, nullptr);
    EXPECT_EQ(c.kind, guidance::StepCommand::Kind::kStep) << c.reason;
    if (expected) {
      EXPECT_EQ(g_.last_plan().status, *expected);
    }
    EXPECT_FALSE(g_.last_plan().reaches_target);
    const double side = stance_ == guidance::Foot::kRight ? robot_.stance_width : -robot_.stance_width;
    guidance::Odometry od;
    od.X_F0F1 = walk ? c.target : guidance::Pose2{0.0, side, 0.0};
    g_.OnStepDone(od);
    stance_ = guidance::Other(stance_);
    return g_.last_plan().nodes_expanded;
  }

 private:
  static guidance::Mission Mission() {
    guidance::Mission m;
    m.first_stance = guidance::Foot::kRight;
    m.goal.x = 20.0;
    return m;
  }
  guidance::RobotModel robot_;
  guidance::Guidance g_;
  guidance::Foot stance_ = guidance::Foot::kRight;
};

guidance::GuidanceOptions Options() {
  guidance::GuidanceOptions o;
  o.budget_nodes = 4;  // fewer expansions than the search's horizon (12 steps): every search is cut
  o.max_untrusted_steps = 1000;  // no frames here: the map stays empty
  return o;
}

TEST(CutSearch, GrowsOnlyWhileTheRobotMakesNoProgress) {
  const auto robot = sim::LoadRobotModel("johnnie");
  ASSERT_TRUE(robot) << robot.error;
  const guidance::GuidanceOptions o = Options();
  OnTheSpot r(*robot.value, o);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r.Step(true), o.budget_nodes) << "walking, step " << i;
  // The count of steps without progress reaches the patience at the fourth step on the spot.
  for (int i = 0; i <= o.cut_search_patience; ++i) EXPECT_EQ(r.Step(false), o.budget_nodes) << i;
  EXPECT_EQ(r.Step(false), 2 * o.budget_nodes);
  EXPECT_EQ(r.Step(false), 4 * o.budget_nodes);
  // Eight times the budget reaches the search's horizon: not cut, and the next search has the budget.
  EXPECT_LT(r.Step(false, Status::kFound), 8 * o.budget_nodes);
  EXPECT_EQ(r.Step(false), o.budget_nodes);
  EXPECT_EQ(r.Step(false), 2 * o.budget_nodes);
  // Walking on (the first step planned before the robot moved), the limit is the budget again.
  r.Step(true);
  r.Step(true, std::nullopt);
  EXPECT_EQ(r.Step(true), o.budget_nodes);
}

TEST(CutSearch, GrowsAtMostToTheLongestSearchAfterAMiss) {
  const auto robot = sim::LoadRobotModel("johnnie");
  ASSERT_TRUE(robot) << robot.error;
  guidance::GuidanceOptions o = Options();
  o.max_deadline_ms = 2 * o.deadline_ms;
  OnTheSpot r(*robot.value, o);
  for (int i = 0; i <= o.cut_search_patience; ++i) r.Step(false);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.Step(false), 2 * o.budget_nodes) << i;
  o.cut_search_patience = -1;
  EXPECT_NE(o.Validate().find("cut_search_patience"), std::string::npos);
}

}  // namespace
