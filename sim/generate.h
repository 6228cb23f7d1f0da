#pragma once
// Random structured scenes (seed 000 Fig. 4 generalised): a rectangular walking area with barriers,
// boxes, cylinders and staircases of random poses and sizes along the way to the goal, each scene
// passable or not by construction, and its expected outcome written into it.
#include "guidance/core/robot.h"
#include "sim/files/scenario.h"

#include <cstdint>
#include <string>

namespace sim {

struct GeneratorOptions {
  double impassable_fraction = 0.2;  // share of scenes with something that blocks the way
  int max_obstacles = 3;             // obstacles along the way (a staircase at the end counts)
  double min_spacing = 1.6;          // m, along the way between obstacles
  double passable_time_s = 240.0;    // max_time_s of passable scenes
  double blocked_time_s = 45.0;      // max_time_s of impassable ones (the run ends blocked)
  std::string Validate() const;
};

struct GeneratedScene {
  Scenario scenario;
  bool passable = true;
  std::string blocker;  // id of what blocks an impassable scene
};

// The same seed and robot give the same scene. Robots that only walk straight (bart) get their
// obstacles on the straight line to the goal; robots that turn get boxes and cylinders to walk
// around and staircases to climb.
GeneratedScene GenerateScene(std::uint64_t seed, const guidance::RobotModel& robot, const GeneratorOptions& options = {});

}  // namespace sim
