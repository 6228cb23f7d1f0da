// The strict loaders of sim/files: shipped files load and mean what the seeds describe, every bad
// input is refused with the file and the JSON path, defaults are the documented ones, and
// ScenarioToJson round-trips.
#include "sim/files/files.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>

#include <unistd.h>

namespace sim {
namespace {

using json = nlohmann::json;
using guidance::DegToRad;

// A small valid scenario used as the base of the bad-input table.
json BaseScenario() {
  return json::parse(R"({
    "schema": "walk-scenario/1",
    "robot": {"model": "johnnie", "start": {"x": 0.0, "y": 0.0, "yaw_deg": 0}},
    "goal": {"x": 5.0, "y": 0.0},
    "area": {"polygon": [[-1, -2], [7, -2], [7, 2], [-1, 2]]},
    "obstacles": [
      {"id": "barrier", "kind": "box", "x": 2.0, "y": 0.0, "length": 0.04, "width": 0.8, "height": 0.08},
      {"id": "drum", "kind": "cylinder", "x": 3.0, "y": 1.0, "radius": 0.2, "height": 0.5},
      {"id": "stairs", "kind": "stairs", "x": 4.0, "y": -1.0, "width": 1.0,
       "steps": [{"depth": 0.3, "rise": 0.06}, {"depth": 0.6, "rise": 0.06}]}
    ],
    "events": [{"at_step": 3, "remove": "drum"}]
  })");
}

TEST(Files, BaseScenarioOfTheTableIsValid) {
  const auto s = ParseScenario(BaseScenario(), "scenario.json");
  ASSERT_TRUE(s) << s.error;
  EXPECT_EQ(s.value->obstacles.size(), 3u);
  // Stairs: length and height are derived from the steps.
  EXPECT_DOUBLE_EQ(s.value->obstacles[2].length, 0.9);
  EXPECT_DOUBLE_EQ(s.value->obstacles[2].height, 0.12);
}

struct BadCase {
  const char* what;
  std::function<void(json&)> mutate;
  const char* message;  // the whole expected error
};

const std::vector<BadCase>& ScenarioCases() {
  static const std::vector<BadCase> cases = {
      {"unknown top-level key", [](json& j) { j["colour"] = 1; }, "scenario.json: colour: unknown key"},
      {"unknown nested key", [](json& j) { j["camera"] = {{"fov", 50}}; }, "scenario.json: camera.fov: unknown key"},
      {"unknown key in an obstacle", [](json& j) { j["obstacles"][0]["heigth"] = 0.1; },
       "scenario.json: obstacles[0].heigth: unknown key (a box has id, kind, x, y, yaw_deg, length, width, height, gray)"},
      {"key of another kind", [](json& j) { j["obstacles"][1]["yaw_deg"] = 10; },
       "scenario.json: obstacles[1].yaw_deg: unknown key (a cylinder has id, kind, x, y, radius, height, gray)"},
      {"unknown key in noise", [](json& j) { j["noise"] = {{"sigma", 1}}; }, "scenario.json: noise.sigma: unknown key"},
      {"missing schema", [](json& j) { j.erase("schema"); }, "scenario.json: schema: required key is missing"},
      {"wrong schema", [](json& j) { j["schema"] = "walk-scenario/2"; },
       "scenario.json: schema: expected \"walk-scenario/1\", got \"walk-scenario/2\""},
      {"missing goal", [](json& j) { j.erase("goal"); }, "scenario.json: goal: required key is missing"},
      {"missing goal.x", [](json& j) { j["goal"].erase("x"); }, "scenario.json: goal.x: required key is missing"},
      {"missing robot.model", [](json& j) { j["robot"].erase("model"); },
       "scenario.json: robot.model: required key is missing"},
      {"wrong type: string for number", [](json& j) { j["goal"]["x"] = "5"; },
       "scenario.json: goal.x: expected a number, got a string"},
      {"wrong type: bool for number", [](json& j) { j["obstacles"][0]["x"] = true; },
       "scenario.json: obstacles[0].x: expected a number, got a boolean"},
      {"wrong type: object for array", [](json& j) { j["obstacles"] = json::object(); },
       "scenario.json: obstacles: expected an array, got an object"},
      {"wrong type: float for integer", [](json& j) { j["floor"] = {{"gray", 1.5}}; },
       "scenario.json: floor.gray: expected an integer, got a number"},
      {"negative height", [](json& j) { j["obstacles"][2] = j["obstacles"][0]; j["obstacles"][2]["id"] = "b2";
                                         j["obstacles"][2]["height"] = -0.1; },
       "scenario.json: obstacles[2].height: must be > 0"},
      {"huge coordinate", [](json& j) { j["obstacles"][0]["x"] = 1e300; },
       "scenario.json: obstacles[0].x: must be <= 10000"},
      {"NaN", [](json& j) { j["goal"]["x"] = std::numeric_limits<double>::quiet_NaN(); },
       "scenario.json: goal.x: must be a finite number"},
      {"infinity", [](json& j) { j["goal"]["tolerance"] = std::numeric_limits<double>::infinity(); },
       "scenario.json: goal.tolerance: must be a finite number"},
      {"gray out of range", [](json& j) { j["border"] = {{"gray", 256}}; },
       "scenario.json: border.gray: must be in [0, 255]"},
      {"duplicate ids", [](json& j) { j["obstacles"][1]["id"] = "barrier"; },
       "scenario.json: obstacles[1].id: duplicate id \"barrier\""},
      {"empty id", [](json& j) { j["obstacles"][0]["id"] = ""; },
       "scenario.json: obstacles[0].id: must be 1 to 64 characters of A-Z a-z 0-9 _ - ."},
      {"id with a slash", [](json& j) { j["obstacles"][0]["id"] = "a/b"; },
       "scenario.json: obstacles[0].id: must be 1 to 64 characters of A-Z a-z 0-9 _ - ."},
      {"unknown kind", [](json& j) { j["obstacles"][0]["kind"] = "sphere"; },
       "scenario.json: obstacles[0].kind: must be one of \"box\", \"cylinder\", \"stairs\", got \"sphere\""},
      {"stairs without steps", [](json& j) { j["obstacles"][2]["steps"] = json::array(); },
       "scenario.json: obstacles[2].steps: needs at least 1 step"},
      {"stair rise 0", [](json& j) { j["obstacles"][2]["steps"][1]["rise"] = 0; },
       "scenario.json: obstacles[2].steps[1].rise: must be > 0"},
      {"goal outside the area", [](json& j) { j["goal"]["x"] = 9.0; },
       "scenario.json: goal: must lie inside area.polygon"},
      {"start outside the area", [](json& j) { j["robot"]["start"]["y"] = -3.0; },
       "scenario.json: robot.start: must lie inside area.polygon"},
      {"start on an obstacle", [](json& j) { j["obstacles"][0]["x"] = 0.0; },
       "scenario.json: robot.start: lies on obstacle \"barrier\""},
      {"waypoint outside", [](json& j) { j["waypoints"] = {{1.0, 5.0}}; },
       "scenario.json: waypoints[0]: must lie inside area.polygon"},
      {"waypoint not a pair", [](json& j) { j["waypoints"] = {{1.0, 0.0, 0.0}}; },
       "scenario.json: waypoints[0]: expected [x, y]"},
      {"obstacle partly outside", [](json& j) { j["obstacles"][1]["y"] = 1.9; },
       "scenario.json: obstacles[1]: must lie inside area.polygon"},
      {"polygon with 2 vertices", [](json& j) { j["area"]["polygon"] = {{0, 0}, {1, 0}}; },
       "scenario.json: area.polygon: needs at least 3 vertices"},
      {"self-intersecting polygon", [](json& j) { j["area"]["polygon"] = {{-1, -2}, {7, 2}, {7, -2}, {-1, 2}}; },
       "scenario.json: area.polygon: edges 0 and 2 intersect"},
      {"zero-area polygon", [](json& j) { j["area"]["polygon"] = {{0, 0}, {1, 0}, {0, 1e-7}}; },
       "scenario.json: area.polygon: must enclose a nonzero area"},
      {"repeated vertex", [](json& j) { j["area"]["polygon"] = {{-1, -2}, {7, -2}, {7, -2}, {7, 2}, {-1, 2}}; },
       "scenario.json: area.polygon[2]: repeats the previous vertex"},
      {"border width negative", [](json& j) { j["area"]["border_width"] = -0.1; },
       "scenario.json: area.border_width: must be >= 0"},
      {"event with both triggers", [](json& j) { j["events"][0]["at_time_s"] = 2.0; },
       "scenario.json: events[0]: needs exactly one of at_step, at_time_s"},
      {"event without trigger", [](json& j) { j["events"][0].erase("at_step"); },
       "scenario.json: events[0]: needs exactly one of at_step, at_time_s"},
      {"event with add and remove", [](json& j) { j["events"][0]["add"] = j["obstacles"][0]; },
       "scenario.json: events[0]: needs exactly one of add, remove"},
      {"event at a negative step", [](json& j) { j["events"][0]["at_step"] = -1; },
       "scenario.json: events[0].at_step: must be in [0, 1000000]"},
      {"remove an unknown id", [](json& j) { j["events"][0]["remove"] = "ghost"; },
       "scenario.json: events[0].remove: unknown obstacle id \"ghost\" (not in obstacles or added before)"},
      {"remove twice", [](json& j) { j["events"].push_back({{"at_step", 4}, {"remove", "drum"}}); },
       "scenario.json: events[1].remove: unknown obstacle id \"drum\" (not in obstacles or added before)"},
      {"add an id already there", [](json& j) { j["events"].push_back({{"at_time_s", 1.0}, {"add", j["obstacles"][0]}}); },
       "scenario.json: events[1].add.id: id \"barrier\" is already in the world at this event"},
      {"bad obstacle inside an event", [](json& j) {
         j["events"].push_back({{"at_time_s", 1.0}, {"add", {{"id", "r"}, {"kind", "box"}, {"x", 1}, {"y", 0},
                                                             {"length", 0.05}, {"width", 0.6}, {"height", 0}}}});
       },
       "scenario.json: events[1].add.height: must be > 0"},
      {"camera too small", [](json& j) { j["camera"] = {{"width", 8}}; },
       "scenario.json: camera.width: must be in [16, 8192]"},
      {"camera fov too wide", [](json& j) { j["camera"] = {{"hfov_deg", 180}}; },
       "scenario.json: camera.hfov_deg: must be < 170"},
      {"fps zero", [](json& j) { j["camera"] = {{"fps", 0}}; }, "scenario.json: camera.fps: must be > 0"},
      {"negative sigma", [](json& j) { j["noise"] = {{"image_sigma", -1}}; },
       "scenario.json: noise.image_sigma: must be >= 0"},
      {"negative seed", [](json& j) { j["noise"] = {{"seed", -1}}; },
       "scenario.json: noise.seed: must be in [0, 9223372036854775807]"},
      {"max_steps zero", [](json& j) { j["limits"] = {{"max_steps", 0}}; },
       "scenario.json: limits.max_steps: must be in [1, 1000000]"},
      {"max_time_s zero", [](json& j) { j["limits"] = {{"max_time_s", 0}}; },
       "scenario.json: limits.max_time_s: must be > 0"},
      {"robot model with a path", [](json& j) { j["robot"]["model"] = "../etc/passwd"; },
       "scenario.json: robot.model: must be a robot name: 1 to 64 characters of A-Z a-z 0-9 _ -"},
      {"unknown expected outcome", [](json& j) { j["expect"] = {{"outcome", "won"}}; },
       "scenario.json: expect.outcome: must be one of reached_goal, blocked, collision, left_area, step_limit, "
       "stopped_by_operator, perception_failure"},
      {"root not an object", [](json& j) { j = json::array(); }, "scenario.json: expected an object, got an array"},
  };
  return cases;
}

TEST(Files, EveryBadScenarioNamesFileAndPath) {
  for (const auto& c : ScenarioCases()) {
    json j = BaseScenario();
    c.mutate(j);
    const auto s = ParseScenario(j, "scenario.json");
    EXPECT_FALSE(s) << c.what;
    EXPECT_EQ(s.error, c.message) << c.what;
  }
}

TEST(Files, JsonTextErrors) {
  // Numbers too large for a double cannot be NaN or inf in JSON text: the parser refuses them.
  auto s = ParseScenarioText(R"({"schema": "walk-scenario/1", "goal": {"x": 1e400}})", "scenario.json");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error.rfind("scenario.json: invalid JSON: ", 0), 0u) << s.error;
  EXPECT_NE(s.error.find("number overflow"), std::string::npos) << s.error;
  // Duplicate keys would silently keep the last value: refused with their path.
  json base = BaseScenario();
  std::string text = base.dump();
  const auto p = text.find("\"goal\":{");
  ASSERT_NE(p, std::string::npos);
  text.insert(p + 8, "\"x\":3.0,");
  s = ParseScenarioText(text, "scenario.json");
  EXPECT_EQ(s.error, "scenario.json: goal.x: duplicate key");
  // Duplicates inside arrays are found with the element's index.
  text = base.dump();
  const auto q = text.find("\"id\":\"drum\"");
  ASSERT_NE(q, std::string::npos);
  text.insert(q, "\"id\":\"x\",");
  s = ParseScenarioText(text, "scenario.json");
  EXPECT_EQ(s.error, "scenario.json: obstacles[1].id: duplicate key");
  s = ParseScenarioText("{\"schema\": \"walk-scenario/1\",", "scenario.json");
  EXPECT_EQ(s.error.rfind("scenario.json: invalid JSON: ", 0), 0u) << s.error;
  s = ParseScenarioText("", "scenario.json");
  EXPECT_FALSE(s);
  s = ParseScenarioText("{} // comment", "scenario.json");
  EXPECT_EQ(s.error.rfind("scenario.json: invalid JSON: ", 0), 0u) << s.error;
}

TEST(Files, ObstacleAloneHasOnlyItsPrefix) {
  json o = BaseScenario()["obstacles"][0];
  auto r = ParseObstacle(o, "");
  ASSERT_TRUE(r) << r.error;
  EXPECT_EQ(r.value->id, "barrier");
  EXPECT_DOUBLE_EQ(r.value->height, 0.08);
  o["height"] = 0;
  EXPECT_EQ(ParseObstacle(o, "").error, "height: must be > 0");
  EXPECT_EQ(ParseObstacle(o, "obstacle").error, "obstacle.height: must be > 0");
  EXPECT_EQ(ParseObstacle(json(3), "obstacle").error, "obstacle: expected an object, got a number");
  // Inside-the-area check used by POST /api/v1/obstacles.
  const guidance::Polygon2 area = {{0, 0}, {4, 0}, {4, 2}, {0, 2}};
  o["height"] = 0.1;
  SimObstacle ob = *ParseObstacle(o, "").value;
  EXPECT_EQ(CheckObstacleInArea(ob, area), "must lie inside area.polygon");  // y -0.4..0.4 crosses y = 0
  ob.y = 1.0;
  EXPECT_EQ(CheckObstacleInArea(ob, area), "");
  ob.y = 1.65;  // reaches y = 2.05
  EXPECT_EQ(CheckObstacleInArea(ob, area), "must lie inside area.polygon");
}

TEST(Files, ObstacleCrossingANonConvexAreaIsRefused) {
  // An L-shaped area whose notch cuts through a box whose four corners all lie inside.
  json j = BaseScenario();
  j["area"]["polygon"] = {{-1, -2}, {7, -2}, {7, 2}, {3.1, 2}, {3.1, -1.0}, {2.9, -1.0}, {2.9, 2}, {-1, 2}};
  j["obstacles"] = {{{"id", "wide"}, {"kind", "box"}, {"x", 3.0}, {"y", -1.5}, {"length", 1.0}, {"width", 0.2},
                     {"height", 0.3}}};
  j.erase("events");
  EXPECT_TRUE(ParseScenario(j, "s.json")) << ParseScenario(j, "s.json").error;
  j["obstacles"][0]["y"] = -0.8;  // corners (2.5, -0.9) .. (3.5, -0.7) inside; the notch's bottom edge crosses it
  EXPECT_EQ(ParseScenario(j, "s.json").error, "s.json: obstacles[0]: must lie inside area.polygon");
}

TEST(Files, DefaultsAreTheDocumentedOnes) {
  const json j = json::parse(R"({"schema": "walk-scenario/1", "robot": {"model": "bart"},
      "goal": {"x": 1.0, "y": 0.5}, "area": {"polygon": [[-1, -1], [2, -1], [2, 1], [-1, 1]]},
      "obstacles": [{"id": "b", "kind": "box", "x": 1.5, "y": -0.5, "length": 0.1, "width": 0.1, "height": 0.1}]})");
  const auto r = ParseScenario(j, "dir/minimal.json");
  ASSERT_TRUE(r) << r.error;
  const Scenario& s = *r.value;
  EXPECT_EQ(s.name, "minimal");  // the file's stem
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.robot_model, "bart");
  EXPECT_EQ(s.start_x, 0.0);
  EXPECT_EQ(s.start_y, 0.0);
  EXPECT_EQ(s.start_yaw, 0.0);
  EXPECT_EQ(s.goal_tolerance, 0.15);
  EXPECT_TRUE(s.waypoints.empty());
  EXPECT_EQ(s.border_width, 0.10);
  EXPECT_EQ(s.floor_gray, 200);
  EXPECT_EQ(s.border_gray, 25);
  EXPECT_EQ(s.obstacles[0].yaw, 0.0);
  EXPECT_EQ(s.obstacles[0].gray, 90);
  EXPECT_TRUE(s.events.empty());
  EXPECT_EQ(s.camera.width, 640);
  EXPECT_EQ(s.camera.height, 480);
  EXPECT_DOUBLE_EQ(s.camera.hfov, DegToRad(55));
  EXPECT_DOUBLE_EQ(s.camera.vfov, DegToRad(42));
  EXPECT_EQ(s.camera.baseline, 0.24);
  EXPECT_EQ(s.camera.fps, 25.0);
  EXPECT_EQ(s.noise.seed, 1u);
  EXPECT_EQ(s.noise.image_sigma, 2.0);
  EXPECT_EQ(s.noise.blur_sigma, 0.7);
  EXPECT_DOUBLE_EQ(s.noise.head_rot_sigma, DegToRad(0.3));
  EXPECT_DOUBLE_EQ(s.noise.head_rot_sigma_steady, DegToRad(0.05));
  EXPECT_EQ(s.noise.odometry_sigma, 0.005);
  EXPECT_DOUBLE_EQ(s.noise.odometry_yaw_sigma, DegToRad(0.3));
  EXPECT_EQ(s.noise.foot_sigma, 0.003);
  EXPECT_EQ(s.max_steps, 300);
  EXPECT_EQ(s.max_time_s, 600.0);
  EXPECT_EQ(s.expect_outcome, "");
  // A partial block keeps the defaults of the keys it leaves out.
  json k = j;
  k["camera"] = {{"fps", 10}};
  k["noise"] = {{"seed", 7}, {"image_sigma", 0}};
  const auto r2 = ParseScenario(k, "x.json");
  ASSERT_TRUE(r2) << r2.error;
  EXPECT_EQ(r2.value->camera.fps, 10.0);
  EXPECT_EQ(r2.value->camera.width, 640);
  EXPECT_EQ(r2.value->noise.seed, 7u);
  EXPECT_EQ(r2.value->noise.image_sigma, 0.0);
  EXPECT_EQ(r2.value->noise.blur_sigma, 0.7);
}

TEST(Files, ShippedScenariosLoadAndRoundTrip) {
  const auto names = ShippedScenarios();
  for (const char* n : {"johnnie-barrier-box-stairs", "bart-ribbon-box", "bart-ribbon-inserted", "bart-box-removed",
                        "empty-floor"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  for (const auto& n : names) {
    const auto s = LoadShippedScenario(n);
    ASSERT_TRUE(s) << s.error;
    EXPECT_EQ(s.value->name, n);
    EXPECT_EQ(ValidateFile(std::filesystem::path(DataDir()) / "scenarios" / (n + ".json")), "");
    const json out = ScenarioToJson(*s.value);
    const auto back = ParseScenario(out, n + ".json");
    ASSERT_TRUE(back) << back.error;
    EXPECT_TRUE(ScenariosEqual(*s.value, *back.value)) << n;
    EXPECT_EQ(ScenarioToJson(*back.value), out) << n;
    // Through text too, as a user or the REST API would send it.
    const auto text = ParseScenarioText(out.dump(2), "x.json");
    ASSERT_TRUE(text) << text.error;
    EXPECT_TRUE(ScenariosEqual(*s.value, *text.value)) << n;
  }
}

TEST(Files, ScenariosEqualSeesEveryChange) {
  const Scenario a = *ParseScenario(BaseScenario(), "a.json").value;
  EXPECT_TRUE(ScenariosEqual(a, a));
  const std::vector<std::function<void(Scenario&)>> changes = {
      [](Scenario& s) { s.goal_x += 1e-9; },
      [](Scenario& s) { s.start_yaw += 1e-9; },
      [](Scenario& s) { s.obstacles[2].steps[1].rise = 0.07; },
      [](Scenario& s) { s.events[0].at_step = 4; },
      [](Scenario& s) { s.noise.seed = 2; },
      [](Scenario& s) { s.area[0].x() = -1.5; },
      [](Scenario& s) { s.camera.hfov += 1e-6; },
      [](Scenario& s) { s.expect_outcome = "blocked"; },
  };
  for (std::size_t i = 0; i < changes.size(); ++i) {
    Scenario b = a;
    changes[i](b);
    EXPECT_FALSE(ScenariosEqual(a, b)) << i;
  }
}

TEST(Files, JohnnieScenarioIsSeed000Figure4) {
  const auto r = LoadShippedScenario(kDefaultScenario);
  ASSERT_TRUE(r) << r.error;
  const Scenario& s = *r.value;
  EXPECT_EQ(s.robot_model, "johnnie");
  EXPECT_NEAR(std::abs(guidance::SignedArea(s.area)), 32.0, 1e-9);  // 4 x 8 m
  const auto find = [&](const std::string& id) {
    return *std::find_if(s.obstacles.begin(), s.obstacles.end(), [&](const SimObstacle& o) { return o.id == id; });
  };
  const SimObstacle barrier = find("barrier"), box = find("box"), stairs = find("stairs");
  EXPECT_EQ(barrier.length, 0.04);
  EXPECT_EQ(barrier.height, 0.08);
  EXPECT_EQ(stairs.kind, SimObstacle::Kind::kStairs);
  // The goal lies on the staircase's top landing.
  const Eigen::Vector2d ex(std::cos(stairs.yaw), std::sin(stairs.yaw));
  const double along = (Eigen::Vector2d(s.goal_x, s.goal_y) - Eigen::Vector2d(stairs.x, stairs.y)).dot(ex);
  EXPECT_GT(along, stairs.length - stairs.steps.back().depth);
  EXPECT_LT(along, stairs.length);
  // The walking line runs along the border: start, barrier, box and stairs on one line parallel to it.
  double min_y = s.area[0].y();
  for (const auto& p : s.area) min_y = std::min(min_y, p.y());
  EXPECT_NEAR(s.start_y - min_y, 0.7, 1e-9);
  for (const auto& o : {barrier, box, stairs}) EXPECT_EQ(o.y, s.start_y) << o.id;
  EXPECT_LT(barrier.x, box.x);
  EXPECT_LT(box.x, stairs.x);
  const auto robot = LoadRobotModel("johnnie");
  ASSERT_TRUE(robot) << robot.error;
  EXPECT_GE(robot.value->limits.max_step_over_height, barrier.height);
  EXPECT_GE(robot.value->limits.max_step_over_length, barrier.length);
  EXPECT_LT(robot.value->limits.max_step_over_height, box.height);  // too large to step over
  EXPECT_LT(robot.value->limits.max_rise, box.height);              // and not a step to climb
  for (const auto& st : stairs.steps) EXPECT_LE(st.rise, robot.value->limits.max_rise);
}

TEST(Files, BartScenariosAreSeed001) {
  const auto a = LoadShippedScenario("bart-ribbon-box");
  ASSERT_TRUE(a) << a.error;
  ASSERT_EQ(a.value->obstacles.size(), 2u);
  EXPECT_EQ(a.value->robot_model, "bart");
  EXPECT_EQ(a.value->obstacles[0].x - a.value->start_x, 6.0);   // ribbon at 6 m
  EXPECT_EQ(a.value->obstacles[1].x - a.value->start_x, 7.59);  // box at 7.59 m
  EXPECT_EQ(a.value->expect_outcome, "blocked");
  const auto bart = *LoadRobotModel("bart").value;
  EXPECT_LE(a.value->obstacles[0].height, bart.limits.max_step_over_height);
  EXPECT_GT(a.value->obstacles[1].height, bart.limits.max_step_over_height);

  const auto ins = LoadShippedScenario("bart-ribbon-inserted");
  ASSERT_TRUE(ins) << ins.error;
  EXPECT_TRUE(ins.value->obstacles.empty());
  ASSERT_EQ(ins.value->events.size(), 1u);
  EXPECT_TRUE(ins.value->events[0].at_step.has_value());
  ASSERT_TRUE(ins.value->events[0].add.has_value());
  EXPECT_LE(ins.value->events[0].add->height, bart.limits.max_step_over_height);

  const auto rem = LoadShippedScenario("bart-box-removed");
  ASSERT_TRUE(rem) << rem.error;
  ASSERT_EQ(rem.value->events.size(), 1u);
  EXPECT_EQ(rem.value->events[0].remove, rem.value->obstacles[0].id);
  ASSERT_TRUE(rem.value->events[0].at_time_s.has_value());
  // It stands blocked for a while first: the removal comes well after walking to the box would take.
  const double walk_s = (rem.value->obstacles[0].x - rem.value->start_x) / bart.nominal_step_length *
                        bart.cycle.duration_s;
  EXPECT_GT(*rem.value->events[0].at_time_s, walk_s + 10.0);
  EXPECT_GT(rem.value->obstacles[0].height, bart.limits.max_step_over_height);

  const auto empty = LoadShippedScenario("empty-floor");
  ASSERT_TRUE(empty) << empty.error;
  EXPECT_TRUE(empty.value->obstacles.empty());
  EXPECT_TRUE(empty.value->events.empty());
}

// Whether one primitive strides over an obstacle of this length and height (seed 001 Fig. 3): the
// gap between the stance toe and the landing heel holds Delta_b, eps1, the obstacle, eps2, Delta_a.
bool CanStrideOver(const guidance::RobotModel& r, const guidance::Primitive& p, double length, double height) {
  const auto& m = r.margins;
  return p.length - r.foot.length >= m.delta_b + m.eps1 + length + m.eps2 + m.delta_a && p.clearance > height;
}

TEST(Files, RobotsMatchTheContract) {
  EXPECT_EQ(ShippedRobots(), (std::vector<std::string>{"bart", "johnnie"}));
  const auto b = LoadRobotModel("bart");
  ASSERT_TRUE(b) << b.error;
  const auto& bart = *b.value;
  EXPECT_TRUE(bart.straight_only);
  std::vector<double> lengths;
  for (const auto& p : bart.primitives) {
    lengths.push_back(p.length);
    EXPECT_EQ(p.lateral, 0.0);
    EXPECT_EQ(p.turn, 0.0);
  }
  std::vector<double> expected;  // seed 001 section 5: [0.08, 0.12] and [0.29, 0.38] by 0.01 m
  for (int i = 8; i <= 12; ++i) expected.push_back(i / 100.0);
  for (int i = 29; i <= 38; ++i) expected.push_back(i / 100.0);
  ASSERT_EQ(lengths.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(lengths[i], expected[i], 1e-12);
  EXPECT_EQ(bart.primitives.front().name, "fwd_0.08");
  EXPECT_NEAR(bart.head.height, 1.0, 0.1);
  // A 0.05 m long, 0.02 m high ribbon: some primitive strides over it; a 0.3 m high box: none.
  EXPECT_TRUE(std::any_of(bart.primitives.begin(), bart.primitives.end(),
                          [&](const auto& p) { return CanStrideOver(bart, p, 0.05, 0.02); }));
  EXPECT_LT(bart.limits.max_step_over_height, 0.30);
  // Seed 001 eq. (5) ranks by cost per distance: the nominal step length is the cheapest per metre.
  const auto per_metre = [](const guidance::Primitive& p) { return p.cost / p.length; };
  const auto best = std::min_element(bart.primitives.begin(), bart.primitives.end(),
                                     [&](const auto& x, const auto& y) { return per_metre(x) < per_metre(y); });
  EXPECT_NEAR(best->length, bart.nominal_step_length, 1e-12);

  const auto j = LoadRobotModel("johnnie");
  ASSERT_TRUE(j) << j.error;
  const auto& jo = *j.value;
  EXPECT_FALSE(jo.straight_only);
  double max_len = 0, min_len = 1, max_lat = 0, max_turn = 0;
  for (const auto& p : jo.primitives) {
    max_len = std::max(max_len, p.length);
    if (p.length > 0) min_len = std::min(min_len, p.length);
    max_lat = std::max(max_lat, p.lateral);
    max_turn = std::max(max_turn, std::abs(p.turn));
  }
  EXPECT_NEAR(max_len, 0.45, 1e-12);
  EXPECT_NEAR(min_len, 0.05, 1e-12);
  EXPECT_GT(max_lat, 0.0);
  EXPECT_NEAR(max_turn, DegToRad(25), 1e-12);
  EXPECT_TRUE(std::any_of(jo.primitives.begin(), jo.primitives.end(),
                          [&](const auto& p) { return CanStrideOver(jo, p, 0.04, 0.08); }));
  EXPECT_NEAR(jo.head.height, 1.7, 0.05);
  // The default tilt looks at the floor 1.5 to 2 m ahead.
  const double ahead = jo.head.height / std::tan(jo.head.tilt_default);
  EXPECT_GT(ahead, 1.5);
  EXPECT_LT(ahead, 2.0);
  const auto fwd = std::find_if(jo.primitives.begin(), jo.primitives.end(), [](const auto& p) { return p.name == "fwd_0.30"; });
  ASSERT_NE(fwd, jo.primitives.end());
  EXPECT_NEAR(fwd->cost, 1.0, 1e-12);  // k0 l_n / l_n + 0
}

TEST(Files, RobotRoundTrip) {
  for (const auto& n : ShippedRobots()) {
    const auto r = LoadRobotModel(n);
    ASSERT_TRUE(r) << r.error;
    const json out = RobotToJson(*r.value);
    const auto back = ParseRobot(out, n + ".json");
    ASSERT_TRUE(back) << back.error;
    EXPECT_EQ(RobotToJson(*back.value), out);
    ASSERT_EQ(back.value->primitives.size(), r.value->primitives.size());
    for (std::size_t i = 0; i < r.value->primitives.size(); ++i) {
      EXPECT_EQ(back.value->primitives[i].name, r.value->primitives[i].name);
      EXPECT_EQ(back.value->primitives[i].length, r.value->primitives[i].length);
      EXPECT_EQ(back.value->primitives[i].cost, r.value->primitives[i].cost);
      EXPECT_NEAR(back.value->primitives[i].turn, r.value->primitives[i].turn, 1e-12);
    }
  }
}

json BaseRobot() {
  return json::parse(R"({"schema": "walk-robot/1", "name": "r",
    "head": {"tilt_min_deg": 0, "tilt_max_deg": 60, "tilt_default_deg": 30},
    "primitive_rule": {"lengths": [[0.1, 0.3]], "step": 0.05, "clearance": 0.05}})");
}

TEST(Files, BadRobots) {
  const std::vector<BadCase> cases = {
      {"unknown key", [](json& j) { j["wheels"] = 4; }, "robot.json: wheels: unknown key"},
      {"unknown nested key", [](json& j) { j["head"]["zoom"] = 1; }, "robot.json: head.zoom: unknown key"},
      {"wrong schema", [](json& j) { j["schema"] = "walk-scenario/1"; },
       "robot.json: schema: expected \"walk-robot/1\", got \"walk-scenario/1\""},
      {"missing name", [](json& j) { j.erase("name"); }, "robot.json: name: required key is missing"},
      {"tilt default outside", [](json& j) { j["head"]["tilt_default_deg"] = 70; },
       "robot.json: head.tilt_default_deg: must be in [tilt_min_deg, tilt_max_deg]"},
      {"steady phase empty", [](json& j) { j["step_cycle"] = {{"steady_begin", 0.5}, {"steady_end", 0.5}}; },
       "robot.json: step_cycle.steady_end: must be > steady_begin"},
      {"steady before impact end", [](json& j) { j["step_cycle"] = {{"impact_end", 0.4}, {"steady_begin", 0.3}}; },
       "robot.json: step_cycle.steady_begin: must be >= impact_end"},
      {"negative margin", [](json& j) { j["margins"] = {{"eps1", -0.01}}; }, "robot.json: margins.eps1: must be >= 0"},
      {"zero length change", [](json& j) { j["limits"] = {{"max_length_change", 0}}; },
       "robot.json: limits.max_length_change: must be > 0"},
      {"no primitives", [](json& j) { j.erase("primitive_rule"); },
       "robot.json: primitives: the robot needs at least one primitive (primitives or primitive_rule)"},
      {"interval reversed", [](json& j) { j["primitive_rule"]["lengths"] = {{0.3, 0.1}}; },
       "robot.json: primitive_rule.lengths[0][1]: must be >= 0.3"},
      {"too many primitives", [](json& j) { j["primitive_rule"]["step"] = 1e-6; },
       "robot.json: primitive_rule.step: gives more than 5000 primitives"},
      {"straight_only with side steps", [](json& j) { j["straight_only"] = true; j["primitive_rule"]["lateral"] = {0.0, 0.1}; },
       "robot.json: primitive_rule.lateral[1]: must be 0 for a straight_only robot"},
      {"straight_only with a turning primitive",
       [](json& j) { j["straight_only"] = true;
                     j["primitives"] = {{{"name", "t"}, {"length", 0.2}, {"turn_deg", 10}, {"clearance", 0.05}}}; },
       "robot.json: primitives[0]: a straight_only robot has no lateral or turning primitives"},
      {"duplicate primitive names",
       [](json& j) { j["primitives"] = {{{"name", "fwd_0.20"}, {"length", 0.2}, {"clearance", 0.05}}}; },
       "robot.json: primitives[0]: primitive name \"fwd_0.20\" repeats"},
      {"primitive without clearance", [](json& j) { j["primitives"] = {{{"name", "p"}, {"length", 0.2}}}; },
       "robot.json: primitives[0].clearance: required key is missing"},
      {"rule group with unknown key", [](json& j) { j["primitive_rule"] = {j["primitive_rule"], {{"lenghts", 1}}}; },
       "robot.json: primitive_rule[1].lenghts: unknown key"},
      {"prefix too long", [](json& j) { j["primitive_rule"]["prefix"] = std::string(17, 'p'); },
       "robot.json: primitive_rule.prefix: must be 1 to 16 characters of A-Z a-z 0-9 _ -"},
      {"straight_only not a bool", [](json& j) { j["straight_only"] = 1; },
       "robot.json: straight_only: expected true or false, got a number"},
  };
  ASSERT_TRUE(ParseRobot(BaseRobot(), "robot.json")) << ParseRobot(BaseRobot(), "robot.json").error;
  EXPECT_EQ(ParseRobot(BaseRobot(), "robot.json").value->primitives.size(), 5u);  // 0.10 .. 0.30 by 0.05
  for (const auto& c : cases) {
    json j = BaseRobot();
    c.mutate(j);
    const auto r = ParseRobot(j, "robot.json");
    EXPECT_FALSE(r) << c.what;
    EXPECT_EQ(r.error, c.message) << c.what;
  }
}

TEST(Files, GeneratedPrimitivesAndCostsRoundTrip) {
  // Found by the libFuzzer target: a free rule group (k0 = 0) gives a zero-cost primitive, which the
  // explicit list written by RobotToJson must accept too; the longest names must fit in 64 characters.
  json j = BaseRobot();
  j["primitive_rule"] = {{"prefix", std::string(16, 'p')}, {"lengths", {{0.0, 0.3}}}, {"step", 0.15},
                         {"lateral", {-0.123456789, 0.0}}, {"turns_deg", {-12.3456789, 0.0}}, {"clearance", 0.0},
                         {"cost", {{"k0", 0.0}, {"w_len", 1.0}}}};
  const auto r = ParseRobot(j, "robot.json");
  ASSERT_TRUE(r) << r.error;
  ASSERT_EQ(r.value->primitives.size(), 3u * 2u * 2u);
  // k = k0 l / l_n + w_len (l - l_n)^2 / l_n^2 with l_n = 0.30 (the default): 0 at l = l_n, 1 at l = 0.
  const auto& prims = r.value->primitives;
  const auto at = [&](const std::string& name) {
    return *std::find_if(prims.begin(), prims.end(), [&](const auto& p) { return p.name == name; });
  };
  EXPECT_NEAR(at(std::string(16, 'p') + "_0.30").cost, 0.0, 1e-15);
  EXPECT_NEAR(at(std::string(16, 'p') + "_0.00").cost, 1.0, 1e-12);
  EXPECT_NEAR(at(std::string(16, 'p') + "_0.15").cost, 0.25, 1e-12);
  const auto back = ParseRobot(RobotToJson(*r.value), "robot.json");
  ASSERT_TRUE(back) << back.error;
  EXPECT_EQ(RobotToJson(*back.value), RobotToJson(*r.value));
}

json BaseCamera() {
  return json::parse(R"({"schema": "walk-camera/1", "width": 640, "height": 480, "fx": 614.6, "fy": 625.3,
    "cx": 319.5, "cy": 239.5, "baseline": 0.24,
    "X_FC": [[0, -0.6, 0.8, 0.05], [-1, 0, 0, 0.1], [0, -0.8, -0.6, 1.7], [0, 0, 0, 1]]})");
}

TEST(Files, Cameras) {
  const auto c = ParseCamera(BaseCamera(), "cam.json");
  ASSERT_TRUE(c) << c.error;
  EXPECT_EQ(c.value->camera.intrinsics.fx, 614.6);
  EXPECT_EQ(c.value->X_FC.translation().z(), 1.7);
  EXPECT_EQ(c.value->X_FC.linear()(0, 2), 0.8);
  const auto back = ParseCamera(CameraToJson(*c.value), "cam.json");
  ASSERT_TRUE(back) << back.error;
  EXPECT_EQ(back.value->X_FC.matrix(), c.value->X_FC.matrix());
  const std::vector<BadCase> cases = {
      {"missing fx", [](json& j) { j.erase("fx"); }, "cam.json: fx: required key is missing"},
      {"unknown key", [](json& j) { j["k1"] = 0.1; }, "cam.json: k1: unknown key"},
      {"cx outside", [](json& j) { j["cx"] = 700; }, "cam.json: cx: must be <= 640"},
      {"scaled rotation", [](json& j) { j["X_FC"][0] = {0, -1.2, 1.0, 0.05}; },
       "cam.json: X_FC: rotation part must be orthonormal with determinant +1 (to 1e-6)"},
      {"mirror", [](json& j) { j["X_FC"][1] = {1, 0, 0, 0.1}; },
       "cam.json: X_FC: rotation part must be orthonormal with determinant +1 (to 1e-6)"},
      {"last row", [](json& j) { j["X_FC"][3] = {0, 0, 0.1, 1}; }, "cam.json: X_FC[3]: must be [0, 0, 0, 1]"},
      {"short row", [](json& j) { j["X_FC"][2] = {0, 0, 1}; }, "cam.json: X_FC[2]: expected a row of 4 numbers"},
      {"three rows", [](json& j) { j["X_FC"].erase(3); },
       "cam.json: X_FC: expected a 4x4 row-major matrix: 4 rows of 4 numbers"},
      {"string entry", [](json& j) { j["X_FC"][1][2] = "0"; }, "cam.json: X_FC[1][2]: expected a number, got a string"},
      {"zero baseline", [](json& j) { j["baseline"] = 0; }, "cam.json: baseline: must be > 0"},
      {"tiny image", [](json& j) { j["height"] = 2; }, "cam.json: height: must be in [16, 8192]"},
  };
  for (const auto& bc : cases) {
    json j = BaseCamera();
    bc.mutate(j);
    const auto r = ParseCamera(j, "cam.json");
    EXPECT_FALSE(r) << bc.what;
    EXPECT_EQ(r.error, bc.message) << bc.what;
  }
}

class TempDir {
 public:
  TempDir() : path_(std::filesystem::temp_directory_path() / ("walkguide-files-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::filesystem::path Write(const std::string& name, const std::string& text) const {
    const auto p = path_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p;
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

TEST(Files, ValidateFileDetectsTheSchemaAndNamesTheFile) {
  const TempDir dir;
  const auto scen = dir.Write("s.json", BaseScenario().dump());
  const auto robot = dir.Write("r.json", BaseRobot().dump());
  const auto cam = dir.Write("c.json", BaseCamera().dump());
  EXPECT_EQ(ValidateFile(scen), "");
  EXPECT_EQ(ValidateFile(robot), "");
  EXPECT_EQ(ValidateFile(cam), "");
  json bad = BaseScenario();
  bad["obstacles"][2]["steps"][0]["depth"] = -1;
  const auto badp = dir.Write("bad.json", bad.dump());
  EXPECT_EQ(ValidateFile(badp), badp.string() + ": obstacles[2].steps[0].depth: must be > 0");
  json unknown_robot = BaseScenario();
  unknown_robot["robot"]["model"] = "hal";
  const auto up = dir.Write("u.json", unknown_robot.dump());
  EXPECT_EQ(ValidateFile(up).rfind(up.string() + ": robot.model: no robot \"hal\" loads (shipped: bart, johnnie)", 0), 0u)
      << ValidateFile(up);
  EXPECT_EQ(ValidateFile(dir.Write("o.json", R"({"schema": "walk-objects/1"})")),
            (dir.path() / "o.json").string() +
                ": schema: unknown schema \"walk-objects/1\" (expected walk-scenario/1, walk-robot/1 or walk-camera/1)");
  EXPECT_EQ(ValidateFile(dir.Write("n.json", "{}")), (dir.path() / "n.json").string() + ": schema: required key is missing");
  EXPECT_EQ(ValidateFile(dir.path() / "missing.json"), (dir.path() / "missing.json").string() + ": cannot open the file");
  const auto broken = dir.Write("t.json", R"({"schema": "walk-scenario/1", )");
  EXPECT_EQ(ValidateFile(broken).rfind(broken.string() + ": invalid JSON: ", 0), 0u);
}

TEST(Files, ShippedNamesAreSafeAndDataDirCanMove) {
  EXPECT_FALSE(LoadRobotModel("../robots/bart"));
  EXPECT_FALSE(LoadRobotModel("bart/"));
  EXPECT_FALSE(LoadRobotModel(""));
  EXPECT_FALSE(LoadShippedScenario("..")) ;
  EXPECT_FALSE(LoadShippedScenario("a/b"));
  EXPECT_FALSE(LoadRobotModel("hal"));
  EXPECT_TRUE(IsSafeName("johnnie-barrier-box-stairs"));
  EXPECT_FALSE(IsSafeName("a.b"));
  EXPECT_FALSE(IsSafeName(std::string(65, 'a')));

  // WALKGUIDE_DATA_DIR moves the data: a robot file there is found, a wrong name inside is refused.
  const TempDir dir;
  json r = BaseRobot();
  r["name"] = "tiny";
  dir.Write("robots/tiny.json", r.dump());
  dir.Write("robots/other.json", r.dump());
  const std::string old = DataDir();
  ::setenv("WALKGUIDE_DATA_DIR", dir.path().c_str(), 1);
  EXPECT_EQ(DataDir(), dir.path().string());
  EXPECT_EQ(ShippedRobots(), (std::vector<std::string>{"other", "tiny"}));
  EXPECT_TRUE(LoadRobotModel("tiny"));
  EXPECT_EQ(LoadRobotModel("other").error,
            (dir.path() / "robots" / "other.json").string() + ": name: \"tiny\" does not match the file name \"other\"");
  EXPECT_TRUE(ShippedScenarios().empty());
  ::unsetenv("WALKGUIDE_DATA_DIR");
  EXPECT_EQ(DataDir(), old);
}

}  // namespace
}  // namespace sim
