// Scene analysis: set E, contour B, the free region D and the walking-area boundary.
#include "guidance/perception/perception.h"
#include "scenes.h"

#include <gtest/gtest.h>

using namespace perception_test;
namespace gp = guidance::perception;

TEST(Scene, FreeRegionStopsAtTheBoxBase) {
  auto g = EmptyArea();
  Add(g, Box(2.0, 0.0, 0, 0.4, 0.5, 0.45));
  const guidance::Frame f = Render(g, CameraPose(1.7, 35), 11);
  const gp::Observation obs = gp::Perceive(f, Johnnie(), gp::PerceptionOptions{});
  ASSERT_TRUE(obs.flags.Trusted());
  ASSERT_GE(obs.free_region.size(), 4u);
  ASSERT_EQ(obs.scene.objects.size(), 1u);
  EXPECT_EQ(obs.scene.boundary_chains.size(), 2u);  // both side borders of the area
  // In front of the box's near edge (x = 1.8) the floor is free, up to 2 cm from it.
  for (double y = -0.2; y <= 0.2; y += 0.05) {
    EXPECT_TRUE(guidance::PointInPolygon(obs.free_region, {1.78, y})) << y;
    EXPECT_FALSE(guidance::PointInPolygon(obs.free_region, {1.82, y})) << y;
  }
  // Nothing of the box's footprint is free.
  for (double x = 1.82; x < 2.2; x += 0.04)
    for (double y = -0.23; y < 0.24; y += 0.04) EXPECT_FALSE(guidance::PointInPolygon(obs.free_region, {x, y}));
  // The vertices along the near edge lie on the true edge within 2 cm.
  int on_edge = 0;
  for (const auto& p : obs.free_region)
    if (std::abs(p.y()) <= 0.26 && p.x() > 1.5 && p.x() < 2.1) {
      EXPECT_NEAR(p.x(), 1.8, 0.02);
      ++on_edge;
    }
  EXPECT_GE(on_edge, 2);
  // The side borders (y = +-2) were seen where they are.
  ASSERT_FALSE(obs.boundary_F.empty());
  for (const auto& e : obs.boundary_F)
    for (const auto& p : e) EXPECT_NEAR(std::abs(p.y()), 2.0, 0.1 + 0.03);
}

TEST(Scene, LabelsBaseBoundaryAndObjectEdges) {
  auto g = EmptyArea();
  Add(g, Box(2.0, 0.1, 30, 0.4, 0.5, 0.45));
  const guidance::Frame f = Render(g, CameraPose(1.7, 35), 12);
  const gp::Observation obs = gp::Perceive(f, Johnnie(), gp::PerceptionOptions{});
  int base = 0, boundary = 0, object = 0;
  for (const auto& s : obs.segments) {
    base += s.label == guidance::SegmentLabel::kBase;
    boundary += s.label == guidance::SegmentLabel::kBoundary;
    object += s.label == guidance::SegmentLabel::kObject;
  }
  EXPECT_EQ(base, 2);       // two visible base edges of a turned box
  EXPECT_GE(boundary, 2);
  EXPECT_GE(object, 5);     // near vertical, silhouette verticals, top edges
  ASSERT_EQ(obs.scene.objects.size(), 1u);
  EXPECT_GE(obs.scene.objects[0].region.size(), 4u);  // G_i
}
