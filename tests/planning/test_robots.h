#pragma once
// Robot models for the planner's tests, built in code (the shipped robot files are sim/'s business):
// bart with the primitives of seed 001 section 5, johnnie with forward, side and turning steps.
#include "guidance/core/robot.h"
#include "guidance/core/types.h"
#include "guidance/geometry/pose.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace guidance::testing {

inline std::string FwdName(double l) {
  char b[32];
  std::snprintf(b, sizeof b, "fwd_%.2f", l);
  return b;
}

// Cost favouring step lengths near l_n (seed 001 section 4).
inline double NominalCost(double l, double l_n) { return 1.0 + 2.0 * ((l - l_n) / l_n) * ((l - l_n) / l_n); }

inline RobotModel Bart() {
  RobotModel r;
  r.name = "bart";
  r.foot = {0.20, 0.10, 0.06};
  r.stance_width = 0.16;
  r.nominal_step_length = 0.32;
  r.straight_only = true;
  r.margins = {0.02, 0.02, 0.04, 0.04};
  r.limits.max_step_over_height = 0.05;
  r.limits.max_step_over_length = 0.10;
  r.limits.max_rise = 0.0;
  r.limits.max_length_change = 0.25;
  // Seed 001 section 5: l in [0.08, 0.12] and [0.29, 0.38], discretised by 0.01 m.
  for (int cm = 8; cm <= 38; ++cm) {
    if (cm > 12 && cm < 29) continue;
    const double l = cm / 100.0;
    r.primitives.push_back({FwdName(l), l, 0.0, 0.0, 0.04, NominalCost(l, r.nominal_step_length)});
  }
  return r;
}

inline RobotModel Johnnie() {
  RobotModel r;
  r.name = "johnnie";
  r.foot = {0.22, 0.12, 0.08};
  r.stance_width = 0.20;
  r.nominal_step_length = 0.40;
  r.straight_only = false;
  r.margins = {0.02, 0.02, 0.05, 0.05};
  r.limits.max_step_over_height = 0.08;
  r.limits.max_step_over_length = 0.04;
  r.limits.max_rise = 0.15;
  r.limits.max_length_change = 0.25;
  const double c = 0.05;
  for (int i = 1; i <= 9; ++i) {
    const double l = 0.05 * i;
    r.primitives.push_back({FwdName(l), l, 0.0, 0.0, c, NominalCost(l, r.nominal_step_length)});
  }
  for (double l : {0.10, 0.20, 0.30})
    for (double deg : {-25.0, -12.5, 12.5, 25.0}) {
      char b[40];
      std::snprintf(b, sizeof b, "turn_%.2f_%+.1f", l, deg);
      r.primitives.push_back({b, l, 0.0, DegToRad(deg), c, NominalCost(l, r.nominal_step_length) + 0.3});
    }
  for (double l : {0.0, 0.10})
    for (double lat : {-0.04, 0.05, 0.10}) {
      char b[40];
      std::snprintf(b, sizeof b, "side_%.2f_%+.2f", l, lat);
      r.primitives.push_back({b, l, lat, 0.0, c, NominalCost(l, r.nominal_step_length) + 0.3});
    }
  return r;
}

inline Obstacle Box(int id, ObstacleClass cls, double x, double y, double yaw, double length, double width,
                    double height) {
  Obstacle o;
  o.id = id;
  o.cls = cls;
  o.pose = {x, y, yaw};
  o.length = length, o.width = width, o.height = height;
  return o;
}

inline Obstacle Stairs(int id, double x_start, double y, double width, const std::vector<StairStep>& steps) {
  Obstacle o;
  o.id = id;
  o.cls = ObstacleClass::kStairs;
  double len = 0, h = 0;
  for (const auto& s : steps) len += s.depth, h += s.rise;
  o.pose = {x_start + 0.5 * len, y, 0.0};
  o.length = len, o.width = width, o.height = h;
  o.steps = steps;
  return o;
}

}  // namespace guidance::testing
