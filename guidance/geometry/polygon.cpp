#include "guidance/geometry/polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace guidance {

double SignedArea(const Polygon2& poly) {
  double a = 0.0;
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

bool PointInPolygon(const Polygon2& poly, const Eigen::Vector2d& p) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

double DistancePointSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double DistanceToBoundary(const Polygon2& poly, const Eigen::Vector2d& p) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = poly.size(); i < n; ++i) d = std::min(d, DistancePointSegment(p, poly[i], poly[(i + 1) % n]));
  return d;
}

Polygon2 RectangleCorners(const Eigen::Vector2d& centre, double yaw, double length, double width) {
  const Eigen::Vector2d ex(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d ey(-ex.y(), ex.x());
  const double hl = 0.5 * length, hw = 0.5 * width;
  return {centre - hl * ex - hw * ey, centre + hl * ex - hw * ey, centre + hl * ex + hw * ey,
          centre - hl * ex + hw * ey};
}

static double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

bool SegmentsIntersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    return DistancePointSegment(r, p, q) < 1e-12;
  };
  return on(a, b, c) || on(a, b, d) || on(c, d, a) || on(c, d, b);
}

double DistanceAhead(const Polygon2& poly, const Eigen::Vector2d& p, const Eigen::Vector2d& d, bool* hits) {
  // Cyrus-Beck: the line enters the polygon where it crosses the last of the edges facing it, and leaves
  // it at the first of those facing away. Past a corner the entry is where it crosses the near edge's line.
  const double orient = SignedArea(poly) >= 0 ? 1.0 : -1.0;  // outward normal of edge e: orient * (e.y, -e.x)
  double enter = -std::numeric_limits<double>::infinity(), leave = std::numeric_limits<double>::infinity();
  double nearest = leave;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - a;
    nearest = std::min(nearest, (a - p).dot(d));
    const Eigen::Vector2d n = orient * Eigen::Vector2d(e.y(), -e.x());
    const double along = n.dot(d);
    if (std::abs(along) < 1e-12) continue;  // an edge along the line
    const double t = n.dot(a - p) / along;
    if (along < 0) enter = std::max(enter, t);
    else leave = std::min(leave, t);
  }
  if (hits) *hits = std::isfinite(enter) && enter <= leave;
  return std::isfinite(enter) ? enter : nearest;
}

double ConvexDistance(const Polygon2& a, const Polygon2& b) {
  if (PointInPolygon(a, b[0]) || PointInPolygon(b, a[0])) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) {
      const auto &a0 = a[i], &a1 = a[(i + 1) % a.size()], &b0 = b[j], &b1 = b[(j + 1) % b.size()];
      if (SegmentsIntersect(a0, a1, b0, b1)) return 0.0;
      d = std::min({d, DistancePointSegment(a0, b0, b1), DistancePointSegment(b0, a0, a1)});
    }
  return d;
}

}  // namespace guidance
