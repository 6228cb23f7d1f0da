// Renders the standard perception test scenes, runs Perceive and writes <dir>/<name>.png debug
// images with every stage drawn, and prints the obstacles found next to the truth. Usage: DIR [SEED].
#include "guidance/perception/perception.h"
#include "scenes.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

using namespace perception_test;
namespace gp = guidance::perception;

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : ".";
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 7;  // the renderer's noise
  struct Case {
    const char* name;
    sim::SimObstacle o;
    double h, tilt;
  };
  const Case cases[] = {
      {"box_yaw0", Box(2.0, 0.0, 0, 0.4, 0.5, 0.45), 1.7, 35},
      {"box_yaw30", Box(2.0, 0.1, 30, 0.4, 0.5, 0.45), 1.7, 35},
      {"box_yaw60", Box(2.2, -0.1, 60, 0.4, 0.5, 0.45), 1.7, 35},
      {"barrier", Box(1.6, 0.0, 0, 0.04, 0.8, 0.08, 60), 1.7, 40},
      {"stairs", Stairs(1.8, 0.0, 0, 1.0, {{0.3, 0.06}, {0.3, 0.06}, {0.6, 0.06}}), 1.7, 35},
      {"cylinder", Cylinder(2.0, 0.2, 0.2, 0.5), 1.7, 35},
      {"bart_box", Box(1.5, 0.0, 10, 0.4, 0.5, 0.45), 1.0, 30},
      {"box_top_from_above", Box(1.0, 0.05, 0, 0.4, 0.5, 0.45), 1.7, 35},
      {"box_foot_hidden", Box(1.2, 0.05, 0, 0.4, 0.5, 0.45), 1.7, 35},
  };
  const auto robot = Johnnie();
  for (const auto& c : cases) {
    auto g = EmptyArea();
    Add(g, c.o);
    const auto X = CameraPose(c.h, c.tilt);
    const guidance::Frame f = Render(g, X, seed);
    gp::PerceptionOptions opt;
    const gp::Observation obs = gp::Perceive(f, robot, opt);
    cv::Mat img;
    gp::DrawDebug(img, obs, f.left);
    cv::imwrite(dir + "/" + c.name + ".png", img);
    cv::imwrite(dir + "/" + c.name + "_raw.png", f.left);
    if (std::getenv("WG_DEBUG_LINES")) {
      const auto cs = gp::ExtractContours(f.left, opt.lines);
      for (const auto& ct : cs) std::printf("contour %zu pts (%.1f,%.1f)..(%.1f,%.1f)\n", ct.points.size(), ct.points.front().x(), ct.points.front().y(), ct.points.back().x(), ct.points.back().y());
      for (const auto& sg : gp::SegmentContours(cs, opt.lines)) std::printf("seg (%.2f,%.2f)-(%.2f,%.2f) n %.0f rms %.3f\n", sg.a.x(), sg.a.y(), sg.b.x(), sg.b.y(), sg.moments.n, sg.rms);
    }
    {
      cv::Mat dx, dy, e;
      cv::Sobel(f.left, dx, CV_16S, 1, 0, 3);
      cv::Sobel(f.left, dy, CV_16S, 0, 1, 3);
      cv::Canny(dx, dy, e, opt.lines.canny_low, opt.lines.canny_high, true);
      cv::Mat crop, both;
      cv::Mat g3 = f.left(cv::Rect(0, 0, 160, 160)).clone();
      cv::Mat e3 = e(cv::Rect(0, 0, 160, 160)).clone();
      cv::hconcat(g3, e3, both);
      cv::resize(both, crop, cv::Size(), 3, 3, cv::INTER_NEAREST);
      cv::imwrite(dir + "/" + c.name + "_edges.png", crop);
    }
    std::printf("%s: %zu segs, E %zu, objects %zu, boundary chains %zu, blur %.2f, %.2f ms (lines %.2f scene %.2f cls %.2f st %.2f)\n",
                c.name, obs.scene.segments.size(), obs.scene.set_e.size(), obs.scene.objects.size(),
                obs.scene.boundary_chains.size(), obs.blur_sigma_px, obs.timing.total_ms, obs.timing.lines_ms,
                obs.timing.scene_ms, obs.timing.classify_ms, obs.timing.stereo_ms);
    for (const auto& m : obs.messages) std::printf("  flag: %s\n", m.c_str());
    for (size_t k = 0; k < obs.obstacles.size(); ++k) {
      const auto& o = obs.obstacles[k];
      std::printf("  %s at (%.3f, %.3f) yaw %.1f  %.3f x %.3f x %.3f  dist %.3f vis %d steps %zu [%s]", guidance::Name(o.cls),
                  o.pose.x, o.pose.y, guidance::RadToDeg(o.pose.yaw), o.length, o.width, o.height, gp::BaseDistance(o),
                  o.fully_visible, o.steps.size(), obs.models[k].note.c_str());
      if (k < obs.stereo.size()) std::printf(" s0 %.4f +- %.4f (%zu pts)", obs.stereo[k].s0, obs.stereo[k].sigma_s0, obs.stereo[k].points.size());
      std::printf("\n");
      for (const auto& s : o.steps) std::printf("     step depth %.3f rise %.3f\n", s.depth, s.rise);
    }
    std::printf("  truth: x %.3f y %.3f yaw %.1f l %.3f w %.3f h %.3f\n", c.o.x, c.o.y, guidance::RadToDeg(c.o.yaw), c.o.length,
                c.o.width, c.o.height);
  }
  return 0;
}
