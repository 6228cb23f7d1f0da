#pragma once
// walk-result/1 (CONTRACT.md section 3) as values, and its JSON form.
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace sim {

struct CollisionRecord { int step = 0; std::string obstacle; std::string part; };  // part: swing, stance, area
struct StopRecord { int step = 0; std::string reason; std::string obstacle; std::optional<int> resumed_step; };
struct FootholdRecord {
  int step = 0;
  std::string foot;
  double x = 0, y = 0, z = 0, yaw = 0;                 // true landing, S_0 (yaw rad)
  double planned_x = 0, planned_y = 0, planned_z = 0, planned_yaw = 0;
  std::string primitive;
};
struct Size3 { double length = 0, width = 0, height = 0; };
struct EstimateRecord {
  int step = 0;
  std::string obstacle;  // the sim id of the true obstacle it matched, or "" for a phantom
  std::string cls, true_class;
  double distance = 0, true_distance = 0;
  Size3 size, true_size;
};
struct ApproachRecord { std::string obstacle; std::string action; double foot_error = 0; };
struct Percentiles { double p50 = 0, p99 = 0; };

struct RunResult {
  std::string scenario;
  unsigned long seed = 0;
  std::string outcome;  // reached_goal, blocked, collision, left_area, step_limit, stopped_by_operator, perception_failure
  int steps = 0;
  double sim_time_s = 0, wall_time_s = 0;
  std::vector<CollisionRecord> collisions;
  std::vector<StopRecord> stops;
  std::vector<FootholdRecord> footholds;
  std::vector<EstimateRecord> estimates;
  std::vector<ApproachRecord> approach;
  Percentiles perception_ms, planning_ms, cycle_ms;
};

nlohmann::json ToJson(const RunResult& r);
Percentiles ComputePercentiles(std::vector<double> samples);

}  // namespace sim
