// guidance-sim analyze: the perception alone, on images from anywhere (CONTRACT.md section 3).
#include "guidance/perception/classify.h"
#include "guidance/perception/perception.h"
#include "sim/files/files.h"
#include "sim/tool/args.h"
#include "sim/tool/verbs.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace sim::tool {

namespace {

double R4(double v) { return std::round(v * 1e4) / 1e4; }

nlohmann::json ObjectsJson(const guidance::Observation& obs) {
  using nlohmann::json;
  json j = {{"schema", "walk-objects/1"}};
  j["obstacles"] = json::array();
  for (const auto& o : obs.obstacles) {
    json e = {{"class", guidance::Name(o.cls)},  {"x", R4(o.pose.x)},           {"y", R4(o.pose.y)},
              {"yaw_deg", R4(guidance::RadToDeg(o.pose.yaw))}, {"length", R4(o.length)}, {"width", R4(o.width)},
              {"height", R4(o.height)},          {"distance", R4(guidance::perception::BaseDistance(o))},
              {"sigma_pos", R4(o.sigma_pos)},     {"sigma_size", R4(o.sigma_size)},  {"fully_visible", o.fully_visible}};
    if (!o.steps.empty()) {
      e["steps"] = json::array();
      for (const auto& s : o.steps) e["steps"].push_back({{"depth", R4(s.depth)}, {"rise", R4(s.rise)}});
    }
    j["obstacles"].push_back(e);
  }
  j["segments"] = json::array();
  for (const auto& s : obs.segments)
    j["segments"].push_back({R4(s.a.x()), R4(s.a.y()), R4(s.b.x()), R4(s.b.y()), guidance::Name(s.label)});
  j["free_region"] = json::array();
  for (const auto& p : obs.free_region) j["free_region"].push_back({R4(p.x()), R4(p.y())});
  const auto& t = obs.timing;
  j["timing_ms"] = {{"lines", R4(t.lines_ms)}, {"scene", R4(t.scene_ms)}, {"classify", R4(t.classify_ms)},
                    {"stereo", R4(t.stereo_ms)}, {"total", R4(t.total_ms)}};
  j["trusted"] = obs.flags.Trusted();
  j["flags"] = json::array();
  for (const auto& m : obs.messages) j["flags"].push_back(m);
  return j;
}

cv::Mat ReadGray(const std::string& path, std::string* error) {
  if (!std::filesystem::is_regular_file(path)) return *error = path + ": no such image file", cv::Mat();
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) *error = path + ": not an image OpenCV can read";
  return img;
}

}  // namespace

int Analyze(const std::vector<std::string>& in) {
  const Args a = Args::Parse(in, {"--camera", "--left", "--right", "--robot", "--out", "--debug"}, {});
  if (!a.error.empty()) return Fail(a.error);
  if (!a.positional.empty()) return Fail("analyze: unexpected argument '" + a.positional[0] + "'");
  if (!a.Has("--camera") || !a.Has("--left")) return Fail("analyze: --camera and --left are required");
  const auto camera = LoadCameraFile(a.Get("--camera"));
  if (!camera) return Fail(camera.error);
  const auto robot = LoadRobotModel(a.Get("--robot", "johnnie"));
  if (!robot) return Fail("--robot: " + robot.error);
  std::string error;
  guidance::Frame f;
  f.steady = true;
  f.camera = camera.value->camera;
  f.X_FC = camera.value->X_FC;
  f.left = ReadGray(a.Get("--left"), &error);
  if (!error.empty()) return Fail(error);
  if (a.Has("--right")) {
    f.right = ReadGray(a.Get("--right"), &error);
    if (!error.empty()) return Fail(error);
  }
  const auto& K = f.camera.intrinsics;
  for (const auto& [name, img] : {std::pair{"--left", &f.left}, std::pair{"--right", &f.right}})
    if (!img->empty() && (img->cols != K.width || img->rows != K.height))
      return Fail(a.Get(name) + ": image is " + std::to_string(img->cols) + "x" + std::to_string(img->rows) +
                  ", the camera file says " + std::to_string(K.width) + "x" + std::to_string(K.height));

  const guidance::Observation obs = guidance::Perceive(f, *robot.value, {});
  const std::string text = ObjectsJson(obs).dump(2) + "\n";
  if (a.Has("--out")) {
    std::ofstream out(a.Get("--out"), std::ios::binary);
    out << text;
    if (!out) return Fail(a.Get("--out") + ": cannot write");
  } else {
    std::fputs(text.c_str(), stdout);
  }
  if (a.Has("--debug")) {
    const std::filesystem::path dir = a.Get("--debug");
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Fail(dir.string() + ": " + ec.message());
    cv::Mat bgr;
    guidance::DrawDebug(bgr, obs, f.left);
    const auto p = dir / "analysis.png";
    if (!cv::imwrite(p.string(), bgr)) return Fail(p.string() + ": cannot write");
    std::fprintf(stderr, "debug image: %s\n", p.string().c_str());
  }
  for (const auto& m : obs.messages) std::fprintf(stderr, "analyze: %s\n", m.c_str());
  return 0;
}

}  // namespace sim::tool
