// libFuzzer entry point: any bytes given to the loaders give a value or a message naming the
// source, never a crash, a hang or an exception. The first byte picks the schema.
#include "sim/files/files.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto j = sim::ParseJsonText(text, "fuzz.json");
  if (!j) {
    if (j.error.rfind("fuzz.json: ", 0) != 0) std::abort();
    return 0;
  }
  const auto check = [](const auto& loaded) {
    if (!loaded && loaded.error.rfind("fuzz.json: ", 0) != 0) std::abort();
    return static_cast<bool>(loaded);
  };
  if (const auto s = sim::ParseScenario(*j.value, "fuzz.json"); check(s)) {
    // What loads must round-trip.
    const auto back = sim::ParseScenario(sim::ScenarioToJson(*s.value), "fuzz.json");
    if (!back || !sim::ScenariosEqual(*s.value, *back.value)) std::abort();
  }
  if (const auto r = sim::ParseRobot(*j.value, "fuzz.json"); check(r)) {
    if (r.value->primitives.empty() || !sim::ParseRobot(sim::RobotToJson(*r.value), "fuzz.json")) std::abort();
  }
  check(sim::ParseCamera(*j.value, "fuzz.json"));
  // An obstacle alone (REST body) carries only its path prefix.
  if (const auto o = sim::ParseObstacle(*j.value, "obstacle"); !o && o.error.rfind("obstacle", 0) != 0) std::abort();
  return 0;
}
