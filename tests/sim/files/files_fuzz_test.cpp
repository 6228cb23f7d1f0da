// Deterministic mutation fuzzing of the loaders: the shipped files are mutated at random (keys
// deleted, types changed, numbers replaced, unknown keys added, subtrees swapped, text truncated or
// garbled). The loader must never throw or crash; it either loads a file that satisfies the
// invariants (and round-trips) or names the file and, for valid JSON, the JSON path of the problem.
#include "sim/files/files.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <regex>
#include <set>
#include <sstream>

namespace sim {
namespace {

using json = nlohmann::json;

void Collect(const json& j, const json::json_pointer& at, std::vector<json::json_pointer>& out) {
  out.push_back(at);
  if (j.is_object())
    for (const auto& [k, v] : j.items()) Collect(v, at / k, out);
  else if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) Collect(j[i], at / i, out);
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  int Int(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double Real(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  json RandomValue() {
    switch (Int(0, 13)) {
      case 0: return nullptr;
      case 1: return Int(0, 1) == 1;
      case 2: return Int(-5, 300);
      case 3: return std::numeric_limits<std::int64_t>::max();
      case 4: return std::numeric_limits<std::uint64_t>::max();
      case 5: return (Int(0, 1) ? 1 : -1) * std::pow(10.0, Real(-12, 300));
      case 6: return std::numeric_limits<double>::quiet_NaN();
      case 7: return Int(0, 1) ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
      case 8: return std::string(Int(0, 1) ? "" : "johnnie");
      case 9: return json::array();
      case 10: return json::object();
      case 11: return json::array({Real(-10, 10), Real(-10, 10)});
      case 12: return json::array({json::array({0, 0}), json::array({1, 0}), json::array({0, 1})});
      default: return Real(-10, 10);
    }
  }

  // One structural mutation of a node below the root.
  void MutateOnce(json& doc) {
    std::vector<json::json_pointer> nodes;
    Collect(doc, json::json_pointer(), nodes);
    if (nodes.size() < 2) return;
    const json::json_pointer at = nodes[static_cast<std::size_t>(Int(1, static_cast<int>(nodes.size()) - 1))];
    json& node = doc[at];
    json& parent = doc[at.parent_pointer()];
    switch (Int(0, 6)) {
      case 0:  // delete
        if (parent.is_object()) parent.erase(at.back());
        else parent.erase(static_cast<std::size_t>(std::stoul(at.back())));
        break;
      case 1: node = RandomValue(); break;
      case 2:  // perturb a number
        if (node.is_number()) {
          const double x = node.get<double>();
          switch (Int(0, 4)) {
            case 0: node = -x; break;
            case 1: node = x * Real(-3, 3); break;
            case 2: node = x + Real(-1, 1); break;
            case 3: node = 0; break;
            default: node = x * 1e6; break;
          }
        } else {
          node = RandomValue();
        }
        break;
      case 3:  // an unknown key or an extra element
        if (node.is_object()) node["zz_unknown"] = RandomValue();
        else if (node.is_array() && !node.empty()) node.push_back(node[static_cast<std::size_t>(Int(0, static_cast<int>(node.size()) - 1))]);
        else node = RandomValue();
        break;
      case 4: {  // swap in another subtree of the document
        const json other = doc[nodes[static_cast<std::size_t>(Int(1, static_cast<int>(nodes.size()) - 1))]];
        doc[at] = other;
        break;
      }
      case 5:  // change a string
        if (node.is_string()) node = node.get<std::string>() + (Int(0, 1) ? "x" : "/..");
        else node = RandomValue();
        break;
      default:  // an integer where a float was and vice versa
        if (node.is_number_integer()) node = node.get<double>() + 0.5;
        else if (node.is_number_float()) node = static_cast<std::int64_t>(std::clamp(node.get<double>(), -1e9, 1e9));
        else node = RandomValue();
        break;
    }
  }

  std::string GarbleText(std::string text) {
    switch (Int(0, 3)) {
      case 0: text.resize(static_cast<std::size_t>(Int(0, static_cast<int>(text.size())))); break;
      case 1:
        for (int k = Int(1, 4); k > 0 && !text.empty(); --k)
          text[static_cast<std::size_t>(Int(0, static_cast<int>(text.size()) - 1))] = static_cast<char>(Int(0, 255));
        break;
      case 2: {
        static const char* const kBits[] = {"{", "}", "[", "]", ",", ":", "\"", "1e999", "-", "\\u0000", "\"a\":1,",
                                            "null", "\xff", "/*", " "};
        text.insert(static_cast<std::size_t>(Int(0, static_cast<int>(text.size()))), kBits[Int(0, 14)]);
        break;
      }
      default: {  // duplicate a key: copy '"name":' somewhere after an opening brace
        const auto p = text.find('{', static_cast<std::size_t>(Int(0, static_cast<int>(text.size()))));
        if (p != std::string::npos) text.insert(p + 1, "\"schema\":1,");
        break;
      }
    }
    return text;
  }

 private:
  std::mt19937_64 rng_;
};

// "fuzz.json: " then a JSON path (names, [i], dots) then ": " and what is wrong.
const std::regex kPathMessage(R"(^fuzz\.json: [A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\]|\.[A-Za-z_][A-Za-z0-9_]*)*: .+$)");

void CheckScenarioInvariants(const Scenario& s) {
  ASSERT_GE(s.area.size(), 3u);
  EXPECT_TRUE(guidance::PointInPolygon(s.area, {s.start_x, s.start_y}));
  EXPECT_TRUE(guidance::PointInPolygon(s.area, {s.goal_x, s.goal_y}));
  EXPECT_GT(s.goal_tolerance, 0.0);
  std::set<std::string> ids;
  for (const auto& o : s.obstacles) {
    EXPECT_TRUE(ids.insert(o.id).second);
    EXPECT_EQ(CheckObstacleInArea(o, s.area), "");
    EXPECT_GE(o.gray, 0);
    EXPECT_LE(o.gray, 255);
    EXPECT_TRUE(std::isfinite(o.x) && std::isfinite(o.y) && std::isfinite(o.yaw));
  }
  for (const auto& e : s.events) {
    EXPECT_NE(e.at_step.has_value(), e.at_time_s.has_value());
    EXPECT_NE(e.add.has_value(), e.remove.has_value());
  }
  EXPECT_GT(s.camera.fps, 0.0);
  EXPECT_GE(s.max_steps, 1);
}

constexpr int kScenarioIterations = 20000;
constexpr int kRobotIterations = 4000;
constexpr int kCameraIterations = 2000;

TEST(FilesFuzz, MutatedScenariosNeverCrashTheLoader) {
  std::vector<json> corpus;
  for (const auto& n : ShippedScenarios()) {
    const auto j = ReadJsonFile(std::filesystem::path(DataDir()) / "scenarios" / (n + ".json"));
    ASSERT_TRUE(j) << j.error;
    corpus.push_back(*j.value);
  }
  ASSERT_GE(corpus.size(), 5u);
  Mutator m(20240501);
  int loaded = 0, refused_json = 0, refused_text = 0;
  for (int it = 0; it < kScenarioIterations; ++it) {
    json doc = corpus[static_cast<std::size_t>(it) % corpus.size()];
    for (int k = m.Int(1, 3); k > 0; --k) m.MutateOnce(doc);
    const bool as_text = m.Int(0, 3) == 0;
    Loaded<Scenario> r;
    if (as_text) {
      std::string text;
      try {
        text = doc.dump();  // NaN/inf dump as null, which the loader must refuse as a type
      } catch (const json::exception&) {
        continue;
      }
      ASSERT_NO_THROW(r = ParseScenarioText(m.GarbleText(text), "fuzz.json")) << it;
    } else {
      ASSERT_NO_THROW(r = ParseScenario(doc, "fuzz.json")) << it << " " << doc.dump();
    }
    if (r) {
      ++loaded;
      CheckScenarioInvariants(*r.value);
      const auto back = ParseScenario(ScenarioToJson(*r.value), "fuzz.json");
      ASSERT_TRUE(back) << back.error;
      EXPECT_TRUE(ScenariosEqual(*r.value, *back.value)) << it;
      continue;
    }
    ASSERT_EQ(r.error.rfind("fuzz.json: ", 0), 0u) << r.error;
    if (as_text) {
      ++refused_text;
    } else {
      ++refused_json;
      EXPECT_TRUE(std::regex_match(r.error, kPathMessage)) << it << ": " << r.error;
    }
  }
  std::cout << "scenario mutations: " << kScenarioIterations << ", loaded " << loaded << ", refused (json) "
            << refused_json << ", refused (text) " << refused_text << "\n";
  // Both branches are exercised in earnest.
  EXPECT_GT(loaded, kScenarioIterations / 50);
  EXPECT_GT(refused_json, kScenarioIterations / 4);
}

TEST(FilesFuzz, MutatedRobotsAndCamerasNeverCrashTheLoader) {
  std::vector<json> robots;
  for (const auto& n : ShippedRobots()) {
    const auto j = ReadJsonFile(std::filesystem::path(DataDir()) / "robots" / (n + ".json"));
    ASSERT_TRUE(j) << j.error;
    robots.push_back(*j.value);
  }
  ASSERT_GE(robots.size(), 2u);
  Mutator m(7);
  int loaded = 0;
  for (int it = 0; it < kRobotIterations; ++it) {
    json doc = robots[static_cast<std::size_t>(it) % robots.size()];
    for (int k = m.Int(1, 3); k > 0; --k) m.MutateOnce(doc);
    Loaded<guidance::RobotModel> r;
    ASSERT_NO_THROW(r = ParseRobot(doc, "fuzz.json")) << doc.dump();
    if (r) {
      ++loaded;
      EXPECT_FALSE(r.value->primitives.empty());
      EXPECT_LE(r.value->primitives.size(), kMaxPrimitives);
      EXPECT_LT(r.value->cycle.steady_begin, r.value->cycle.steady_end);
    } else {
      EXPECT_TRUE(std::regex_match(r.error, kPathMessage)) << r.error;
    }
  }
  EXPECT_GT(loaded, kRobotIterations / 50);

  const json cam = json::parse(R"({"schema": "walk-camera/1", "width": 640, "height": 480, "fx": 614.6,
    "fy": 625.3, "cx": 319.5, "cy": 239.5, "baseline": 0.24,
    "X_FC": [[0, -0.6, 0.8, 0.05], [-1, 0, 0, 0.1], [0, -0.8, -0.6, 1.7], [0, 0, 0, 1]]})");
  for (int it = 0; it < kCameraIterations; ++it) {
    json doc = cam;
    for (int k = m.Int(1, 2); k > 0; --k) m.MutateOnce(doc);
    Loaded<CameraFile> r;
    ASSERT_NO_THROW(r = ParseCamera(doc, "fuzz.json")) << doc.dump();
    if (r) {
      const Eigen::Matrix3d R = r.value->X_FC.linear();
      EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-5);
    } else {
      EXPECT_TRUE(std::regex_match(r.error, kPathMessage)) << r.error;
    }
  }
}

}  // namespace
}  // namespace sim
