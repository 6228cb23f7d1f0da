#pragma once
// A cost-to-go field for the robot's centre (the feet's midpoint) on the floor: the length of the
// shortest path to a target around the obstacles it walks around, kept `clearance` away from them
// and from the walking area's edge. It is what the goal search's weighted passes are ordered by: a
// distance bound alone sees little difference between walking straight at a box and turning away from
// it early, and a robot that cannot step back is trapped by the first.
//
// Fast marching from the target on a grid; a cell nearer an obstacle or the edge than the clearance
// costs `inside_factor` times as much per metre, so that the field is finite everywhere and points out
// of such a band by its cheapest way.
#include "guidance/geometry/polygon.h"

#include <Eigen/Core>

#include <vector>

namespace guidance {

struct GuideFieldOptions {
  double clearance = 0.2;      // m, about half the robot's width across both feet plus a few cm
  double cell = 0.1;           // m, grid step (grown when the area would need more than max_cells)
  double inside_factor = 10.0;  // cost per metre inside the clearance band, relative to open floor
  int max_cells = 40000;
  double margin = 0.3;         // m, the grid reaches this far beyond the area (or the points it must hold)
};

class GuideField {
 public:
  // blocks: convex polygons (S_F) the centre goes around; area: the walking area (empty: unbounded);
  // cover: points the grid must hold besides the target (the robot).
  GuideField(const std::vector<Polygon2>& blocks, const Polygon2& area, const Eigen::Vector2d& target,
             const std::vector<Eigen::Vector2d>& cover, const GuideFieldOptions& options = {});

  // The path cost (m of open floor) from p to the target; outside the grid, the grid's edge value plus
  // the distance to it.
  double Distance(const Eigen::Vector2d& p) const;
  // The direction (unit) the path leaves p in: down the field's slope.
  Eigen::Vector2d Direction(const Eigen::Vector2d& p) const;

 private:
  size_t Index(int ix, int iy) const { return static_cast<size_t>(iy) * static_cast<size_t>(nx_) + static_cast<size_t>(ix); }
  double At(int ix, int iy) const { return value_[Index(ix, iy)]; }
  double Interpolate(const Eigen::Vector2d& p) const;  // bilinear, of the cell-centre values

  Eigen::Vector2d origin_;  // centre of cell (0, 0)
  Eigen::Vector2d target_;
  double cell_ = 0.1;
  int nx_ = 0, ny_ = 0;
  std::vector<double> value_;
};

}  // namespace guidance
