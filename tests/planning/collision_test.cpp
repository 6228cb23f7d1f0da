// The Bullet world and the foothold / swing checks on hand-made cases with known answers.
#include "guidance/planning/collision_world.h"
#include "guidance/planning/step_checker.h"
#include "test_robots.h"

#include <gtest/gtest.h>

namespace guidance {
namespace {

using testing::Box;
using testing::Johnnie;
using testing::Stairs;

TEST(CollisionWorld, SweepHitsAndMisses) {
  const CollisionWorld w({{5, 0, 1.0, 0.0, 0.0, 0.1, 0.5, 0.0, 0.2}});
  EXPECT_EQ(w.size(), 1u);
  // Sliding at 0.1 m through a 0.2 m high box: hit, reported with the box's id.
  SweepHit h = w.Sweep({{0, 0, 0.1, 0}, {2, 0, 0.1, 0}}, 0.1, 0.05, 0.05);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.id, 5);
  // The front of the foot (x + 0.1) meets the box face at x = 0.9: fraction 0.4 of the 2 m sweep.
  EXPECT_NEAR(h.fraction, 0.4, 0.01);
  // Above it: no hit; beside it: no hit.
  EXPECT_FALSE(w.Sweep({{0, 0, 0.21, 0}, {2, 0, 0.21, 0}}, 0.1, 0.05, 0.05).hit);
  EXPECT_FALSE(w.Sweep({{0, 0.6, 0.0, 0}, {2, 0.6, 0.0, 0}}, 0.1, 0.05, 0.05).hit);
  // Starting inside it: hit.
  EXPECT_TRUE(w.Sweep({{1.0, 0, 0.05, 0}, {1.0, 0, 0.5, 0}}, 0.1, 0.05, 0.05).hit);
  EXPECT_TRUE(w.Overlap({1.05, 0.3, 0.0, 0.3}, 0.1, 0.05, 0.05).hit);
  EXPECT_FALSE(w.Overlap({1.5, 0.0, 0.0, 0.0}, 0.1, 0.05, 0.05).hit);
}

TEST(StepChecker, StanceOnFloorTreadsAndEdges) {
  const RobotModel j = Johnnie();
  CheckOptions o;
  o.k_sigma = 0;
  const StepChecker c({Stairs(5, 1.0, 0.0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}})}, {}, j, o);
  // Floor, well before the first riser (the foot's half length 0.11).
  StanceResult r = c.CheckStance({1.0 - 0.11 - 0.10, 0.0, 0.0});
  EXPECT_TRUE(r.ok);
  EXPECT_DOUBLE_EQ(r.foothold.z, 0.0);
  // On the floor, the toe keeps stairs_floor_margin (0.06) from the first riser: its place rests on
  // views from where the robot stands. Within it: refused, naming the staircase.
  r = c.CheckStance({1.0 - 0.11 - 0.065, 0.0, 0.0});
  EXPECT_TRUE(r.ok) << r.refusal.detail;
  r = c.CheckStance({1.0 - 0.11 - 0.055, 0.0, 0.0});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.obstacle_id, 5);
  // So does a foot beside it from its side (side views move none of its faces).
  EXPECT_FALSE(c.CheckStance({1.2, 0.5 + 0.06 + 0.055, 0.0}).ok);
  EXPECT_TRUE(c.CheckStance({1.2, 0.5 + 0.06 + 0.065, 0.0}).ok);
  // With a margin of 0.02, as near as that (a riser within the staircase keeps riser_margin, below).
  CheckOptions near = o;
  near.stairs_floor_margin = 0.02;
  const StepChecker cn({Stairs(5, 1.0, 0.0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}})}, {}, j, near);
  EXPECT_TRUE(cn.CheckStance({1.0 - 0.11 - 0.025, 0.0, 0.0}).ok);
  EXPECT_FALSE(cn.CheckStance({1.0 - 0.11 - 0.015, 0.0, 0.0}).ok);
  EXPECT_TRUE(cn.CheckStance({1.2, 0.5 + 0.06 + 0.025, 0.0}).ok);
  // Centred on tread 1: on it, at its height.
  r = c.CheckStance({1.0 + 0.145, 0.2, 0.0});
  ASSERT_TRUE(r.ok) << r.refusal.detail;
  EXPECT_NEAR(r.foothold.z, 0.06, 1e-12);
  EXPECT_EQ(r.foothold.surface, 5000);
  // Toward the staircase's side it keeps tread_end_margin (0.04): 3 cm from it is refused, 5 cm is not.
  EXPECT_FALSE(c.CheckStance({1.0 + 0.145, 0.5 - 0.06 - 0.03, 0.0}).ok);
  EXPECT_TRUE(c.CheckStance({1.0 + 0.145, 0.5 - 0.06 - 0.05, 0.0}).ok);
  // Across the edge between tread 1 and 2: refused as straddling.
  r = c.CheckStance({1.3, 0.0, 0.0});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.kind, RefusalKind::kStance);
  // On the top tread.
  r = c.CheckStance({1.9, 0.0, 0.0});
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.foothold.z, 0.18, 1e-12);
  // Hanging over the side of the staircase: refused.
  EXPECT_FALSE(c.CheckStance({1.9, 0.5, 0.0}).ok);
  // Down on the floor just behind the top (x 2.2): never seen from below, refused, naming the
  // staircase; beyond_stairs_top (0.4) and eps behind it, the floor is the floor again.
  r = c.CheckStance({2.2 + 0.11 + 0.05, 0.0, 0.0});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.obstacle_id, 5);
  EXPECT_TRUE(c.CheckStance({2.2 + 0.4 + 0.11 + 0.05, 0.0, 0.0}).ok);
  CheckOptions open = o;
  open.beyond_stairs_top = 0.0;
  EXPECT_TRUE(StepChecker({Stairs(5, 1.0, 0.0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}})}, {}, j, open)
                  .CheckStance({2.2 + 0.11 + 0.05, 0.0, 0.0})
                  .ok);
}

TEST(StepChecker, SwingOverBarrierNeedsClearanceAndRoom) {
  const RobotModel j = Johnnie();
  const StepChecker c({Box(3, ObstacleClass::kStepOver, 0.3, 0.0, 0.0, 0.04, 0.8, 0.08)}, {}, j, {});
  const Foothold from{{-0.2, 0.0, 0.0}, 0.0, -1};
  // Landing 0.2 m beyond: the swing clears the 0.08 barrier by c at the apex.
  SwingResult r = c.CheckSwing(from, {{0.58, 0.0, 0.0}, 0.0, -1}, 0.05);
  ASSERT_TRUE(r.ok) << r.refusal.detail;
  EXPECT_NEAR(r.apex_z, 0.08 + 0.05, 1e-12);
  // Landing so close behind it that the heel comes down onto it (Delta_a): the sweep hits it.
  r = c.CheckSwing(from, {{0.3 + 0.02 + 0.11 + 0.005, 0.0, 0.0}, 0.0, -1}, 0.05);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.kind, RefusalKind::kSwing);
  EXPECT_EQ(r.refusal.obstacle_id, 3);
  // Too high a barrier for the robot: refused by its limit before any sweep.
  const StepChecker high({Box(4, ObstacleClass::kStepOver, 0.3, 0.0, 0.0, 0.04, 0.8, 0.12)}, {}, j, {});
  r = high.CheckSwing(from, {{0.58, 0.0, 0.0}, 0.0, -1}, 0.05);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.kind, RefusalKind::kLimit);
  // A go-around box is never lifted over: a 0.07 m one lies above the plain swing (c = 0.05) and stops it,
  // though a step-over barrier that high would be cleared.
  const StepChecker box({Box(6, ObstacleClass::kGoAround, 0.3, 0.0, 0.0, 0.04, 0.8, 0.07)}, {}, j, {});
  r = box.CheckSwing(from, {{0.58, 0.0, 0.0}, 0.0, -1}, 0.05);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.kind, RefusalKind::kSwing);
  // Beside the box: free.
  EXPECT_TRUE(box.CheckSwing({{-0.2, 0.6, 0.0}, 0.0, -1}, {{0.58, 0.6, 0.3}, 0.0, -1}, 0.05).ok);
  // Nor is it swung over by a clearance that happens to pass above it: a barrier whose top face was not
  // seen reads as a thin go_around (0.012 x 0.8 x 0.05 m), and the step-over primitive's clearance
  // (0.13) would carry the foot over the part seen and down onto the part unseen. As a step-over
  // barrier of that size it is crossed.
  const StepChecker thin({Box(7, ObstacleClass::kGoAround, 0.3, 0.0, 0.0, 0.012, 0.8, 0.05)}, {}, j, {});
  r = thin.CheckSwing(from, {{0.58, 0.0, 0.0}, 0.0, -1}, 0.13);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.kind, RefusalKind::kSwing);
  EXPECT_EQ(r.refusal.obstacle_id, 7);
  const StepChecker barrier({Box(7, ObstacleClass::kStepOver, 0.3, 0.0, 0.0, 0.012, 0.8, 0.05)}, {}, j, {});
  EXPECT_TRUE(barrier.CheckSwing(from, {{0.58, 0.0, 0.0}, 0.0, -1}, 0.13).ok);
  // Beside it, or from a sole already over it (the map moved after it was set down): not refused for it.
  EXPECT_TRUE(thin.CheckSwing({{-0.2, 0.6, 0.0}, 0.0, -1}, {{0.58, 0.6, 0.0}, 0.0, -1}, 0.13).ok);
  const SwingResult out = thin.CheckSwing({{0.3, 0.0, 0.0}, 0.0, -1}, {{0.6, 0.0, 0.0}, 0.0, -1}, 0.13);
  EXPECT_EQ(out.refusal.detail.find("passes over"), std::string::npos) << out.refusal.detail;
}

// max_rise (0.15 m) is the largest rise between the feet once the swing foot is down. Rises of 0.10 m:
// from tread 1 to tread 3 the swing travels 0.20 m, and the foot standing on tread 2 is one rise from
// either; from the floor to tread 2 the feet would stand 0.20 m apart.
TEST(StepChecker, MaxRiseBoundsTheFeetsHeightApartNotTheSwingsTravel) {
  const RobotModel j = Johnnie();
  const StepChecker c({Stairs(5, 1.0, 0.0, 1.0, {{0.3, 0.10}, {0.3, 0.10}, {0.6, 0.10}})}, {}, j, {});
  const Foothold floor = c.CheckStance({1.0 - 0.11 - 0.10, 0.1, 0.0}).foothold;
  const Foothold tread1 = c.CheckStance({1.0 + 0.15, -0.1, 0.0}).foothold;
  const Foothold tread2 = c.CheckStance({1.3 + 0.15, 0.1, 0.0}).foothold;
  const Foothold tread3 = c.CheckStance({1.6 + 0.15, -0.1, 0.0}).foothold;
  ASSERT_EQ(tread1.surface, 5000);
  ASSERT_EQ(tread3.surface, 5002);
  EXPECT_FALSE(c.CheckRise(tread2, tread3).has_value());
  EXPECT_FALSE(c.CheckRise(tread2, tread1).has_value());
  const SwingResult past = c.CheckSwing(tread1, tread3, 0.05);
  EXPECT_TRUE(past.ok) << past.refusal.detail;
  EXPECT_NEAR(past.apex_z, 0.30 + 0.05, 1e-9);
  const auto apart = c.CheckRise(floor, tread2);
  ASSERT_TRUE(apart.has_value());
  EXPECT_EQ(apart->kind, RefusalKind::kLimit);
  EXPECT_NE(apart->detail.find("max_rise"), std::string::npos) << apart->detail;
}

// A staircase is known from its front: a foot steps onto it from in front of its first riser, never over
// its side (seen from the side, a tread mapped short hides a higher one: generated-johnnie-9 swung into
// its top tread from beside it). Between its treads, and from them, the feet move as the climb needs.
TEST(StepChecker, AStaircaseIsEnteredAcrossItsFirstRiserOnly) {
  const RobotModel j = Johnnie();
  CheckOptions o;
  o.k_sigma = 0;
  const StepChecker c({Stairs(5, 1.0, 0.0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}})}, {}, j, o);
  const Foothold front = c.CheckStance({1.0 - 0.11 - 0.10, 0.2, 0.0}).foothold;
  const Foothold tread1 = c.CheckStance({1.0 + 0.145, 0.2, 0.0}).foothold;
  ASSERT_EQ(tread1.surface, 5000);
  SwingResult r = c.CheckSwing(front, tread1, 0.05);
  EXPECT_TRUE(r.ok) << r.refusal.detail;
  // From the floor beside tread 1 onto it: refused, naming the staircase.
  const Foothold beside = c.CheckStance({1.0 + 0.145, 0.5 + 0.06 + 0.07, 0.0}).foothold;
  ASSERT_EQ(beside.surface, -1);
  r = c.CheckSwing(beside, c.CheckStance({1.0 + 0.145, 0.3, 0.0}).foothold, 0.05);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.refusal.kind, RefusalKind::kSwing);
  EXPECT_EQ(r.refusal.obstacle_id, 5);
  EXPECT_NE(r.refusal.detail.find("over its side"), std::string::npos) << r.refusal.detail;
  // From in front but beyond its side (diagonally onto it): refused too.
  EXPECT_FALSE(c.CheckSwing(c.CheckStance({1.0 - 0.11 - 0.07, 0.75, 0.0}).foothold, tread1, 0.05).ok);
  // Tread to tread, and down from tread 1 to the floor in front: as before.
  const Foothold tread2 = c.CheckStance({1.3 + 0.145, 0.2, 0.0}).foothold;
  EXPECT_TRUE(c.CheckSwing(tread1, tread2, 0.05).ok);
  EXPECT_TRUE(c.CheckSwing(tread1, front, 0.05).ok);
}

// A swing from `from` whose lift over Delta_b hits: refused for a planned foothold, accepted with the
// lift straight up for the foot standing there. Returns the placed foot's result.
SwingResult OnlyThePlacedFootLiftsStraightUp(const StepChecker& c, const Foothold& from, const Foothold& to,
                                             double clearance) {
  const SwingResult planned = c.CheckSwing(from, to, clearance);
  EXPECT_FALSE(planned.ok);
  EXPECT_NE(planned.refusal.detail.find("lift"), std::string::npos) << planned.refusal.detail;
  const SwingResult placed = c.CheckSwing(from, to, clearance, true);
  EXPECT_TRUE(placed.ok) << placed.refusal.detail;
  EXPECT_TRUE(placed.vertical_lift);
  return placed;
}

// A toe close to the riser it is to climb (set down before the map moved that riser 1 cm nearer): the lift
// over Delta_b (0.05) would drive it into the riser. Planned there, refused; the foot standing there now
// lifts straight up, and the result says so (the guidance then commands a lift run of 0). Farther back
// the lift keeps its run.
TEST(StepChecker, AToeAtTheRiserLiftsStraightUp) {
  const RobotModel j = Johnnie();
  CheckOptions o;
  o.k_sigma = 0;
  const StepChecker c({Stairs(5, 1.0, 0.0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}})}, {}, j, o);
  const Foothold tread2 = c.CheckStance({1.3 + 0.145, 0.0, 0.0}).foothold;
  ASSERT_NEAR(tread2.z, 0.12, 1e-12);
  const Foothold near{{1.3 - 0.012 - 0.11, -0.2, 0.0}, 0.06, 5000};
  SwingResult r = OnlyThePlacedFootLiftsStraightUp(c, near, tread2, 0.05);
  // The profile it was checked with: straight up, then across at the apex.
  const auto p = SwingProfile(near, tread2, r.apex_z, j.margins, true);
  ASSERT_GE(p.size(), 3u);
  EXPECT_DOUBLE_EQ(p[1].x, p[0].x);
  EXPECT_DOUBLE_EQ(p[1].z, r.apex_z);
  // The diagonal lift alone hits the riser.
  const auto diagonal = SwingProfile(near, tread2, r.apex_z, j.margins);
  EXPECT_GT(diagonal[1].x, diagonal[0].x + 0.04);
  const Foothold back{{1.0 + 0.13, -0.2, 0.0}, 0.06, 5000};
  r = c.CheckSwing(back, tread2, 0.05, true);
  ASSERT_TRUE(r.ok) << r.refusal.detail;
  EXPECT_FALSE(r.vertical_lift);
}

// The trailing foot behind a barrier it straddles, its toe 1 cm from it (the map moved the barrier after
// the foot was set down): lifting over Delta_b drives it into the barrier. A planned foothold there is
// refused (a plan keeps the seed's Delta_b); the foot standing there now lifts straight up and over.
TEST(StepChecker, AFootAlreadyAtABarrierLiftsStraightUpOutOfIt) {
  const RobotModel j = Johnnie();
  const StepChecker c({Box(3, ObstacleClass::kStepOver, 0.3, 0.0, 0.0, 0.04, 0.8, 0.08)}, {}, j, {});
  const Foothold behind{{0.3 - 0.02 - 0.01 - 0.11, 0.0, 0.0}, 0.0, -1};
  const Foothold beyond{{0.58, 0.0, 0.0}, 0.0, -1};
  const SwingResult r = OnlyThePlacedFootLiftsStraightUp(c, behind, beyond, 0.13);
  EXPECT_NEAR(r.apex_z, 0.08 + 0.13, 1e-12);
}

// The trailing foot set down just outside a barrier's margin, its toe 1 mm from it (johnnie-low-barrier,
// noise seed 1, the barrier yawed 19.6 degrees): it may stand there, but Bullet's collision skin around
// the enlarged barrier reaches over its toe. Its lift straight up met that skin, so no swing was left
// and the robot stood straddling the barrier. Straight up moves toward nothing: the raw barrier decides.
TEST(StepChecker, AFootJustOutsideABarriersMarginLiftsStraightUp) {
  const RobotModel j = Johnnie();
  const StepChecker c({Box(3, ObstacleClass::kStepOver, 0.3, 0.0, 0.0, 0.04, 0.8, 0.08)}, {}, j, {});
  double x = 0.3 - 0.02 - 0.11;  // the toe at the barrier's face: walk back to the margin's edge
  while (!c.CheckStance({x, 0.0, 0.0}).ok) x -= 0.0005;
  const Foothold behind{{x, 0.0, 0.0}, 0.0, -1};
  ASSERT_LT(0.3 - 0.02 - (x + 0.11), 0.05);  // within a few cm of the barrier
  const SwingResult r = OnlyThePlacedFootLiftsStraightUp(c, behind, {{0.58, 0.0, 0.0}, 0.0, -1}, 0.13);
  EXPECT_NEAR(r.apex_z, 0.08 + 0.13, 1e-12);
}

// A foot that stands within a box's margin (eps1 = 0.02; the map moved the box after the foot was set
// down) may lift out of it: away from the box the swing passes, its lift checked against the raw box.
// Toward the box or landing in the margin it is refused as ever.
TEST(StepChecker, AFootWithinAMarginMayLiftOutOfIt) {
  const RobotModel j = Johnnie();
  const StepChecker c({Box(3, ObstacleClass::kGoAround, 1.0, 0.0, 0.0, 0.4, 0.5, 0.45)}, {}, j, {});
  const double side = 0.25 + 0.06;  // the foot's side on the box's side face
  const Foothold in_margin{{1.0, side + 0.01, 0.0}, 0.0, -1};
  ASSERT_FALSE(c.CheckStance(in_margin.pose).ok);  // it could not be planned there
  const SwingResult out = c.CheckSwing(in_margin, {{1.3, side + 0.15, 0.0}, 0.0, -1}, 0.05);
  EXPECT_TRUE(out.ok) << out.refusal.detail;
  // Along the box, landing still in its margin: the set-down hits the enlarged box.
  EXPECT_FALSE(c.CheckSwing(in_margin, {{1.15, side + 0.01, 0.0}, 0.0, -1}, 0.05).ok);
  // Standing 2 mm from the box and turning toward it: the lift itself hits the raw box.
  const Foothold close{{1.0, side + 0.002, 0.0}, 0.0, -1};
  EXPECT_FALSE(c.CheckSwing(close, {{1.25, side + 0.15, -0.5}, 0.0, -1}, 0.05).ok);
}

TEST(StepChecker, UncertaintyEnlargesObstacles) {
  const RobotModel j = Johnnie();
  Obstacle b = Box(3, ObstacleClass::kGoAround, 1.0, 0.0, 0.0, 0.4, 0.5, 0.45);
  const Pose2 near{1.0 - 0.2 - 0.02 - 0.11 - 0.01, 0.0, 0.0};  // 1 cm outside eps1
  EXPECT_TRUE(StepChecker({b}, {}, j, {}).CheckStance(near).ok);
  b.sigma_pos = 0.01;  // k_sigma 2: 2 cm more
  EXPECT_FALSE(StepChecker({b}, {}, j, {}).CheckStance(near).ok);
}

TEST(StepChecker, SwingProfileFollowsSeed001Fig3) {
  const SecurityMargins m{0.02, 0.02, 0.05, 0.05};
  const auto p = SwingProfile({{0, 0, 0}, 0.0, -1}, {{0.6, 0, 0}, 0.06, -1}, 0.2, m);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_NEAR(p[1].x, 0.05, 1e-12);
  EXPECT_NEAR(p[1].z, 0.2, 1e-12);
  EXPECT_NEAR(p[2].x, 0.55, 1e-12);
  EXPECT_NEAR(p[3].z, 0.06, 1e-12);
  // Shorter than Delta_b + Delta_a: both scaled, no flat part.
  const auto q = SwingProfile({{0, 0, 0}, 0.0, -1}, {{0.05, 0, 0}, 0.0, -1}, 0.1, m);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_NEAR(q[1].x, 0.025, 1e-12);
}

}  // namespace
}  // namespace guidance
