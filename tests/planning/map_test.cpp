#include "guidance/map/local_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace guidance {
namespace {

Obstacle Obs(double x, double y, double yaw, double sigma, ObstacleClass cls = ObstacleClass::kGoAround) {
  Obstacle o;
  o.cls = cls;
  o.pose = {x, y, yaw};
  o.length = 0.4, o.width = 0.5, o.height = 0.45;
  o.sigma_pos = sigma, o.sigma_size = sigma, o.sigma_yaw = 0.02;
  return o;
}

Polygon2 Rect(double x0, double x1, double y0, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// The shipped scenario's staircase (three steps, first riser at x = 1.0), fully seen.
Obstacle ThreeStepStairs() {
  Obstacle stairs = Obs(1.6, 0.0, 0.0, 0.01, ObstacleClass::kStairs);
  stairs.length = 1.2, stairs.width = 1.0, stairs.height = 0.18;
  stairs.steps = {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}};
  return stairs;
}

// A partly seen piece centred at (x, 0), axis-aligned.
Obstacle Piece(double x, double length, double width, double height, double sigma) {
  Obstacle o = Obs(x, 0.0, 0.0, sigma);
  o.length = length, o.width = width, o.height = height, o.fully_visible = false;
  return o;
}

// One update of the map with `seen` seen in the region `visible`.
void SeeOnce(LocalMap& map, const std::vector<Obstacle>& seen, const Polygon2& visible) {
  MapObservation a;
  a.visible_F = visible;
  a.obstacles = seen;
  map.Update(a);
}
void SeeOnce(LocalMap& map, const Obstacle& o, const Polygon2& visible) { SeeOnce(map, std::vector<Obstacle>{o}, visible); }

// One update in which `view` is offered as a refinement of the map's only track.
void Refine(LocalMap& map, const Obstacle& view, const Polygon2& visible) {
  MapObservation a;
  a.visible_F = visible;
  a.refinements = {{map.obstacles().at(0).id, view}};
  map.Update(a);
}

// The map after `o` was seen whole settled_views times in the region `visible`.
void Settle(LocalMap& map, const Obstacle& o, const Polygon2& visible) {
  MapObservation a;
  a.visible_F = visible;
  a.obstacles = {o};
  for (int i = 0; i < map.options().settled_views; ++i) map.Update(a);
}

TEST(LocalMap, FusionShrinksUncertaintyByInverseVariance) {
  LocalMap map;
  MapObservation a;
  a.obstacles = {Obs(2.00, 0.10, 0.0, 0.02)};
  a.visible_F = Rect(0.5, 4, -1.5, 1.5);
  map.Update(a);
  MapObservation b = a;
  b.obstacles = {Obs(2.04, 0.10, 0.0, 0.02)};
  const MapUpdateStats s = map.Update(b);
  EXPECT_EQ(s.fused, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& o = map.obstacles()[0];
  EXPECT_NEAR(o.pose.x, 2.02, 1e-12);                 // equal weights: the mean
  EXPECT_NEAR(o.sigma_pos, 0.02 / std::sqrt(2.0), 1e-12);
  // A sharper observation pulls harder: weights 1/0.02^2 and 1/0.005^2.
  MapObservation c = a;
  c.obstacles = {Obs(2.10, 0.10, 0.0, 0.005)};
  map.Update(c);
  const double w1 = 1 / (0.02 * 0.02 / 2), w2 = 1 / (0.005 * 0.005);
  EXPECT_NEAR(map.obstacles()[0].pose.x, (w1 * 2.02 + w2 * 2.10) / (w1 + w2), 1e-12);
  EXPECT_NEAR(map.obstacles()[0].sigma_pos, 1 / std::sqrt(w1 + w2), 1e-12);
  EXPECT_EQ(map.obstacles()[0].id, 0);
}

TEST(LocalMap, BoxYawAmbiguityByPiAndHalfPi) {
  LocalMap map;
  MapObservation a;
  a.obstacles = {Obs(2.0, 0.0, 0.1, 0.01)};
  map.Update(a);
  a.obstacles = {Obs(2.0, 0.0, 0.1 + kPi, 0.01)};  // the same box seen with its axes flipped
  map.Update(a);
  EXPECT_NEAR(map.obstacles()[0].pose.yaw, 0.1, 1e-9);
  Obstacle swapped = Obs(2.0, 0.0, 0.1 + kPi / 2, 0.01);
  std::swap(swapped.length, swapped.width);
  a.obstacles = {swapped};
  map.Update(a);
  EXPECT_NEAR(map.obstacles()[0].pose.yaw, 0.1, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].length, 0.4, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].width, 0.5, 1e-9);
}

// A barrier 0.8 m wide, then a close-up full view of a 0.02 m piece of it (the rest cut off): the piece
// confirms the track but must not shrink it; a fuller view of a sliver track replaces it.
TEST(LocalMap, AViewThatDisagreesInSizeKeepsTheLargerFootprint) {
  LocalMap map;
  MapObservation a;
  a.visible_F = Rect(0.1, 4, -1.5, 1.5);
  Obstacle barrier = Obs(0.5, 0.0, 0.0, 0.01, ObstacleClass::kStepOver);
  barrier.length = 0.04, barrier.width = 0.80, barrier.height = 0.08;
  a.obstacles = {barrier};
  map.Update(a);
  Obstacle piece = barrier;
  piece.pose.y = 0.2, piece.width = 0.02, piece.sigma_pos = piece.sigma_size = 0.002;
  a.obstacles = {piece};
  const MapUpdateStats s = map.Update(a);
  EXPECT_EQ(s.confirmed, 1);
  EXPECT_EQ(s.fused, 0);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].width, 0.80, 1e-12);
  EXPECT_NEAR(map.obstacles()[0].pose.y, 0.0, 1e-12);

  LocalMap boxes;
  Obstacle sliver = Obs(1.0, 0.0, 0.0, 0.01);
  sliver.length = 0.012;  // a box's front face taken for the whole box
  a.obstacles = {sliver};
  boxes.Update(a);
  a.obstacles = {Obs(1.19, 0.0, 0.0, 0.01)};  // the whole 0.4 x 0.5 box
  boxes.Update(a);
  ASSERT_EQ(boxes.obstacles().size(), 1u);
  EXPECT_NEAR(boxes.obstacles()[0].length, 0.4, 1e-12);
  EXPECT_NEAR(boxes.obstacles()[0].pose.x, 1.19, 1e-12);
  EXPECT_EQ(boxes.obstacles()[0].id, 0);
}

// Two views that each see only part of a box bound its size from below: the track takes the larger.
TEST(LocalMap, PartialViewsBoundTheSizeFromBelow) {
  LocalMap map;
  MapObservation a;
  Obstacle p1 = Obs(2.0, 0.0, 0.0, 0.01);
  p1.fully_visible = false, p1.length = 0.30, p1.width = 0.20;
  Obstacle p2 = p1;
  p2.length = 0.10, p2.width = 0.45;
  a.obstacles = {p1};
  map.Update(a);
  a.obstacles = {p2};
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].length, 0.30, 1e-12);
  EXPECT_NEAR(map.obstacles()[0].width, 0.45, 1e-12);
}

// Two pieces of a wall wider than the view, seen a little apart: the track covers both wholly (a mean
// of their centres with the larger width would leave an end of each outside it).
TEST(LocalMap, PartialPiecesOfOneObstacleAreCoveredWhole) {
  LocalMap map;
  MapObservation a;
  Obstacle p1 = Obs(2.0, 0.0, 0.0, 0.01);
  p1.fully_visible = false, p1.length = 0.30, p1.width = 1.0;  // y in [-0.5, 0.5]
  Obstacle p2 = p1;
  p2.pose.y = 0.25;  // y in [-0.25, 0.75]
  a.obstacles = {p1};
  map.Update(a);
  a.obstacles = {p2};
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  EXPECT_NEAR(t.pose.y, 0.125, 1e-9);
  EXPECT_NEAR(t.width, 1.25, 1e-9);
  EXPECT_NEAR(t.pose.x, 2.0, 1e-9);
  EXPECT_NEAR(t.length, 0.30, 1e-9);
}

// The same piece of a wall seen again and again, its yaw a little off each time (standing in front of
// it): the track stays the piece's size. Bounding both along the fused yaw had grown it by its turn at
// every view, to 3.6 m from 1.3 m over 40 steps in a generated scene.
TEST(LocalMap, RepeatedViewsOfOnePieceDoNotGrowIt) {
  LocalMap map;
  MapObservation a;
  Obstacle p = Obs(2.0, 0.0, 0.0, 0.01);
  p.fully_visible = false, p.length = 0.30, p.width = 1.3;
  std::mt19937 rng(3);
  std::normal_distribution<double> yaw(0.0, 0.01);
  for (int i = 0; i < 200; ++i) {
    Obstacle v = p;
    v.pose.yaw = yaw(rng);
    a.obstacles = {v};
    map.Update(a);
  }
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  // Bounded by the piece turned by the largest yaw error (about 3 sigma): 1.3 * 0.03 and 0.3 + 1.3 * 0.03.
  EXPECT_LT(t.width, 1.3 + 0.05);
  EXPECT_LT(t.length, 0.30 + 0.05);
  EXPECT_NEAR(t.pose.x, 2.0, 0.03);
}

// A foot set down where a partly seen piece was mapped proves that part floor, not the rest: the piece
// is cut back to beyond the sole (a box first seen cut by the image's lower edge, its near side read
// under the feet, stays in the map), and goes only when nothing of it is left. A fully seen box and a
// barrier under the same foot stay whole (the map disagreeing with the feet there is a real error).
TEST(LocalMap, APartlySeenPieceUnderAFootIsCutBackToBeyondIt) {
  LocalMap map;
  MapObservation a;
  Obstacle piece = Obs(1.0, 0.0, 0.0, 0.01);  // x 0.8 to 1.2, y -0.25 to 0.25
  piece.fully_visible = false;
  Obstacle box = Obs(1.0, 1.0, 0.0, 0.01);
  Obstacle barrier = Obs(1.0, -1.0, 0.0, 0.01, ObstacleClass::kStepOver);
  barrier.fully_visible = false;
  a.obstacles = {piece, box, barrier};
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 3u);
  const std::vector<Polygon2> soles = {Rect(0.75, 0.97, 0.9, 1.02), Rect(0.75, 0.97, -0.06, 0.06),
                                       Rect(0.75, 0.97, -1.02, -0.9)};
  EXPECT_TRUE(map.TrimPartialUnder(soles).empty());
  ASSERT_EQ(map.obstacles().size(), 3u);
  // The largest part beyond the sole: x 0.97 to 1.2 at full width (the slabs beside it are smaller).
  const Obstacle& cut = map.obstacles()[0];
  EXPECT_NEAR(cut.pose.x, 1.085, 1e-9);
  EXPECT_NEAR(cut.pose.y, 0.0, 1e-9);
  EXPECT_NEAR(cut.length, 0.23, 1e-9);
  EXPECT_NEAR(cut.width, 0.5, 1e-9);
  EXPECT_FALSE(cut.fully_visible);
  for (int k : {1, 2}) {
    EXPECT_NEAR(map.obstacles()[k].pose.x, 1.0, 1e-12);
    EXPECT_NEAR(map.obstacles()[k].length, 0.4, 1e-12);
  }
  // Away from every sole nothing changes; a sole over all of the piece removes it.
  EXPECT_TRUE(map.TrimPartialUnder({Rect(3.0, 3.2, 0.0, 0.1)}).empty());
  EXPECT_NEAR(map.obstacles()[0].length, 0.23, 1e-12);
  const std::vector<int> removed = map.TrimPartialUnder({Rect(0.9, 1.3, -0.3, 0.3)});
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_EQ(removed[0], 0);
  ASSERT_EQ(map.obstacles().size(), 2u);
  EXPECT_EQ(map.obstacles()[0].id, 1);
  EXPECT_EQ(map.obstacles()[1].id, 2);
}

// A box seen from above and cut by the image's lower edge, its top taken for floor farther off, reads as
// a piece 1.26 m long with no measured size (the dashboard's dropped box at 1 m, a barrier behind it).
// A measured piece lying within it replaces that guess; one reaching outside it only confirms it.
TEST(LocalMap, AMeasuredPieceWithinAGuessReplacesIt) {
  LocalMap map;
  const Polygon2 visible = Rect(0.1, 3, -1.5, 1.5);
  Obstacle guess = Piece(0.78, 1.26, 0.69, 1.6, 0.002);
  guess.sigma_size = 0.5;
  SeeOnce(map, guess, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle outside = Piece(1.3, 0.43, 0.61, 0.45, 0.005);  // x 1.085 to 1.515: past the guess's end
  EXPECT_FALSE(MeasuresGuess(outside, map.obstacles()[0], map.options()));
  const Obstacle within = Piece(1.01, 0.43, 0.61, 0.45, 0.005);
  ASSERT_TRUE(MeasuresGuess(within, map.obstacles()[0], map.options()));
  Refine(map, outside, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].length, 1.26, 1e-9);
  Refine(map, within, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  EXPECT_EQ(t.id, 0);
  EXPECT_NEAR(t.pose.x, 1.01, 1e-9);
  EXPECT_NEAR(t.length, 0.43, 1e-9);
  EXPECT_NEAR(t.width, 0.61, 1e-9);
  EXPECT_NEAR(t.height, 0.45, 1e-9);
  EXPECT_FALSE(t.fully_visible);
  // Measured now: a later guess over it is no refinement.
  EXPECT_FALSE(MeasuresGuess(within, t, map.options()));
}

// A staircase seen first from its side as a piece 0.77 m wide, then from in front as a piece 1.14 m wide
// that covers the first (generated-johnnie-2005): the track grows to cover it. It used to stay the
// first piece, 0.37 m short of the staircase's edge, and the robot walking past that edge hit a riser.
// A view that covers only part of the track (another piece beside it) does not grow it.
TEST(LocalMap, AWiderPartialViewCoveringAPieceGrowsIt) {
  LocalMap map;
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  Obstacle side = Piece(2.15, 0.3, 0.774, 0.108, 0.003);
  side.pose.y = -0.19;
  SeeOnce(map, side, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  Obstacle front = Piece(2.37, 0.735, 1.137, 0.256, 0.002);
  front.pose.y = -0.03;
  Obstacle beside = Piece(2.37, 0.735, 0.5, 0.256, 0.002);
  beside.pose.y = 0.4;
  EXPECT_TRUE(ExtendsPiece(front, map.obstacles()[0], map.options()));
  EXPECT_FALSE(ExtendsPiece(beside, map.obstacles()[0], map.options()));
  Refine(map, beside, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].width, 0.774, 1e-9);
  Refine(map, front, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  EXPECT_EQ(t.id, 0);
  EXPECT_NEAR(t.pose.x - 0.5 * t.length, 2.0, 1e-9);   // the near face stays
  EXPECT_NEAR(t.pose.x + 0.5 * t.length, 2.7375, 1e-9);
  EXPECT_NEAR(t.pose.y - 0.5 * t.width, -0.5985, 1e-9);
  EXPECT_NEAR(t.pose.y + 0.5 * t.width, 0.5385, 1e-9);
  EXPECT_NEAR(t.height, 0.256, 1e-9);
  EXPECT_FALSE(t.fully_visible);
}

// A box confirmed by several full views keeps its size and place when one odd view (its outline taken
// for a round object from an oblique angle) disagrees; a young track would take the larger footprint.
TEST(LocalMap, ASettledTrackIsNotReplacedByOneOddView) {
  LocalMap map;
  MapObservation a;
  a.visible_F = Rect(0.1, 4, -1.5, 1.5);
  a.obstacles = {Obs(1.0, 0.0, 0.15, 0.01)};
  for (int i = 0; i < map.options().settled_views; ++i) map.Update(a);
  Obstacle round = Obs(0.95, -0.03, 0.0, 0.005);
  round.length = round.width = 0.53;
  a.obstacles = {round};
  const MapUpdateStats s = map.Update(a);
  EXPECT_EQ(s.confirmed, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].length, 0.4, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].width, 0.5, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].pose.x, 1.0, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].pose.yaw, 0.15, 1e-9);
}

// A partial view of a fully seen obstacle, centred on it but of another class (the first step of a
// staircase seen close up as a box cut by the image's edge), is a piece of it: it moves the track's face
// towards the robot onto the face it saw, changes neither size, class nor steps, and adds no track. A
// piece whose face lies far from the track's near face (the next riser) only confirms it.
TEST(LocalMap, APartialViewRefinesTheNearFaceOfAFullTrack) {
  LocalMap map;
  MapObservation a;
  a.visible_F = Rect(0.1, 4, -1.5, 1.5);
  const Obstacle stairs = ThreeStepStairs();
  a.obstacles = {stairs};
  map.Update(a);
  // Near face at 1.02 (the track's at 1.00), sharper than the track: the track moves by the fused shift.
  Obstacle piece = Obs(1.17, 0.0, 0.0, 0.005);
  piece.fully_visible = false, piece.length = 0.3, piece.width = 1.0, piece.height = 1.0;
  a.obstacles = {piece};
  MapUpdateStats s = map.Update(a);
  EXPECT_EQ(s.fused, 1);
  EXPECT_EQ(s.added, 0);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const double w_t = 1 / (0.01 * 0.01), w_a = 1 / (0.005 * 0.005);
  const Obstacle& t = map.obstacles()[0];
  EXPECT_EQ(t.cls, ObstacleClass::kStairs);
  EXPECT_NEAR(t.pose.x, 1.6 + 0.02 * w_a / (w_t + w_a), 1e-9);
  EXPECT_NEAR(t.length, 1.2, 1e-12);
  EXPECT_EQ(t.steps.size(), 3u);
  EXPECT_LT(t.sigma_pos, 0.005);
  // The second riser (0.30 m further) seen as a box: confirms only.
  Obstacle riser = piece;
  riser.pose.x += 0.30;
  a.obstacles = {riser};
  const double x_before = map.obstacles()[0].pose.x;
  s = map.Update(a);
  EXPECT_EQ(s.confirmed, 1);
  EXPECT_EQ(s.added, 0);
  EXPECT_NEAR(map.obstacles()[0].pose.x, x_before, 1e-12);
}

// A box first seen from afar with a far edge taken for its base sits 0.27 m too far: the close,
// sharper partial view moves the track's near face onto the one it saw.
TEST(LocalMap, ASharperCloseUpMovesAWronglyPlacedBox) {
  LocalMap map;
  MapObservation a;
  a.visible_F = Rect(0.1, 4, -1.5, 1.5);
  a.obstacles = {Obs(1.47, 0.0, 0.0, 0.02)};  // near face at 1.27
  map.Update(a);
  Obstacle close = Obs(1.05, 0.0, 0.0, 0.003);  // near face at 1.00, the box cut by the image's edge
  close.fully_visible = false, close.length = 0.1;
  a.obstacles = {close};
  EXPECT_EQ(map.Update(a).fused, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].pose.x, 1.20, 1e-9);  // near face 1.00, the track's 0.4 m length kept
  EXPECT_NEAR(map.obstacles()[0].length, 0.4, 1e-12);
  EXPECT_NEAR(map.obstacles()[0].sigma_pos, 0.003, 1e-12);
}

// Perception missing an obstacle in view for the frames of one step does not erase it.
TEST(LocalMap, ADropoutOverOneStepKeepsTheTrack) {
  LocalMap map;
  MapObservation a;
  a.visible_F = Rect(0.1, 4, -1.5, 1.5);
  a.obstacles = {Obs(2.0, 0.0, 0.0, 0.01)};
  map.Update(a);
  MapObservation nothing;
  nothing.visible_F = a.visible_F;
  for (int i = 0; i + 1 < map.options().misses_to_remove; ++i) EXPECT_EQ(map.Update(nothing).removed, 0);
  EXPECT_GE(map.options().misses_to_remove, 7);  // more than a step's steady-phase frames
  EXPECT_EQ(map.Update(nothing).removed, 1);
}

// A barrier in view but not recognised (close up its far edge reads as the boundary) stays however
// many frames miss it; seen as floor, it goes at once. So does anything as low (low_height), whatever
// its class: a barrier whose top face was not seen reads as a thin go_around. A box missed as often goes.
TEST(LocalMap, AMissedBarrierGoesOnlyWhenSeenAsFloor) {
  MapOptions opt;
  opt.misses_to_remove = 2;
  LocalMap map(opt);
  MapObservation a;
  Obstacle barrier = Obs(1.0, 0.0, 0.0, 0.01, ObstacleClass::kStepOver);
  barrier.length = 0.05, barrier.width = 0.7, barrier.height = 0.03;
  Obstacle thin = Obs(1.0, -1.0, 0.0, 0.01);  // go_around, its depth a lower bound
  thin.length = 0.012, thin.width = 0.7, thin.height = 0.09, thin.fully_visible = false;
  a.obstacles = {barrier, Obs(1.0, 1.5, 0.0, 0.01), thin};
  a.visible_F = Rect(0.3, 3, -2, 2);
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 3u);
  ASSERT_GT(Obs(1.0, 1.5, 0.0, 0.01).height, map.options().low_height);
  MapObservation missed;
  missed.visible_F = a.visible_F;
  for (int i = 0; i < 10; ++i) map.Update(missed);
  ASSERT_EQ(map.obstacles().size(), 2u);
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kStepOver);
  EXPECT_EQ(map.obstacles()[1].cls, ObstacleClass::kGoAround);
  EXPECT_NEAR(map.obstacles()[1].pose.y, -1.0, 1e-12);
  MapObservation floor = missed;
  floor.free_region_F = Rect(0.3, 3, -2, 2);
  EXPECT_EQ(map.Update(floor).removed, 2);
  EXPECT_TRUE(map.obstacles().empty());
}

// A place where perception saw edges it could not make an object of (a dark barrier whose top face is
// not told from its front) holds the track there: missed, it would be walked into.
TEST(LocalMap, ATrackWhereSomethingUnexplainedIsSeenIsNotMissed) {
  MapOptions opt;
  opt.misses_to_remove = 2;
  LocalMap map(opt);
  MapObservation a;
  a.obstacles = {Obs(1.0, 0.0, 0.0, 0.01), Obs(1.0, 1.5, 0.0, 0.01)};
  a.visible_F = Rect(0.3, 3, -2, 2);
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 2u);
  ASSERT_GT(map.obstacles()[0].height, map.options().low_height);
  MapObservation held;
  held.visible_F = a.visible_F;
  held.held_F = {Rect(0.78, 0.79, -0.3, 0.3)};  // a sliver on the first track's near face
  for (int i = 0; i < 10; ++i) map.Update(held);
  ASSERT_EQ(map.obstacles().size(), 1u);  // the second, with nothing seen at its place, is gone
  EXPECT_NEAR(map.obstacles()[0].pose.y, 0.0, 1e-12);
  // Floor seen over it removes it all the same.
  held.free_region_F = Rect(0.3, 3, -2, 2);
  EXPECT_EQ(map.Update(held).removed, 1);
  // Non-finite held places are refused, nothing applied.
  MapObservation bad;
  bad.held_F = {{{0, 0}, {std::nan(""), 1}, {1, 1}}};
  EXPECT_THROW(map.Update(bad), std::invalid_argument);
}

// A track's place is not seen empty while something else is seen there: a staircase seen whole once,
// then its steps read as boxes (no staircase's class, so another track) for more frames than removal
// takes, stays, and so does the box beside it that the boxes overlap. A track with nothing seen at its
// place goes (generated-johnnie-1003: the staircase removed so, its far half left unmapped, a foot
// was set on it).
TEST(LocalMap, ATrackOverlappedByWhatIsSeenIsNotMissed) {
  MapOptions opt;
  opt.misses_to_remove = 2;
  LocalMap map(opt);
  const Polygon2 visible = Rect(0.1, 4, -2, 2);
  Obstacle lone = Obs(1.0, 1.5, 0.0, 0.01);
  SeeOnce(map, {ThreeStepStairs(), lone}, visible);
  ASSERT_EQ(map.obstacles().size(), 2u);
  Obstacle steps_as_box = Obs(1.2, 0.0, 0.0, 0.01);  // the first two steps, 0.4 m of 1.2
  ASSERT_GT(steps_as_box.height, map.options().low_height);
  for (int i = 0; i < 10; ++i) SeeOnce(map, steps_as_box, visible);
  ASSERT_EQ(map.obstacles().size(), 2u);  // the lone box, nothing seen at its place, is gone
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kStairs);
  EXPECT_EQ(map.obstacles()[1].cls, ObstacleClass::kGoAround);
  EXPECT_NEAR(map.obstacles()[1].pose.x, 1.2, 1e-12);
  // The boxes no longer seen, the staircase's place in view and empty: it goes as any track does.
  for (int i = 0; i < opt.misses_to_remove; ++i) SeeOnce(map, std::vector<Obstacle>{}, visible);
  EXPECT_TRUE(map.obstacles().empty());
}

TEST(LocalMap, KeepsOutOfViewRemovesWhenSeenEmpty) {
  MapOptions opt;
  opt.misses_to_remove = 2;
  LocalMap map(opt);
  MapObservation a;
  a.obstacles = {Obs(2.0, 0.0, 0.0, 0.01), Obs(2.0, 2.0, 0.0, 0.01)};
  a.visible_F = Rect(0.5, 4, -3, 3);
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 2u);
  // Looking elsewhere: nothing observed, nothing in view: both kept.
  MapObservation away;
  away.visible_F = Rect(5, 8, -1, 1);
  for (int i = 0; i < 5; ++i) map.Update(away);
  EXPECT_EQ(map.obstacles().size(), 2u);
  // The first box's place is in view but empty: one miss keeps it, the second removes it.
  MapObservation empty;
  empty.visible_F = Rect(0.5, 4, -1, 1);
  empty.obstacles = {};
  EXPECT_EQ(map.Update(empty).removed, 0);
  const MapUpdateStats s = map.Update(empty);
  EXPECT_EQ(s.removed, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].pose.y, 2.0, 1e-12);  // the one out of view stays
  // Seen as free floor: removed at once.
  // Its centre seen as free floor but the footprint not wholly in view: kept (a tread taken for floor).
  MapObservation glimpse;
  glimpse.visible_F = Rect(1, 3, 1.9, 3);
  glimpse.free_region_F = Rect(1, 3, 1.9, 3);
  EXPECT_EQ(map.Update(glimpse).removed, 0);
  // In view and seen as free floor: removed at once.
  MapObservation free;
  free.visible_F = Rect(1, 3, 1, 3);
  free.free_region_F = Rect(1, 3, 1, 3);
  EXPECT_EQ(map.Update(free).removed, 1);
  EXPECT_TRUE(map.obstacles().empty());
}

// The shipped staircase, seen once already, seen whole until it is settled while every other track is
// seen where it is (confirmed, so never missed). Returns how many tracks those updates removed.
int SettleStairsConfirmingTheRest(LocalMap& map) {
  int removed = 0;
  for (int i = 1; i < map.options().settled_views; ++i) {
    MapObservation b;
    b.visible_F = Rect(0.1, 4, -1.5, 1.5);
    b.obstacles = {ThreeStepStairs()};
    for (const Obstacle& t : map.obstacles())
      if (t.cls != ObstacleClass::kStairs) b.confirmed_ids.push_back(t.id);
    removed += map.Update(b).removed;
  }
  return removed;
}

// A wall piece mapped from afar where a staircase later settles (its first riser's edge taken for a
// wall's face, 0.3 m deep and 1 m high): once the staircase is settled the piece goes, since objects do
// not stand inside one another (generated-johnnie-2015 stood blocked in front of such a piece). A partly
// seen piece beside the staircase stays, and so does one on a staircase not yet settled.
TEST(LocalMap, AWallPieceOnASettledStaircaseIsAnEarlierViewOfIt) {
  LocalMap map;
  const Obstacle wall = Piece(1.15, 0.3, 1.0, 1.0, 0.005);  // on the first two treads
  Obstacle beside = Piece(1.15, 0.3, 0.4, 1.0, 0.005);
  beside.pose.y = -1.0;
  SeeOnce(map, {wall, beside}, Rect(0.1, 4, -1.5, 1.5));
  ASSERT_EQ(map.obstacles().size(), 2u);
  SeeOnce(map, ThreeStepStairs(), Rect(0.1, 4, -1.5, 1.5));
  ASSERT_EQ(map.obstacles().size(), 3u);  // not settled yet: all kept
  EXPECT_EQ(SettleStairsConfirmingTheRest(map), 1);
  ASSERT_EQ(map.obstacles().size(), 2u);
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kGoAround);
  EXPECT_NEAR(map.obstacles()[0].pose.y, -1.0, 1e-12);
  EXPECT_EQ(map.obstacles()[1].cls, ObstacleClass::kStairs);
}

// Standing on a settled staircase, the camera sees its upper steps close up and from above: heights read
// so had moved its top 2.2 cm above the sole standing on it (generated-johnnie-2132), and the map then
// contradicted the feet. Such views confirm it; from the floor the same view still measures its rises.
TEST(LocalMap, ViewsFromOnASettledStaircaseDoNotChangeItsProfile) {
  Obstacle higher = ThreeStepStairs();
  for (auto& st : higher.steps) st.rise = 0.07;
  higher.height = 0.21;
  for (const bool on_it : {false, true}) {
    LocalMap map;
    Settle(map, ThreeStepStairs(), Rect(0.1, 4, -1.5, 1.5));
    Obstacle view = higher;
    if (on_it) {
      map.MoveToNextFoot({{1.45, 0.0, 0.0}, 0.12});  // onto tread 2
      view.pose.x -= 1.45, view.z = -0.12;
    }
    MapObservation b;
    b.visible_F = on_it ? Rect(-1.4, 2.5, -1.5, 1.5) : Rect(0.1, 4, -1.5, 1.5);
    b.obstacles = {view};
    const MapUpdateStats st = map.Update(b);
    ASSERT_EQ(map.obstacles().size(), 1u) << on_it;
    const Obstacle& t = map.obstacles()[0];
    if (on_it) {
      EXPECT_EQ(st.confirmed, 1);
      for (const auto& k : t.steps) EXPECT_NEAR(k.rise, 0.06, 1e-12);
      EXPECT_NEAR(t.z, -0.12, 1e-12);
    } else {
      EXPECT_GT(t.steps[0].rise, 0.061);  // fused toward the view's 7 cm
    }
  }
}

// Views of a staircase misread before it settled, seen whole and no higher than its top: the square
// around steps taken for a round thing (1.77 m wide and 7 cm high, larger than the staircase), a
// tread's front edge taken for a barrier. Once the staircase is settled they go (in 35 of the 46
// generated scenes where johnnie stood blocked at a staircase, such a track was on it). A box beside it
// stays, and so does a taller piece on it: something the staircase does not explain (in
// generated-johnnie-2021 the second riser it lacked, read as a 0.3 m wall).
TEST(LocalMap, ATrackCentredOnASettledStaircaseNoHigherThanItIsAMisreadViewOfIt) {
  LocalMap map;
  Obstacle round = Obs(1.5, 0.1, 0.0, 0.01);
  round.length = round.width = 1.77, round.height = 0.067;
  Obstacle sliver = Obs(1.3, 0.0, 0.0, 0.005, ObstacleClass::kStepOver);
  sliver.length = 0.02, sliver.width = 1.2, sliver.height = 0.06;
  Obstacle box = Obs(1.5, -1.1, 0.0, 0.005);  // fully seen, 0.4 x 0.5, its centre 0.6 m beside the stairs
  Obstacle wall = Obs(1.9, -0.2, 0.0, 0.005);  // on the top tread, 0.3 m high: above the top (0.18)
  wall.length = 0.09, wall.width = 0.6, wall.height = 0.3;
  SeeOnce(map, {round, sliver, box, wall}, Rect(0.1, 4, -1.5, 1.5));
  ASSERT_EQ(map.obstacles().size(), 4u);
  SeeOnce(map, ThreeStepStairs(), Rect(0.1, 4, -1.5, 1.5));
  ASSERT_EQ(map.obstacles().size(), 5u);  // not settled yet: all kept
  EXPECT_EQ(SettleStairsConfirmingTheRest(map), 2);
  ASSERT_EQ(map.obstacles().size(), 3u);
  EXPECT_NEAR(map.obstacles()[0].pose.y, -1.1, 1e-12);  // the box
  EXPECT_NEAR(map.obstacles()[1].height, 0.3, 1e-12);   // the wall
  EXPECT_EQ(map.obstacles()[2].cls, ObstacleClass::kStairs);
}

// A settled staircase seen close up or from the side: a riser read as a wall, a tread with its
// neighbours read as a box. Such views lying on it confirm it and add no track (a phantom box on the
// stairs kept the robot off them). Its centre seen as floor while its first riser is not (a tread
// taken for floor, the riser below the image) removes nothing.
TEST(LocalMap, ViewsLyingOnASettledStaircaseAreItsPieces) {
  LocalMap map;
  Settle(map, ThreeStepStairs(), Rect(0.1, 4, -1.5, 1.5));
  Obstacle wall = Obs(1.3, 0.0, 0.0, 0.003);  // a fully seen go-around "box" on tread 2
  wall.length = 0.17, wall.width = 0.9, wall.height = 0.48;
  MapObservation b;
  b.visible_F = Rect(1.1, 2.4, -0.6, 0.6);
  b.obstacles = {wall};
  const MapUpdateStats s = map.Update(b);
  EXPECT_EQ(s.added, 0);
  EXPECT_EQ(s.confirmed, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kStairs);
  EXPECT_NEAR(map.obstacles()[0].pose.x, 1.6, 0.003);
  // The whole staircase in view, its centre and the far treads seen as floor, the first riser not.
  MapObservation tread;
  tread.visible_F = Rect(0.5, 3, -1, 1);
  tread.free_region_F = Rect(1.3, 3, -1, 1);
  for (int i = 0; i < map.options().misses_to_remove - 1; ++i) EXPECT_EQ(map.Update(tread).removed, 0);
  // All of it seen as floor: gone.
  MapObservation gone;
  gone.visible_F = Rect(0.5, 3, -1, 1);
  gone.free_region_F = Rect(0.5, 3, -1, 1);
  EXPECT_EQ(map.Update(gone).removed, 1);
}

// Close up, a settled staircase is seen in pieces or not at all: in view and unmatched it stays (a
// misread close view must not remove the stairs the robot is about to climb). A smaller staircase lying
// on it (one step read as a staircase of its own) is a piece of it, not a second track.
TEST(LocalMap, ASettledStaircaseGoesOnlyWhenSeenAsFloor) {
  LocalMap map;
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  Settle(map, ThreeStepStairs(), visible);
  Obstacle step = ThreeStepStairs();
  step.pose.x = 1.15, step.length = 0.3, step.height = 0.06, step.steps = {{0.3, 0.06}};
  MapObservation close;
  close.visible_F = visible;
  close.obstacles = {step};
  for (int i = 0; i < 3 * map.options().misses_to_remove; ++i) {
    ASSERT_EQ(map.Update(close).added, 0) << i;
    close.obstacles.clear();
  }
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kStairs);
  EXPECT_NEAR(map.obstacles()[0].length, 1.2, 1e-12);
  MapObservation gone;
  gone.visible_F = visible;
  gone.free_region_F = Rect(0.5, 3, -1, 1);
  EXPECT_EQ(map.Update(gone).removed, 1);
}

// A staircase first seen two steps high, then whole (its landing came into view): one track that gains
// the third step, its first riser where it was. (The views' centres lie 0.3 m apart: matched by centre,
// the whole view had become a second staircase beside a two-step one the planner climbed.)
TEST(LocalMap, AStaircaseSeenFartherUpGainsItsSteps) {
  LocalMap map;
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  Obstacle two = ThreeStepStairs();
  two.steps.pop_back();
  two.length = 0.6, two.height = 0.12, two.pose.x = 1.3;
  Settle(map, two, visible);
  MapObservation whole;
  whole.visible_F = visible;
  whole.obstacles = {ThreeStepStairs()};
  const MapUpdateStats s = map.Update(whole);
  EXPECT_EQ(s.added, 0);
  EXPECT_EQ(s.fused, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  ASSERT_EQ(t.steps.size(), 3u);
  EXPECT_NEAR(t.steps[2].depth, 0.6, 1e-9);
  EXPECT_NEAR(t.length, 1.2, 1e-9);
  EXPECT_NEAR(t.height, 0.18, 1e-9);
  EXPECT_NEAR(t.pose.x - 0.5 * t.length, 1.0, 1e-9);  // the first riser
}

// The views of a settled staircase that agree with its steps refine them, a smaller one (two of the
// three steps) as well as a whole one; one odd view (a riser's top taken for the next riser's foot) is
// ignored; views that keep disagreeing from the first riser on replace the profile.
TEST(LocalMap, AStaircaseProfileFollowsTheViewsThatAgree) {
  LocalMap map;
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  Settle(map, ThreeStepStairs(), visible);
  MapObservation view;
  view.visible_F = visible;
  Obstacle odd = ThreeStepStairs();
  odd.steps = {{0.45, 0.06}, {0.15, 0.06}, {0.6, 0.06}};
  view.obstacles = {odd};
  EXPECT_EQ(map.Update(view).confirmed, 1);
  EXPECT_NEAR(map.obstacles()[0].steps[0].depth, 0.3, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].steps[1].depth, 0.3, 1e-9);

  Obstacle two = ThreeStepStairs();
  two.steps = {{0.32, 0.06}, {0.28, 0.06}};
  two.length = 0.6, two.height = 0.12, two.pose.x = 1.3;
  view.obstacles = {two};
  const double before = map.obstacles()[0].steps[0].depth;
  EXPECT_EQ(map.Update(view).fused, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  EXPECT_GT(t.steps[0].depth, before + 0.001);
  EXPECT_LT(t.steps[0].depth, 0.32);
  EXPECT_NEAR(t.length, t.steps[0].depth + t.steps[1].depth + t.steps[2].depth, 1e-12);
  ASSERT_EQ(t.steps.size(), 3u);

  Obstacle other = ThreeStepStairs();
  other.steps = {{0.42, 0.06}, {0.18, 0.06}, {0.6, 0.06}};
  view.obstacles = {other};
  for (int i = 0; i < map.options().settled_views - 1; ++i) map.Update(view);
  EXPECT_LT(map.obstacles()[0].steps[0].depth, 0.33);
  map.Update(view);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_NEAR(map.obstacles()[0].steps[0].depth, 0.42, 1e-9);
  EXPECT_NEAR(map.obstacles()[0].steps[1].depth, 0.18, 1e-9);
}

// A view of fewer steps never replaces a settled profile, however often it disagrees: a staircase read
// whole with its upper risers missed had replaced a right three-step profile by one 0.81 m tread, and a
// foot met the second riser (generated-johnnie-2193).
TEST(LocalMap, AStaircaseIsNeverCutShortByViewsOfFewerSteps) {
  LocalMap map;
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  Settle(map, ThreeStepStairs(), visible);
  Obstacle one = ThreeStepStairs();
  one.steps = {{0.81, 0.06}};
  one.length = 0.81, one.height = 0.06, one.pose.x = 1.0 + 0.405;
  for (int i = 0; i < 3 * map.options().settled_views; ++i) SeeOnce(map, one, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  ASSERT_EQ(t.steps.size(), 3u);
  EXPECT_NEAR(t.length, 1.2, 1e-9);
  EXPECT_NEAR(t.height, 0.18, 1e-9);
}

// While a settled staircase is seen, a track reaching beyond its top stays: the whole staircase's
// outline seen as a box, taller and longer than the profile, may be the steps the profile lacks (dropped
// by misses, it had left a third step unmapped under a foot, generated-johnnie-2048). One on the
// staircase goes (TreadsSeenWhereAPhantomStandsOnAStaircaseAreTheStaircases).
TEST(LocalMap, ATrackBeyondASettledStaircasesTopStaysWhileTheStaircaseIsSeen) {
  MapOptions opt;
  opt.misses_to_remove = 2;
  LocalMap map(opt);
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  Obstacle outline = Obs(1.8, 0.0, 0.0, 0.01);  // from the first riser (1.0) to 2.6, the staircase ends at 2.2
  outline.length = 1.6, outline.width = 1.0, outline.height = 0.25;
  SeeOnce(map, {ThreeStepStairs(), outline}, visible);
  ASSERT_EQ(map.obstacles().size(), 2u);
  for (int i = 0; i < 10; ++i) SeeOnce(map, ThreeStepStairs(), visible);
  ASSERT_EQ(map.obstacles().size(), 2u);
  EXPECT_NEAR(map.obstacles()[1].length, 1.6, 1e-9);
  // Nothing seen any more: it goes as any track does (the settled staircase only when seen as floor).
  for (int i = 0; i < opt.misses_to_remove; ++i) SeeOnce(map, std::vector<Obstacle>{}, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kStairs);
}

// The feet are where they are: a riser mapped a little under a sole moves clear of it, the tread a sole
// stands on is as high as the sole; a contradiction beyond max_fit, or a sole beside the staircase,
// changes nothing. (A tread mapped 5 mm higher than the foot on it had stopped a robot on the stairs:
// "the current foot stands inside the staircase".)
TEST(LocalMap, AStaircaseFitsTheFeetStandingOnIt) {
  const Polygon2 visible = Rect(0.1, 4, -1.5, 1.5);
  auto sole = [](double x, double y) { return RectangleCorners({x, y}, 0.0, 0.22, 0.12); };
  {
    LocalMap map;
    Settle(map, ThreeStepStairs(), visible);  // risers at 1.0, 1.3, 1.6; far end 2.2
    // On tread 1, 5 mm lower than mapped, its toe 1 cm over riser 2.
    EXPECT_EQ(map.FitStairsToFeet({{sole(1.2, 0.0), 0.055}}).size(), 1u);
    const Obstacle& t = map.obstacles()[0];
    EXPECT_NEAR(t.steps[0].depth, 0.3 + 0.011, 1e-9);
    EXPECT_NEAR(t.pose.x - 0.5 * t.length, 1.0, 1e-9);  // the first riser stays
    EXPECT_NEAR(t.steps[0].rise, 0.055, 1e-9);
    EXPECT_NEAR(t.steps[0].rise + t.steps[1].rise, 0.12, 1e-9);  // tread 2 keeps its height
    EXPECT_NEAR(t.length, 1.211, 1e-9);
  }
  {
    LocalMap map;
    Settle(map, ThreeStepStairs(), visible);
    // On tread 2, its heel 1 cm behind riser 2: that riser is nearer, tread 1 shallower.
    map.FitStairsToFeet({{sole(1.4, 0.0), 0.12}});
    const Obstacle& t = map.obstacles()[0];
    EXPECT_NEAR(t.steps[0].depth, 0.3 - 0.011, 1e-9);
    EXPECT_NEAR(t.steps[1].depth, 0.3 + 0.011, 1e-9);
    EXPECT_NEAR(t.length, 1.2, 1e-9);
  }
  {
    LocalMap map;
    Settle(map, ThreeStepStairs(), visible);
    // On the floor, its toe 1 cm over the first riser: the staircase begins beyond it.
    map.FitStairsToFeet({{sole(0.9, 0.0), 0.0}});
    EXPECT_NEAR(map.obstacles()[0].pose.x - 0.5 * map.obstacles()[0].length, 1.011, 1e-9);
  }
  {
    LocalMap map;
    Settle(map, ThreeStepStairs(), visible);
    const Obstacle before = map.obstacles()[0];
    EXPECT_TRUE(map.FitStairsToFeet({{sole(1.24, 0.0), 0.06}}).empty());  // 5 cm over riser 2
    EXPECT_TRUE(map.FitStairsToFeet({{sole(0.9, 1.0), 0.0}}).empty());    // beside the staircase
    EXPECT_EQ(map.obstacles()[0].pose.x, before.pose.x);
    EXPECT_EQ(map.obstacles()[0].steps[0].depth, before.steps[0].depth);
  }
}

// Beside a staircase a partial view shows a riser or a tread from the side: it confirms the staircase
// and moves none of its faces (such views had pushed one 10 cm sideways under a robot walking by it).
TEST(LocalMap, BesideAStaircaseAPartialViewMovesNothing) {
  LocalMap map;
  Obstacle stairs = ThreeStepStairs();
  stairs.pose.x = 0.4, stairs.pose.y = 0.9;  // the robot (the origin) beside it, 0.4 m from its side face
  const Polygon2 visible = Rect(-1, 3, -1.5, 2.5);
  Settle(map, stairs, visible);
  const Obstacle before = map.obstacles()[0];
  Obstacle piece = Obs(-0.05, 0.45, 0.0, 0.002);  // tread 1's side edge seen as a thin box, 4 cm nearer
  piece.length = 0.3, piece.width = 0.02, piece.height = 0.06, piece.fully_visible = false;
  MapObservation side;
  side.visible_F = visible;
  side.obstacles = {piece};
  const MapUpdateStats s = map.Update(side);
  EXPECT_EQ(s.added, 0);
  EXPECT_EQ(s.confirmed, 1);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].pose.y, before.pose.y);
  EXPECT_EQ(map.obstacles()[0].pose.x, before.pose.x);

  // Seen at an angle from in front, its first riser is the near face and is refined as ever (without
  // it the shipped scenario's seed 5 walked into a first riser mapped 1 cm too far).
  LocalMap front;
  stairs.pose.x = 1.6;  // the first riser at 1.0, the robot 1 m before it and 0.9 m to the side
  Settle(front, stairs, visible);
  const double x_before = front.obstacles()[0].pose.x;
  Obstacle riser = Obs(1.0 - 0.01 + 0.15, 0.9, 0.0, 0.002);  // tread 1 seen as a wall, 1 cm nearer
  riser.length = 0.3, riser.width = 1.0, riser.height = 0.9, riser.fully_visible = false;
  side.obstacles = {riser};
  front.Update(side);
  EXPECT_LT(front.obstacles()[0].pose.x, x_before - 0.005);
}

// In front of a staircase, a piece along its side (a tread's side edge read as a thin box, its end
// 3.5 cm past the first riser) shows no riser, beside the staircase or just within it: the riser stays.
// A tread seen across it, 1 cm farther, still refines it (generated-johnnie-2150 had its first riser
// moved 3 cm under the toe by such a side edge).
TEST(LocalMap, InFrontOfAStaircaseAPieceAlongItsSideMovesNoRiser) {
  LocalMap map;
  const Obstacle stairs = ThreeStepStairs();  // the first riser at 1.0, 1 m wide, the robot 1 m before it
  const Polygon2 visible = Rect(-1, 3, -1.5, 1.5);
  Settle(map, stairs, visible);
  const Obstacle before = map.obstacles()[0];
  for (const double y : {-0.52, -0.45}) {
    Obstacle side = Piece(1.0 + 0.035 + 0.15, 0.3, 0.012, 0.06, 0.002);
    side.pose.y = y;
    SeeOnce(map, side, visible);
    ASSERT_EQ(map.obstacles().size(), 1u) << y;
    EXPECT_EQ(map.obstacles()[0].pose.x, before.pose.x) << y;
    EXPECT_EQ(map.obstacles()[0].sigma_pos, before.sigma_pos) << y;
  }
  SeeOnce(map, Piece(1.0 + 0.01 + 0.15, 0.3, 1.0, 0.06, 0.002), visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_GT(map.obstacles()[0].pose.x, before.pose.x + 0.005);
}

// A round thing fitted once to a staircase's outline, taller than the staircase, before the staircase had
// settled: the treads seen in its place afterwards are the staircase's, not its, so it is missed and goes
// (generated-johnnie-11 stood before such a phantom for ten steps). A tread's view lies on the staircase
// before anything else mapped there.
TEST(LocalMap, TreadsSeenWhereAPhantomStandsOnAStaircaseAreTheStaircases) {
  LocalMap map;
  const Obstacle stairs = ThreeStepStairs();  // the first riser at 1.0
  const Polygon2 visible = Rect(-1, 3, -1.5, 1.5);
  Obstacle phantom = Obs(1.25, 0.1, 0.0, 0.002);
  phantom.length = phantom.width = 0.735, phantom.height = 1.08;
  SeeOnce(map, {stairs, phantom}, visible);
  ASSERT_EQ(map.obstacles().size(), 2u);
  Settle(map, stairs, visible);
  Obstacle tread = Piece(1.15, 0.3, 1.0, 0.06, 0.002);  // tread 1 as a box, where the phantom stands
  EXPECT_EQ(TrackUnder(tread, map.obstacles(), 0.1)->cls, ObstacleClass::kStairs);
  EXPECT_EQ(TrackUnder(tread, {phantom}, 0.1)->cls, ObstacleClass::kGoAround);
  // A piece reaching past the staircase's end is of what was mapped there, not of the staircase.
  Obstacle beyond = Piece(2.3, 0.3, 1.0, 0.1, 0.002), top = beyond;
  top.pose.x = 2.35;
  EXPECT_EQ(TrackUnder(beyond, {stairs, top}, 0.1)->pose.x, 2.35);
  tread.pose.y = 3.0;
  EXPECT_EQ(TrackUnder(tread, map.obstacles(), 0.1), nullptr);
  tread.pose.y = 0.0;
  for (int i = 0; i < map.options().misses_to_remove; ++i) SeeOnce(map, tread, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].cls, ObstacleClass::kStairs);
}

// A staircase seen in part from afar (two steps, the second as deep as the image showed it), then whole:
// one track, the whole staircase, from its first riser on. Its centre lies 0.32 m from the first view's,
// beyond the gate by centres, and the two had stayed two staircases 2 cm apart (generated-johnnie-8: the
// feet found no place on either).
TEST(LocalMap, AStaircaseSeenInPartThenWholeIsOneTrack) {
  LocalMap map;
  const Polygon2 visible = Rect(-1, 3, -1.5, 1.5);
  Obstacle part = ThreeStepStairs();  // the first riser at 1.0
  part.steps = {{0.3, 0.06}, {0.3, 0.06}};
  part.length = 0.6, part.height = 0.12, part.pose.x = 1.3, part.fully_visible = false;
  SeeOnce(map, part, visible);
  Obstacle whole = ThreeStepStairs();
  whole.pose.x += 0.02;
  SeeOnce(map, whole, visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  EXPECT_TRUE(t.fully_visible);
  EXPECT_EQ(t.steps.size(), 3u);
  EXPECT_NEAR(t.pose.x - 0.5 * t.length, 1.02, 1e-9);
  // A later whole view fuses into it as into any staircase.
  SeeOnce(map, ThreeStepStairs(), visible);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_LT(map.obstacles()[0].pose.x - 0.5 * map.obstacles()[0].length, 1.02 - 0.005);
}

// A track seen but not measured (confirmed_ids): kept, and nothing of it changes, its uncertainty least
// of all (copies of a track fused into it had made it look ever surer while the robot stood).
TEST(LocalMap, ConfirmedTracksStayAsTheyAre) {
  LocalMap map;
  MapObservation a;
  a.visible_F = Rect(0.5, 4, -1.5, 1.5);
  a.obstacles = {Obs(2.0, 0.1, 0.0, 0.02)};
  map.Update(a);
  const Obstacle before = map.obstacles()[0];
  MapObservation seen;
  seen.visible_F = a.visible_F;
  seen.confirmed_ids = {before.id, 77};  // an id the map does not have is ignored
  for (int i = 0; i < 3 * map.options().misses_to_remove; ++i) EXPECT_EQ(map.Update(seen).removed, 0);
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].sigma_pos, before.sigma_pos);
  EXPECT_EQ(map.obstacles()[0].pose.x, before.pose.x);
  seen.confirmed_ids.clear();
  int removed = 0;
  for (int i = 0; i < map.options().misses_to_remove; ++i) removed += map.Update(seen).removed;
  EXPECT_EQ(removed, 1);
}

// Standing on tread 1, a close partial view shows the next riser (the near face of what it sees): it
// refines the staircase there, as a partial view in front of it refines the first riser.
TEST(LocalMap, OnAStaircaseACloseViewRefinesTheNextRiser) {
  LocalMap map;
  Obstacle stairs = ThreeStepStairs();
  stairs.pose.x = 1.6 - 1.15;  // the robot (the origin) on tread 1: risers at -0.15, 0.15, 0.45
  const Polygon2 visible = Rect(-1, 3, -1.5, 1.5);
  Settle(map, stairs, visible);
  const Obstacle before = map.obstacles()[0];
  SeeOnce(map, Piece(0.15 + 0.012 + 0.15, 0.3, 1.0, 0.9, 0.002), visible);  // tread 2 as a wall, 12 mm farther
  ASSERT_EQ(map.obstacles().size(), 1u);
  const Obstacle& t = map.obstacles()[0];
  const double w_t = 1 / (before.sigma_pos * before.sigma_pos), w_a = 1 / (0.002 * 0.002);
  EXPECT_NEAR(t.pose.x - before.pose.x, 0.012 * w_a / (w_t + w_a), 1e-9);
  EXPECT_LT(t.sigma_pos, before.sigma_pos);
  EXPECT_EQ(t.length, before.length);
  EXPECT_EQ(t.cls, ObstacleClass::kStairs);
}

// A partial view of a staircase whose near face lies 4 cm from the riser it would refine shows another
// of its edges there (a tread's front, the end of its side): the riser stays. Within face_gate (5 cm)
// such a view had moved a well-seen first riser 5 cm, and the next swing hit it.
TEST(LocalMap, AStaircasePartialViewFarFromTheRiserMovesNothing) {
  LocalMap map;
  Obstacle stairs = ThreeStepStairs();  // the first riser at 1.0, the robot 1 m before it
  const Polygon2 visible = Rect(-1, 3, -1.5, 1.5);
  Settle(map, stairs, visible);
  const Obstacle before = map.obstacles()[0];
  SeeOnce(map, Piece(1.0 + 0.04 + 0.34, 0.68, 1.0, 0.06, 0.001), visible);  // two treads, their front 4 cm farther
  ASSERT_EQ(map.obstacles().size(), 1u);
  EXPECT_EQ(map.obstacles()[0].pose.x, before.pose.x);
  EXPECT_EQ(map.obstacles()[0].sigma_pos, before.sigma_pos);
}

TEST(LocalMap, MoveToNextFootAndBackIsExact) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  LocalMap map;
  MapObservation a;
  for (int i = 0; i < 30; ++i) a.obstacles.push_back(Obs(3 * u(rng) + 4, 3 * u(rng), 3 * u(rng), 0.01));
  a.boundary_F = Rect(-1, 8, -2, 2);
  map.Update(a);
  const std::vector<Obstacle> before = map.obstacles();
  const Polygon2 boundary = map.boundary();
  double max_err = 0;
  for (int k = 0; k < 200; ++k) {
    const Odometry odo{{0.4 * u(rng), 0.3 * u(rng), 0.5 * u(rng)}, 0.1 * u(rng)};
    map.MoveToNextFoot(odo);
    map.MoveToNextFoot({odo.X_F0F1.Inverse(), -odo.dz});
  }
  for (size_t i = 0; i < before.size(); ++i) {
    const Obstacle& o = map.obstacles()[i];
    max_err = std::max({max_err, std::abs(o.pose.x - before[i].pose.x), std::abs(o.pose.y - before[i].pose.y),
                        std::abs(WrapAngle(o.pose.yaw - before[i].pose.yaw)), std::abs(o.z - before[i].z)});
    EXPECT_GT(o.sigma_pos, before[i].sigma_pos);  // odometry noise only adds uncertainty
  }
  for (size_t i = 0; i < boundary.size(); ++i) max_err = std::max(max_err, (map.boundary()[i] - boundary[i]).norm());
  EXPECT_LE(max_err, 1e-9);
  RecordProperty("move_and_back_max_error", std::to_string(max_err));
}

// Dead reckoning: every step adds its own part whatever its length, and parts by the distance and the
// turn; the heading's part moves an obstacle by its distance from the new foot.
TEST(LocalMap, EveryStepAddsOdometryNoiseByItsLengthTurnAndLever) {
  LocalMap map;
  MapObservation a;
  a.obstacles = {Obs(2.0, 0.0, 0.0, 0.004)};
  map.Update(a);
  const MapOptions& o = map.options();
  map.MoveToNextFoot({{0.3, 0.4, 0.1}, 0.0});
  const double travelled = 0.5;
  const double s_pos = std::hypot(o.odometry_sigma_per_step, o.odometry_sigma_per_m * travelled);
  const double s_yaw = std::hypot(o.odometry_sigma_yaw_per_step,
                                  o.odometry_sigma_yaw_per_rad * 0.1 + o.odometry_sigma_yaw_per_m * travelled);
  const Obstacle& t = map.obstacles()[0];
  const double r = t.pose.p().norm();
  EXPECT_NEAR(t.sigma_pos, std::sqrt(0.004 * 0.004 + s_pos * s_pos + r * s_yaw * r * s_yaw), 1e-12);
  EXPECT_NEAR(t.sigma_yaw, std::hypot(0.02, s_yaw), 1e-12);
  // A step of the simulated robots (5 mm, 0.3 deg of noise each) grows a sigma by at least that much.
  EXPECT_GE(s_pos, 0.005);
  EXPECT_GE(s_yaw, DegToRad(0.29));
}

TEST(LocalMap, MoveIntoNextFootFrame) {
  LocalMap map;
  MapObservation a;
  a.obstacles = {Obs(2.0, 0.5, 0.0, 0.01)};
  map.Update(a);
  map.MoveToNextFoot({{0.3, 0.2, kPi / 2}, 0.05});
  const Obstacle& o = map.obstacles()[0];
  // The new foot at (0.3, 0.2) facing +y: the obstacle is 0.3 ahead (x) and 1.7 to the right (-y).
  EXPECT_NEAR(o.pose.x, 0.3, 1e-12);
  EXPECT_NEAR(o.pose.y, -1.7, 1e-12);
  EXPECT_NEAR(o.pose.yaw, -kPi / 2, 1e-12);
  EXPECT_NEAR(o.z, -0.05, 1e-12);
}

TEST(LocalMap, BadInputThrowsWithAReason) {
  LocalMap map;
  MapObservation a;
  a.obstacles = {Obs(std::nan(""), 0, 0, 0.01)};
  EXPECT_THROW(map.Update(a), std::invalid_argument);
  EXPECT_THROW(map.MoveToNextFoot({{0, std::nan(""), 0}, 0}), std::invalid_argument);
  // A refinement's view is checked like any other, before anything is applied.
  Obstacle guess = Piece(0.78, 1.26, 0.69, 1.6, 0.002);
  guess.sigma_size = 0.5;
  a.obstacles = {guess};
  map.Update(a);
  ASSERT_EQ(map.obstacles().size(), 1u);
  MapObservation r;
  r.refinements = {{map.obstacles()[0].id, Piece(1.01, 0.43, std::nan(""), 0.45, 0.005)}};
  EXPECT_THROW(map.Update(r), std::invalid_argument);
  EXPECT_NEAR(map.obstacles()[0].length, 1.26, 1e-12);
  MapOptions bad;
  bad.misses_to_remove = 0;
  EXPECT_NE(bad.Validate().find("misses_to_remove"), std::string::npos);
  EXPECT_THROW(LocalMap{bad}, std::invalid_argument);
  for (double v : {-0.01, std::nan("")}) {
    MapOptions o;
    o.min_trimmed_extent = v;
    EXPECT_NE(o.Validate().find("min_trimmed_extent"), std::string::npos) << v;
    o = MapOptions{};
    o.unmeasured_sigma = v;
    EXPECT_NE(o.Validate().find("unmeasured_sigma"), std::string::npos) << v;
  }
}

}  // namespace
}  // namespace guidance
