#include "sim/generate.h"

#include <cmath>
#include <random>

namespace sim {

std::string GeneratorOptions::Validate() const {
  if (!(impassable_fraction >= 0 && impassable_fraction <= 1)) return "impassable_fraction: must be in [0, 1]";
  if (max_obstacles < 0 || max_obstacles > 6) return "max_obstacles: must be in [0, 6]";
  if (!(min_spacing >= 1.0)) return "min_spacing: must be >= 1 m";
  if (!(passable_time_s > 0 && blocked_time_s > 0)) return "*_time_s: must be > 0";
  return {};
}

namespace {

struct Rng {
  std::mt19937_64 g;
  double U(double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); }
  int I(int a, int b) { return std::uniform_int_distribution<int>(a, b)(g); }
  bool P(double p) { return U(0, 1) < p; }
};

SimObstacle Box(const std::string& id, double x, double y, double yaw_deg, double l, double w, double h, int gray) {
  SimObstacle o;
  o.id = id, o.kind = SimObstacle::Kind::kBox, o.x = x, o.y = y, o.yaw = guidance::DegToRad(yaw_deg);
  o.length = l, o.width = w, o.height = h, o.gray = gray;
  return o;
}

}  // namespace

GeneratedScene GenerateScene(std::uint64_t seed, const guidance::RobotModel& robot, const GeneratorOptions& opt) {
  Rng r{std::mt19937_64(seed)};
  GeneratedScene out;
  Scenario& s = out.scenario;
  s.name = "generated-" + robot.name + "-" + std::to_string(seed);
  s.robot_model = robot.name;
  s.noise.seed = seed;
  const bool straight = robot.straight_only;
  const double length = r.U(6.0, 9.0);
  const double half_width = straight ? r.U(1.2, 1.6) : r.U(1.5, 2.0);
  s.area = {{-0.6, -half_width}, {length, -half_width}, {length, half_width}, {-0.6, half_width}};
  s.start_x = s.start_y = s.start_yaw = 0.0;
  s.goal_x = length - 1.0, s.goal_y = 0.0, s.goal_tolerance = 0.15;
  const auto gray = [&] { return r.I(40, 130); };

  const bool impassable = r.P(opt.impassable_fraction);
  const int n = r.I(1, std::max(1, opt.max_obstacles));
  const bool stairs_at_end = !straight && !impassable && r.P(0.4);
  // Slots along the way, leaving room to stop in front of the first one and to reach the goal.
  const double first = 1.8, last = (stairs_at_end ? length - 3.2 : length - 2.0);
  const int slots = std::max(0, static_cast<int>((last - first) / opt.min_spacing) + 1);
  const int count = std::min(n - (stairs_at_end ? 1 : 0), slots);
  const int blocker_index = impassable ? r.I(0, std::max(0, count - 1)) : -1;
  for (int i = 0; i < count; ++i) {
    const double x = first + i * opt.min_spacing + r.U(0.0, 0.3);
    const std::string id = "obstacle" + std::to_string(i);
    if (i == blocker_index) {
      // Too high to step over and, for a robot that turns, spanning the whole area: no way past.
      const double w = straight ? r.U(0.4, 0.8) : 2 * half_width - 0.02;
      s.obstacles.push_back(Box(id, x, 0.0, 0.0, r.U(0.25, 0.4), w, r.U(0.3, 0.5), gray()));
      out.passable = false;
      out.blocker = id;
      continue;
    }
    const int kind = straight ? 0 : r.I(0, 2);
    if (kind == 0) {
      // A barrier or ribbon the robot can stride over.
      const double h = r.U(0.015, 0.9 * robot.limits.max_step_over_height);
      const double l = r.U(0.02, std::min(0.06, 0.8 * robot.limits.max_step_over_length));
      const double yaw = straight ? r.U(-5, 5) : r.U(-20, 20);
      s.obstacles.push_back(Box(id, x, straight ? 0.0 : r.U(-0.2, 0.2), yaw, l, r.U(0.5, straight ? 0.9 : 1.0), h, gray()));
    } else if (kind == 1) {
      // A box too large to step over, with room to walk around it on at least one side.
      s.obstacles.push_back(Box(id, x, r.U(-0.3, 0.3), r.U(-30, 30), r.U(0.3, 0.5), r.U(0.3, 0.6), r.U(0.3, 0.6), gray()));
    } else {
      SimObstacle c;
      c.id = id, c.kind = SimObstacle::Kind::kCylinder, c.x = x, c.y = r.U(-0.3, 0.3);
      c.radius = r.U(0.1, 0.25), c.height = r.U(0.3, 0.8), c.gray = gray();
      s.obstacles.push_back(c);
    }
  }
  if (stairs_at_end) {
    SimObstacle st;
    st.id = "stairs", st.kind = SimObstacle::Kind::kStairs, st.width = r.U(0.9, 1.4), st.gray = gray();
    const int steps = r.I(2, 4);
    double total = 0;
    for (int i = 0; i < steps; ++i) {
      const bool top = i == steps - 1;
      st.steps.push_back({top ? r.U(0.7, 0.9) : r.U(0.3, 0.4), r.U(0.04, std::min(0.12, robot.limits.max_rise))});
      total += st.steps.back().depth;
    }
    st.x = length - 0.4 - total, st.y = 0.0;
    s.obstacles.push_back(st);
    // The goal: the middle of the top landing.
    s.goal_x = length - 0.4 - 0.5 * st.steps.back().depth, s.goal_y = 0.0;
  }
  s.expect_outcome = out.passable ? "reached_goal" : "blocked";
  s.max_steps = 300;
  s.max_time_s = out.passable ? opt.passable_time_s : opt.blocked_time_s;
  s.description = std::string(out.passable ? "passable" : "impassable (blocked by " + out.blocker + ")") +
                  " scene generated from seed " + std::to_string(seed) + " for " + robot.name;
  return out;
}

}  // namespace sim
