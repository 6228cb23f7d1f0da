// Line extraction on rendered frames: segments lie on the projected true edges.
#include "guidance/perception/lines.h"
#include "guidance/perception/view.h"
#include "scenes.h"

#include <gtest/gtest.h>

using namespace perception_test;
namespace gp = guidance::perception;

TEST(Lines, EndpointsOnProjectedTrueEdges) {
  for (double yaw : {0.0, 30.0, 60.0}) {
    auto g = EmptyArea();
    Add(g, Box(2.0, 0.1, yaw, 0.4, 0.5, 0.45));
    const auto X = CameraPose(1.7, 35);
    const guidance::Frame f = Render(g, X, 3);
    const gp::Segments segs = gp::ExtractLines(f.left, gp::LineOptions{});
    const gp::View view(f.camera.intrinsics, X);
    int matched = 0;
    double sum = 0;
    int n = 0;
    for (const auto& s : segs) {
      if (s.Length() < 20) continue;
      // The true edge the segment lies along: the closest one in direction and offset.
      double da = 1e9, db = 1e9;
      for (const auto& e : BoxEdges(g)) {
        const auto a = view.ProjectF(e[0]), b = view.ProjectF(e[1]);
        if (!a || !b) continue;
        const Eigen::Vector2d d = (*b - *a).normalized(), nrm(-d.y(), d.x());
        const double ea = std::abs(nrm.dot(s.a - *a)), eb = std::abs(nrm.dot(s.b - *a));
        if (gp::SinAngle(d, s.Dir()) > 0.05 || std::max(ea, eb) >= std::max(da, db)) continue;
        da = ea, db = eb;
      }
      {
        if (da > 3 || db > 3) continue;
        ++matched;
        EXPECT_LT(da, 1.0) << "yaw " << yaw << " seg " << s.a.transpose() << " / " << s.b.transpose();
        EXPECT_LT(db, 1.0) << "yaw " << yaw;
        sum += da + db;
        n += 2;
      }
    }
    EXPECT_GE(matched, 6) << "yaw " << yaw;
    ASSERT_GT(n, 0);
    EXPECT_LT(sum / n, 0.3) << "mean endpoint distance from the true line, yaw " << yaw;
  }
}

TEST(Lines, EmptyFloorGivesOnlyBorderLines) {
  const auto g = EmptyArea();
  const guidance::Frame f = Render(g, CameraPose(1.7, 35), 5);
  const gp::Segments segs = gp::ExtractLines(f.left, gp::LineOptions{});
  // The two side borders, each with an inner and an outer edge of the black band, nothing else.
  EXPECT_EQ(segs.size(), 4u);
}

TEST(Lines, RejectsWrongInput) {
  EXPECT_THROW(gp::ExtractLines(cv::Mat(), gp::LineOptions{}), std::invalid_argument);
  EXPECT_THROW(gp::ExtractLines(cv::Mat(10, 10, CV_32F), gp::LineOptions{}), std::invalid_argument);
  gp::LineOptions bad;
  bad.canny_high = 1;
  EXPECT_FALSE(bad.Validate().empty());
}
