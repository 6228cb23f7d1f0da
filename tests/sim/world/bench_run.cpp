// A whole headless run of the seed 000 scenario (issue: under 2 s wall with the nominal walker;
// under 5 s with the guidance, perception included).
#include "sim/files/files.h"
#include "sim/runner.h"
#include "sim/walkers.h"

#include <benchmark/benchmark.h>

namespace {

void RunScenario(benchmark::State& state, const char* walker) {
  auto s = sim::LoadShippedScenario(sim::kDefaultScenario);
  auto r = sim::LoadRobotModel(s.value->robot_model);
  std::string error;
  const auto factory = sim::MakeSourceFactory(walker, &error, sim::kHeadlessBudgetNodes);
  int steps = 0;
  for (auto _ : state) {
    sim::RunnerOptions o;
    o.images_in_snapshot = false;
    sim::Runner runner(*s.value, *r.value, o, factory);
    while (runner.Tick()) {
    }
    steps = runner.Result().steps;
  }
  state.counters["steps"] = steps;
}

void BM_Seed000RunNominal(benchmark::State& state) { RunScenario(state, "nominal"); }
void BM_Seed000RunGuidance(benchmark::State& state) { RunScenario(state, "guidance"); }
BENCHMARK(BM_Seed000RunNominal)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Seed000RunGuidance)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
