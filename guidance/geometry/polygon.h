#pragma once
// Simple planar polygons on the floor (vertices in order, either orientation).
#include <Eigen/Core>
#include <vector>

namespace guidance {

using Polygon2 = std::vector<Eigen::Vector2d>;

double SignedArea(const Polygon2& poly);
bool PointInPolygon(const Polygon2& poly, const Eigen::Vector2d& p);
// Distance from p to the polygon's boundary (>= 0).
double DistanceToBoundary(const Polygon2& poly, const Eigen::Vector2d& p);
double DistancePointSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b);
// The four corners of an oriented rectangle, counter-clockwise.
Polygon2 RectangleCorners(const Eigen::Vector2d& centre, double yaw, double length, double width);
// Shortest distance between two convex polygons (0 when they overlap).
double ConvexDistance(const Polygon2& a, const Polygon2& b);
// How far along the unit direction d from p a convex polygon begins: where the line through p along d
// enters it (negative when that lies behind p); when the line passes it by, where it crosses the line of
// the edge it passes last (*hits false). The gap from a toe to the edge in front of it, whatever the
// edge's turn to the foot.
double DistanceAhead(const Polygon2& poly, const Eigen::Vector2d& p, const Eigen::Vector2d& d, bool* hits = nullptr);
bool SegmentsIntersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& d);

}  // namespace guidance
