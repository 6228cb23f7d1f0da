#include "server/handler.h"

#include "guidance/geometry/polygon.h"
#include "sim/files/files.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::size_t kMaxStaticFileBytes = 32u << 20;
constexpr std::size_t kMaxTargetBytes = 2048;

Response Error(int status, const std::string& code, const std::string& message) {
  Response r;
  r.status = status;
  r.body = ErrorBody(code, message);
  return r;
}

Response Json(int status, const json& j) {
  Response r;
  r.status = status;
  r.body = j.dump(-1, ' ', false, json::error_handler_t::replace);
  return r;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// "application/json" or "application/json; charset=utf-8" (any case).
bool IsJsonContentType(const std::string& ct) {
  std::string t = Lower(ct);
  const auto semi = t.find(';');
  std::string params = semi == std::string::npos ? "" : t.substr(semi + 1);
  t = t.substr(0, semi);
  while (!t.empty() && t.back() == ' ') t.pop_back();
  if (t != "application/json") return false;
  params.erase(std::remove(params.begin(), params.end(), ' '), params.end());
  return params.empty() || params == "charset=utf-8";
}

std::string Trimmed(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

struct Route {
  const char* pattern;   // metrics label
  std::vector<std::string> methods;
};

// Splits "/a/b?c" into path "/a/b".
std::string PathOf(const std::string& target) {
  const auto q = target.find('?');
  return target.substr(0, q);
}

// Parses the body as JSON strictly (sim::ParseJsonText: no duplicate keys, no overflowing numbers).
// Empty body gives a null json when allowed.
std::variant<json, Response> ParseBody(const Request& req, bool body_required) {
  if (Trimmed(req.body).empty()) {
    if (body_required) return Error(400, "bad_request", "body: expected a JSON object");
    return json(nullptr);
  }
  if (!IsJsonContentType(req.content_type))
    return Error(415, "unsupported_media_type",
                 "Content-Type must be application/json (got '" + req.content_type.substr(0, 100) + "')");
  auto parsed = sim::ParseJsonText(req.body, "body");
  if (!parsed) return Error(400, "bad_request", parsed.error);
  return std::move(*parsed.value);
}

Response Accepted(const char* what, json extra = json::object()) {
  extra["accepted"] = what;
  return Json(202, extra);
}

json GoalJson(const guidance::Goal& g) { return {{"x", g.x}, {"y", g.y}, {"tolerance", g.tolerance}}; }

// POST /api/v1/start and /stop take no body, or an empty object.
std::optional<Response> CheckEmptyObject(const json& j, const char* what) {
  if (j.is_null()) return std::nullopt;
  if (!j.is_object()) return Error(400, "bad_request", std::string(what) + ": expected no body or {}");
  if (!j.empty()) return Error(400, "bad_request", std::string(what) + "." + j.begin().key() + ": unknown field");
  return std::nullopt;
}

Response ResetWorld(const json& j, const View& view, Context& ctx) {
  sim::Scenario scenario;
  if (j.is_null()) {
    const auto base = ctx.BaseScenario();
    if (!base && !view.scenario) return Error(503, "unavailable", "no scenario loaded yet");
    scenario = base ? *base : *view.scenario;
  } else if (!j.is_object()) {
    return Error(400, "bad_request", "reset: expected an object {\"scenario\": NAME} or a walk-scenario/1 object");
  } else if (j.contains("schema")) {
    auto s = sim::ParseScenario(j, "scenario");
    if (!s) return Error(400, "bad_request", s.error);
    scenario = std::move(*s.value);
  } else {
    for (const auto& [key, v] : j.items())
      if (key != "scenario") return Error(400, "bad_request", "reset." + key + ": unknown field");
    if (!j.contains("scenario")) return Error(400, "bad_request", "reset.scenario: missing");
    if (!j["scenario"].is_string()) return Error(400, "bad_request", "reset.scenario: expected a string");
    const std::string name = j["scenario"].get<std::string>();
    if (!sim::IsSafeName(name))
      return Error(422, "unprocessable", "reset.scenario: not a valid scenario name");
    const auto names = sim::ShippedScenarios();
    if (std::find(names.begin(), names.end(), name) == names.end())
      return Error(422, "unprocessable", "reset.scenario: unknown scenario '" + name + "' (GET /api/v1/scenarios)");
    auto s = sim::LoadShippedScenario(name);
    if (!s) return Error(500, "internal", "shipped scenario '" + name + "' does not load: " + s.error);
    scenario = std::move(*s.value);
  }
  auto robot = sim::LoadRobotModel(scenario.robot_model);
  if (!robot) return Error(422, "unprocessable", "robot.model: unknown robot '" + scenario.robot_model + "'");
  Response r = Accepted("reset", {{"scenario", scenario.name}});
  ctx.SetBaseScenario(std::make_shared<const sim::Scenario>(scenario));
  r.commands.push_back(sim::Reset{std::move(scenario), std::move(*robot.value)});
  ctx.NoteReset();
  return r;
}

Response PutObstacle(const json& j, const View& view, Context& ctx) {
  if (!j.is_object()) return Error(400, "bad_request", "obstacle: expected an object");
  auto o = sim::ParseObstacle(j, "obstacle");
  if (!o) return Error(400, "bad_request", o.error);
  const auto known = ctx.KnownObstacleIds(view);
  if (known.count(o.value->id))
    return Error(409, "conflict", "obstacle.id: an obstacle '" + o.value->id + "' exists already");
  if (!view.scenario) return Error(503, "unavailable", "no scenario loaded yet");
  if (const std::string bad = sim::CheckObstacleInArea(*o.value, view.scenario->area); !bad.empty())
    return Error(422, "unprocessable", "obstacle: " + bad);
  Response r = Json(201, sim::ObstacleToJson(*o.value));
  r.headers.emplace_back("Location", "/api/v1/obstacles/" + o.value->id);
  ctx.NoteAdded(o.value->id);
  r.commands.push_back(sim::AddObstacle{std::move(*o.value)});
  return r;
}

Response MetricsPage(Context& ctx) {
  Response r;
  r.content_type = "text/plain; version=0.0.4; charset=utf-8";
  r.body = ctx.metrics().Render();
  return r;
}

Response Static(const Request& req, Context& ctx) {
  const std::string& root = ctx.options().web_root;
  if (root.empty()) return Error(404, "not_found", "no such resource");
  if (req.method != "GET") {
    Response r = Error(405, "method_not_allowed", "static files answer GET only");
    r.headers.emplace_back("Allow", "GET");
    return r;
  }
  const auto decoded = PercentDecode(PathOf(req.target));
  if (!decoded) return Error(400, "bad_request", "malformed path");
  const auto file = ResolveStatic(root, *decoded);
  if (!file) return Error(404, "not_found", "no such file");
  std::ifstream in(*file, std::ios::binary);
  std::error_code ec;
  const auto size = fs::file_size(*file, ec);
  if (!in || ec || size > kMaxStaticFileBytes) return Error(404, "not_found", "no such file");
  Response r;
  r.content_type = MimeType(*file);
  r.body.resize(size);
  in.read(r.body.data(), static_cast<std::streamsize>(size));
  r.body.resize(static_cast<size_t>(in.gcount()));
  r.headers.emplace_back("Cache-Control", "no-cache");
  return r;
}

Response Dispatch(const Request& req, Context& ctx) {
  const std::string path = PathOf(req.target);
  static const std::vector<Route> kRoutes = {
      {"/api/v1/health", {"GET"}},     {"/api/v1/state", {"GET"}},     {"/api/v1/scenario", {"GET"}},
      {"/api/v1/scenarios", {"GET"}},  {"/api/v1/goal", {"POST"}},     {"/api/v1/start", {"POST"}},
      {"/api/v1/stop", {"POST"}},      {"/api/v1/reset", {"POST"}},    {"/api/v1/obstacles", {"POST"}},
      {"/api/v1/obstacles/{id}", {"DELETE"}}, {"/api/v1/openapi.json", {"GET"}}, {"/metrics", {"GET"}},
      {"/ws", {"GET"}},
  };
  const Route* route = nullptr;
  std::string obstacle_id;
  for (const auto& rt : kRoutes)
    if (path == rt.pattern) route = &rt;
  constexpr std::string_view kObstaclePrefix = "/api/v1/obstacles/";
  if (!route && path.size() > kObstaclePrefix.size() && path.rfind(kObstaclePrefix, 0) == 0) {
    const auto id = PercentDecode(path.substr(kObstaclePrefix.size()));
    if (!id || id->find('/') != std::string::npos) {
      Response r = Error(404, "not_found", "no such resource");
      r.route = "/api/v1/obstacles/{id}";
      return r;
    }
    obstacle_id = *id;
    route = &kRoutes[9];
  }
  if (!route) {
    const bool api = path == "/api" || path.rfind("/api/", 0) == 0;
    Response r = api ? Error(404, "not_found", "no such endpoint: " + path.substr(0, 200)) : Static(req, ctx);
    r.route = api ? "unmatched" : "static";
    return r;
  }
  const auto respond = [&](Response r) {
    r.route = route->pattern;
    return r;
  };
  if (std::find(route->methods.begin(), route->methods.end(), req.method) == route->methods.end()) {
    Response r = Error(405, "method_not_allowed", req.method.substr(0, 20) + " is not allowed on " + route->pattern);
    r.headers.emplace_back("Allow", route->methods.front());
    return respond(std::move(r));
  }
  const std::string pattern = route->pattern;
  if (pattern == "/ws") return respond(Error(426, "upgrade_required", "/ws is a WebSocket endpoint"));
  if (req.method == "GET") {
    if (pattern == "/api/v1/health") return respond(Json(200, {{"status", "ok"}, {"version", kVersion}}));
    if (pattern == "/api/v1/openapi.json") {
      Response r;
      r.body = kOpenApiJson;
      return respond(std::move(r));
    }
    if (pattern == "/metrics") return respond(MetricsPage(ctx));
    if (pattern == "/api/v1/scenarios") {
      Response r;
      r.body = ctx.ScenariosText();
      return respond(std::move(r));
    }
    const View view = ctx.Current();
    if (pattern == "/api/v1/state") {
      if (!view.snapshot) return respond(Error(503, "unavailable", "the guidance loop has not started yet"));
      Response r;
      r.body = ctx.StateText(view.snapshot);
      return respond(std::move(r));
    }
    if (pattern == "/api/v1/scenario") {
      if (!view.scenario) return respond(Error(503, "unavailable", "no scenario loaded yet"));
      return respond(Json(200, sim::ScenarioToJson(*view.scenario)));
    }
  }
  // Mutations: token, then Origin (a browser page elsewhere must not drive the robot), then the body.
  if (ctx.TokenRequired()) {
    constexpr std::string_view kBearer = "Bearer ";
    const bool has = req.authorization.size() > kBearer.size() && req.authorization.rfind(kBearer, 0) == 0;
    if (!has || !ctx.TokenMatches(std::string_view(req.authorization).substr(kBearer.size()))) {
      Response r = Error(401, "unauthorized", has ? "wrong token" : "missing Authorization: Bearer TOKEN");
      r.headers.emplace_back("WWW-Authenticate", "Bearer");
      return respond(std::move(r));
    }
  }
  if (!ctx.OriginAllowed(req.origin, req.host))
    return respond(Error(403, "forbidden", "Origin not allowed: " + req.origin.substr(0, 200)));
  if (req.body.size() > ctx.options().body_limit)
    return respond(Error(413, "payload_too_large",
                         "body over the limit of " + std::to_string(ctx.options().body_limit) + " bytes"));
  if (pattern == "/api/v1/obstacles/{id}") {
    if (!req.body.empty()) return respond(Error(400, "bad_request", "DELETE takes no body"));
    const View view = ctx.Current();
    if (!ctx.KnownObstacleIds(view).count(obstacle_id))
      return respond(Error(404, "not_found", "no obstacle with id '" + obstacle_id.substr(0, 100) + "'"));
    Response r;
    r.status = 204;
    r.content_type.clear();
    ctx.NoteRemoved(obstacle_id);
    r.commands.push_back(sim::RemoveObstacle{obstacle_id});
    return respond(std::move(r));
  }
  const bool body_required = pattern == "/api/v1/goal" || pattern == "/api/v1/obstacles";
  auto body = ParseBody(req, body_required);
  if (auto* err = std::get_if<Response>(&body)) return respond(std::move(*err));
  const json& j = std::get<json>(body);
  const View view = ctx.Current();
  if (pattern == "/api/v1/goal") {
    auto goal = ParseGoalBody(j);
    if (auto* err = std::get_if<std::string>(&goal)) return respond(Error(400, "bad_request", *err));
    const auto& g = std::get<guidance::Goal>(goal);
    if (!view.scenario) return respond(Error(503, "unavailable", "no scenario loaded yet"));
    if (!guidance::PointInPolygon(view.scenario->area, {g.x, g.y}))
      return respond(Error(422, "unprocessable", "goal: (" + std::to_string(g.x) + ", " + std::to_string(g.y) +
                                                     ") lies outside the walking area"));
    Response r = Accepted("goal", {{"goal", GoalJson(g)}});
    r.commands.push_back(sim::SetGoal{g});
    return respond(std::move(r));
  }
  if (pattern == "/api/v1/start" || pattern == "/api/v1/stop") {
    const bool start = pattern == "/api/v1/start";
    if (auto err = CheckEmptyObject(j, start ? "start" : "stop")) return respond(std::move(*err));
    Response r = Accepted(start ? "start" : "stop");
    if (start) r.commands.push_back(sim::Start{});
    else r.commands.push_back(sim::Stop{});
    return respond(std::move(r));
  }
  if (pattern == "/api/v1/reset") return respond(ResetWorld(j, view, ctx));
  if (pattern == "/api/v1/obstacles") return respond(PutObstacle(j, view, ctx));
  return respond(Error(500, "internal", "unhandled route"));
}

}  // namespace

bool RateLimiter::Allow(const std::string& key, std::chrono::steady_clock::time_point now) {
  if (rate_ <= 0.0) return true;
  std::lock_guard lock(mutex_);
  if (buckets_.size() > 10000) {
    // Forget clients whose bucket has refilled: they are indistinguishable from new ones.
    for (auto it = buckets_.begin(); it != buckets_.end();) {
      const double idle = std::chrono::duration<double>(now - it->second.last).count();
      it = it->second.tokens + idle * rate_ >= burst_ ? buckets_.erase(it) : std::next(it);
    }
  }
  auto [it, fresh] = buckets_.try_emplace(key, Bucket{burst_, now});
  Bucket& b = it->second;
  if (!fresh) {
    const double dt = std::chrono::duration<double>(now - b.last).count();
    b.tokens = std::min(burst_, b.tokens + std::max(0.0, dt) * rate_);
    b.last = now;
  }
  if (b.tokens < 1.0) return false;
  b.tokens -= 1.0;
  return true;
}

Context::Context(ServerOptions options, std::function<View()> current, Metrics* metrics)
    : options_(std::move(options)),
      current_(std::move(current)),
      metrics_(metrics),
      limiter_(options_.rate_limit, options_.rate_burst),
      bound_port_(options_.port) {}

bool Context::TokenMatches(std::string_view given) const {
  const std::string& want = options_.token;
  if (want.empty()) return true;
  // Constant time in the token's content: every byte of the longer string is visited.
  const size_t n = std::max(want.size(), given.size());
  volatile unsigned char diff = static_cast<unsigned char>(want.size() != given.size());
  for (size_t i = 0; i < n; ++i) {
    const unsigned char a = i < want.size() ? static_cast<unsigned char>(want[i]) : 0;
    const unsigned char b = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    diff = static_cast<unsigned char>(diff | (a ^ b));
  }
  return diff == 0;
}

bool Context::OriginAllowed(const std::string& origin, const std::string& host) const {
  if (origin.empty()) return true;
  for (const auto& o : options_.allow_origins)
    if (Lower(o) == Lower(origin)) return true;
  const std::string port = std::to_string(bound_port_);
  std::vector<std::string> own;
  const std::string& b = options_.bind;
  own.push_back(b.find(':') != std::string::npos ? "[" + b + "]:" + port : b + ":" + port);
  if (IsLoopback(b)) {
    own.push_back("localhost:" + port);
    own.push_back("127.0.0.1:" + port);
    own.push_back("[::1]:" + port);
  }
  // Bound to every interface: the server's own name is whatever the client used to reach it.
  if ((b == "0.0.0.0" || b == "::") && !host.empty()) own.push_back(Lower(host));
  const std::string lo = Lower(origin);
  for (const auto& h : own)
    if (lo == "http://" + h || lo == "https://" + h) return true;
  return false;
}

std::set<std::string> Context::KnownObstacleIds(const View& view) {
  std::set<std::string> ids;
  bool from_truth = false;
  if (view.snapshot && view.snapshot->truth) {
    for (const auto& o : view.snapshot->truth->obstacles)
      if (!o.source_id.empty()) {
        ids.insert(o.source_id);
        from_truth = true;
      }
  }
  if (!from_truth && view.scenario)
    for (const auto& o : view.scenario->obstacles) ids.insert(o.id);
  std::lock_guard lock(mutex_);
  if (pending_reset_) {
    // The reset may not be applied yet; the new world's ids arrive with the next snapshot.
    pending_reset_ = false;
  }
  // Pending changes stay pending until the runner's truth shows them applied.
  for (auto it = pending_added_.begin(); it != pending_added_.end();)
    it = from_truth && ids.count(*it) ? pending_added_.erase(it) : std::next(it);
  for (auto it = pending_removed_.begin(); it != pending_removed_.end();)
    it = from_truth && !ids.count(*it) ? pending_removed_.erase(it) : std::next(it);
  for (const auto& id : pending_added_) ids.insert(id);
  for (const auto& id : pending_removed_) ids.erase(id);
  return ids;
}

void Context::NoteAdded(const std::string& id) {
  std::lock_guard lock(mutex_);
  pending_removed_.erase(id);
  pending_added_.insert(id);
}

void Context::NoteRemoved(const std::string& id) {
  std::lock_guard lock(mutex_);
  pending_added_.erase(id);
  pending_removed_.insert(id);
}

void Context::NoteReset() {
  std::lock_guard lock(mutex_);
  pending_added_.clear();
  pending_removed_.clear();
  pending_reset_ = true;
}

void Context::SetBaseScenario(std::shared_ptr<const sim::Scenario> s) {
  std::lock_guard lock(mutex_);
  base_scenario_ = std::move(s);
}

std::shared_ptr<const sim::Scenario> Context::BaseScenario() {
  std::lock_guard lock(mutex_);
  return base_scenario_;
}

std::string Context::StateText(const std::shared_ptr<const guidance::Snapshot>& s) {
  {
    std::lock_guard lock(mutex_);
    if (s == cached_snapshot_) return cached_state_;
  }
  std::string text = StateJson(*s).dump(-1, ' ', false, json::error_handler_t::replace);
  std::lock_guard lock(mutex_);
  cached_snapshot_ = s;
  cached_seq_ = s->seq;
  cached_state_ = text;
  return text;
}

const std::string& Context::ScenariosText() {
  std::lock_guard lock(mutex_);
  if (scenarios_text_.empty()) {
    json list = json::array();
    for (const auto& name : sim::ShippedScenarios()) {
      json e = {{"name", name}};
      if (auto s = sim::LoadShippedScenario(name)) {
        e["description"] = s.value->description;
        e["robot"] = s.value->robot_model;
        e["valid"] = true;
      } else {
        e["valid"] = false;
        e["error"] = s.error;
      }
      list.push_back(e);
    }
    scenarios_text_ = json{{"scenarios", list}, {"default", sim::kDefaultScenario}}.dump(
        -1, ' ', false, json::error_handler_t::replace);
  }
  return scenarios_text_;
}

std::vector<std::pair<std::string, std::string>> SecurityHeaders(const std::string& host) {
  std::string connect = "'self'";
  const bool host_ok = !host.empty() && host.size() < 256 &&
                       std::all_of(host.begin(), host.end(), [](unsigned char c) {
                         return std::isalnum(c) || c == '.' || c == ':' || c == '-' || c == '[' || c == ']';
                       });
  if (host_ok) connect += " ws://" + host + " wss://" + host;
  return {
      {"X-Content-Type-Options", "nosniff"},
      {"X-Frame-Options", "DENY"},
      {"Referrer-Policy", "no-referrer"},
      {"Content-Security-Policy", "default-src 'self'; connect-src " + connect +
                                      "; img-src 'self' blob: data:; object-src 'none'; frame-ancestors 'none'; "
                                      "base-uri 'none'"},
      {"Cross-Origin-Resource-Policy", "same-origin"},
  };
}

std::optional<std::string> PercentDecode(std::string_view s) {
  const auto hex = [](char h) -> int {
    if (h >= '0' && h <= '9') return h - '0';
    if (h >= 'a' && h <= 'f') return h - 'a' + 10;
    if (h >= 'A' && h <= 'F') return h - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c == '%') {
      if (i + 2 >= s.size()) return std::nullopt;  // needs two hex digits
      const int hi = hex(s[i + 1]), lo = hex(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    }
    if (c == '\0') return std::nullopt;
    out.push_back(c);
  }
  return out;
}

std::optional<std::string> QueryParam(std::string_view target, std::string_view key) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    const auto eq = pair.find('=');
    if (pair.substr(0, eq) == key) {
      if (eq == std::string_view::npos) return std::string();
      std::string v(pair.substr(eq + 1));
      std::replace(v.begin(), v.end(), '+', ' ');
      return PercentDecode(v);
    }
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return std::nullopt;
}

std::optional<std::string> ResolveStatic(const std::string& web_root, const std::string& url_path) {
  if (url_path.empty() || url_path.front() != '/' || url_path.size() > kMaxTargetBytes) return std::nullopt;
  if (url_path.find('\\') != std::string::npos) return std::nullopt;
  // Refuse any ".." segment outright, before touching the file system.
  std::istringstream parts(url_path);
  for (std::string seg; std::getline(parts, seg, '/');)
    if (seg == "..") return std::nullopt;
  std::error_code ec;
  const fs::path root = fs::canonical(web_root, ec);
  if (ec) return std::nullopt;
  fs::path p = root / fs::path(url_path.substr(1));
  if (url_path.back() == '/') p /= "index.html";
  if (fs::is_directory(p, ec)) p /= "index.html";
  const fs::path real = fs::canonical(p, ec);  // resolves symlinks: a link out of the root is caught below
  if (ec) return std::nullopt;
  auto r = root.begin();
  auto f = real.begin();
  for (; r != root.end(); ++r, ++f)
    if (f == real.end() || *f != *r) return std::nullopt;
  if (!fs::is_regular_file(real, ec)) return std::nullopt;
  return real.string();
}

const char* MimeType(const std::string& path) {
  const std::string ext = Lower(fs::path(path).extension().string());
  static const std::map<std::string, const char*> kTypes = {
      {".html", "text/html; charset=utf-8"},   {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},     {".json", "application/json"},
      {".map", "application/json"},            {".svg", "image/svg+xml"},
      {".png", "image/png"},                   {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},                 {".gif", "image/gif"},
      {".ico", "image/x-icon"},                {".wasm", "application/wasm"},
      {".txt", "text/plain; charset=utf-8"},   {".woff2", "font/woff2"},
      {".woff", "font/woff"},                  {".glb", "model/gltf-binary"},
  };
  const auto it = kTypes.find(ext);
  return it == kTypes.end() ? "application/octet-stream" : it->second;
}

Response HandleRequest(const Request& req, Context& ctx) {
  Response r;
  if (!ctx.AllowRate(req.client_ip)) {
    r = Error(429, "too_many_requests", "rate limit exceeded; slow down");
    r.headers.emplace_back("Retry-After", "1");
    r.route = "ratelimited";
  } else if (req.target.empty() || req.target.front() != '/' || req.target.size() > kMaxTargetBytes) {
    r = Error(400, "bad_request", "malformed request target");
    r.route = "unmatched";
  } else {
    try {
      r = Dispatch(req, ctx);
    } catch (const std::exception& e) {
      // Should not happen: every expected failure above is a value. Answer rather than crash.
      r = Error(500, "internal", std::string("internal error: ") + e.what());
      r.route = "error";
    }
  }
  for (auto& h : SecurityHeaders(req.host)) r.headers.push_back(std::move(h));
  if (r.status != 200 || r.route != "static") r.headers.emplace_back("Cache-Control", "no-store");
  ctx.metrics().CountRequest(r.route, req.method == "GET" || req.method == "POST" || req.method == "DELETE" ||
                                              req.method == "PUT" || req.method == "HEAD" ||
                                              req.method == "OPTIONS" || req.method == "PATCH"
                                          ? req.method
                                          : "other",
                             r.status);
  return r;
}

}  // namespace server
