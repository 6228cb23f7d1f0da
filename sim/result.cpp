#include "sim/result.h"

#include "guidance/geometry/pose.h"

#include <algorithm>
#include <cmath>

namespace sim {

using nlohmann::json;

// Results are read by people and scripts: round to what is meaningful (0.1 mm, 0.01 ms).
static double R(double v, double q = 1e-4) { return std::isfinite(v) ? std::round(v / q) * q : 0.0; }

Percentiles ComputePercentiles(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(std::floor(q * (v.size() - 1) + 0.5)))]; };
  return {at(0.5), at(0.99)};
}

static json Size(const Size3& s) { return {{"length", R(s.length)}, {"width", R(s.width)}, {"height", R(s.height)}}; }
static json Pct(const Percentiles& p) { return {{"p50", R(p.p50, 0.01)}, {"p99", R(p.p99, 0.01)}}; }

json ToJson(const RunResult& r) {
  json j = {{"schema", "walk-result/1"}, {"scenario", r.scenario}, {"seed", r.seed},     {"outcome", r.outcome},
            {"steps", r.steps},          {"sim_time_s", R(r.sim_time_s, 0.001)}, {"wall_time_s", R(r.wall_time_s, 0.001)}};
  j["collisions"] = json::array();
  for (const auto& c : r.collisions) j["collisions"].push_back({{"step", c.step}, {"obstacle", c.obstacle}, {"part", c.part}});
  j["stops"] = json::array();
  for (const auto& s : r.stops) {
    json e = {{"step", s.step}, {"reason", s.reason}, {"obstacle", s.obstacle}};
    e["resumed_step"] = s.resumed_step ? json(*s.resumed_step) : json(nullptr);
    j["stops"].push_back(e);
  }
  j["footholds"] = json::array();
  for (const auto& f : r.footholds)
    j["footholds"].push_back({{"step", f.step}, {"foot", f.foot}, {"x", R(f.x)}, {"y", R(f.y)}, {"z", R(f.z)},
                              {"yaw_deg", R(guidance::RadToDeg(f.yaw), 0.01)},
                              {"planned", {{"x", R(f.planned_x)}, {"y", R(f.planned_y)}, {"z", R(f.planned_z)},
                                           {"yaw_deg", R(guidance::RadToDeg(f.planned_yaw), 0.01)}}},
                              {"primitive", f.primitive}});
  j["estimates"] = json::array();
  for (const auto& e : r.estimates)
    j["estimates"].push_back({{"step", e.step}, {"obstacle", e.obstacle}, {"class", e.cls}, {"true_class", e.true_class},
                              {"true_distance", R(e.true_distance)}, {"distance", R(e.distance)}, {"size", Size(e.size)},
                              {"true_size", Size(e.true_size)}});
  j["approach"] = json::array();
  for (const auto& a : r.approach)
    j["approach"].push_back({{"obstacle", a.obstacle}, {"action", a.action}, {"foot_error", R(a.foot_error)}});
  j["timing_ms"] = {{"perception", Pct(r.perception_ms)}, {"planning", Pct(r.planning_ms)}, {"cycle", Pct(r.cycle_ms)}};
  return j;
}

}  // namespace sim
