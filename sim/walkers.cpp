#include "sim/tool/walkers.h"

namespace sim::tool {

SourceFactory MakeSourceFactory(const std::string& walker, std::string* error) {
  if (walker == "nominal") return {};  // the runner's default: the blind nominal walker
  if (walker == "guidance") return {};  // TODO(integration): the guidance cycle
  *error = "--walker: expected guidance or nominal, got '" + walker + "'";
  return {};
}

}  // namespace sim::tool
