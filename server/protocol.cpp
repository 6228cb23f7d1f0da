#include "server/protocol.h"

#include "guidance/geometry/pose.h"

#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cmath>

namespace server {
namespace {

using nlohmann::json;
using guidance::RadToDeg;

// Non-finite numbers would make invalid JSON; the wire carries null for them.
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json PoseJson(const guidance::Pose2& p, double z) {
  return {{"x", Num(p.x)}, {"y", Num(p.y)}, {"z", Num(z)}, {"yaw_deg", Num(RadToDeg(p.yaw))}};
}

json PolygonJson(const guidance::Polygon2& poly) {
  json a = json::array();
  for (const auto& v : poly) a.push_back({Num(v.x()), Num(v.y())});
  return a;
}

json ObstacleJson(const guidance::Obstacle& o) {
  json steps = json::array();
  for (const auto& s : o.steps) steps.push_back({{"depth", Num(s.depth)}, {"rise", Num(s.rise)}});
  return {{"id", o.id},
          {"class", guidance::Name(o.cls)},
          {"x", Num(o.pose.x)},
          {"y", Num(o.pose.y)},
          {"z", Num(o.z)},
          {"yaw_deg", Num(RadToDeg(o.pose.yaw))},
          {"length", Num(o.length)},
          {"width", Num(o.width)},
          {"height", Num(o.height)},
          {"steps", steps},
          {"uncertainty",
           {{"position", Num(o.sigma_pos)}, {"size", Num(o.sigma_size)}, {"yaw_deg", Num(RadToDeg(o.sigma_yaw))}}},
          {"fully_visible", o.fully_visible},
          {"source_id", o.source_id}};
}

json RobotJson(const guidance::RobotView& r) {
  return {{"stance", guidance::Name(r.stance)},
          {"stance_foot", PoseJson(r.stance_pose, r.stance_z)},
          {"swing_foot",
           {{"x", Num(r.swing.x())}, {"y", Num(r.swing.y())}, {"z", Num(r.swing.z())},
            {"yaw_deg", Num(RadToDeg(r.swing_yaw))}}},
          {"pan_deg", Num(RadToDeg(r.pan))},
          {"tilt_deg", Num(RadToDeg(r.tilt))},
          {"camera", {{"x", Num(r.camera.x())}, {"y", Num(r.camera.y())}, {"z", Num(r.camera.z())}}},
          {"gaze_reason", r.gaze_reason}};
}

double UnixMs() {
  using namespace std::chrono;
  return duration<double, std::milli>(system_clock::now().time_since_epoch()).count();
}

}  // namespace

json StateJson(const guidance::Snapshot& s) {
  json j;
  j["type"] = "state";
  j["seq"] = s.seq;
  j["t"] = Num(s.t);
  j["step"] = s.step;
  j["phase"] = Num(s.phase);
  j["steady"] = s.steady;
  j["mode"] = guidance::Name(s.mode);
  j["scenario"] = s.scenario;
  j["outcome"] = s.outcome.empty() ? json(nullptr) : json(s.outcome);
  j["robot"] = RobotJson(s.robot);
  j["goal"] = s.goal ? json{{"x", Num(s.goal->x)}, {"y", Num(s.goal->y)}, {"tolerance", Num(s.goal->tolerance)}}
                     : json(nullptr);
  json obstacles = json::array();
  for (const auto& o : s.map) obstacles.push_back(ObstacleJson(o));
  j["map"] = {{"obstacles", obstacles}, {"boundary", PolygonJson(s.boundary_seen)}};
  json footholds = json::array();
  for (const auto& f : s.plan.footholds) {
    json fj = PoseJson(f.pose, f.z);
    fj["foot"] = guidance::Name(f.foot);
    fj["primitive"] = f.primitive;
    footholds.push_back(fj);
  }
  j["plan"] = {{"status", s.plan.status},
               {"footholds", footholds},
               {"cost", Num(s.plan.cost)},
               {"nodes_expanded", s.plan.nodes_expanded},
               {"planning_ms", Num(s.plan.planning_ms)},
               {"within_deadline", s.plan.within_deadline},
               {"refusal", s.plan.refusal},
               {"outdated_from", s.plan.outdated_from >= 0 ? json(s.plan.outdated_from) : json(nullptr)}};
  json lines = json::array();
  for (const auto& l : s.lines)
    lines.push_back({Num(l.a.x()), Num(l.a.y()), Num(l.b.x()), Num(l.b.y()), guidance::Name(l.label)});
  j["lines"] = lines;
  j["free_region"] = PolygonJson(s.free_region);
  if (s.truth) {
    json tob = json::array();
    for (size_t i = 0; i < s.truth->obstacles.size(); ++i) {
      json o = ObstacleJson(s.truth->obstacles[i]);
      o["id"] = s.truth->obstacles[i].source_id;  // the sim's id names the true obstacle
      o["kind"] = i < s.truth->kinds.size() ? s.truth->kinds[i] : "";
      tob.push_back(o);
    }
    j["truth"] = {{"obstacles", tob}, {"robot", RobotJson(s.truth->robot)}};
  } else {
    j["truth"] = nullptr;
  }
  j["image_seq"] = s.image_seq;
  // Wall clock when this message was made (unix ms): lets clients measure latency.
  j["sent_unix_ms"] = UnixMs();
  return j;
}

json HelloJson(const guidance::Snapshot* latest, const sim::Scenario& sc, const guidance::RobotModel& robot,
               const std::string& default_images) {
  const guidance::CameraIntrinsics K = sc.camera.Intrinsics();
  json prims = json::array();
  for (const auto& p : robot.primitives)
    prims.push_back({{"name", p.name}, {"length", p.length}, {"lateral", p.lateral},
                     {"turn_deg", RadToDeg(p.turn)}, {"clearance", p.clearance}, {"cost", p.cost}});
  return {
      {"type", "hello"},
      {"version", kVersion},
      {"protocol", kProtocolVersion},
      {"scenario", sc.name},
      {"seq", latest ? latest->seq : 0},
      {"area", PolygonJson(sc.area)},
      {"camera",
       {{"width", K.width}, {"height", K.height}, {"fx", K.fx}, {"fy", K.fy}, {"cx", K.cx}, {"cy", K.cy},
        {"baseline", sc.camera.baseline}, {"fps", sc.camera.fps}}},
      {"robot",
       {{"model", robot.name},
        {"description", robot.description},
        {"foot", {{"length", robot.foot.length}, {"width", robot.foot.width}, {"height", robot.foot.height}}},
        {"stance_width", robot.stance_width},
        {"head",
         {{"height", robot.head.height},
          {"pan_min_deg", RadToDeg(robot.head.pan_min)},
          {"pan_max_deg", RadToDeg(robot.head.pan_max)},
          {"tilt_min_deg", RadToDeg(robot.head.tilt_min)},
          {"tilt_max_deg", RadToDeg(robot.head.tilt_max)}}},
        {"step_duration_s", robot.cycle.duration_s},
        {"nominal_step_length", robot.nominal_step_length},
        {"straight_only", robot.straight_only},
        {"primitives", prims}}},
      {"images", default_images},
  };
}

std::string ErrorBody(const std::string& code, const std::string& message) {
  return json{{"error", {{"code", code}, {"message", message}}}}.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string WsError(const std::string& code, const std::string& message) {
  return json{{"type", "error"}, {"error", {{"code", code}, {"message", message}}}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

std::shared_ptr<const std::string> EncodeImageFrame(unsigned long seq, const char* camera, const cv::Mat& image,
                                                    int jpeg_quality) {
  if (image.empty()) return nullptr;
  std::vector<uchar> jpeg;
  try {
    if (!cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality})) return nullptr;
  } catch (const cv::Exception&) {
    return nullptr;
  }
  const std::string header =
      json{{"seq", seq}, {"camera", camera}, {"width", image.cols}, {"height", image.rows}, {"encoding", "jpeg"}}
          .dump();
  auto out = std::make_shared<std::string>();
  out->reserve(4 + header.size() + jpeg.size());
  const auto n = static_cast<uint32_t>(header.size());
  out->push_back(static_cast<char>((n >> 24) & 0xff));
  out->push_back(static_cast<char>((n >> 16) & 0xff));
  out->push_back(static_cast<char>((n >> 8) & 0xff));
  out->push_back(static_cast<char>(n & 0xff));
  out->append(header);
  out->append(reinterpret_cast<const char*>(jpeg.data()), jpeg.size());
  return out;
}

std::optional<ImageFrameHeader> DecodeImageFrameHeader(const std::string& frame) {
  if (frame.size() < 4) return std::nullopt;
  const auto b = [&](int i) { return static_cast<uint32_t>(static_cast<unsigned char>(frame[i])); };
  const uint32_t n = (b(0) << 24) | (b(1) << 16) | (b(2) << 8) | b(3);
  if (n > frame.size() - 4) return std::nullopt;
  const json j = json::parse(frame.substr(4, n), nullptr, false);
  if (!j.is_object()) return std::nullopt;
  try {
    ImageFrameHeader h;
    h.seq = j.at("seq").get<unsigned long>();
    h.camera = j.at("camera").get<std::string>();
    h.encoding = j.at("encoding").get<std::string>();
    h.width = j.at("width").get<int>();
    h.height = j.at("height").get<int>();
    h.payload_offset = 4 + n;
    return h;
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

Parsed<guidance::Goal> ParseGoalBody(const json& j, const InputLimits& limits) {
  if (!j.is_object()) return std::string("goal: expected an object {\"x\", \"y\", \"tolerance\"}");
  guidance::Goal g;
  bool has_x = false, has_y = false;
  for (const auto& [key, v] : j.items()) {
    const std::string path = "goal." + key;
    if (key != "x" && key != "y" && key != "tolerance") return path + ": unknown field";
    if (!v.is_number()) return path + ": expected a number";
    const double d = v.get<double>();
    if (!std::isfinite(d)) return path + ": must be finite";
    if (key == "tolerance") {
      if (d < limits.min_tolerance || d > limits.max_tolerance)
        return path + ": must be in [" + std::to_string(limits.min_tolerance) + ", " +
               std::to_string(limits.max_tolerance) + "] m";
      g.tolerance = d;
    } else {
      if (std::abs(d) > limits.max_abs_coordinate)
        return path + ": out of range (|value| <= " + std::to_string(limits.max_abs_coordinate) + " m)";
      (key == "x" ? g.x : g.y) = d;
      (key == "x" ? has_x : has_y) = true;
    }
  }
  if (!has_x) return std::string("goal.x: missing");
  if (!has_y) return std::string("goal.y: missing");
  return g;
}

std::optional<ImageSubscription> ParseImageSubscription(const std::string& s) {
  if (s == "none") return ImageSubscription::kNone;
  if (s == "left") return ImageSubscription::kLeft;
  if (s == "both") return ImageSubscription::kBoth;
  return std::nullopt;
}

const char* Name(ImageSubscription s) {
  switch (s) {
    case ImageSubscription::kNone: return "none";
    case ImageSubscription::kLeft: return "left";
    case ImageSubscription::kBoth: return "both";
  }
  return "?";
}

}  // namespace server
