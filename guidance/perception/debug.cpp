#include "guidance/perception/perception.h"
#include "guidance/perception/view.h"

#include <opencv2/imgproc.hpp>

#include <cstdio>

namespace guidance::perception {

namespace {
cv::Point2d P(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }
void Line(cv::Mat& img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const cv::Scalar& c, int w) {
  constexpr int kShift = 4;  // sub-pixel drawing
  cv::line(img, cv::Point(cvRound(a.x() * 16), cvRound(a.y() * 16)), cv::Point(cvRound(b.x() * 16), cvRound(b.y() * 16)),
           c, w, cv::LINE_AA, kShift);
}
}  // namespace

void DrawDebug(cv::Mat& bgr, const Observation& obs, const cv::Mat& gray) {
  if (bgr.empty() && !gray.empty()) cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  if (bgr.empty()) bgr = cv::Mat(obs.K.height > 0 ? obs.K.height : 480, obs.K.width > 0 ? obs.K.width : 640, CV_8UC3, cv::Scalar(0, 0, 0));
  if (bgr.type() == CV_8UC1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
  const SceneAnalysis& sa = obs.scene;
  const cv::Scalar kAll(160, 160, 160), kE(0, 255, 255), kB(0, 200, 0), kG(255, 120, 0), kBase(0, 0, 255),
      kObj(0, 140, 255), kBoundary(255, 0, 255), kModel(255, 0, 200), kFree(0, 255, 0);
  // G_i first so that the lines stay on top.
  for (const auto& obj : sa.objects) {
    std::vector<cv::Point> poly;
    for (const auto& p : obj.region) poly.push_back(cv::Point(cvRound(p.x()), cvRound(p.y())));
    if (poly.size() >= 3) cv::polylines(bgr, poly, true, kG, 1, cv::LINE_AA);
  }
  const Segments& S = sa.segments.empty() ? Segments() : sa.segments;
  if (S.empty()) {
    for (const auto& s : obs.segments) Line(bgr, s.a, s.b, kAll, 1);
  }
  for (size_t i = 0; i < S.size(); ++i) Line(bgr, S[i].a, S[i].b, kAll, 1);
  for (int i : sa.set_e) Line(bgr, S[i].a, S[i].b, kE, 3);
  for (size_t i = 0; i < S.size(); ++i) {
    switch (sa.labels[i]) {
      case SegmentLabel::kBoundary: Line(bgr, S[i].a, S[i].b, kBoundary, 1); break;
      case SegmentLabel::kBase: Line(bgr, S[i].a, S[i].b, kBase, 1); break;
      case SegmentLabel::kObject: Line(bgr, S[i].a, S[i].b, kObj, 2); break;
      case SegmentLabel::kOther: break;
    }
  }
  for (size_t i = 1; i < sa.contour_b.size(); ++i) Line(bgr, sa.contour_b[i - 1], sa.contour_b[i], kB, 1);
  for (const auto& c : sa.corners) cv::circle(bgr, P(c.p), 2, kE, 1, cv::LINE_AA);
  const View view(obs.K, obs.X_FC);
  if (obs.K.Validate().empty() && IsFinite(obs.X_FC)) {
    // Free region outline (dotted by its vertices) and the reconstructed obstacles.
    for (const auto& p : obs.free_region)
      if (const auto m = view.ProjectF({p.x(), p.y(), 0.0})) cv::circle(bgr, P(*m), 1, kFree, -1);
    for (size_t k = 0; k < obs.obstacles.size(); ++k) {
      const Obstacle& o = obs.obstacles[k];
      const bool rect = k < obs.models.size() ? obs.models[k].rectangular : true;
      Eigen::Vector2d lab(1e9, 1e9);
      for (const auto& e : Wireframe(o, rect)) {
        const auto a = view.ProjectF(e[0]), b = view.ProjectF(e[1]);
        if (a && b) {
          Line(bgr, *a, *b, kModel, 1);
          if (a->y() < lab.y()) lab = *a;
        }
      }
      if (lab.x() < 1e8) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s d=%.3f %.2fx%.2fx%.2f%s", Name(o.cls), BaseDistance(o), o.length, o.width, o.height,
                      o.fully_visible ? "" : " partial");
        cv::putText(bgr, buf, cv::Point(cvRound(std::max(2.0, lab.x())), cvRound(std::max(12.0, lab.y() - 4))),
                    cv::FONT_HERSHEY_SIMPLEX, 0.4, kModel, 1, cv::LINE_AA);
      }
    }
  }
  int y = 14;
  for (const auto& m : obs.messages) {
    cv::putText(bgr, m, cv::Point(4, y), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    y += 14;
  }
}

}  // namespace guidance::perception
