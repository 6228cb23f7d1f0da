#pragma once
// The robot model: everything the guidance needs to know about the walking machine.
// Loaded from a walk-robot/1 file by sim/ (guidance/ reads no files); all units SI, angles in rad.
#include <string>
#include <vector>

namespace guidance {

enum class Foot { kLeft, kRight };
inline Foot Other(Foot f) { return f == Foot::kLeft ? Foot::kRight : Foot::kLeft; }
inline const char* Name(Foot f) { return f == Foot::kLeft ? "left" : "right"; }

struct FootGeometry {
  double length = 0.22;  // m, along the foot's x
  double width = 0.12;   // m
  double height = 0.08;  // m, sole to ankle: the height of the box swept during the swing
};

struct HeadGeometry {
  double height = 1.75;          // m, left camera centre above the stance sole at mid-stance
  double forward = 0.05;         // m, camera ahead of the body centre
  double pan_min = -1.0, pan_max = 1.0;    // rad
  double tilt_min = 0.0, tilt_max = 1.2;   // rad, positive looks down
  double tilt_default = 0.6;     // rad
  double max_rate = 2.0;         // rad/s, pan and tilt speed limit
};

// Phases of one step, as fractions of the step duration (0 = lift-off, 1 = touch-down).
struct StepCycle {
  double duration_s = 0.9;
  double impact_end = 0.15;    // [0, impact_end): the previous touch-down still shakes the head
  double steady_begin = 0.35;  // [steady_begin, steady_end]: slowest head motion, images for analysis
  double steady_end = 0.65;
};

// One walking primitive (seed 001 section 4, p^zeta = [l_I, l_II, c]^T with cost k^zeta). The new
// foothold lies at (length, +-stance_width + lateral) in the stance foot frame, turned by turn.
struct Primitive {
  std::string name;
  double length = 0.0;     // m, l_II: forward displacement of the swing foot relative to the stance foot
  double lateral = 0.0;    // m, sideways displacement beyond the nominal stance width (+ = outward)
  double turn = 0.0;       // rad, yaw of the new foot relative to the stance foot
  double clearance = 0.0;  // m, c: height of the swing foot's sole above the ground at mid-swing
  double cost = 1.0;       // k
};

struct SecurityMargins {
  double eps1 = 0.02;     // m, before an obstacle (seed 001 Fig. 3)
  double eps2 = 0.02;     // m, behind an obstacle
  double delta_b = 0.05;  // m, Delta_b: swing foot rises over this run before the obstacle
  double delta_a = 0.05;  // m, Delta_a: and sets down over this run after it
};

struct RobotLimits {
  double max_step_over_height = 0.0;  // m, largest barrier height it can stride over
  double max_step_over_length = 0.0;  // m, largest barrier length (along walking) it can stride over
  double max_rise = 0.0;              // m, largest stair rise
  double max_length_change = 1.0;     // m, |l_II - l_I| allowed between successive primitives
};

struct RobotModel {
  std::string name;
  std::string description;
  FootGeometry foot;
  double stance_width = 0.20;  // m, lateral distance between the feet's centres
  HeadGeometry head;
  StepCycle cycle;
  double nominal_step_length = 0.30;  // m, l_n
  std::vector<Primitive> primitives;
  bool straight_only = false;  // bart: no side steps and no turns
  SecurityMargins margins;
  RobotLimits limits;
};

}  // namespace guidance
