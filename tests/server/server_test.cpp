// guidanced end to end: a real daemon process on a free loopback port, real HTTP and WebSocket clients.
#include "server/protocol.h"
#include "tests/server/client.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

namespace {

using nlohmann::json;
using walktest::Daemon;
using walktest::Http;
using walktest::WsClient;
using namespace std::chrono_literals;

std::string Source() { return std::getenv("WALKGUIDE_SOURCE_DIR") ? std::getenv("WALKGUIDE_SOURCE_DIR") : "."; }
std::string EmptyFloor() { return Source() + "/sim/scenarios/empty-floor.json"; }

json Body(const walktest::HttpResult& r) { return json::parse(r.body, nullptr, false); }
std::string Code(const walktest::HttpResult& r) {
  const json j = Body(r);
  return j.is_object() && j.contains("error") ? j["error"].value("code", "") : "";
}
std::string Message(const walktest::HttpResult& r) {
  const json j = Body(r);
  return j.is_object() && j.contains("error") ? j["error"].value("message", "") : "";
}

json State(int port) { return Body(Http(port, "GET", "/api/v1/state")); }

// Polls the state until pred holds or the timeout passes.
template <class Pred>
std::optional<json> WaitState(int port, Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    json s = State(port);
    if (s.is_object() && pred(s)) return s;
    std::this_thread::sleep_for(10ms);
  }
  return std::nullopt;
}

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = std::make_unique<Daemon>(std::vector<std::string>{"--scenario", EmptyFloor(), "--speed", "3",
                                                                "--rate-limit", "0"});
  }
  static void TearDownTestSuite() { daemon_.reset(); }
  void SetUp() override {
    // Every test starts from a freshly reset, idle world (applied at the next step boundary: the sim
    // clock starts again from 0).
    // Wait until the clock has run a bit, so that the restarted clock is seen below it for long enough.
    const auto ran = WaitState(port(), [](const json& s) { return s["t"].get<double>() >= 0.6; }, 5s);
    ASSERT_TRUE(ran);
    const double t_before = (*ran)["t"].get<double>();
    ASSERT_EQ(Http(port(), "POST", "/api/v1/reset").status, 202);
    ASSERT_TRUE(WaitState(port(), [&](const json& s) {
      return s["mode"] == "idle" && s["step"] == 0 && s["t"].get<double>() < t_before;
    }, 5s));
  }
  static int port() { return daemon_->port(); }
  static std::unique_ptr<Daemon> daemon_;
};
std::unique_ptr<Daemon> ServerTest::daemon_;

TEST_F(ServerTest, HealthAnswersOkAndVersion) {
  const auto r = Http(port(), "GET", "/api/v1/health");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(Body(r)["status"], "ok");
  EXPECT_EQ(Body(r)["version"], WALKGUIDE_VERSION);
  EXPECT_EQ(r.Header("content-type"), "application/json");
  EXPECT_EQ(r.Header("x-content-type-options"), "nosniff");
  EXPECT_EQ(r.Header("x-frame-options"), "DENY");
  EXPECT_EQ(r.Header("referrer-policy"), "no-referrer");
  EXPECT_NE(r.Header("content-security-policy").find("default-src 'self'"), std::string::npos);
}

TEST_F(ServerTest, StateHasEveryContractField) {
  const json s = State(port());
  for (const char* k : {"seq", "t", "step", "mode", "robot", "goal", "map", "plan", "lines", "free_region", "truth"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["type"], "state");
  EXPECT_EQ(s["mode"], "idle");
  EXPECT_TRUE(s["robot"]["stance_foot"].contains("yaw_deg"));
  EXPECT_TRUE(s["robot"].contains("pan_deg"));
  EXPECT_TRUE(s["robot"].contains("tilt_deg"));
  EXPECT_TRUE(s["map"].contains("obstacles"));
  EXPECT_TRUE(s["map"].contains("boundary"));
  for (const char* k : {"footholds", "cost", "nodes_expanded", "planning_ms", "within_deadline"})
    EXPECT_TRUE(s["plan"].contains(k)) << k;
  EXPECT_DOUBLE_EQ(s["goal"]["x"].get<double>(), 6.0);  // empty-floor.json
  // The snapshots move on with the loop.
  const auto later = WaitState(port(), [&](const json& n) { return n["seq"] > s["seq"]; }, 2s);
  ASSERT_TRUE(later);
  EXPECT_GT((*later)["t"].get<double>(), s["t"].get<double>());
}

TEST_F(ServerTest, ScenarioAndScenarios) {
  const auto sc = Http(port(), "GET", "/api/v1/scenario");
  ASSERT_EQ(sc.status, 200);
  EXPECT_EQ(Body(sc)["schema"], "walk-scenario/1");
  EXPECT_EQ(Body(sc)["name"], "empty-floor");
  const auto list = Http(port(), "GET", "/api/v1/scenarios");
  ASSERT_EQ(list.status, 200);
  const json listed = Body(list);
  std::vector<std::string> names;
  for (const auto& e : listed["scenarios"]) names.push_back(e["name"]);
  std::vector<std::string> on_disk;
  for (const auto& f : std::filesystem::directory_iterator(Source() + "/sim/scenarios"))
    if (f.path().extension() == ".json") on_disk.push_back(f.path().stem().string());
  std::sort(on_disk.begin(), on_disk.end());
  EXPECT_EQ(names, on_disk);
  EXPECT_EQ(listed["default"], "johnnie-barrier-box-stairs");
}

TEST_F(ServerTest, GoalAcceptedAndApplied) {
  const auto r = Http(port(), "POST", "/api/v1/goal", R"({"x": 5.0, "y": 1.0, "tolerance": 0.2})");
  EXPECT_EQ(r.status, 202) << r.body;
  const auto s = WaitState(port(), [](const json& j) { return j["goal"]["x"] == 5.0; }, 5s);
  ASSERT_TRUE(s);
  EXPECT_DOUBLE_EQ((*s)["goal"]["y"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ((*s)["goal"]["tolerance"].get<double>(), 0.2);
}

TEST_F(ServerTest, GoalOutsideTheAreaIs422AndNotApplied) {
  const auto r = Http(port(), "POST", "/api/v1/goal", R"({"x": 50.0, "y": 1.0})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Code(r), "unprocessable");
  std::this_thread::sleep_for(300ms);
  EXPECT_DOUBLE_EQ(State(port())["goal"]["x"].get<double>(), 6.0);
}

struct BadBody {
  const char* body;
  const char* content_type;
  int status;
  const char* message_part;
};

TEST_F(ServerTest, EveryBadGoalBodyGetsItsStatusAndPath) {
  const std::vector<BadBody> cases = {
      {R"({"x": 5.0)", "application/json", 400, "invalid JSON"},             // malformed
      {R"({"x": "5", "y": 0})", "application/json", 400, "goal.x: expected a number"},  // wrong type
      {R"({"x": 5.0})", "application/json", 400, "goal.y: missing"},
      {R"({"x": 1e400, "y": 0})", "application/json", 400, "overflow"},      // huge
      {R"({"x": NaN, "y": 0})", "application/json", 400, "invalid JSON"},    // NaN is not JSON
      {R"({"x": 1e9, "y": 0})", "application/json", 400, "goal.x: out of range"},
      {R"({"x": 1, "y": 0, "z": 3})", "application/json", 400, "goal.z: unknown field"},
      {R"({"x": 1, "x": 2, "y": 0})", "application/json", 400, "duplicate"},
      {R"({"x": 1, "y": 0, "tolerance": -1})", "application/json", 400, "goal.tolerance"},
      {R"([1, 2])", "application/json", 400, "goal: expected an object"},
      {R"({"x": 1, "y": 0})", "text/plain", 415, "Content-Type"},
      {R"({"x": 1, "y": 0})", "application/x-www-form-urlencoded", 415, "Content-Type"},
  };
  for (const auto& c : cases) {
    const auto r = Http(port(), "POST", "/api/v1/goal", c.body, {{"Content-Type", c.content_type}});
    EXPECT_EQ(r.status, c.status) << c.body << " " << r.body;
    EXPECT_NE(Message(r).find(c.message_part), std::string::npos) << c.body << " -> " << r.body;
  }
  std::this_thread::sleep_for(200ms);
  EXPECT_DOUBLE_EQ(State(port())["goal"]["x"].get<double>(), 6.0);  // nothing half applied
}

TEST_F(ServerTest, BodyOverTheLimitIs413) {
  const std::string big = R"({"x": 1, "y": 0, "pad": ")" + std::string(2u << 20, 'a') + "\"}";
  const auto r = Http(port(), "POST", "/api/v1/goal", big);
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(Code(r), "payload_too_large");
}

TEST_F(ServerTest, HeadersOverTheLimitAre431) {
  const auto r = Http(port(), "GET", "/api/v1/health", "", {{"X-Big", std::string(20000, 'h')}});
  EXPECT_EQ(r.status, 431);
}

TEST_F(ServerTest, WrongMethodIs405UnknownIs404) {
  auto r = Http(port(), "GET", "/api/v1/goal");
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.Header("allow"), "POST");
  EXPECT_EQ(Code(r), "method_not_allowed");
  r = Http(port(), "DELETE", "/api/v1/state");
  EXPECT_EQ(r.status, 405);
  r = Http(port(), "PUT", "/api/v1/obstacles/x");
  EXPECT_EQ(r.status, 405);
  r = Http(port(), "GET", "/api/v1/nothing");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(Code(r), "not_found");
  r = Http(port(), "GET", "/ws");
  EXPECT_EQ(r.status, 426);
}

TEST_F(ServerTest, StartWalksStopIsLatchedIdempotentAndStartWalksOn) {
  ASSERT_EQ(Http(port(), "POST", "/api/v1/start").status, 202);
  ASSERT_TRUE(WaitState(port(), [](const json& s) { return s["mode"] == "walking" && s["step"] >= 2; }, 10s));
  ASSERT_EQ(Http(port(), "POST", "/api/v1/stop").status, 202);
  const auto stopped = WaitState(port(), [](const json& s) { return s["mode"] == "stopped"; }, 3s);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(Http(port(), "POST", "/api/v1/stop", "{}").status, 202);  // idempotent
  std::this_thread::sleep_for(800ms);
  const json still = State(port());
  EXPECT_EQ(still["mode"], "stopped");
  EXPECT_EQ(still["step"], (*stopped)["step"]);
  EXPECT_EQ(still["robot"]["stance_foot"]["x"], (*stopped)["robot"]["stance_foot"]["x"]);
  ASSERT_EQ(Http(port(), "POST", "/api/v1/start").status, 202);
  const int at = still["step"].get<int>();
  EXPECT_TRUE(WaitState(port(), [&](const json& s) { return s["mode"] == "walking" && s["step"] > at + 1; }, 10s));
  // start/stop take no fields.
  const auto bad = Http(port(), "POST", "/api/v1/stop", R"({"now": true})");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(Message(bad), "stop.now: unknown field");
}

TEST_F(ServerTest, ObstaclesAddAndRemove) {
  const std::string crate = R"({"id": "crate", "kind": "box", "x": 3.0, "y": 1.2, "yaw_deg": 0,
                                "length": 0.3, "width": 0.3, "height": 0.3, "gray": 80})";
  auto r = Http(port(), "POST", "/api/v1/obstacles", crate);
  ASSERT_EQ(r.status, 201) << r.body;
  EXPECT_EQ(r.Header("location"), "/api/v1/obstacles/crate");
  EXPECT_EQ(Http(port(), "POST", "/api/v1/obstacles", crate).status, 409);  // even before it is applied
  const auto has_crate = [](const json& s) {
    for (const auto& o : s["truth"]["obstacles"])
      if (o["id"] == "crate") return true;
    return false;
  };
  ASSERT_TRUE(WaitState(port(), has_crate, 5s));
  r = Http(port(), "POST", "/api/v1/obstacles", R"({"id": "neg", "kind": "box", "x": 3, "y": 0, "length": 0.3,
                                                    "width": 0.3, "height": -1})");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(Message(r).find("height"), std::string::npos) << r.body;
  r = Http(port(), "POST", "/api/v1/obstacles", R"({"id": "far", "kind": "box", "x": 30, "y": 0, "length": 0.3,
                                                    "width": 0.3, "height": 0.3})");
  EXPECT_EQ(r.status, 422) << r.body;
  r = Http(port(), "POST", "/api/v1/obstacles", R"({"id": "typo", "kind": "box", "x": 3, "y": 0, "lenght": 0.3,
                                                    "width": 0.3, "height": 0.3})");
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_EQ(Http(port(), "DELETE", "/api/v1/obstacles/nope").status, 404);
  r = Http(port(), "DELETE", "/api/v1/obstacles/crate");
  EXPECT_EQ(r.status, 204);
  EXPECT_TRUE(r.body.empty());
  EXPECT_EQ(Http(port(), "DELETE", "/api/v1/obstacles/crate").status, 404);  // already gone
  EXPECT_TRUE(WaitState(port(), [&](const json& s) { return !has_crate(s); }, 5s));
}

TEST_F(ServerTest, ResetByNameByObjectAndErrors) {
  auto r = Http(port(), "POST", "/api/v1/reset", R"({"scenario": "bart-ribbon-box"})");
  ASSERT_EQ(r.status, 202) << r.body;
  ASSERT_TRUE(WaitState(port(), [](const json& s) { return s["scenario"] == "bart-ribbon-box"; }, 5s));
  EXPECT_EQ(Body(Http(port(), "GET", "/api/v1/scenario"))["name"], "bart-ribbon-box");
  r = Http(port(), "POST", "/api/v1/reset", R"({"scenario": "no-such-thing"})");
  EXPECT_EQ(r.status, 422);
  r = Http(port(), "POST", "/api/v1/reset", R"({"scenario": "../etc/passwd"})");
  EXPECT_EQ(r.status, 422);
  r = Http(port(), "POST", "/api/v1/reset", R"({"scenario": 3})");
  EXPECT_EQ(r.status, 400);
  // A whole scenario object: the empty floor again, with another name; then a broken one.
  std::ifstream in(EmptyFloor());
  json sc = json::parse(in);
  sc["name"] = "posted";
  r = Http(port(), "POST", "/api/v1/reset", sc.dump());
  ASSERT_EQ(r.status, 202) << r.body;
  EXPECT_TRUE(WaitState(port(), [](const json& s) { return s["scenario"] == "posted"; }, 5s));
  sc["obstacles"] = json::array({{{"id", "b"}, {"kind", "box"}, {"x", 1}, {"y", 0}, {"length", 0.3},
                                  {"width", "wide"}, {"height", 0.3}}});
  r = Http(port(), "POST", "/api/v1/reset", sc.dump());
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(Message(r).find("obstacles[0].width"), std::string::npos) << r.body;
  EXPECT_EQ(Body(Http(port(), "GET", "/api/v1/scenario"))["name"], "posted");  // not applied
  ASSERT_EQ(Http(port(), "POST", "/api/v1/reset", R"({"scenario": "empty-floor"})").status, 202);
  ASSERT_TRUE(WaitState(port(), [](const json& s) { return s["scenario"] == "empty-floor"; }, 5s));
}

TEST_F(ServerTest, MetricsCountRequests) {
  for (int i = 0; i < 3; ++i) Http(port(), "GET", "/api/v1/health");
  Http(port(), "GET", "/api/v1/nothing");
  const auto r = Http(port(), "GET", "/metrics");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.Header("content-type").rfind("text/plain", 0), 0u);
  const auto count = [&](const std::string& series) -> double {
    const auto p = r.body.find("\n" + series + " ");
    return p == std::string::npos ? -1 : std::stod(r.body.substr(p + series.size() + 2));
  };
  EXPECT_GE(count(R"(walkguide_http_requests_total{route="/api/v1/health",method="GET",status="200"})"), 3);
  EXPECT_GE(count(R"(walkguide_http_requests_total{route="unmatched",method="GET",status="404"})"), 1);
  EXPECT_GE(count("walkguide_cycle_seconds_count"), 1);
  EXPECT_EQ(count("walkguide_ws_clients"), 0);
}

TEST_F(ServerTest, WebSocketHelloStateImagesSubscribeAndErrors) {
  WsClient ws;
  ASSERT_EQ(ws.Connect(port()), 101);
  auto first = ws.Read();
  ASSERT_TRUE(first && first->text);
  const json hello = json::parse(first->data);
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["scenario"], "empty-floor");
  EXPECT_EQ(hello["robot"]["model"], "johnnie");
  EXPECT_GT(hello["camera"]["fx"].get<double>(), 100.0);
  EXPECT_EQ(hello["camera"]["width"], 640);
  EXPECT_EQ(hello["images"], "left");
  // Default subscription "left": states and left images, no right images.
  // States come at the camera's 25 frames per simulated second, at most 30 per wall second; a loaded
  // machine runs the simulation slower than --speed, so the count is judged against both clocks.
  int states = 0, left = 0, right = 0;
  double t_first = -1, t_last = -1;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < 2s) {
    auto m = ws.Read(1s);
    ASSERT_TRUE(m);
    if (m->text) {
      const json state = json::parse(m->data);
      if (state["type"] != "state") continue;
      ++states;
      t_last = state["t"].get<double>();
      if (t_first < 0) t_first = t_last;
    } else {
      const auto h = server::DecodeImageFrameHeader(m->data);
      ASSERT_TRUE(h);
      EXPECT_EQ(h->encoding, "jpeg");
      EXPECT_EQ(h->width, 640);
      EXPECT_EQ(static_cast<unsigned char>(m->data[h->payload_offset]), 0xFF);  // JPEG SOI
      EXPECT_EQ(static_cast<unsigned char>(m->data[h->payload_offset + 1]), 0xD8);
      (h->camera == "left" ? left : right)++;
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double sim_s = t_last - t_first;
  EXPECT_GT(sim_s, 0.3);                                          // the simulation runs
  EXPECT_GE(states, 0.5 * std::min(25 * sim_s, 30 * wall_s));    // frames made, or the cap
  EXPECT_LE(states, 30 * wall_s + 2);                             // at most 30 a second (+1 for the first)
  EXPECT_GT(left, 5);
  EXPECT_EQ(right, 0);
  ASSERT_TRUE(ws.Write(R"({"type": "subscribe", "images": "both"})"));
  ASSERT_TRUE(ws.ReadType("subscribed"));
  const auto t1 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t1 < 1s) {
    auto m = ws.Read(1s);
    ASSERT_TRUE(m);
    if (!m->text) (server::DecodeImageFrameHeader(m->data)->camera == "left" ? left : right)++;
  }
  EXPECT_GT(right, 3);
  // Bad messages: an error each, the connection stays.
  for (const char* bad : {"not json", R"({"type": "launch"})", R"({"type": "subscribe", "images": "all"})", "[]"}) {
    ASSERT_TRUE(ws.Write(bad));
    const auto e = ws.ReadType("error");
    ASSERT_TRUE(e) << bad;
    EXPECT_EQ(json::parse(*e)["error"]["code"], "bad_request");
  }
  ASSERT_TRUE(ws.Write(R"({"type": "ping"})"));
  EXPECT_TRUE(ws.ReadType("pong"));
  // A message over the limit closes with "too big" (the server may close before the write is done).
  EXPECT_TRUE(ws.WriteUntilClosed(std::string(100000, 'x')));
  EXPECT_EQ(ws.close_reason().code, walktest::websocket::close_code::too_big);
}

TEST_F(ServerTest, WebSocketOriginChecked) {
  WsClient evil;
  EXPECT_EQ(evil.Connect(port(), "/ws", {{"Origin", "http://evil.example"}}), 403);
  WsClient own;
  EXPECT_EQ(own.Connect(port(), "/ws", {{"Origin", "http://127.0.0.1:" + std::to_string(port())}}), 101);
  WsClient local;
  EXPECT_EQ(local.Connect(port(), "/ws", {{"Origin", "http://localhost:" + std::to_string(port())}}), 101);
  // Mutations from a foreign page are refused too.
  const auto r = Http(port(), "POST", "/api/v1/stop", "", {{"Origin", "http://evil.example"}});
  EXPECT_EQ(r.status, 403);
}

TEST_F(ServerTest, OpenApiDocumentIsServed) {
  const auto r = Http(port(), "GET", "/api/v1/openapi.json");
  ASSERT_EQ(r.status, 200);
  std::ifstream in(Source() + "/server/openapi.json");
  EXPECT_EQ(Body(r), json::parse(in));
}

// ---- separate daemons ---------------------------------------------------------------------------

TEST(ServerSecurity, TokenRequiredForMutationsAndWebSocket) {
  const std::string dir = walktest::TempDir();
  { std::ofstream(dir + "/token") << "s3cret-token\n"; }
  Daemon d({"--scenario", EmptyFloor(), "--token-file", dir + "/token"});
  EXPECT_EQ(Http(d.port(), "GET", "/api/v1/health").status, 200);  // reads need no token
  auto r = Http(d.port(), "POST", "/api/v1/start");
  EXPECT_EQ(r.status, 401);
  EXPECT_EQ(r.Header("www-authenticate"), "Bearer");
  EXPECT_EQ(Http(d.port(), "POST", "/api/v1/start", "", {{"Authorization", "Bearer wrong"}}).status, 401);
  EXPECT_EQ(Http(d.port(), "POST", "/api/v1/start", "", {{"Authorization", "Bearer s3cret-token-and-more"}}).status, 401);
  EXPECT_EQ(Http(d.port(), "POST", "/api/v1/start", "", {{"Authorization", "Basic s3cret-token"}}).status, 401);
  EXPECT_EQ(Http(d.port(), "DELETE", "/api/v1/obstacles/x").status, 401);
  EXPECT_EQ(Http(d.port(), "POST", "/api/v1/stop", "", {{"Authorization", "Bearer s3cret-token"}}).status, 202);
  WsClient bad;
  EXPECT_EQ(bad.Connect(d.port(), "/ws?token=nope"), 401);
  WsClient good;
  ASSERT_EQ(good.Connect(d.port(), "/ws?token=s3cret-token"), 101);
  EXPECT_TRUE(good.ReadType("hello"));
  WsClient later;  // the token as the first message
  ASSERT_EQ(later.Connect(d.port(), "/ws"), 101);
  EXPECT_FALSE(later.Read(300ms));  // nothing before auth
  ASSERT_TRUE(later.Write(R"({"type": "auth", "token": "s3cret-token"})"));
  EXPECT_TRUE(later.ReadType("hello"));
  WsClient wrong;
  ASSERT_EQ(wrong.Connect(d.port(), "/ws"), 101);
  ASSERT_TRUE(wrong.Write(R"({"type": "auth", "token": "guess"})"));
  EXPECT_TRUE(wrong.ReadType("error"));
  for (int i = 0; i < 10 && wrong.Read(1s);) ++i;
  EXPECT_FALSE(wrong.open());
  EXPECT_EQ(d.Log().find("s3cret"), std::string::npos);  // never logged
  std::filesystem::remove_all(dir);
}

TEST(ServerSecurity, NonLoopbackBindWithoutTokenRefusesToStart) {
  Daemon d({"--scenario", EmptyFloor(), "--bind", "0.0.0.0"}, {}, false);
  EXPECT_EQ(d.Wait(10s), 2);
  EXPECT_NE(d.Log().find("refusing to bind to non-loopback address 0.0.0.0 without a token"), std::string::npos)
      << d.Log();
  Daemon with_token({"--scenario", EmptyFloor(), "--bind", "0.0.0.0"}, {{"WALKGUIDE_TOKEN", "tok"}});
  EXPECT_EQ(Http(with_token.port(), "GET", "/api/v1/health").status, 200);
}

TEST(ServerSecurity, BadFlagsExitWith2) {
  Daemon d({"--speed", "fast"}, {}, false);
  EXPECT_EQ(d.Wait(10s), 2);
  EXPECT_NE(d.Log().find("--speed fast"), std::string::npos) << d.Log();
  Daemon e({"--scenario", "/nonexistent/scenario.json"}, {}, false);
  EXPECT_EQ(e.Wait(10s), 2);
}

TEST(ServerSecurity, ConfigFileSettingsApply) {
  const std::string dir = walktest::TempDir();
  { std::ofstream(dir + "/g.json") << R"({"scenario": ")" << EmptyFloor() << R"(", "rate_limit": 3, "rate_burst": 3})"; }
  Daemon d({"--config", dir + "/g.json"});
  EXPECT_EQ(Body(Http(d.port(), "GET", "/api/v1/scenario"))["name"], "empty-floor");
  { std::ofstream(dir + "/bad.json") << R"({"prot": 80})"; }
  Daemon bad({"--config", dir + "/bad.json"}, {}, false);
  EXPECT_EQ(bad.Wait(10s), 2);
  EXPECT_NE(bad.Log().find("prot: unknown key"), std::string::npos) << bad.Log();
  std::filesystem::remove_all(dir);
}

TEST(ServerLimits, RateLimitAnswers429) {
  Daemon d({"--scenario", EmptyFloor(), "--rate-limit", "5", "--rate-burst", "5"});
  walktest::HttpClient c(d.port());
  int ok = 0, limited = 0;
  for (int i = 0; i < 20; ++i) {
    const auto r = c.Request("GET", "/api/v1/health");
    ok += r.status == 200;
    limited += r.status == 429;
    if (r.status == 429) {
      EXPECT_EQ(Code(r), "too_many_requests");
    }
  }
  EXPECT_GE(ok, 5);
  EXPECT_LE(ok, 7);  // the burst plus what refills during the loop
  EXPECT_EQ(ok + limited, 20);
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(c.Request("GET", "/api/v1/health").status, 200);  // refilled
}

TEST(ServerLimits, ConnectionCapAnswers503) {
  Daemon d({"--scenario", EmptyFloor(), "--max-clients", "3"});
  std::vector<std::unique_ptr<WsClient>> held;
  for (int i = 0; i < 3; ++i) {
    held.push_back(std::make_unique<WsClient>());
    ASSERT_EQ(held.back()->Connect(d.port()), 101);
  }
  const auto r = Http(d.port(), "GET", "/api/v1/health");
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(Code(r), "unavailable");
  held.pop_back();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(Http(d.port(), "GET", "/api/v1/health").status, 200);
}

TEST(ServerLimits, ReadTimeoutClosesSlowRequests) {
  Daemon d({"--scenario", EmptyFloor(), "--read-timeout", "0.5"});
  walktest::net::io_context ioc;
  walktest::tcp::socket s(ioc);
  s.connect({walktest::net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(d.port())});
  walktest::net::write(s, walktest::net::buffer(std::string("GET /api/v1/health HTTP/1.1\r\nHost: x\r\n")));
  const auto t0 = std::chrono::steady_clock::now();
  char buf[256];
  walktest::beast::error_code ec;
  s.read_some(walktest::net::buffer(buf), ec);  // blocks until the server gives up
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(ec);  // closed without an answer
  EXPECT_GT(waited, 0.3);
  EXPECT_LT(waited, 3.0);
}

TEST(ServerStatic, WebRootOnlyWithMimeTypes) {
  const std::string dir = walktest::TempDir();
  std::filesystem::create_directories(dir + "/root/assets");
  std::filesystem::create_directories(dir + "/outside");
  { std::ofstream(dir + "/root/index.html") << "<html>walkguide</html>"; }
  { std::ofstream(dir + "/root/assets/app.js") << "export {};"; }
  { std::ofstream(dir + "/root/assets/style.css") << "body{}"; }
  { std::ofstream(dir + "/outside/secret.txt") << "secret"; }
  std::filesystem::create_symlink(dir + "/outside/secret.txt", dir + "/root/link.txt");
  std::filesystem::create_directory_symlink(dir + "/outside", dir + "/root/out");
  Daemon d({"--scenario", EmptyFloor(), "--web-root", dir + "/root"});
  auto r = Http(d.port(), "GET", "/");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, "<html>walkguide</html>");
  EXPECT_EQ(r.Header("content-type"), "text/html; charset=utf-8");
  EXPECT_EQ(r.Header("x-content-type-options"), "nosniff");
  EXPECT_NE(r.Header("content-security-policy").find("img-src 'self' blob: data:"), std::string::npos);
  EXPECT_EQ(Http(d.port(), "GET", "/assets/app.js").Header("content-type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(Http(d.port(), "GET", "/assets/style.css").Header("content-type"), "text/css; charset=utf-8");
  for (const char* evil : {"/../outside/secret.txt", "/assets/../../outside/secret.txt", "/%2e%2e/outside/secret.txt",
                           "/link.txt", "/out/secret.txt", "/nothing.html", "/assets/%00.js", "/..%2foutside%2fsecret.txt"}) {
    r = Http(d.port(), "GET", evil);
    EXPECT_TRUE(r.status == 404 || r.status == 400) << evil << " " << r.status;
    EXPECT_EQ(r.body.find("secret"), std::string::npos) << evil;
  }
  EXPECT_EQ(Http(d.port(), "POST", "/index.html").status, 405);
  std::filesystem::remove_all(dir);
}

TEST(ServerLifecycle, SigtermClosesClientsWithCloseFrameAndExits0) {
  Daemon d({"--scenario", EmptyFloor()});
  WsClient ws;
  ASSERT_EQ(ws.Connect(d.port()), 101);
  ASSERT_TRUE(ws.ReadType("hello"));
  ASSERT_EQ(Http(d.port(), "POST", "/api/v1/start").status, 202);
  kill(d.pid(), SIGTERM);
  for (int i = 0; i < 500 && ws.Read(2s);) ++i;
  EXPECT_FALSE(ws.open());
  EXPECT_EQ(ws.close_reason().code, walktest::websocket::close_code::going_away);
  EXPECT_EQ(d.Wait(5s), 0);
  EXPECT_NE(d.Log().find("\"event\":\"shutdown\""), std::string::npos);
}

// Stop latency under load: 50 WebSocket clients, one of which stopped reading.
TEST(ServerStop, StopWithinTheStepInProgressUnderFiftyClients) {
  Daemon d({"--scenario", EmptyFloor(), "--speed", "1", "--max-clients", "100", "--rate-limit", "0"});
  std::vector<std::unique_ptr<WsClient>> clients;
  std::atomic<bool> done{false};
  for (int i = 0; i < 50; ++i) {
    clients.push_back(std::make_unique<WsClient>());
    if (i == 0) clients.back()->SetSmallReceiveBuffer();
    ASSERT_EQ(clients.back()->Connect(d.port()), 101);
    if (i == 0) {
      ASSERT_TRUE(clients.back()->Write(R"({"type": "subscribe", "images": "both"})"));
    }
  }
  // 49 readers on two threads; client 0 never reads again.
  std::vector<std::thread> readers;
  for (int t = 0; t < 2; ++t)
    readers.emplace_back([&, t] {
      while (!done)
        for (size_t i = 1 + t; i < clients.size(); i += 2) clients[i]->Read(5ms);
    });
  ASSERT_EQ(Http(d.port(), "POST", "/api/v1/start").status, 202);
  ASSERT_TRUE(WaitState(d.port(), [](const json& s) { return s["step"] >= 2; }, 10s));
  // Post in the middle of a step: the rest of the step is then about half a step.
  ASSERT_TRUE(WaitState(d.port(), [](const json& s) { return s["phase"] > 0.4 && s["phase"] < 0.6; }, 5s));
  const json before = State(d.port());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(Http(d.port(), "POST", "/api/v1/stop").status, 202);
  const auto stopped = WaitState(d.port(), [](const json& s) { return s["mode"] == "stopped"; }, 5s);
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(stopped);
  const double step_s = 0.9;  // johnnie's step duration
  const double rest = (1.0 - before["phase"].get<double>()) * step_s;
  // In sim time (the machine may run the loop slower than --speed); the first state that shows
  // `stopped` may lag the stop itself by one frame (0.04 s) and by our polling.
  const double sim_latency = (*stopped)["t"].get<double>() - before["t"].get<double>();
  std::printf("stop: %.3f s sim, %.3f s wall after the POST; rest of the step %.3f s; %zu clients, one stalled\n",
              sim_latency, latency, rest, clients.size());
  EXPECT_LE(sim_latency, rest + 0.1);
  EXPECT_LE(latency, 3.0);
  EXPECT_LE((*stopped)["step"].get<int>(), before["step"].get<int>() + 1);
  std::this_thread::sleep_for(1500ms);
  const json after = State(d.port());
  EXPECT_EQ(after["mode"], "stopped");
  EXPECT_EQ(after["step"], (*stopped)["step"]);
  done = true;
  for (auto& r : readers) r.join();
}

// Every path and method of server/openapi.json answers with a status the document lists for it.
TEST(ServerOpenApi, EveryDocumentedOperationAnswersADocumentedStatus) {
  std::ifstream in(Source() + "/server/openapi.json");
  const json doc = json::parse(in);
  Daemon d({"--scenario", EmptyFloor(), "--rate-limit", "0"});
  int checked = 0;
  for (const auto& [path, ops] : doc["paths"].items()) {
    std::string target = path;
    if (const auto p = target.find("{id}"); p != std::string::npos) target.replace(p, 4, "no-such-id");
    for (const auto& [method, op] : ops.items()) {
      std::string upper = method;
      for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      std::string body;
      if (op.contains("requestBody")) body = op["requestBody"]["content"]["application/json"]["example"].dump();
      if (path == "/ws") {
        WsClient ws;
        const int status = ws.Connect(d.port(), target);
        EXPECT_TRUE(op["responses"].contains(std::to_string(status))) << path << " " << status;
      } else {
        const auto r = Http(d.port(), upper, target, body);
        EXPECT_TRUE(op["responses"].contains(std::to_string(r.status))) << upper << " " << path << " -> " << r.status
                                                                         << " " << r.body;
        if (r.status < 300 && r.status != 204 && op["responses"][std::to_string(r.status)].contains("content")) {
          const auto& content = op["responses"][std::to_string(r.status)]["content"];
          const std::string ct = r.Header("content-type");
          EXPECT_TRUE(content.contains(ct.substr(0, ct.find(';')))) << path << " " << ct;
          if (ct == "application/json") {
            // Required fields of the documented schema are present.
            json schema = content["application/json"]["schema"];
            if (schema.contains("$ref")) {
              const std::string ref = schema["$ref"];
              schema = doc["components"]["schemas"][ref.substr(ref.rfind('/') + 1)];
            }
            const json b = Body(r);
            for (const auto& k : schema.value("required", json::array()))
              EXPECT_TRUE(b.contains(k.get<std::string>())) << path << " lacks " << k;
          }
        }
      }
      ++checked;
    }
    // A method the document does not list: 405, which it documents for every operation.
    if (path != "/ws") {
      const std::string wrong = ops.contains("get") ? "PATCH" : "GET";
      const auto r = Http(d.port(), wrong, target);
      EXPECT_EQ(r.status, 405) << wrong << " " << path;
      EXPECT_TRUE(ops.begin().value()["responses"].contains("405")) << path;
    }
  }
  EXPECT_GE(checked, 13);
}

}  // namespace
