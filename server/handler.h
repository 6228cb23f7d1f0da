#pragma once
// The pure request handler: routing, authentication, validation and answers, callable without a socket
// (tests and the fuzzer call it directly). Commands are returned, not applied: the caller pushes them
// to the runner after a successful answer, whole, so nothing is ever half applied.
#include "guidance/core/robot.h"
#include "guidance/core/snapshot.h"
#include "server/config.h"
#include "server/metrics.h"
#include "server/protocol.h"
#include "sim/files/scenario.h"
#include "sim/runner.h"

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace server {

struct Request {
  std::string method;         // "GET", "POST", ...
  std::string target;         // path and query as sent, e.g. "/api/v1/obstacles/box"
  std::string content_type;   // header value or empty
  std::string authorization;  // header value or empty
  std::string origin;         // header value or empty
  std::string host;           // header value or empty
  std::string client_ip;      // for the rate limit
  std::string body;
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  // extra headers (security headers are added too)
  std::string route;                  // metrics label: the matched route template, "static" or "unmatched"
  std::vector<sim::Command> commands; // to push to the runner, in order, once this answer is final
};

// What the handler reads of the running loop, fetched once per request.
struct View {
  std::shared_ptr<const guidance::Snapshot> snapshot;
  std::shared_ptr<const sim::Scenario> scenario;
  std::shared_ptr<const guidance::RobotModel> robot;
};

// Per-client-IP token bucket (rate requests/s, `burst` deep). Thread-safe.
class RateLimiter {
 public:
  RateLimiter(double rate, double burst) : rate_(rate), burst_(burst) {}
  // True when the request may proceed; `now` is injectable for tests.
  bool Allow(const std::string& key, std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now());

 private:
  struct Bucket {
    double tokens;
    std::chrono::steady_clock::time_point last;
  };
  double rate_, burst_;
  std::mutex mutex_;
  std::map<std::string, Bucket> buckets_;
};

// Long-lived state shared by every request: options, metrics, rate limiter and the obstacle ids the
// server has added or removed but the runner may not have applied yet.
class Context {
 public:
  Context(ServerOptions options, std::function<View()> current, Metrics* metrics);

  const ServerOptions& options() const { return options_; }
  Metrics& metrics() { return *metrics_; }
  View Current() const { return current_(); }
  void SetBoundPort(int port) { bound_port_ = port; }
  int bound_port() const { return bound_port_; }

  bool TokenRequired() const { return !options_.token.empty(); }
  // Constant-time comparison with the configured token (true when no token is configured).
  bool TokenMatches(std::string_view given) const;
  // An absent Origin (non-browser client) passes; else the server's own origin or the allow-list.
  bool OriginAllowed(const std::string& origin, const std::string& host) const;
  bool AllowRate(const std::string& client_ip) { return limiter_.Allow(client_ip); }

  // Obstacle ids that exist or will once the queued commands are applied.
  std::set<std::string> KnownObstacleIds(const View& view);
  void NoteAdded(const std::string& id);
  void NoteRemoved(const std::string& id);
  void NoteReset();

  // The scenario an empty POST /reset restarts: the one loaded at start or by the last reset (goals
  // set since then are not part of it). Falls back to the runner's current scenario.
  void SetBaseScenario(std::shared_ptr<const sim::Scenario> s);
  std::shared_ptr<const sim::Scenario> BaseScenario();

  // The state JSON of the latest snapshot, serialised once per snapshot.
  std::string StateText(const std::shared_ptr<const guidance::Snapshot>& s);
  // The shipped scenarios' summary (read from disk once).
  const std::string& ScenariosText();

 private:
  ServerOptions options_;
  std::function<View()> current_;
  Metrics* metrics_;
  RateLimiter limiter_;
  int bound_port_ = 0;
  std::mutex mutex_;
  std::set<std::string> pending_added_, pending_removed_;
  bool pending_reset_ = false;
  unsigned long cached_seq_ = 0;
  std::shared_ptr<const guidance::Snapshot> cached_snapshot_;
  std::string cached_state_;
  std::string scenarios_text_;
  std::shared_ptr<const sim::Scenario> base_scenario_;
};

Response HandleRequest(const Request& request, Context& context);

// Applied to every HTTP answer, API and static alike.
std::vector<std::pair<std::string, std::string>> SecurityHeaders(const std::string& host);

// Percent-decodes a path; empty optional when malformed or decoding to NUL.
std::optional<std::string> PercentDecode(std::string_view s);
// The value of query parameter `key` in `target` (decoded), or empty optional.
std::optional<std::string> QueryParam(std::string_view target, std::string_view key);

// Resolves a URL path against the web root: the canonical file inside the root (symlinks resolved),
// or empty optional when it escapes, does not exist or is not a regular file.
std::optional<std::string> ResolveStatic(const std::string& web_root, const std::string& url_path);
const char* MimeType(const std::string& path);

// The OpenAPI 3 document (server/openapi.json, embedded at build time).
extern const char* const kOpenApiJson;

}  // namespace server
