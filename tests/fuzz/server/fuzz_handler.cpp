// libFuzzer target on the pure request handler (server::HandleRequest), without a socket.
// Input layout: "METHOD TARGET\nContent-Type\nAuthorization\nOrigin\n" then the body; missing lines are
// empty. The context has a token, a web root and the shipped empty-floor scenario, so that every
// route (auth, static files, reset, obstacles) is reachable.
#include "server/handler.h"
#include "sim/files/files.h"

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

struct Env {
  server::Metrics metrics;
  std::shared_ptr<const sim::Scenario> scenario;
  std::shared_ptr<guidance::Snapshot> snapshot = std::make_shared<guidance::Snapshot>();
  std::unique_ptr<server::Context> ctx;
  Env() {
    auto s = sim::LoadShippedScenario("empty-floor");
    if (!s) std::abort();
    scenario = std::make_shared<const sim::Scenario>(*s.value);
    guidance::TruthView truth;
    for (const auto& o : scenario->obstacles) {
      guidance::Obstacle t;
      t.source_id = o.id;
      truth.obstacles.push_back(t);
    }
    snapshot->truth = truth;
    const auto root = std::filesystem::temp_directory_path() / "walkguide-fuzz-web";
    std::filesystem::create_directories(root / "sub");
    std::ofstream(root / "index.html") << "<html></html>";
    std::ofstream(root / "sub" / "a.js") << "1";
    server::ServerOptions o;
    o.token = "fuzz-token";
    o.web_root = root.string();
    o.rate_limit = 0.0;
    ctx = std::make_unique<server::Context>(o, [this] { return server::View{snapshot, scenario, nullptr}; },
                                            &metrics);
  }
};

std::string Line(std::string_view& in) {
  const auto nl = in.find('\n');
  std::string l(in.substr(0, nl));
  in = nl == std::string_view::npos ? std::string_view() : in.substr(nl + 1);
  return l;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Env env;
  std::string_view in(reinterpret_cast<const char*>(data), size);
  server::Request r;
  const std::string first = Line(in);
  const auto sp = first.find(' ');
  r.method = first.substr(0, sp);
  r.target = sp == std::string::npos ? "/" : first.substr(sp + 1);
  r.content_type = Line(in);
  r.authorization = Line(in);
  r.origin = Line(in);
  r.client_ip = "127.0.0.1";
  r.body = std::string(in);
  const server::Response res = server::HandleRequest(r, *env.ctx);
  // Invariants: a status in range, commands only with a success, a JSON body for every error.
  if (res.status < 100 || res.status > 599) std::abort();
  if (!res.commands.empty() && res.status >= 300) std::abort();
  if (res.status >= 400 && res.body.find("\"error\"") == std::string::npos) std::abort();
  return 0;
}
