#pragma once
// Which step source drives a run: "guidance" (the guidance cycle of seed 000 Fig. 1) or "nominal"
// (blind nominal steps, the baseline).
#include "sim/runner.h"

#include <string>

namespace sim {

// Empty *error and a factory on success; the nominal walker is the runner's default (empty factory).
SourceFactory MakeSourceFactory(const std::string& walker, std::string* error);

}  // namespace sim
