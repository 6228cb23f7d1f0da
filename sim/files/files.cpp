#include "sim/files/files.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#ifndef WALKGUIDE_SIM_DATA_DIR
#define WALKGUIDE_SIM_DATA_DIR "sim"
#endif

namespace sim {
namespace {

using json = nlohmann::json;
using guidance::DegToRad;
using guidance::RadToDeg;

// Internal only: the first problem found, thrown from deep inside a parse and turned into a
// Loaded<T> value at the API boundary.
struct FileError {
  std::string path;  // JSON path, empty for the document itself
  std::string what;
};

[[noreturn]] void Fail(const std::string& path, std::string what) { throw FileError{path, std::move(what)}; }

std::string Message(const FileError& e) { return e.path.empty() ? e.what : e.path + ": " + e.what; }
std::string WithSource(std::string_view source, const std::string& msg) {
  return source.empty() ? msg : std::string(source) + ": " + msg;
}

std::string Key(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}
std::string Index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

const char* TypeName(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "a number";
    default: return "something else";
  }
}

[[noreturn]] void WrongType(const json& j, const std::string& path, const char* expected) {
  Fail(path, std::string("expected ") + expected + ", got " + TypeName(j));
}

// A closed or open interval for a number's valid values.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  // Names the bound that v violates: "must be > 0", "must be <= 100".
  std::string Violation(double v) const {
    if (!(lo_open ? v > lo : v >= lo)) return std::string("must be ") + (lo_open ? "> " : ">= ") + Num(lo);
    return std::string("must be ") + (hi_open ? "< " : "<= ") + Num(hi);
  }
};
Range Closed(double lo, double hi) { return {lo, hi, false, false}; }
Range Positive(double hi) { return {0.0, hi, true, false}; }  // (0, hi]
Range Open(double lo, double hi) { return {lo, hi, true, true}; }

// Coordinates are bounded so that area and distance computations cannot overflow.
constexpr double kMaxCoord = 1e4;          // m
constexpr double kMaxSize = 100.0;         // m, any obstacle dimension
constexpr double kMaxAngleDeg = 360.0;     // yaw_deg in files
constexpr double kMinPolygonArea = 1e-6;   // m^2
constexpr double kRigidTolerance = 1e-6;   // X_FC orthonormality
constexpr std::size_t kMaxTextLength = 10000;

double GetNumber(const json& v, const std::string& path) {
  if (!v.is_number()) WrongType(v, path, "a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) Fail(path, "must be a finite number");
  return d;
}
double GetNumber(const json& v, const std::string& path, const Range& r) {
  const double d = GetNumber(v, path);
  if (!r.Contains(d)) Fail(path, r.Violation(d));
  return d;
}
long long GetInteger(const json& v, const std::string& path, long long lo, long long hi) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(hi)) Fail(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<long long>(u);
  }
  if (!v.is_number_integer()) WrongType(v, path, "an integer");
  const auto i = v.get<long long>();
  if (i < lo || i > hi) Fail(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return i;
}
std::string GetString(const json& v, const std::string& path) {
  if (!v.is_string()) WrongType(v, path, "a string");
  return v.get<std::string>();
}
bool GetBool(const json& v, const std::string& path) {
  if (!v.is_boolean()) WrongType(v, path, "true or false");
  return v.get<bool>();
}
const json& GetArray(const json& v, const std::string& path, std::size_t max_size) {
  if (!v.is_array()) WrongType(v, path, "an array");
  if (v.size() > max_size) Fail(path, "has more than " + std::to_string(max_size) + " entries");
  return v;
}

bool IsIdentifier(std::string_view s, std::string_view extra) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [&](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           extra.find(c) != std::string_view::npos;
  });
}

// A JSON object whose keys are checked against a fixed set when it is opened.
class Obj {
 public:
  Obj(const json& j, std::string path, std::initializer_list<std::string_view> allowed, std::string hint = {})
      : j_(j), path_(std::move(path)) {
    if (!j.is_object()) WrongType(j, path_.empty() ? std::string() : path_, "an object");
    for (const auto& [k, v] : j.items()) {
      (void)v;
      if (std::find(allowed.begin(), allowed.end(), std::string_view(k)) == allowed.end())
        Fail(Key(path_, k), hint.empty() ? "unknown key" : "unknown key (" + hint + ")");
    }
  }
  const std::string& path() const { return path_; }
  std::string Path(std::string_view key) const { return Key(path_, key); }
  bool Has(std::string_view key) const { return j_.contains(key); }
  const json& At(std::string_view key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) Fail(Path(key), "required key is missing");
    return *it;
  }
  double Number(std::string_view key, const Range& r) const { return GetNumber(At(key), Path(key), r); }
  double Number(std::string_view key, double def, const Range& r) const {
    return Has(key) ? GetNumber(At(key), Path(key), r) : def;
  }
  // A *_deg key read into radians.
  double Angle(std::string_view key, double def_rad, const Range& r_deg) const {
    return Has(key) ? DegToRad(GetNumber(At(key), Path(key), r_deg)) : def_rad;
  }
  long long Integer(std::string_view key, long long def, long long lo, long long hi) const {
    return Has(key) ? GetInteger(At(key), Path(key), lo, hi) : def;
  }
  std::string String(std::string_view key) const { return GetString(At(key), Path(key)); }
  std::string String(std::string_view key, std::string def) const {
    return Has(key) ? GetString(At(key), Path(key)) : def;
  }
  bool Bool(std::string_view key, bool def) const { return Has(key) ? GetBool(At(key), Path(key)) : def; }

 private:
  const json& j_;
  std::string path_;
};

Eigen::Vector2d GetPoint(const json& v, const std::string& path) {
  if (!v.is_array() || v.size() != 2) Fail(path, "expected [x, y]");
  return {GetNumber(v[0], Index(path, 0), Closed(-kMaxCoord, kMaxCoord)),
          GetNumber(v[1], Index(path, 1), Closed(-kMaxCoord, kMaxCoord))};
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// >= 3 vertices, no repeated neighbours, no edge folding back, no two edges crossing or touching
// except neighbours at their shared vertex, nonzero area.
void CheckPolygon(const guidance::Polygon2& p, const std::string& path) {
  const std::size_t n = p.size();
  if (n < 3) Fail(path, "needs at least 3 vertices");
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % n];
    const auto& c = p[(i + 2) % n];
    if ((b - a).norm() < 1e-9) Fail(Index(path, (i + 1) % n), "repeats the previous vertex");
    if (std::abs(Cross(b - a, c - b)) <= 1e-12 * (b - a).norm() * (c - b).norm() && (b - a).dot(c - b) < 0)
      Fail(Index(path, (i + 1) % n), "the polygon folds back on itself here");
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = i + 2; k < n; ++k) {
      if (i == 0 && k == n - 1) continue;  // neighbours through vertex 0
      if (guidance::SegmentsIntersect(p[i], p[(i + 1) % n], p[k], p[(k + 1) % n]))
        Fail(path, "edges " + std::to_string(i) + " and " + std::to_string(k) + " intersect");
    }
  if (std::abs(guidance::SignedArea(p)) < kMinPolygonArea) Fail(path, "must enclose a nonzero area");
}

const char* KindName(SimObstacle::Kind k) {
  switch (k) {
    case SimObstacle::Kind::kBox: return "box";
    case SimObstacle::Kind::kCylinder: return "cylinder";
    case SimObstacle::Kind::kStairs: return "stairs";
  }
  return "?";
}

SimObstacle ObstacleFrom(const json& j, const std::string& path) {
  if (!j.is_object()) WrongType(j, path, "an object");
  const auto kit = j.find("kind");
  if (kit == j.end()) Fail(Key(path, "kind"), "required key is missing");
  const std::string kind = GetString(*kit, Key(path, "kind"));
  SimObstacle o;
  if (kind == "box") {
    o.kind = SimObstacle::Kind::kBox;
    (void)Obj(j, path, {"id", "kind", "x", "y", "yaw_deg", "length", "width", "height", "gray"},
              "a box has id, kind, x, y, yaw_deg, length, width, height, gray");
  } else if (kind == "cylinder") {
    o.kind = SimObstacle::Kind::kCylinder;
    (void)Obj(j, path, {"id", "kind", "x", "y", "radius", "height", "gray"},
              "a cylinder has id, kind, x, y, radius, height, gray");
  } else if (kind == "stairs") {
    o.kind = SimObstacle::Kind::kStairs;
    (void)Obj(j, path, {"id", "kind", "x", "y", "yaw_deg", "width", "steps", "gray"},
              "stairs have id, kind, x, y, yaw_deg, width, steps, gray");
  } else {
    Fail(Key(path, "kind"), "must be one of \"box\", \"cylinder\", \"stairs\", got \"" + kind.substr(0, 64) + "\"");
  }
  const Obj ob(j, path, {"id", "kind", "x", "y", "yaw_deg", "length", "width", "height", "radius", "steps", "gray"});
  o.id = ob.String("id");
  if (!IsIdentifier(o.id, ".")) Fail(ob.Path("id"), "must be 1 to 64 characters of A-Z a-z 0-9 _ - .");
  o.x = ob.Number("x", Closed(-kMaxCoord, kMaxCoord));
  o.y = ob.Number("y", Closed(-kMaxCoord, kMaxCoord));
  if (o.kind != SimObstacle::Kind::kCylinder) o.yaw = ob.Angle("yaw_deg", 0.0, Closed(-kMaxAngleDeg, kMaxAngleDeg));
  switch (o.kind) {
    case SimObstacle::Kind::kBox:
      o.length = ob.Number("length", Positive(kMaxSize));
      o.width = ob.Number("width", Positive(kMaxSize));
      o.height = ob.Number("height", Positive(kMaxSize));
      break;
    case SimObstacle::Kind::kCylinder:
      o.radius = ob.Number("radius", Positive(kMaxSize));
      o.height = ob.Number("height", Positive(kMaxSize));
      break;
    case SimObstacle::Kind::kStairs: {
      o.width = ob.Number("width", Positive(kMaxSize));
      const json& steps = GetArray(ob.At("steps"), ob.Path("steps"), kMaxStairSteps);
      if (steps.empty()) Fail(ob.Path("steps"), "needs at least 1 step");
      for (std::size_t i = 0; i < steps.size(); ++i) {
        const Obj st(steps[i], Index(ob.Path("steps"), i), {"depth", "rise"});
        guidance::StairStep step;
        step.depth = st.Number("depth", Positive(10.0));
        step.rise = st.Number("rise", Positive(10.0));
        o.steps.push_back(step);
        o.length += step.depth;  // derived: the whole staircase's footprint and height
        o.height += step.rise;
      }
      break;
    }
  }
  o.gray = static_cast<int>(ob.Integer("gray", 90, 0, 255));
  return o;
}

// The floor footprint of a box or staircase (cylinders are handled as circles).
guidance::Polygon2 Footprint(const SimObstacle& o) {
  if (o.kind == SimObstacle::Kind::kStairs) {
    const Eigen::Vector2d ex(std::cos(o.yaw), std::sin(o.yaw));
    return guidance::RectangleCorners(Eigen::Vector2d(o.x, o.y) + 0.5 * o.length * ex, o.yaw, o.length, o.width);
  }
  return guidance::RectangleCorners(Eigen::Vector2d(o.x, o.y), o.yaw, o.length, o.width);
}

bool OnObstacle(const SimObstacle& o, const Eigen::Vector2d& p) {
  if (o.kind == SimObstacle::Kind::kCylinder) return (p - Eigen::Vector2d(o.x, o.y)).norm() <= o.radius;
  const auto f = Footprint(o);
  if (guidance::PointInPolygon(f, p)) return true;
  return guidance::DistanceToBoundary(f, p) < 1e-9;
}

std::string InArea(const SimObstacle& o, const guidance::Polygon2& area) {
  static const std::string kOutside = "must lie inside area.polygon";
  if (area.size() < 3) return kOutside;
  if (o.kind == SimObstacle::Kind::kCylinder) {
    const Eigen::Vector2d c(o.x, o.y);
    if (!guidance::PointInPolygon(area, c) || guidance::DistanceToBoundary(area, c) <= o.radius) return kOutside;
    return {};
  }
  const auto f = Footprint(o);
  for (const auto& q : f)
    if (!guidance::PointInPolygon(area, q)) return kOutside;
  for (std::size_t i = 0; i < f.size(); ++i)
    for (std::size_t k = 0; k < area.size(); ++k)
      if (guidance::SegmentsIntersect(f[i], f[(i + 1) % f.size()], area[k], area[(k + 1) % area.size()]))
        return kOutside;
  return {};
}

Scenario ScenarioFrom(const json& j, std::string_view source) {
  const Obj top(j, "",
                {"schema", "name", "description", "robot", "goal", "waypoints", "area", "floor", "border", "obstacles",
                 "events", "camera", "noise", "limits", "expect"});
  const std::string schema = top.String("schema");
  if (schema != kScenarioSchema)
    Fail("schema", std::string("expected \"") + kScenarioSchema + "\", got \"" + schema.substr(0, 64) + "\"");
  Scenario s;
  std::string stem = std::filesystem::path(std::string(source)).stem().string();
  s.name = top.String("name", stem.empty() ? std::string("unnamed") : stem);
  if (s.name.empty() || s.name.size() > 128) Fail("name", "must be 1 to 128 characters");
  s.description = top.String("description", "");
  if (s.description.size() > kMaxTextLength) Fail("description", "is longer than 10000 characters");

  const Obj robot(top.At("robot"), "robot", {"model", "start"});
  s.robot_model = robot.String("model");
  if (!IsSafeName(s.robot_model)) Fail("robot.model", "must be a robot name: 1 to 64 characters of A-Z a-z 0-9 _ -");
  if (robot.Has("start")) {
    const Obj st(robot.At("start"), "robot.start", {"x", "y", "yaw_deg"});
    s.start_x = st.Number("x", 0.0, Closed(-kMaxCoord, kMaxCoord));
    s.start_y = st.Number("y", 0.0, Closed(-kMaxCoord, kMaxCoord));
    s.start_yaw = st.Angle("yaw_deg", 0.0, Closed(-kMaxAngleDeg, kMaxAngleDeg));
  }

  const Obj goal(top.At("goal"), "goal", {"x", "y", "tolerance"});
  s.goal_x = goal.Number("x", Closed(-kMaxCoord, kMaxCoord));
  s.goal_y = goal.Number("y", Closed(-kMaxCoord, kMaxCoord));
  s.goal_tolerance = goal.Number("tolerance", 0.15, Positive(10.0));

  const Obj area(top.At("area"), "area", {"polygon", "border_width"});
  const json& poly = GetArray(area.At("polygon"), "area.polygon", kMaxPolygonVertices);
  for (std::size_t i = 0; i < poly.size(); ++i) s.area.push_back(GetPoint(poly[i], Index("area.polygon", i)));
  CheckPolygon(s.area, "area.polygon");
  s.border_width = area.Number("border_width", 0.10, Closed(0.0, 1.0));

  if (top.Has("floor")) s.floor_gray = static_cast<int>(Obj(top.At("floor"), "floor", {"gray"}).Integer("gray", 200, 0, 255));
  if (top.Has("border"))
    s.border_gray = static_cast<int>(Obj(top.At("border"), "border", {"gray"}).Integer("gray", 25, 0, 255));

  const auto inside = [&](const Eigen::Vector2d& p) { return guidance::PointInPolygon(s.area, p); };
  if (!inside({s.start_x, s.start_y})) Fail("robot.start", "must lie inside area.polygon");
  if (!inside({s.goal_x, s.goal_y})) Fail("goal", "must lie inside area.polygon");

  if (top.Has("waypoints")) {
    const json& w = GetArray(top.At("waypoints"), "waypoints", kMaxObstacles);
    for (std::size_t i = 0; i < w.size(); ++i) {
      const auto p = GetPoint(w[i], Index("waypoints", i));
      if (!inside(p)) Fail(Index("waypoints", i), "must lie inside area.polygon");
      s.waypoints.push_back(p);
    }
  }

  std::set<std::string> present;  // ids in the world, followed through the events in file order
  if (top.Has("obstacles")) {
    const json& obs = GetArray(top.At("obstacles"), "obstacles", kMaxObstacles);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const std::string p = Index("obstacles", i);
      SimObstacle o = ObstacleFrom(obs[i], p);
      if (!present.insert(o.id).second) Fail(Key(p, "id"), "duplicate id \"" + o.id + "\"");
      if (auto e = InArea(o, s.area); !e.empty()) Fail(p, e);
      if (OnObstacle(o, {s.start_x, s.start_y})) Fail("robot.start", "lies on obstacle \"" + o.id + "\"");
      s.obstacles.push_back(std::move(o));
    }
  }

  if (top.Has("events")) {
    const json& ev = GetArray(top.At("events"), "events", kMaxObstacles);
    for (std::size_t i = 0; i < ev.size(); ++i) {
      const std::string p = Index("events", i);
      const Obj e(ev[i], p, {"at_step", "at_time_s", "add", "remove"});
      Event event;
      if (e.Has("at_step") == e.Has("at_time_s")) Fail(p, "needs exactly one of at_step, at_time_s");
      if (e.Has("add") == e.Has("remove")) Fail(p, "needs exactly one of add, remove");
      if (e.Has("at_step")) event.at_step = static_cast<int>(e.Integer("at_step", 0, 0, 1000000));
      if (e.Has("at_time_s")) event.at_time_s = e.Number("at_time_s", Closed(0.0, 1e7));
      if (e.Has("add")) {
        SimObstacle o = ObstacleFrom(e.At("add"), e.Path("add"));
        if (!present.insert(o.id).second)
          Fail(Key(e.Path("add"), "id"), "id \"" + o.id + "\" is already in the world at this event");
        if (auto m = InArea(o, s.area); !m.empty()) Fail(e.Path("add"), m);
        event.add = std::move(o);
      } else {
        const std::string id = e.String("remove");
        if (present.erase(id) == 0)
          Fail(e.Path("remove"), "unknown obstacle id \"" + id.substr(0, 64) + "\" (not in obstacles or added before)");
        event.remove = id;
      }
      s.events.push_back(std::move(event));
    }
  }

  if (top.Has("camera")) {
    const Obj c(top.At("camera"), "camera", {"width", "height", "hfov_deg", "vfov_deg", "baseline", "fps"});
    s.camera.width = static_cast<int>(c.Integer("width", 640, 16, 8192));
    s.camera.height = static_cast<int>(c.Integer("height", 480, 16, 8192));
    s.camera.hfov = c.Angle("hfov_deg", s.camera.hfov, Open(0.0, 170.0));
    s.camera.vfov = c.Angle("vfov_deg", s.camera.vfov, Open(0.0, 170.0));
    s.camera.baseline = c.Number("baseline", 0.24, Positive(10.0));
    s.camera.fps = c.Number("fps", 25.0, Positive(1000.0));
    if (auto m = s.camera.Intrinsics().Validate(); !m.empty()) Fail("camera", m);
  }

  if (top.Has("noise")) {
    const Obj n(top.At("noise"), "noise",
                {"seed", "image_sigma", "blur_sigma", "head_rot_sigma_deg", "head_rot_sigma_steady_deg",
                 "odometry_sigma", "odometry_yaw_sigma_deg", "foot_sigma"});
    if (n.Has("seed")) {
      const json& v = n.At("seed");
      if (v.is_number_unsigned()) s.noise.seed = v.get<std::uint64_t>();
      else s.noise.seed = static_cast<unsigned long>(GetInteger(v, "noise.seed", 0, std::numeric_limits<long long>::max()));
    }
    s.noise.image_sigma = n.Number("image_sigma", s.noise.image_sigma, Closed(0.0, 255.0));
    s.noise.blur_sigma = n.Number("blur_sigma", s.noise.blur_sigma, Closed(0.0, 20.0));
    s.noise.head_rot_sigma = n.Angle("head_rot_sigma_deg", s.noise.head_rot_sigma, Closed(0.0, 10.0));
    s.noise.head_rot_sigma_steady = n.Angle("head_rot_sigma_steady_deg", s.noise.head_rot_sigma_steady, Closed(0.0, 10.0));
    s.noise.odometry_sigma = n.Number("odometry_sigma", s.noise.odometry_sigma, Closed(0.0, 1.0));
    s.noise.odometry_yaw_sigma = n.Angle("odometry_yaw_sigma_deg", s.noise.odometry_yaw_sigma, Closed(0.0, 45.0));
    s.noise.foot_sigma = n.Number("foot_sigma", s.noise.foot_sigma, Closed(0.0, 0.5));
  }

  if (top.Has("limits")) {
    const Obj l(top.At("limits"), "limits", {"max_steps", "max_time_s"});
    s.max_steps = static_cast<int>(l.Integer("max_steps", 300, 1, 1000000));
    s.max_time_s = l.Number("max_time_s", 600.0, Positive(1e7));
  }

  if (top.Has("expect")) {
    const Obj e(top.At("expect"), "expect", {"outcome"});
    s.expect_outcome = e.String("outcome");
    static const char* const kOutcomes[] = {"reached_goal", "blocked",          "collision",         "left_area",
                                            "step_limit",   "stopped_by_operator", "perception_failure"};
    if (std::find(std::begin(kOutcomes), std::end(kOutcomes), s.expect_outcome) == std::end(kOutcomes))
      Fail("expect.outcome", "must be one of reached_goal, blocked, collision, left_area, step_limit, "
                             "stopped_by_operator, perception_failure");
  }
  return s;
}

// ---- robots -------------------------------------------------------------------------------------

struct RuleCost {
  double k0 = 1.0, w_len = 1.0, w_lat = 0.0, w_turn = 0.0;
};

std::string FormatLength(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string PrimitiveName(const std::string& prefix, double length, double lateral, double turn_deg, int decimals) {
  std::string n = prefix + "_" + FormatLength(length, decimals);
  if (lateral != 0.0) n += "_lat" + std::string(lateral > 0 ? "+" : "") + FormatLength(lateral, decimals);
  if (turn_deg != 0.0) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "_yaw%+g", turn_deg);
    n += buf;
  }
  return n;
}

// Rounds to 1e-9 so that 0.05 + 25 * 0.01 is the same double as the text "0.3".
double RoundNano(double v) { return std::round(v * 1e9) / 1e9; }

// Appends the primitives of one rule group (seed 001 section 4: step-length intervals discretised
// by Delta l), with the cost k = k0 l / l_n + w_len (l - l_n)^2 / l_n^2 + w_lat |lateral| + w_turn |turn|.
// Seed 001 eq. (5) ranks sequences by cost per distance; k / l of this k is smallest at l = l_n, so
// the nominal step length is favoured as the seed asks (a constant k0 would favour l_n sqrt(1 + k0/w_len)).
void ExpandRule(const json& j, const std::string& path, const guidance::RobotModel& r,
                std::vector<std::pair<guidance::Primitive, std::string>>& out) {
  const Obj g(j, path, {"prefix", "lengths", "step", "lateral", "turns_deg", "clearance", "cost"});
  const std::string prefix = g.String("prefix", "fwd");
  // Short enough that every generated name stays within the 64 characters of a primitive name.
  if (!IsIdentifier(prefix, "") || prefix.size() > 16)
    Fail(g.Path("prefix"), "must be 1 to 16 characters of A-Z a-z 0-9 _ -");
  const double step = g.Number("step", 0.01, Positive(1.0));
  const double clearance = g.Number("clearance", Closed(0.0, 1.0));
  const json& lengths = GetArray(g.At("lengths"), g.Path("lengths"), 100);
  if (lengths.empty()) Fail(g.Path("lengths"), "needs at least one [min, max] interval");
  std::vector<double> ls;
  double count = 0.0;
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    const std::string p = Index(g.Path("lengths"), i);
    if (!lengths[i].is_array() || lengths[i].size() != 2) Fail(p, "expected [min, max]");
    const double a = GetNumber(lengths[i][0], Index(p, 0), Closed(0.0, 2.0));
    const double b = GetNumber(lengths[i][1], Index(p, 1), Closed(0.0, 2.0));
    if (b < a) Fail(Index(p, 1), "must be >= " + Num(a));
    count += std::floor((b - a) / step + 1e-9) + 1.0;
    if (count > static_cast<double>(kMaxPrimitives))
      Fail(g.Path("step"), "gives more than " + std::to_string(kMaxPrimitives) + " primitives");
    const auto n = static_cast<std::size_t>(std::floor((b - a) / step + 1e-9));
    for (std::size_t k = 0; k <= n; ++k) ls.push_back(RoundNano(a + static_cast<double>(k) * step));
  }
  const auto list = [&](std::string_view key, const Range& range) {
    std::vector<double> v;
    if (!g.Has(key)) return std::vector<double>{0.0};
    const json& a = GetArray(g.At(key), g.Path(key), 100);
    if (a.empty()) Fail(g.Path(key), "needs at least one value (use [0] for none)");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double x = GetNumber(a[i], Index(g.Path(key), i), range);
      if (r.straight_only && x != 0.0) Fail(Index(g.Path(key), i), "must be 0 for a straight_only robot");
      v.push_back(x);
    }
    return v;
  };
  const std::vector<double> lats = list("lateral", Closed(-1.0, 1.0));
  const std::vector<double> turns = list("turns_deg", Closed(-90.0, 90.0));
  if (count * static_cast<double>(lats.size() * turns.size()) + static_cast<double>(out.size()) >
      static_cast<double>(kMaxPrimitives))
    Fail(path, "gives more than " + std::to_string(kMaxPrimitives) + " primitives");
  RuleCost cost;
  if (g.Has("cost")) {
    const Obj c(g.At("cost"), g.Path("cost"), {"k0", "w_len", "w_lat", "w_turn"});
    cost.k0 = c.Number("k0", cost.k0, Closed(0.0, 1e6));
    cost.w_len = c.Number("w_len", cost.w_len, Closed(0.0, 1e6));
    cost.w_lat = c.Number("w_lat", cost.w_lat, Closed(0.0, 1e6));
    cost.w_turn = c.Number("w_turn", cost.w_turn, Closed(0.0, 1e6));
  }
  // Enough decimals in names to tell neighbouring lengths apart (0.01 -> 2, 0.005 -> 3).
  const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 2, 9);
  const double ln = r.nominal_step_length;
  for (double l : ls)
    for (double lat : lats)
      for (double turn_deg : turns) {
        guidance::Primitive p;
        p.name = PrimitiveName(prefix, l, lat, turn_deg, decimals);
        p.length = l;
        p.lateral = lat;
        p.turn = DegToRad(turn_deg);
        p.clearance = clearance;
        p.cost = cost.k0 * l / ln + cost.w_len * (l - ln) * (l - ln) / (ln * ln) + cost.w_lat * std::abs(lat) +
                 cost.w_turn * std::abs(p.turn);
        out.emplace_back(std::move(p), path);
      }
}

guidance::RobotModel RobotFrom(const json& j) {
  const Obj top(j, "",
                {"schema", "name", "description", "foot", "stance_width", "head", "step_cycle", "nominal_step_length",
                 "straight_only", "limits", "margins", "primitives", "primitive_rule"});
  const std::string schema = top.String("schema");
  if (schema != kRobotSchema)
    Fail("schema", std::string("expected \"") + kRobotSchema + "\", got \"" + schema.substr(0, 64) + "\"");
  guidance::RobotModel r;
  r.name = top.String("name");
  if (!IsSafeName(r.name)) Fail("name", "must be a robot name: 1 to 64 characters of A-Z a-z 0-9 _ -");
  r.description = top.String("description", "");
  if (r.description.size() > kMaxTextLength) Fail("description", "is longer than 10000 characters");
  if (top.Has("foot")) {
    const Obj f(top.At("foot"), "foot", {"length", "width", "height"});
    r.foot.length = f.Number("length", r.foot.length, Positive(1.0));
    r.foot.width = f.Number("width", r.foot.width, Positive(1.0));
    r.foot.height = f.Number("height", r.foot.height, Positive(1.0));
  }
  r.stance_width = top.Number("stance_width", r.stance_width, Positive(2.0));
  if (top.Has("head")) {
    const Obj h(top.At("head"), "head",
                {"height", "forward", "pan_min_deg", "pan_max_deg", "tilt_min_deg", "tilt_max_deg", "tilt_default_deg",
                 "max_rate_deg_s"});
    r.head.height = h.Number("height", r.head.height, Positive(5.0));
    r.head.forward = h.Number("forward", r.head.forward, Closed(-1.0, 1.0));
    r.head.pan_min = h.Angle("pan_min_deg", r.head.pan_min, Closed(-180.0, 0.0));
    r.head.pan_max = h.Angle("pan_max_deg", r.head.pan_max, Closed(0.0, 180.0));
    r.head.tilt_min = h.Angle("tilt_min_deg", r.head.tilt_min, Closed(-90.0, 90.0));
    r.head.tilt_max = h.Angle("tilt_max_deg", r.head.tilt_max, Closed(-90.0, 90.0));
    if (r.head.tilt_max < r.head.tilt_min) Fail("head.tilt_max_deg", "must be >= tilt_min_deg");
    r.head.tilt_default = h.Angle("tilt_default_deg", r.head.tilt_default, Closed(-90.0, 90.0));
    r.head.max_rate = h.Angle("max_rate_deg_s", r.head.max_rate, Positive(3600.0));
  }
  if (r.head.tilt_default < r.head.tilt_min || r.head.tilt_default > r.head.tilt_max)
    Fail("head.tilt_default_deg", "must be in [tilt_min_deg, tilt_max_deg]");
  if (top.Has("step_cycle")) {
    const Obj c(top.At("step_cycle"), "step_cycle", {"duration_s", "impact_end", "steady_begin", "steady_end"});
    r.cycle.duration_s = c.Number("duration_s", r.cycle.duration_s, Positive(10.0));
    r.cycle.impact_end = c.Number("impact_end", r.cycle.impact_end, Closed(0.0, 1.0));
    r.cycle.steady_begin = c.Number("steady_begin", r.cycle.steady_begin, Closed(0.0, 1.0));
    r.cycle.steady_end = c.Number("steady_end", r.cycle.steady_end, Closed(0.0, 1.0));
  }
  if (r.cycle.steady_begin < r.cycle.impact_end) Fail("step_cycle.steady_begin", "must be >= impact_end");
  if (r.cycle.steady_end <= r.cycle.steady_begin) Fail("step_cycle.steady_end", "must be > steady_begin");
  r.nominal_step_length = top.Number("nominal_step_length", r.nominal_step_length, Positive(2.0));
  r.straight_only = top.Bool("straight_only", false);
  if (top.Has("limits")) {
    const Obj l(top.At("limits"), "limits",
                {"max_step_over_height", "max_step_over_length", "max_rise", "max_length_change"});
    r.limits.max_step_over_height = l.Number("max_step_over_height", r.limits.max_step_over_height, Closed(0.0, 2.0));
    r.limits.max_step_over_length = l.Number("max_step_over_length", r.limits.max_step_over_length, Closed(0.0, 2.0));
    r.limits.max_rise = l.Number("max_rise", r.limits.max_rise, Closed(0.0, 2.0));
    r.limits.max_length_change = l.Number("max_length_change", r.limits.max_length_change, Positive(2.0));
  }
  if (top.Has("margins")) {
    const Obj m(top.At("margins"), "margins", {"eps1", "eps2", "delta_b", "delta_a"});
    r.margins.eps1 = m.Number("eps1", r.margins.eps1, Closed(0.0, 1.0));
    r.margins.eps2 = m.Number("eps2", r.margins.eps2, Closed(0.0, 1.0));
    r.margins.delta_b = m.Number("delta_b", r.margins.delta_b, Closed(0.0, 1.0));
    r.margins.delta_a = m.Number("delta_a", r.margins.delta_a, Closed(0.0, 1.0));
  }

  std::vector<std::pair<guidance::Primitive, std::string>> prims;  // with the path that made each
  if (top.Has("primitive_rule")) {
    const json& rule = top.At("primitive_rule");
    if (rule.is_array()) {
      GetArray(rule, "primitive_rule", 100);
      if (rule.empty()) Fail("primitive_rule", "needs at least one rule");
      for (std::size_t i = 0; i < rule.size(); ++i) ExpandRule(rule[i], Index("primitive_rule", i), r, prims);
    } else {
      ExpandRule(rule, "primitive_rule", r, prims);
    }
  }
  if (top.Has("primitives")) {
    const json& list = GetArray(top.At("primitives"), "primitives", kMaxPrimitives);
    if (list.size() + prims.size() > kMaxPrimitives)
      Fail("primitives", "more than " + std::to_string(kMaxPrimitives) + " primitives in all");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string p = Index("primitives", i);
      const Obj o(list[i], p, {"name", "length", "lateral", "turn_deg", "clearance", "cost"});
      guidance::Primitive q;
      q.name = o.String("name");
      if (!IsIdentifier(q.name, ".+")) Fail(o.Path("name"), "must be 1 to 64 characters of A-Z a-z 0-9 _ - . +");
      q.length = o.Number("length", Closed(-1.0, 2.0));
      q.lateral = o.Number("lateral", 0.0, Closed(-1.0, 1.0));
      q.turn = o.Angle("turn_deg", 0.0, Closed(-90.0, 90.0));
      q.clearance = o.Number("clearance", Closed(0.0, 1.0));
      q.cost = o.Number("cost", 1.0, Closed(0.0, 1e6));
      if (r.straight_only && (q.lateral != 0.0 || q.turn != 0.0))
        Fail(p, "a straight_only robot has no lateral or turning primitives");
      prims.emplace_back(std::move(q), p);
    }
  }
  if (prims.empty()) Fail("primitives", "the robot needs at least one primitive (primitives or primitive_rule)");
  std::set<std::string> names;
  for (auto& [q, p] : prims) {
    if (!names.insert(q.name).second) Fail(p, "primitive name \"" + q.name + "\" repeats");
    r.primitives.push_back(std::move(q));
  }
  return r;
}

// ---- cameras ------------------------------------------------------------------------------------

CameraFile CameraFrom(const json& j) {
  const Obj top(j, "", {"schema", "name", "width", "height", "fx", "fy", "cx", "cy", "baseline", "X_FC"});
  const std::string schema = top.String("schema");
  if (schema != kCameraSchema)
    Fail("schema", std::string("expected \"") + kCameraSchema + "\", got \"" + schema.substr(0, 64) + "\"");
  CameraFile c;
  c.name = top.String("name", "");
  if (c.name.size() > 128) Fail("name", "is longer than 128 characters");
  auto& k = c.camera.intrinsics;
  k.width = static_cast<int>(GetInteger(top.At("width"), "width", 16, 8192));
  k.height = static_cast<int>(GetInteger(top.At("height"), "height", 16, 8192));
  k.fx = top.Number("fx", Positive(1e6));
  k.fy = top.Number("fy", Positive(1e6));
  k.cx = top.Number("cx", Closed(0.0, k.width));
  k.cy = top.Number("cy", Closed(0.0, k.height));
  c.camera.baseline = top.Number("baseline", Positive(10.0));
  const json& m = top.At("X_FC");
  if (!m.is_array() || m.size() != 4) Fail("X_FC", "expected a 4x4 row-major matrix: 4 rows of 4 numbers");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    const std::string pr = Index("X_FC", static_cast<std::size_t>(r));
    if (!m[r].is_array() || m[r].size() != 4) Fail(pr, "expected a row of 4 numbers");
    for (int col = 0; col < 4; ++col)
      M(r, col) = GetNumber(m[r][col], Index(pr, static_cast<std::size_t>(col)),
                            col == 3 && r < 3 ? Closed(-100.0, 100.0) : Closed(-1.5, 1.5));
  }
  if (M(3, 0) != 0.0 || M(3, 1) != 0.0 || M(3, 2) != 0.0 || M(3, 3) != 1.0) Fail("X_FC[3]", "must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > kRigidTolerance ||
      std::abs(R.determinant() - 1.0) > kRigidTolerance)
    Fail("X_FC", "rotation part must be orthonormal with determinant +1 (to 1e-6)");
  c.X_FC.matrix() = M;
  return c;
}

// ---- helpers around the three ---------------------------------------------------------------------

template <class T, class F>
Loaded<T> Guard(std::string_view source, F&& f) {
  try {
    return Loaded<T>::Ok(f());
  } catch (const FileError& e) {
    return Loaded<T>::Fail(WithSource(source, Message(e)));
  } catch (const json::exception& e) {  // a type mismatch slipped past the checks: still a value
    return Loaded<T>::Fail(WithSource(source, e.what()));
  }
}

std::string StripJsonPrefix(const char* what) {
  std::string s(what);
  if (s.rfind("[json.exception.", 0) == 0) {
    const auto p = s.find("] ");
    if (p != std::string::npos) s = s.substr(p + 2);
  }
  return s;
}

// Angles go out in degrees; a value like 10 deg comes back as exactly 10 rather than 9.999999999999998.
double CleanDeg(double rad) {
  const double deg = RadToDeg(rad);
  const double rounded = std::round(deg * 1e9) / 1e9;
  return DegToRad(rounded) == rad ? rounded : deg;
}

json PointJson(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

bool AngleEq(double a, double b) { return std::abs(a - b) <= 1e-12; }

std::vector<std::string> Stems(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".json" && IsSafeName(e.path().stem().string())) out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

template <class T, class P>
Loaded<T> LoadWith(const std::filesystem::path& path, P&& parse) {
  auto j = ReadJsonFile(path);
  if (!j) return Loaded<T>::Fail(j.error);
  return parse(*j.value, path.string());
}

}  // namespace

// ---- JSON text ------------------------------------------------------------------------------------

Loaded<nlohmann::json> ParseJsonText(std::string_view text, std::string_view source) {
  // Tracks where the parser is so that a duplicate key can be reported with its path (nlohmann's
  // DOM keeps the last value silently, which would let a typo change an experiment).
  struct Frame {
    bool array = false;
    std::size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  std::vector<Frame> frames;
  std::optional<std::string> duplicate;
  const auto path_of_top = [&]() {
    std::string p;
    for (std::size_t i = 0; i + 1 < frames.size(); ++i)
      p = frames[i].array ? Index(p, frames[i].index) : Key(p, frames[i].key);
    return p;
  };
  json::parser_callback_t cb = [&](int, json::parse_event_t ev, json& parsed) {
    switch (ev) {
      case json::parse_event_t::object_start: frames.push_back({}); break;
      case json::parse_event_t::array_start: frames.push_back({true, 0, {}, {}}); break;
      case json::parse_event_t::key: {
        if (frames.empty()) break;
        std::string k = parsed.is_string() ? parsed.get<std::string>() : std::string();
        if (!frames.back().keys.insert(k).second && !duplicate) duplicate = Key(path_of_top(), k);
        frames.back().key = std::move(k);
        break;
      }
      case json::parse_event_t::value:
        if (!frames.empty() && frames.back().array) ++frames.back().index;
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!frames.empty()) frames.pop_back();
        if (!frames.empty() && frames.back().array) ++frames.back().index;
        break;
    }
    return true;
  };
  try {
    json j = json::parse(text.begin(), text.end(), cb, /*allow_exceptions=*/true, /*ignore_comments=*/false);
    if (duplicate) return Loaded<json>::Fail(WithSource(source, *duplicate + ": duplicate key"));
    return Loaded<json>::Ok(std::move(j));
  } catch (const json::exception& e) {
    return Loaded<json>::Fail(WithSource(source, "invalid JSON: " + StripJsonPrefix(e.what())));
  }
}

Loaded<nlohmann::json> ReadJsonFile(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) return Loaded<json>::Fail(WithSource(source, "cannot open the file"));
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) return Loaded<json>::Fail(WithSource(source, "file is larger than 16 MiB"));
  }
  if (in.bad()) return Loaded<json>::Fail(WithSource(source, "cannot read the file"));
  return ParseJsonText(text, source);
}

// ---- scenarios ------------------------------------------------------------------------------------

Loaded<Scenario> ParseScenario(const nlohmann::json& j, std::string_view source) {
  return Guard<Scenario>(source, [&] { return ScenarioFrom(j, source); });
}

Loaded<Scenario> ParseScenarioText(std::string_view text, std::string_view source) {
  auto j = ParseJsonText(text, source);
  if (!j) return Loaded<Scenario>::Fail(j.error);
  return ParseScenario(*j.value, source);
}

Loaded<Scenario> LoadScenarioFile(const std::filesystem::path& path) {
  auto s = LoadWith<Scenario>(path, [](const json& j, const std::string& src) { return ParseScenario(j, src); });
  if (!s) return s;
  if (auto r = LoadRobotModel(s.value->robot_model); !r) {
    const auto robots = ShippedRobots();
    std::string list;
    for (const auto& n : robots) list += (list.empty() ? "" : ", ") + n;
    return Loaded<Scenario>::Fail(WithSource(path.string(), "robot.model: no robot \"" + s.value->robot_model +
                                                                "\" loads (shipped: " + list + "): " + r.error));
  }
  return s;
}

Loaded<SimObstacle> ParseObstacle(const nlohmann::json& j, std::string_view path_prefix) {
  return Guard<SimObstacle>("", [&] { return ObstacleFrom(j, std::string(path_prefix)); });
}

std::string CheckObstacleInArea(const SimObstacle& o, const guidance::Polygon2& area) { return InArea(o, area); }

nlohmann::json ObstacleToJson(const SimObstacle& o) {
  json j = {{"id", o.id}, {"kind", KindName(o.kind)}, {"x", o.x}, {"y", o.y}, {"gray", o.gray}};
  switch (o.kind) {
    case SimObstacle::Kind::kBox:
      j["yaw_deg"] = CleanDeg(o.yaw);
      j["length"] = o.length;
      j["width"] = o.width;
      j["height"] = o.height;
      break;
    case SimObstacle::Kind::kCylinder:
      j["radius"] = o.radius;
      j["height"] = o.height;
      break;
    case SimObstacle::Kind::kStairs:
      j["yaw_deg"] = CleanDeg(o.yaw);
      j["width"] = o.width;
      j["steps"] = json::array();
      for (const auto& s : o.steps) j["steps"].push_back({{"depth", s.depth}, {"rise", s.rise}});
      break;
  }
  return j;
}

nlohmann::json ScenarioToJson(const Scenario& s) {
  json j;
  j["schema"] = kScenarioSchema;
  if (!s.name.empty()) j["name"] = s.name;
  j["description"] = s.description;
  j["robot"] = {{"model", s.robot_model}, {"start", {{"x", s.start_x}, {"y", s.start_y}, {"yaw_deg", CleanDeg(s.start_yaw)}}}};
  j["goal"] = {{"x", s.goal_x}, {"y", s.goal_y}, {"tolerance", s.goal_tolerance}};
  j["waypoints"] = json::array();
  for (const auto& w : s.waypoints) j["waypoints"].push_back(PointJson(w));
  json poly = json::array();
  for (const auto& p : s.area) poly.push_back(PointJson(p));
  j["area"] = {{"polygon", poly}, {"border_width", s.border_width}};
  j["floor"] = {{"gray", s.floor_gray}};
  j["border"] = {{"gray", s.border_gray}};
  j["obstacles"] = json::array();
  for (const auto& o : s.obstacles) j["obstacles"].push_back(ObstacleToJson(o));
  j["events"] = json::array();
  for (const auto& e : s.events) {
    json ej;
    if (e.at_step) ej["at_step"] = *e.at_step;
    if (e.at_time_s) ej["at_time_s"] = *e.at_time_s;
    if (e.add) ej["add"] = ObstacleToJson(*e.add);
    if (e.remove) ej["remove"] = *e.remove;
    j["events"].push_back(ej);
  }
  j["camera"] = {{"width", s.camera.width},          {"height", s.camera.height},
                 {"hfov_deg", CleanDeg(s.camera.hfov)}, {"vfov_deg", CleanDeg(s.camera.vfov)},
                 {"baseline", s.camera.baseline},    {"fps", s.camera.fps}};
  j["noise"] = {{"seed", s.noise.seed},
                {"image_sigma", s.noise.image_sigma},
                {"blur_sigma", s.noise.blur_sigma},
                {"head_rot_sigma_deg", CleanDeg(s.noise.head_rot_sigma)},
                {"head_rot_sigma_steady_deg", CleanDeg(s.noise.head_rot_sigma_steady)},
                {"odometry_sigma", s.noise.odometry_sigma},
                {"odometry_yaw_sigma_deg", CleanDeg(s.noise.odometry_yaw_sigma)},
                {"foot_sigma", s.noise.foot_sigma}};
  j["limits"] = {{"max_steps", s.max_steps}, {"max_time_s", s.max_time_s}};
  if (!s.expect_outcome.empty()) j["expect"] = {{"outcome", s.expect_outcome}};
  return j;
}

bool ObstaclesEqual(const SimObstacle& a, const SimObstacle& b) {
  if (a.steps.size() != b.steps.size()) return false;
  for (std::size_t i = 0; i < a.steps.size(); ++i)
    if (a.steps[i].depth != b.steps[i].depth || a.steps[i].rise != b.steps[i].rise) return false;
  return a.id == b.id && a.kind == b.kind && a.x == b.x && a.y == b.y && AngleEq(a.yaw, b.yaw) &&
         a.length == b.length && a.width == b.width && a.height == b.height && a.radius == b.radius && a.gray == b.gray;
}

bool ScenariosEqual(const Scenario& a, const Scenario& b) {
  if (a.obstacles.size() != b.obstacles.size() || a.events.size() != b.events.size()) return false;
  for (std::size_t i = 0; i < a.obstacles.size(); ++i)
    if (!ObstaclesEqual(a.obstacles[i], b.obstacles[i])) return false;
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    const Event &x = a.events[i], &y = b.events[i];
    if (x.at_step != y.at_step || x.at_time_s != y.at_time_s || x.remove != y.remove ||
        x.add.has_value() != y.add.has_value() || (x.add && !ObstaclesEqual(*x.add, *y.add)))
      return false;
  }
  const auto& ca = a.camera;
  const auto& cb = b.camera;
  const auto& na = a.noise;
  const auto& nb = b.noise;
  return a.name == b.name && a.description == b.description && a.robot_model == b.robot_model &&
         a.start_x == b.start_x && a.start_y == b.start_y && AngleEq(a.start_yaw, b.start_yaw) && a.goal_x == b.goal_x &&
         a.goal_y == b.goal_y && a.goal_tolerance == b.goal_tolerance && a.waypoints == b.waypoints &&
         a.area == b.area && a.border_width == b.border_width && a.floor_gray == b.floor_gray &&
         a.border_gray == b.border_gray && ca.width == cb.width && ca.height == cb.height && AngleEq(ca.hfov, cb.hfov) &&
         AngleEq(ca.vfov, cb.vfov) && ca.baseline == cb.baseline && ca.fps == cb.fps && na.seed == nb.seed &&
         na.image_sigma == nb.image_sigma && na.blur_sigma == nb.blur_sigma &&
         AngleEq(na.head_rot_sigma, nb.head_rot_sigma) && AngleEq(na.head_rot_sigma_steady, nb.head_rot_sigma_steady) &&
         na.odometry_sigma == nb.odometry_sigma && AngleEq(na.odometry_yaw_sigma, nb.odometry_yaw_sigma) &&
         na.foot_sigma == nb.foot_sigma && a.max_steps == b.max_steps && a.max_time_s == b.max_time_s &&
         a.expect_outcome == b.expect_outcome;
}

// ---- robots ---------------------------------------------------------------------------------------

Loaded<guidance::RobotModel> ParseRobot(const nlohmann::json& j, std::string_view source) {
  return Guard<guidance::RobotModel>(source, [&] { return RobotFrom(j); });
}

Loaded<guidance::RobotModel> LoadRobotFile(const std::filesystem::path& path) {
  return LoadWith<guidance::RobotModel>(path, [](const json& j, const std::string& src) { return ParseRobot(j, src); });
}

nlohmann::json RobotToJson(const guidance::RobotModel& r) {
  json j;
  j["schema"] = kRobotSchema;
  j["name"] = r.name;
  j["description"] = r.description;
  j["foot"] = {{"length", r.foot.length}, {"width", r.foot.width}, {"height", r.foot.height}};
  j["stance_width"] = r.stance_width;
  j["head"] = {{"height", r.head.height},
               {"forward", r.head.forward},
               {"pan_min_deg", CleanDeg(r.head.pan_min)},
               {"pan_max_deg", CleanDeg(r.head.pan_max)},
               {"tilt_min_deg", CleanDeg(r.head.tilt_min)},
               {"tilt_max_deg", CleanDeg(r.head.tilt_max)},
               {"tilt_default_deg", CleanDeg(r.head.tilt_default)},
               {"max_rate_deg_s", CleanDeg(r.head.max_rate)}};
  j["step_cycle"] = {{"duration_s", r.cycle.duration_s},
                     {"impact_end", r.cycle.impact_end},
                     {"steady_begin", r.cycle.steady_begin},
                     {"steady_end", r.cycle.steady_end}};
  j["nominal_step_length"] = r.nominal_step_length;
  j["straight_only"] = r.straight_only;
  j["limits"] = {{"max_step_over_height", r.limits.max_step_over_height},
                 {"max_step_over_length", r.limits.max_step_over_length},
                 {"max_rise", r.limits.max_rise},
                 {"max_length_change", r.limits.max_length_change}};
  j["margins"] = {{"eps1", r.margins.eps1}, {"eps2", r.margins.eps2}, {"delta_b", r.margins.delta_b},
                  {"delta_a", r.margins.delta_a}};
  j["primitives"] = json::array();
  for (const auto& p : r.primitives)
    j["primitives"].push_back({{"name", p.name},
                               {"length", p.length},
                               {"lateral", p.lateral},
                               {"turn_deg", CleanDeg(p.turn)},
                               {"clearance", p.clearance},
                               {"cost", p.cost}});
  return j;
}

// ---- cameras --------------------------------------------------------------------------------------

Loaded<CameraFile> ParseCamera(const nlohmann::json& j, std::string_view source) {
  return Guard<CameraFile>(source, [&] { return CameraFrom(j); });
}

Loaded<CameraFile> LoadCameraFile(const std::filesystem::path& path) {
  return LoadWith<CameraFile>(path, [](const json& j, const std::string& src) { return ParseCamera(j, src); });
}

nlohmann::json CameraToJson(const CameraFile& c) {
  const auto& k = c.camera.intrinsics;
  json m = json::array();
  for (int r = 0; r < 4; ++r) {
    json row = json::array();
    for (int col = 0; col < 4; ++col) row.push_back(c.X_FC.matrix()(r, col));
    m.push_back(row);
  }
  json j = {{"schema", kCameraSchema}, {"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy},
            {"cx", k.cx},              {"cy", k.cy},       {"baseline", c.camera.baseline},   {"X_FC", m}};
  if (!c.name.empty()) j["name"] = c.name;
  return j;
}

// ---- any ------------------------------------------------------------------------------------------

std::string ValidateFile(const std::filesystem::path& path) {
  const std::string source = path.string();
  auto j = ReadJsonFile(path);
  if (!j) return j.error;
  const json& doc = *j.value;
  if (!doc.is_object()) return WithSource(source, std::string("expected an object, got ") + TypeName(doc));
  const auto it = doc.find("schema");
  if (it == doc.end()) return WithSource(source, "schema: required key is missing");
  if (!it->is_string()) return WithSource(source, std::string("schema: expected a string, got ") + TypeName(*it));
  const std::string schema = it->get<std::string>();
  if (schema == kScenarioSchema) return LoadScenarioFile(path).error;
  if (schema == kRobotSchema) return ParseRobot(doc, source).error;
  if (schema == kCameraSchema) return ParseCamera(doc, source).error;
  return WithSource(source, "schema: unknown schema \"" + schema.substr(0, 64) + "\" (expected " + kScenarioSchema +
                                ", " + kRobotSchema + " or " + kCameraSchema + ")");
}

// ---- shipped data ---------------------------------------------------------------------------------

std::string DataDir() {
  const char* env = std::getenv("WALKGUIDE_DATA_DIR");
  if (env && *env) return env;
  return WALKGUIDE_SIM_DATA_DIR;
}

bool IsSafeName(std::string_view name) { return IsIdentifier(name, ""); }

Loaded<guidance::RobotModel> LoadRobotModel(std::string_view name) {
  if (!IsSafeName(name))
    return Loaded<guidance::RobotModel>::Fail("robot name \"" + std::string(name.substr(0, 64)) +
                                              "\" must be 1 to 64 characters of A-Z a-z 0-9 _ -");
  const auto path = std::filesystem::path(DataDir()) / "robots" / (std::string(name) + ".json");
  auto r = LoadRobotFile(path);
  if (r && r.value->name != name)
    return Loaded<guidance::RobotModel>::Fail(WithSource(
        path.string(), "name: \"" + r.value->name + "\" does not match the file name \"" + std::string(name) + "\""));
  return r;
}

std::vector<std::string> ShippedRobots() { return Stems(std::filesystem::path(DataDir()) / "robots"); }
std::vector<std::string> ShippedScenarios() { return Stems(std::filesystem::path(DataDir()) / "scenarios"); }

Loaded<Scenario> LoadShippedScenario(std::string_view name) {
  if (!IsSafeName(name))
    return Loaded<Scenario>::Fail("scenario name \"" + std::string(name.substr(0, 64)) +
                                  "\" must be 1 to 64 characters of A-Z a-z 0-9 _ -");
  return LoadScenarioFile(std::filesystem::path(DataDir()) / "scenarios" / (std::string(name) + ".json"));
}

}  // namespace sim
