// guidanced: the guidance daemon (CONTRACT.md section 4, docs/api.md).
#include "server/config.h"
#include "server/daemon.h"

#include <cstdlib>
#include <iostream>

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  const server::ParsedArgs parsed = server::ParseArgs(args, std::getenv("WALKGUIDE_TOKEN"));
  if (parsed.help) {
    std::cout << server::Usage();
    return 0;
  }
  if (!parsed.error.empty()) {
    std::cerr << "guidanced: " << parsed.error << "\n";
    return 2;
  }
  return server::RunDaemon(parsed.options);
}
