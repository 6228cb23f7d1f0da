#include "guidance/planning/primitives.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace guidance {

std::string ValidatePrimitives(const RobotModel& robot) {
  if (robot.primitives.empty()) return "robot '" + robot.name + "': no walking primitives";
  for (const Primitive& p : robot.primitives) {
    const std::string where = "robot '" + robot.name + "' primitive '" + p.name + "': ";
    if (!std::isfinite(p.length) || !std::isfinite(p.lateral) || !std::isfinite(p.turn) ||
        !std::isfinite(p.clearance) || !std::isfinite(p.cost))
      return where + "non-finite parameter";
    if (!(p.cost > 0)) return where + "cost must be > 0";
    if (p.clearance < 0) return where + "clearance must be >= 0";
    if (robot.straight_only && (p.lateral != 0.0 || p.turn != 0.0))
      return where + "straight_only robot with a side step or turn";
  }
  if (!(robot.limits.max_length_change >= 0)) return "robot '" + robot.name + "': max_length_change must be >= 0";
  return {};
}

int PrimitiveGraph::NodeFor(double length) const {
  int best = 0;
  double best_d = INFINITY;
  for (size_t i = 0; i < nodes.size(); ++i) {
    const double d = std::abs(nodes[i].length - length);
    if (d < best_d) best_d = d, best = static_cast<int>(i);
  }
  return best;
}

PrimitiveGraph BuildPrimitiveGraph(const RobotModel& robot, const std::vector<double>& extra_start_lengths) {
  const std::string err = ValidatePrimitives(robot);
  if (!err.empty()) throw std::invalid_argument(err);
  PrimitiveGraph g;
  g.max_length_change = robot.limits.max_length_change;
  std::vector<double> lengths;
  for (const Primitive& p : robot.primitives) lengths.push_back(p.length);
  for (double l : extra_start_lengths) lengths.push_back(l);
  std::sort(lengths.begin(), lengths.end());
  lengths.erase(std::unique(lengths.begin(), lengths.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                lengths.end());
  // Cheaper progress first: depth-first search finds good sequences early (seed 001 section 4).
  std::vector<int> order(robot.primitives.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  auto rate = [&](int i) {
    const Primitive& p = robot.primitives[static_cast<size_t>(i)];
    return p.cost / std::max(p.length, 1e-3);
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return rate(a) < rate(b); });
  for (double l_I : lengths) {
    PrimitiveGraph::Node n;
    n.length = l_I;
    for (int i : order)
      if (std::abs(robot.primitives[static_cast<size_t>(i)].length - l_I) <= g.max_length_change + 1e-9)
        n.out_primitives.push_back(i);
    g.nodes.push_back(std::move(n));
  }
  return g;
}

}  // namespace guidance
