#pragma once
// Strict loaders for the project's JSON files (CONTRACT.md sections 1 to 3):
//   walk-scenario/1 -> sim::Scenario, walk-robot/1 -> guidance::RobotModel, walk-camera/1 -> CameraFile.
// Every failure is a value: Loaded<T> holds either the value or one message that names the file and
// the JSON path of the first problem, e.g. "scenario.json: obstacles[2].height: must be > 0".
// Unknown keys, duplicate keys, wrong types, NaN/inf, out-of-range values and missing required
// fields are all errors. The defaults of every optional field are listed in docs/files.md.
#include "guidance/core/robot.h"
#include "guidance/geometry/camera.h"
#include "sim/files/scenario.h"

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sim {

template <class T>
struct Loaded {
  std::optional<T> value;
  std::string error;  // empty when value holds
  explicit operator bool() const { return value.has_value(); }
  static Loaded Ok(T v) { return Loaded{std::move(v), {}}; }
  static Loaded Fail(std::string e) { return Loaded{std::nullopt, std::move(e)}; }
};

inline constexpr const char* kScenarioSchema = "walk-scenario/1";
inline constexpr const char* kRobotSchema = "walk-robot/1";
inline constexpr const char* kCameraSchema = "walk-camera/1";

// Limits that keep a valid file cheap to load and to simulate (a fuzzed file must not hang us).
inline constexpr std::size_t kMaxFileBytes = 16u << 20;   // 16 MiB
inline constexpr std::size_t kMaxPolygonVertices = 1000;
inline constexpr std::size_t kMaxObstacles = 1000;        // also the cap for events and waypoints
inline constexpr std::size_t kMaxStairSteps = 100;
inline constexpr std::size_t kMaxPrimitives = 5000;

// A walk-camera/1 file: rectified stereo intrinsics and the left camera's pose in the foot frame.
struct CameraFile {
  std::string name;  // optional in the file, default: empty
  guidance::StereoCamera camera;
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();
};

// ---- JSON text -------------------------------------------------------------------------------
// Parses JSON text strictly: no comments, no duplicate keys (reported with their path), numbers
// that overflow a double are errors. Messages start with "source: ".
Loaded<nlohmann::json> ParseJsonText(std::string_view text, std::string_view source);
// Reads a file (at most kMaxFileBytes) and parses it as above; source = the path as given.
Loaded<nlohmann::json> ReadJsonFile(const std::filesystem::path& path);

// ---- walk-scenario/1 -------------------------------------------------------------------------
// source names the file in messages ("scenario.json: ..."); the scenario's name defaults to the
// stem of source. Checks everything that needs no disk (not whether robot.model ships).
Loaded<Scenario> ParseScenario(const nlohmann::json& j, std::string_view source);
Loaded<Scenario> ParseScenarioText(std::string_view text, std::string_view source);
// As ParseScenario, and also checks that robot.model names a shipped robot (LoadRobotModel).
Loaded<Scenario> LoadScenarioFile(const std::filesystem::path& path);

// One obstacle object as in a scenario's "obstacles" (also the body of POST /api/v1/obstacles).
// path_prefix is prepended to paths in messages ("obstacles[2]" -> "obstacles[2].height: ...");
// with an empty prefix messages read "height: must be > 0". No file name is added.
Loaded<SimObstacle> ParseObstacle(const nlohmann::json& j, std::string_view path_prefix);
// Empty when the obstacle's footprint lies inside the walking area, else what is wrong.
std::string CheckObstacleInArea(const SimObstacle& o, const guidance::Polygon2& area);

// Writes every field, defaults included; ParseScenario(ScenarioToJson(s)) gives s back (angles up
// to 1e-12 rad, since files carry degrees: see ScenariosEqual).
nlohmann::json ScenarioToJson(const Scenario& s);
nlohmann::json ObstacleToJson(const SimObstacle& o);
// Exact comparison of every field, except angles, which may differ by 1e-12 rad.
bool ScenariosEqual(const Scenario& a, const Scenario& b);
bool ObstaclesEqual(const SimObstacle& a, const SimObstacle& b);

// ---- walk-robot/1 ----------------------------------------------------------------------------
// Primitives come from an explicit "primitives" list and/or a "primitive_rule" (one object or a
// list of them) expanded here; the cost rule is documented in docs/files.md:
//   k = k0 l / l_n + w_len (l - l_n)^2 / l_n^2 + w_lat |lateral| + w_turn |turn|   (seed 001 section 4)
// (lateral in m, turn in rad); per distance travelled, as seed 001 eq. (5) ranks sequences, it is
// smallest at the nominal step length l_n.
Loaded<guidance::RobotModel> ParseRobot(const nlohmann::json& j, std::string_view source);
Loaded<guidance::RobotModel> LoadRobotFile(const std::filesystem::path& path);
// The model with its primitives listed explicitly (ParseRobot gives it back, angles to 1e-12 rad).
nlohmann::json RobotToJson(const guidance::RobotModel& r);

// ---- walk-camera/1 ---------------------------------------------------------------------------
// X_FC must be a rigid transform: orthonormal rotation with det +1 (to 1e-6), last row 0 0 0 1.
Loaded<CameraFile> ParseCamera(const nlohmann::json& j, std::string_view source);
Loaded<CameraFile> LoadCameraFile(const std::filesystem::path& path);
nlohmann::json CameraToJson(const CameraFile& c);

// ---- any of the three --------------------------------------------------------------------------
// Detects the schema from the file's "schema" key and loads it; empty when valid, else the message
// (for `guidance-sim validate`).
std::string ValidateFile(const std::filesystem::path& path);

// ---- shipped data ------------------------------------------------------------------------------
// The folder holding robots/ and scenarios/: $WALKGUIDE_DATA_DIR when set, else the source tree's
// sim/ folder (fixed at build time).
std::string DataDir();
// True for names made of [A-Za-z0-9_-] only, 1 to 64 characters (no '/', no "..").
bool IsSafeName(std::string_view name);
// DataDir()/robots/<name>.json; names that are not IsSafeName are refused.
Loaded<guidance::RobotModel> LoadRobotModel(std::string_view name);
std::vector<std::string> ShippedRobots();     // sorted stems of DataDir()/robots/*.json
std::vector<std::string> ShippedScenarios();  // sorted stems of DataDir()/scenarios/*.json
Loaded<Scenario> LoadShippedScenario(std::string_view name);
inline constexpr const char* kDefaultScenario = "johnnie-barrier-box-stairs";

}  // namespace sim
