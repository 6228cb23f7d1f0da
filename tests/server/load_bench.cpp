// Load benchmark for guidanced (bounded in time): requests/s on /api/v1/health and /api/v1/state,
// state latency to 20 WebSocket clients (p50, p99) and, with --soak S, the daemon's RSS before and
// after S seconds of that with one stalled client (must grow less than 10 MB).
//   guidanced_load [--duration 10] [--soak 60] [--connections 4]
#include "tests/server/client.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>

namespace {

using walktest::Daemon;
using Clock = std::chrono::steady_clock;

double UnixMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, q * (v.size() - 1) + 0.5))];
}

double RequestsPerSecond(int port, const std::string& target, int connections, double seconds) {
  std::atomic<long> ok{0}, failed{0};
  std::vector<std::thread> threads;
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  for (int c = 0; c < connections; ++c)
    threads.emplace_back([&] {
      walktest::HttpClient client(port);
      while (Clock::now() < end) (client.Request("GET", target).status == 200 ? ok : failed)++;
    });
  for (auto& t : threads) t.join();
  if (failed) std::fprintf(stderr, "%s: %ld failed requests\n", target.c_str(), failed.load());
  return static_cast<double>(ok) / seconds;
}

struct Latency {
  std::vector<double> ms;
  long messages = 0;
};

// n clients read states for `seconds`; latency = receive time - the state's sent_unix_ms.
Latency StateLatency(int port, int n, double seconds, bool with_stalled) {
  std::vector<std::unique_ptr<walktest::WsClient>> clients;
  std::unique_ptr<walktest::WsClient> stalled;
  if (with_stalled) {
    stalled = std::make_unique<walktest::WsClient>();
    stalled->SetSmallReceiveBuffer();
    stalled->Connect(port);
    stalled->Write(R"({"type": "subscribe", "images": "both"})");  // and never reads again
  }
  for (int i = 0; i < n; ++i) {
    clients.push_back(std::make_unique<walktest::WsClient>());
    if (clients.back()->Connect(port) != 101) std::fprintf(stderr, "client %d did not connect\n", i);
    clients.back()->Write(R"({"type": "subscribe", "images": "none"})");
  }
  Latency out;
  std::mutex mutex;
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  constexpr int kThreads = 2;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      std::vector<double> local;
      long count = 0;
      while (Clock::now() < end)
        for (size_t i = t; i < clients.size(); i += kThreads) {
          while (auto m = clients[i]->Read(std::chrono::milliseconds(1))) {
            if (!m->text) continue;
            const auto p = m->data.find("\"sent_unix_ms\":");
            if (p == std::string::npos) continue;
            local.push_back(UnixMs() - std::stod(m->data.substr(p + 15)));
            ++count;
          }
        }
      std::lock_guard lock(mutex);
      out.ms.insert(out.ms.end(), local.begin(), local.end());
      out.messages += count;
    });
  for (auto& t : threads) t.join();
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 10.0, soak = 0.0;
  int connections = 4;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--duration") duration = std::stod(argv[i + 1]);
    else if (a == "--soak") soak = std::stod(argv[i + 1]);
    else if (a == "--connections") connections = std::stoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: guidanced_load [--duration S] [--soak S] [--connections N]\n");
      return 2;
    }
  }
  const std::string src = std::getenv("WALKGUIDE_SOURCE_DIR") ? std::getenv("WALKGUIDE_SOURCE_DIR") : ".";
  const std::string timeout = std::to_string(static_cast<int>(soak + 60));
  Daemon d({"--scenario", src + "/sim/scenarios/empty-floor.json", "--speed", "1", "--rate-limit", "0",
            "--max-clients", "200", "--ws-send-timeout", timeout, "--idle-timeout", timeout});
  walktest::Http(d.port(), "POST", "/api/v1/start");

  const double health = RequestsPerSecond(d.port(), "/api/v1/health", connections, duration / 2);
  const double state = RequestsPerSecond(d.port(), "/api/v1/state", connections, duration / 2);
  std::printf("requests/s with %d keep-alive connections: /api/v1/health %.0f, /api/v1/state %.0f\n", connections,
              health, state);

  const Latency lat = StateLatency(d.port(), 20, duration, false);
  std::printf("state latency to 20 clients over %.0f s: p50 %.2f ms, p99 %.2f ms (%.1f states/s per client)\n",
              duration, Percentile(lat.ms, 0.5), Percentile(lat.ms, 0.99), lat.messages / duration / 20.0);
  int status = 0;
  nlohmann::json out = {{"health_rps", health}, {"state_rps", state}, {"latency_p50_ms", Percentile(lat.ms, 0.5)},
                        {"latency_p99_ms", Percentile(lat.ms, 0.99)}};
  if (soak > 0) {
    const long before = d.RssKb();
    const Latency soaked = StateLatency(d.port(), 20, soak, true);
    const long after = d.RssKb();
    std::printf("RSS before %.1f MB, after %.0f s with 20 clients and one stalled %.1f MB: growth %.2f MB; "
                "latency p50 %.2f ms, p99 %.2f ms\n",
                before / 1024.0, soak, after / 1024.0, (after - before) / 1024.0, Percentile(soaked.ms, 0.5),
                Percentile(soaked.ms, 0.99));
    out["rss_before_kb"] = before;
    out["rss_after_kb"] = after;
    out["soak_latency_p99_ms"] = Percentile(soaked.ms, 0.99);
    if (after - before >= 10 * 1024) status = 1;
  }
  std::printf("%s\n", out.dump().c_str());
  if (lat.messages == 0) status = 1;
  return status;
}
