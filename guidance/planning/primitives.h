#pragma once
// The walking-primitive graph of seed 001 Fig. 4: a node is the robot's state after a primitive, labelled
// by its step length l; an edge is a primitive p = [l_I, l_II, c]^T with cost k that may follow a node
// with step length l_I. Successive primitives are allowed when |l_II - l_I| <= limits.max_length_change.
#include "guidance/core/robot.h"

#include <string>
#include <vector>

namespace guidance {

struct PrimitiveGraph {
  struct Node {
    double length = 0.0;             // l of the primitive that led here (m)
    std::vector<int> out_primitives; // indices into RobotModel::primitives, ordered by cost per length
  };
  std::vector<Node> nodes;           // one per distinct step length, ascending
  double max_length_change = 1.0;    // m

  // The node labelled with the step length closest to l (for l_0 of a search's start node).
  int NodeFor(double length) const;
  // Primitives that may follow a step of length l_I.
  const std::vector<int>& Successors(double l_I) const { return nodes[static_cast<size_t>(NodeFor(l_I))].out_primitives; }
};

// Builds the graph from the robot's primitives. Throws std::invalid_argument for an empty or invalid
// primitive set (a robot file that sim/ should have rejected). A start length that is no primitive's
// length (e.g. 0 when standing) still gets a node so that the search can start there.
PrimitiveGraph BuildPrimitiveGraph(const RobotModel& robot, const std::vector<double>& extra_start_lengths = {});

// What is wrong with a robot's primitive set for planning (empty = usable).
std::string ValidatePrimitives(const RobotModel& robot);

}  // namespace guidance
