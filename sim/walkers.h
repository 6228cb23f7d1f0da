#pragma once
// Which step source drives a run: "guidance" (the real guidance cycle) or "nominal" (blind steps).
#include "sim/runner.h"

#include <string>

namespace sim::tool {

SourceFactory MakeSourceFactory(const std::string& walker, std::string* error);

}  // namespace sim::tool
