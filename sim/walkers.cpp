#include "sim/walkers.h"

#include "guidance/cycle/guidance.h"

namespace sim {

SourceFactory MakeSourceFactory(const std::string& walker, std::string* error, long budget_nodes) {
  if (walker == "nominal") return {};
  if (walker == "guidance") {
    return [budget_nodes](const Scenario& s, const guidance::RobotModel& robot) -> std::unique_ptr<guidance::StepSource> {
      guidance::Mission m;
      m.start = {s.start_x, s.start_y, s.start_yaw};
      m.first_stance = guidance::Foot::kRight;  // as sim::World starts
      m.area = s.area;
      m.waypoints = s.waypoints;
      m.goal = {s.goal_x, s.goal_y, s.goal_tolerance};
      guidance::GuidanceOptions o;
      o.budget_nodes = budget_nodes;
      return std::make_unique<guidance::Guidance>(robot, m, o);
    };
  }
  *error = "--walker: expected guidance or nominal, got '" + walker + "'";
  return {};
}

}  // namespace sim
