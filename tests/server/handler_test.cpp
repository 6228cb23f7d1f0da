// The pure request handler and its helpers, without a socket.
#include "server/config.h"
#include "server/handler.h"
#include "sim/files/files.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace {

using nlohmann::json;
using namespace server;

struct Fixture {
  Metrics metrics;
  std::shared_ptr<const sim::Scenario> scenario;
  std::shared_ptr<guidance::Snapshot> snapshot = std::make_shared<guidance::Snapshot>();
  std::unique_ptr<Context> ctx;
  explicit Fixture(ServerOptions o = {}) {
    auto s = sim::LoadShippedScenario("empty-floor");
    EXPECT_TRUE(s) << s.error;
    scenario = std::make_shared<const sim::Scenario>(*s.value);
    ctx = std::make_unique<Context>(o, [this] { return View{snapshot, scenario, nullptr}; }, &metrics);
  }
  Response Call(const std::string& method, const std::string& target, const std::string& body = "",
                const std::string& ct = "application/json") {
    Request r;
    r.method = method;
    r.target = target;
    r.body = body;
    r.content_type = body.empty() ? "" : ct;
    r.client_ip = "127.0.0.1";
    return HandleRequest(r, *ctx);
  }
};

TEST(Handler, CommandsAreReturnedWholeOnlyOnSuccess) {
  Fixture f;
  auto r = f.Call("POST", "/api/v1/goal", R"({"x": 2.0, "y": 0.5})");
  EXPECT_EQ(r.status, 202);
  ASSERT_EQ(r.commands.size(), 1u);
  const auto* g = std::get_if<sim::SetGoal>(&r.commands[0]);
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(g->goal.x, 2.0);
  EXPECT_DOUBLE_EQ(g->goal.y, 0.5);
  EXPECT_DOUBLE_EQ(g->goal.tolerance, 0.15);
  r = f.Call("POST", "/api/v1/goal", R"({"x": 200.0, "y": 0.5})");
  EXPECT_EQ(r.status, 422);
  EXPECT_TRUE(r.commands.empty());
  r = f.Call("POST", "/api/v1/stop");
  EXPECT_EQ(r.status, 202);
  ASSERT_EQ(r.commands.size(), 1u);
  EXPECT_TRUE(std::holds_alternative<sim::Stop>(r.commands[0]));
  EXPECT_EQ(r.route, "/api/v1/stop");
  EXPECT_EQ(f.metrics.Requests("/api/v1/stop", "POST", 202), 1u);
}

TEST(Handler, PendingObstacleIdsAreKnownBeforeTheRunnerAppliesThem) {
  Fixture f;
  const std::string box = R"({"id": "b1", "kind": "box", "x": 2, "y": 0, "length": 0.2, "width": 0.2, "height": 0.2})";
  EXPECT_EQ(f.Call("POST", "/api/v1/obstacles", box).status, 201);
  EXPECT_EQ(f.Call("POST", "/api/v1/obstacles", box).status, 409);
  EXPECT_EQ(f.Call("DELETE", "/api/v1/obstacles/b1").status, 204);
  EXPECT_EQ(f.Call("DELETE", "/api/v1/obstacles/b1").status, 404);
  EXPECT_EQ(f.Call("DELETE", "/api/v1/obstacles/b%31").status, 404);
  // Truth with a sim id: known from the snapshot.
  guidance::TruthView truth;
  guidance::Obstacle o;
  o.source_id = "from truth";
  truth.obstacles.push_back(o);
  f.snapshot->truth = truth;
  const auto r = f.Call("DELETE", "/api/v1/obstacles/from%20truth");
  EXPECT_EQ(r.status, 204);
  ASSERT_EQ(r.commands.size(), 1u);
  EXPECT_EQ(std::get<sim::RemoveObstacle>(r.commands[0]).id, "from truth");
}

TEST(Handler, TokenComparisonAndOrigins) {
  ServerOptions o;
  o.token = "abc";
  o.port = 8080;
  o.allow_origins = {"http://dash.example:5173"};
  Fixture f(o);
  EXPECT_TRUE(f.ctx->TokenMatches("abc"));
  EXPECT_FALSE(f.ctx->TokenMatches("abd"));
  EXPECT_FALSE(f.ctx->TokenMatches("ab"));
  EXPECT_FALSE(f.ctx->TokenMatches("abcd"));
  EXPECT_FALSE(f.ctx->TokenMatches(""));
  EXPECT_TRUE(f.ctx->OriginAllowed("", ""));
  EXPECT_TRUE(f.ctx->OriginAllowed("http://127.0.0.1:8080", ""));
  EXPECT_TRUE(f.ctx->OriginAllowed("http://localhost:8080", ""));
  EXPECT_TRUE(f.ctx->OriginAllowed("http://dash.example:5173", ""));
  EXPECT_FALSE(f.ctx->OriginAllowed("http://localhost:8081", ""));
  EXPECT_FALSE(f.ctx->OriginAllowed("http://evil.example", "evil.example"));
  EXPECT_EQ(f.Call("POST", "/api/v1/start").status, 401);
}

TEST(Handler, RateLimiterRefillsAtItsRate) {
  RateLimiter rl(10.0, 2.0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(rl.Allow("a", t0));
  EXPECT_TRUE(rl.Allow("a", t0));
  EXPECT_FALSE(rl.Allow("a", t0));
  EXPECT_TRUE(rl.Allow("b", t0));  // per client
  EXPECT_FALSE(rl.Allow("a", t0 + std::chrono::milliseconds(50)));  // half a token
  EXPECT_TRUE(rl.Allow("a", t0 + std::chrono::milliseconds(110)));
}

TEST(Handler, PathHelpers) {
  EXPECT_EQ(*PercentDecode("a%20b%2F"), "a b/");
  EXPECT_FALSE(PercentDecode("a%2"));
  EXPECT_FALSE(PercentDecode("a%zz"));
  EXPECT_FALSE(PercentDecode("a%00"));
  EXPECT_EQ(*QueryParam("/ws?x=1&token=a%2Bb", "token"), "a+b");
  EXPECT_FALSE(QueryParam("/ws?x=1", "token"));
  EXPECT_STREQ(MimeType("/a/b.JS"), "text/javascript; charset=utf-8");
  EXPECT_STREQ(MimeType("/a/b.bin"), "application/octet-stream");
}

TEST(Config, FlagsConfigFileAndRefusals) {
  const auto dir = std::filesystem::temp_directory_path() / "guidanced-config-test";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "c.json") << R"({"port": 9000, "speed": 2.5, "allow_origins": ["http://a:1"], "token_file": "tok"})"; }
  { std::ofstream(dir / "tok") << "file-token\n"; }
  auto p = ParseArgs({"--config", (dir / "c.json").string(), "--port", "9001"}, "env-token");
  ASSERT_EQ(p.error, "");
  EXPECT_EQ(p.options.port, 9001);  // the flag wins
  EXPECT_DOUBLE_EQ(p.options.speed, 2.5);
  EXPECT_EQ(p.options.token, "file-token");  // relative to the config file; the file wins over env
  EXPECT_EQ(p.options.allow_origins, std::vector<std::string>{"http://a:1"});
  p = ParseArgs({"--bind", "0.0.0.0"}, nullptr);
  EXPECT_NE(p.error.find("refusing to bind"), std::string::npos);
  p = ParseArgs({"--bind", "0.0.0.0"}, "t");
  EXPECT_EQ(p.error, "");
  EXPECT_EQ(ParseArgs({"--port", "70000"}, nullptr).error, "--port: must be in 0..65535");
  EXPECT_EQ(ParseArgs({"--speed", "-1"}, nullptr).error, "--speed: must be in [0, 1000]");
  EXPECT_EQ(ParseArgs({"--nope", "1"}, nullptr).error, "unknown flag --nope");
  EXPECT_EQ(ParseArgs({"--port"}, nullptr).error, "--port: missing value");
  EXPECT_TRUE(IsLoopback("127.0.0.2"));
  EXPECT_TRUE(IsLoopback("::1"));
  EXPECT_FALSE(IsLoopback("10.0.0.1"));
  std::filesystem::remove_all(dir);
}

}  // namespace
