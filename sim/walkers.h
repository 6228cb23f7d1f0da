#pragma once
// Which step source drives a run: "guidance" (the guidance cycle of seed 000 Fig. 1) or "nominal"
// (blind nominal steps, the baseline).
#include "sim/runner.h"

#include <string>

namespace sim {

// Planning limit of headless runs, in node expansions per step (guidance::GuidanceOptions::budget_nodes):
// about the seed's 50 ms deadline on a 2-core x86 machine, and the same run under any machine load.
inline constexpr long kHeadlessBudgetNodes = 4000;

// Empty *error and a factory on success; the nominal walker is the runner's default (empty factory).
// budget_nodes > 0 bounds the guidance's planning by node expansions, 0 by its wall-clock deadline.
SourceFactory MakeSourceFactory(const std::string& walker, std::string* error, long budget_nodes = 0);

}  // namespace sim
