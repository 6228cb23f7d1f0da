// guidance-sim as a user runs it: exit statuses, messages, files written, sharding.
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>

namespace {

namespace fs = std::filesystem;

struct Ran {
  int status = -1;
  std::string out;  // stdout and stderr together
};

Ran Tool(const std::string& args) {
  const std::string cmd = std::string(GUIDANCE_SIM) + " " + args + " 2>&1";
  Ran r;
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string Src(const std::string& rel) { return std::string(std::getenv("WALKGUIDE_SOURCE_DIR")) + "/" + rel; }

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("walkguide-tool-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(GuidanceSim, ValidateAcceptsShippedFilesAndNamesThePathOfABadOne) {
  const Ran ok = Tool("validate " + Src("sim/scenarios/empty-floor.json") + " " + Src("sim/robots/bart.json"));
  EXPECT_EQ(ok.status, 0) << ok.out;
  const fs::path d = TempDir("validate");
  std::ofstream(d / "bad.json") << R"({"schema": "walk-scenario/1", "robot": {"model": "johnnie"},
    "goal": {"x": 1, "y": 0}, "area": {"polygon": [[-1,-1],[3,-1],[3,1],[-1,1]]},
    "obstacles": [{"id": "a", "kind": "box", "x": 1, "y": 0, "length": 0.1, "width": 0.1, "height": -1}]})";
  const Ran bad = Tool("validate " + (d / "bad.json").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.out.find("bad.json: obstacles[0].height: must be > 0"), std::string::npos) << bad.out;
  EXPECT_EQ(Tool("run").status, 2);
  EXPECT_EQ(Tool("frobnicate").status, 2);
  EXPECT_EQ(Tool("run " + Src("sim/scenarios/empty-floor.json") + " --seed banana").status, 2);
}

TEST(GuidanceSim, RunWritesACompleteResult) {
  const fs::path d = TempDir("run");
  const Ran r = Tool("run " + Src("sim/scenarios/empty-floor.json") + " --walker nominal --quiet --seed 4 --out " +
                     (d / "r.json").string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(Slurp(d / "r.json"));
  EXPECT_EQ(j["schema"], "walk-result/1");
  EXPECT_EQ(j["seed"], 4);
  EXPECT_EQ(j["outcome"], "reached_goal");
  EXPECT_EQ(j["footholds"].size(), j["steps"].get<size_t>());
  for (const char* k : {"collisions", "stops", "estimates", "approach", "timing_ms", "sim_time_s", "wall_time_s"})
    EXPECT_TRUE(j.contains(k)) << k;
}

// --trace: the stream's `state` message at every step's first frame and at the end, so a person can
// replay what the map believed when a run went wrong.
TEST(GuidanceSim, RunWritesATraceOfWhatTheGuidanceBelieved) {
  const fs::path d = TempDir("trace");
  const std::string run = "run " + Src("sim/scenarios/johnnie-barrier-box-stairs.json") + " --quiet --max-steps 5 ";
  const Ran r = Tool(run + "--out " + (d / "r.json").string() + " --trace " + (d / "t.jsonl").string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto result = nlohmann::json::parse(Slurp(d / "r.json"));
  std::vector<nlohmann::json> lines;
  std::istringstream in(Slurp(d / "t.jsonl"));
  for (std::string l; std::getline(in, l);) lines.push_back(nlohmann::json::parse(l));
  ASSERT_EQ(lines.size(), result["steps"].get<size_t>() + 1);
  for (size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i]["type"], "state");
    EXPECT_EQ(lines[i]["step"], static_cast<int>(i));
  }
  EXPECT_EQ(lines.back()["outcome"], result["outcome"]);
  // By the last step the barrier is mapped where it truly is.
  const auto& truth = lines.back()["truth"]["obstacles"];
  const auto barrier = std::find_if(truth.begin(), truth.end(), [](const auto& o) { return o["id"] == "barrier"; });
  ASSERT_NE(barrier, truth.end());
  bool mapped = false;
  for (const auto& o : lines.back()["map"]["obstacles"])
    mapped = mapped || (o["class"] == "step_over" && std::abs(o["x"].get<double>() - (*barrier)["x"].get<double>()) < 0.05);
  EXPECT_TRUE(mapped) << lines.back()["map"].dump();
  const Ran bad = Tool(run + "--trace " + (d / "no-such-dir" / "t.jsonl").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.out.find("t.jsonl: cannot write"), std::string::npos) << bad.out;
}

TEST(GuidanceSim, ShardsTogetherAreTheWholeSweep) {
  const fs::path d = TempDir("shard");
  const std::string common = "batch " + Src("sim/scenarios/empty-floor.json") + " " +
                             Src("sim/scenarios/bart-ribbon-box.json") + " --walker nominal --seeds 1..5 ";
  ASSERT_EQ(Tool(common + "--jobs 2 --out " + (d / "all.jsonl").string()).status, 1)
      << "the blind walker does not end bart-ribbon-box as expected, so the batch says so";
  auto lines = [](const fs::path& p) {
    std::multiset<std::string> out;
    std::istringstream in(Slurp(p));
    for (std::string l; std::getline(in, l);) {
      auto j = nlohmann::json::parse(l);
      j.erase("wall_time_s");
      j.erase("timing_ms");
      out.insert(j.dump());
    }
    return out;
  };
  const auto all = lines(d / "all.jsonl");
  EXPECT_EQ(all.size(), 10u);
  std::multiset<std::string> joined;
  for (int i = 0; i < 3; ++i) {
    const fs::path p = d / ("shard" + std::to_string(i) + ".jsonl");
    Tool(common + "--shard " + std::to_string(i) + "/3 --out " + p.string());
    const auto part = lines(p);
    EXPECT_GE(part.size(), 3u);
    joined.insert(part.begin(), part.end());
  }
  EXPECT_EQ(joined, all);
  EXPECT_EQ(Tool(common + "--shard 3/3").status, 2);
}

TEST(GuidanceSim, RenderWritesBothCameraImages) {
  const fs::path d = TempDir("render");
  const Ran r = Tool("render " + Src("sim/scenarios/johnnie-barrier-box-stairs.json") + " --walker nominal --step 1 --out " +
                     d.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_GT(fs::file_size(d / "step1_left.png"), 10000u);
  EXPECT_GT(fs::file_size(d / "step1_right.png"), 10000u);
}

TEST(GuidanceSim, GenerateWritesValidScenariosMarkedByConstruction) {
  const fs::path d = TempDir("generate");
  const Ran r = Tool("generate --count 20 --seed 100 --impassable 30 --out " + d.string());
  ASSERT_EQ(r.status, 0) << r.out;
  int files = 0, blocked = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    ++files;
    EXPECT_EQ(Tool("validate " + e.path().string()).status, 0) << e.path();
    const auto j = nlohmann::json::parse(Slurp(e.path()));
    blocked += j["expect"]["outcome"] == "blocked";
  }
  EXPECT_EQ(files, 20);
  EXPECT_GT(blocked, 0);
  EXPECT_LT(blocked, 20);
}

}  // namespace
