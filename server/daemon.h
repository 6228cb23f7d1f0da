#pragma once
// guidanced as a whole: the guidance loop (sim::Runner) on its own thread paced at --speed, a publisher
// thread that turns new snapshots into `state` JSON and JPEG frames once for all clients, and the
// Beast io_context on --threads threads. Returns the process exit status.
#include "server/config.h"

namespace server {

int RunDaemon(const ServerOptions& options);

}  // namespace server
