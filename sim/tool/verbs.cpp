#include "sim/tool/verbs.h"

#include "server/protocol.h"
#include "sim/files/files.h"
#include "sim/generate.h"
#include "sim/render/render.h"
#include "sim/runner.h"
#include "sim/tool/args.h"
#include "sim/walkers.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace sim::tool {

namespace fs = std::filesystem;
using nlohmann::json;

int Fail(const std::string& msg) {
  std::fprintf(stderr, "guidance-sim: %s\n", msg.c_str());
  return 2;
}

namespace {

bool WriteText(const std::string& path, const std::string& text, std::string* error) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) *error = path + ": cannot write";
  return static_cast<bool>(out);
}

struct Loadedrun {
  Scenario scenario;
  guidance::RobotModel robot;
};

std::optional<Loadedrun> LoadRun(const std::string& path, std::string* error) {
  auto s = LoadScenarioFile(path);
  if (!s) return *error = s.error, std::nullopt;
  auto r = LoadRobotModel(s.value->robot_model);
  if (!r) return *error = path + ": robot.model: " + r.error, std::nullopt;
  return Loadedrun{std::move(*s.value), std::move(*r.value)};
}

// Runs one scenario to its end. progress: one human line per step to stderr. trace: the stream's
// `state` message at each step's first frame and at the end, one JSON line each.
RunResult RunOne(const Scenario& scenario, const guidance::RobotModel& robot, const SourceFactory& factory, bool progress,
                 std::ostream* trace = nullptr) {
  RunnerOptions o;
  o.images_in_snapshot = false;
  Runner runner(scenario, robot, o, factory);
  int last_step = -1;
  const auto write = [&](const guidance::Snapshot& s) {
    *trace << server::StateJson(s).dump(-1, ' ', false, json::error_handler_t::replace) << '\n';
  };
  while (runner.Tick()) {
    if (!progress && !trace) continue;
    const auto s = runner.Latest();
    if (s->step != last_step) {
      last_step = s->step;
      if (trace) write(*s);
      if (!progress) continue;
      std::fprintf(stderr, "step %3d  t=%6.2fs  %-8s stance=(%.3f, %.3f, %.1f deg)  plan=%s %s\n", s->step, s->t,
                   guidance::Name(s->mode), s->robot.stance_pose.x, s->robot.stance_pose.y,
                   guidance::RadToDeg(s->robot.stance_pose.yaw), s->plan.status.c_str(), s->plan.refusal.c_str());
    }
  }
  if (trace && runner.Latest()) write(*runner.Latest());
  return runner.Result();
}

bool AsExpected(const Scenario& s, const RunResult& r) {
  return s.expect_outcome.empty() ? r.outcome == "reached_goal" : r.outcome == s.expect_outcome;
}

}  // namespace

int Run(const std::vector<std::string>& in) {
  const Args a = Args::Parse(in, {"--seed", "--out", "--max-steps", "--walker", "--trace"}, {"--quiet"});
  if (!a.error.empty()) return Fail(a.error);
  if (a.positional.size() != 1) return Fail("run: expects exactly one SCENARIO.json");
  std::string error;
  auto run = LoadRun(a.positional[0], &error);
  if (!run) return Fail(error);
  if (a.Has("--seed")) {
    const auto v = ParseInt(a.Get("--seed"));
    if (!v || *v < 0) return Fail("--seed: expected a non-negative integer");
    run->scenario.noise.seed = static_cast<unsigned long>(*v);
  }
  if (a.Has("--max-steps")) {
    const auto v = ParseInt(a.Get("--max-steps"));
    if (!v || *v < 1 || *v > 100000) return Fail("--max-steps: expected an integer in [1, 100000]");
    run->scenario.max_steps = static_cast<int>(*v);
  }
  const auto factory = sim::MakeSourceFactory(a.Get("--walker", "guidance"), &error, sim::kHeadlessBudgetNodes);
  if (!error.empty()) return Fail(error);
  std::ofstream trace;
  if (a.Has("--trace")) {
    trace.open(a.Get("--trace"), std::ios::binary);
    if (!trace) return Fail(a.Get("--trace") + ": cannot write");
  }
  const RunResult r = RunOne(run->scenario, run->robot, factory, !a.Has("--quiet"), a.Has("--trace") ? &trace : nullptr);
  if (a.Has("--trace") && !trace.flush()) return Fail(a.Get("--trace") + ": cannot write");
  const std::string text = ToJson(r).dump(2) + "\n";
  if (a.Has("--out")) {
    if (!WriteText(a.Get("--out"), text, &error)) return Fail(error);
  } else {
    std::fputs(text.c_str(), stdout);
  }
  std::fprintf(stderr, "%s: %s after %d steps, %.1f s simulated, %.2f s wall\n", r.scenario.c_str(), r.outcome.c_str(),
               r.steps, r.sim_time_s, r.wall_time_s);
  return 0;
}

int Batch(const std::vector<std::string>& in) {
  const Args a = Args::Parse(in, {"--seeds", "--jobs", "--shard", "--out", "--walker"}, {});
  if (!a.error.empty()) return Fail(a.error);
  if (a.positional.empty()) return Fail("batch: expects at least one SCENARIO.json");
  long seed_lo = -1, seed_hi = -1;
  if (a.Has("--seeds")) {
    const std::string s = a.Get("--seeds");
    const auto dots = s.find("..");
    const auto lo = dots == std::string::npos ? std::nullopt : ParseInt(s.substr(0, dots));
    const auto hi = dots == std::string::npos ? std::nullopt : ParseInt(s.substr(dots + 2));
    if (!lo || !hi || *lo < 0 || *hi < *lo || *hi - *lo > 1000000) return Fail("--seeds: expected A..B with 0 <= A <= B");
    seed_lo = *lo, seed_hi = *hi;
  }
  long jobs = 1;
  if (a.Has("--jobs")) {
    const auto v = ParseInt(a.Get("--jobs"));
    if (!v || *v < 1 || *v > 256) return Fail("--jobs: expected an integer in [1, 256]");
    jobs = *v;
  }
  long shard = 0, shards = 1;
  if (a.Has("--shard")) {
    const std::string s = a.Get("--shard");
    const auto slash = s.find('/');
    const auto i = slash == std::string::npos ? std::nullopt : ParseInt(s.substr(0, slash));
    const auto n = slash == std::string::npos ? std::nullopt : ParseInt(s.substr(slash + 1));
    if (!i || !n || *n < 1 || *i < 0 || *i >= *n) return Fail("--shard: expected I/N with 0 <= I < N");
    shard = *i, shards = *n;
  }
  std::string error;
  const auto factory = sim::MakeSourceFactory(a.Get("--walker", "guidance"), &error, sim::kHeadlessBudgetNodes);
  if (!error.empty()) return Fail(error);

  // Every (scenario, seed) pair in a fixed order; a shard takes every shards-th one.
  std::vector<Loadedrun> loaded;
  for (const auto& p : a.positional) {
    auto r = LoadRun(p, &error);
    if (!r) return Fail(error);
    loaded.push_back(std::move(*r));
  }
  struct Job { size_t scenario; unsigned long seed; };
  std::vector<Job> all;
  for (size_t i = 0; i < loaded.size(); ++i) {
    if (seed_lo < 0) all.push_back({i, loaded[i].scenario.noise.seed});
    else
      for (long s = seed_lo; s <= seed_hi; ++s) all.push_back({i, static_cast<unsigned long>(s)});
  }
  std::vector<Job> mine;
  for (size_t k = 0; k < all.size(); ++k)
    if (static_cast<long>(k % shards) == shard) mine.push_back(all[k]);

  std::vector<std::string> lines(mine.size());
  std::vector<RunResult> results(mine.size());
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t k; (k = next.fetch_add(1)) < mine.size();) {
      Scenario s = loaded[mine[k].scenario].scenario;
      s.noise.seed = mine[k].seed;
      results[k] = RunOne(s, loaded[mine[k].scenario].robot, factory, false);
      lines[k] = ToJson(results[k]).dump();
    }
  };
  std::vector<std::thread> pool;
  for (long j = 0; j < std::min<long>(jobs, static_cast<long>(mine.size())); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  std::string text;
  for (const auto& l : lines) text += l + "\n";
  if (a.Has("--out")) {
    if (!WriteText(a.Get("--out"), text, &error)) return Fail(error);
  } else {
    std::fputs(text.c_str(), stdout);
  }

  // Summary: one row per scenario.
  struct Row { int runs = 0, expected = 0; std::map<std::string, int> outcomes; double steps = 0, wall = 0; };
  std::map<std::string, Row> rows;
  int failed = 0;
  for (size_t k = 0; k < mine.size(); ++k) {
    const auto& sc = loaded[mine[k].scenario].scenario;
    Row& row = rows[sc.name];
    ++row.runs;
    const bool ok = AsExpected(sc, results[k]);
    row.expected += ok;
    failed += !ok;
    ++row.outcomes[results[k].outcome];
    row.steps += results[k].steps;
    row.wall += results[k].wall_time_s;
  }
  std::fprintf(stderr, "%-34s %5s %8s %8s %8s  %s\n", "scenario", "runs", "expected", "steps", "wall_s", "outcomes");
  for (const auto& [name, row] : rows) {
    std::string oc;
    for (const auto& [o, n] : row.outcomes) oc += o + "=" + std::to_string(n) + " ";
    std::fprintf(stderr, "%-34s %5d %8d %8.1f %8.2f  %s\n", name.c_str(), row.runs, row.expected, row.steps / row.runs,
                 row.wall / row.runs, oc.c_str());
  }
  std::fprintf(stderr, "shard %ld/%ld: %zu runs, %d not as expected\n", shard, shards, mine.size(), failed);
  return failed ? 1 : 0;
}

int Render(const std::vector<std::string>& in) {
  const Args a = Args::Parse(in, {"--step", "--out", "--seed", "--walker"}, {});
  if (!a.error.empty()) return Fail(a.error);
  if (a.positional.size() != 1) return Fail("render: expects exactly one SCENARIO.json");
  long step = 0;
  if (a.Has("--step")) {
    const auto v = ParseInt(a.Get("--step"));
    if (!v || *v < 0 || *v > 100000) return Fail("--step: expected a non-negative integer");
    step = *v;
  }
  std::string error;
  auto run = LoadRun(a.positional[0], &error);
  if (!run) return Fail(error);
  if (a.Has("--seed")) {
    const auto v = ParseInt(a.Get("--seed"));
    if (!v || *v < 0) return Fail("--seed: expected a non-negative integer");
    run->scenario.noise.seed = static_cast<unsigned long>(*v);
  }
  const auto factory = sim::MakeSourceFactory(a.Get("--walker", "guidance"), &error, sim::kHeadlessBudgetNodes);
  if (!error.empty()) return Fail(error);
  const fs::path out = a.Get("--out", ".");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return Fail(out.string() + ": " + ec.message());

  // Walk until step K is in its steady phase (the frame the guidance analyses), then save it.
  RunnerOptions o;
  o.images_in_snapshot = true;
  Runner runner(run->scenario, run->robot, o, factory);
  std::shared_ptr<const guidance::Snapshot> shot;
  bool alive = true;
  while (alive) {
    alive = runner.Tick();
    auto s = runner.Latest();
    if (s->left && s->step == step && s->steady && s->phase >= 0.5 * (run->robot.cycle.steady_begin + run->robot.cycle.steady_end)) {
      shot = s;
      break;
    }
    if (s->step > step) break;
  }
  if (!shot) return std::fprintf(stderr, "guidance-sim: the run ended before step %ld\n", step), 1;
  const std::string stem = "step" + std::to_string(step);
  for (const auto& [name, img] : {std::pair{"left", shot->left}, std::pair{"right", shot->right}}) {
    const fs::path p = out / (stem + "_" + name + ".png");
    if (!cv::imwrite(p.string(), *img)) return Fail(p.string() + ": cannot write");
    std::printf("%s\n", p.string().c_str());
  }
  // The camera file for `guidance-sim analyze` on these images: the measured pose, as a robot knows it.
  CameraFile cam;
  cam.name = run->scenario.name + " step " + std::to_string(step);
  cam.camera = shot->camera;
  cam.X_FC = shot->image_X_FC;
  const fs::path cp = out / (stem + "_camera.json");
  if (!WriteText(cp.string(), CameraToJson(cam).dump(2) + "\n", &error)) return Fail(error);
  std::printf("%s\n", cp.string().c_str());
  return 0;
}

int Validate(const std::vector<std::string>& in) {
  if (in.empty()) return Fail("validate: expects at least one FILE.json");
  int bad = 0;
  for (const auto& f : in) {
    const std::string e = ValidateFile(f);
    if (e.empty()) {
      std::printf("%s: ok\n", f.c_str());
    } else {
      std::fprintf(stderr, "%s\n", e.c_str());
      ++bad;
    }
  }
  return bad ? 2 : 0;
}

}  // namespace sim::tool

namespace sim::tool {
int Generate(const std::vector<std::string>& in) {
  const Args a = Args::Parse(in, {"--count", "--seed", "--robot", "--out", "--impassable"}, {});
  if (!a.error.empty()) return Fail(a.error);
  if (!a.positional.empty()) return Fail("generate: unexpected argument '" + a.positional[0] + "'");
  const auto count = ParseInt(a.Get("--count", "1"));
  if (!count || *count < 1 || *count > 100000) return Fail("--count: expected an integer in [1, 100000]");
  const auto seed = ParseInt(a.Get("--seed", "1"));
  if (!seed || *seed < 0) return Fail("--seed: expected a non-negative integer");
  if (!a.Has("--out")) return Fail("generate: --out DIR is required");
  GeneratorOptions go;
  if (a.Has("--impassable")) {
    const auto pct = ParseInt(a.Get("--impassable"));
    if (!pct || *pct < 0 || *pct > 100) return Fail("--impassable: expected a percentage in [0, 100]");
    go.impassable_fraction = *pct / 100.0;
  }
  const auto robot = LoadRobotModel(a.Get("--robot", "johnnie"));
  if (!robot) return Fail("--robot: " + robot.error);
  const fs::path dir = a.Get("--out");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Fail(dir.string() + ": " + ec.message());
  std::string error;
  for (long i = 0; i < *count; ++i) {
    const auto scene = GenerateScene(static_cast<std::uint64_t>(*seed + i), *robot.value, go);
    const fs::path p = dir / (scene.scenario.name + ".json");
    if (!WriteText(p.string(), ScenarioToJson(scene.scenario).dump(2) + "\n", &error)) return Fail(error);
    std::printf("%s %s\n", p.string().c_str(), scene.passable ? "passable" : "impassable");
  }
  return 0;
}
}  // namespace sim::tool
