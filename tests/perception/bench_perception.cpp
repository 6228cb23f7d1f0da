// Speed (Google Benchmark, one core) and accuracy of the perception on rendered 640x480 frames, with
// OpenCV's LSD and ximgproc's FastLineDetector as baselines on the same frames. The accuracy tables
// are printed before the timings.
#include "guidance/perception/perception.h"
#include "guidance/perception/tracker.h"
#include "guidance/perception/view.h"
#include "scenes.h"

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/fast_line_detector.hpp>

#include <algorithm>
#include <cstdio>
#include <random>

using namespace perception_test;
namespace gp = guidance::perception;

namespace {

struct Scene {
  sim::SceneGeometry g;
  Eigen::Isometry3d X;
  guidance::Frame f;
};

const Scene& Frame0() {
  static const Scene s = [] {
    Scene r;
    r.g = EmptyArea();
    Add(r.g, Box(2.0, 0.1, 30, 0.4, 0.5, 0.45));
    r.X = CameraPose(1.7, 35);
    r.f = Render(r.g, r.X, 17);
    return r;
  }();
  return s;
}

struct Seg {
  Eigen::Vector2d a, b;
};

// Mean distance of segment endpoints from the projected true box edges they lie along.
struct EndpointStats {
  double mean = 0, p95 = 0;
  int matched = 0;
};
EndpointStats Endpoints(const std::vector<Seg>& segs, const Scene& s) {
  const gp::View view(s.f.camera.intrinsics, s.X);
  std::vector<double> d;
  int matched = 0;
  for (const auto& sg : segs) {
    if ((sg.b - sg.a).norm() < 20) continue;
    const Eigen::Vector2d sd = (sg.b - sg.a).normalized();
    for (const auto& e : BoxEdges(s.g)) {
      const auto a = view.ProjectF(e[0]), b = view.ProjectF(e[1]);
      if (!a || !b) continue;
      const Eigen::Vector2d dd = (*b - *a).normalized(), n(-dd.y(), dd.x());
      const double da = std::abs(n.dot(sg.a - *a)), db = std::abs(n.dot(sg.b - *a));
      if (da > 3 || db > 3 || gp::SinAngle(dd, sd) > 0.05) continue;
      d.push_back(da);
      d.push_back(db);
      ++matched;
      break;
    }
  }
  EndpointStats st;
  st.matched = matched;
  if (d.empty()) return st;
  for (double v : d) st.mean += v / d.size();
  std::sort(d.begin(), d.end());
  st.p95 = d[static_cast<size_t>(0.95 * (d.size() - 1))];
  return st;
}

std::vector<Seg> Ours(const cv::Mat& img) {
  std::vector<Seg> r;
  for (const auto& s : gp::ExtractLines(img, gp::LineOptions{})) r.push_back({s.a, s.b});
  return r;
}
std::vector<Seg> Lsd(const cv::Mat& img) {
  static cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
  std::vector<cv::Vec4f> lines;
  lsd->detect(img, lines);
  std::vector<Seg> r;
  // LSD gives pixel-corner coordinates offset by half a pixel relative to pixel centres? It uses
  // centres already; taken as they come.
  for (const auto& l : lines) r.push_back({{l[0], l[1]}, {l[2], l[3]}});
  return r;
}
std::vector<Seg> Fld(const cv::Mat& img) {
  static cv::Ptr<cv::ximgproc::FastLineDetector> fld = cv::ximgproc::createFastLineDetector();
  std::vector<cv::Vec4f> lines;
  fld->detect(img, lines);
  std::vector<Seg> r;
  for (const auto& l : lines) r.push_back({{l[0], l[1]}, {l[2], l[3]}});
  return r;
}

// Corner error: the refined corners (ours) against the projected true box corners.
double MedianCornerError(const Scene& s) {
  const gp::Observation obs = gp::Perceive(s.f, Johnnie(), gp::PerceptionOptions{});
  const gp::View view(s.f.camera.intrinsics, s.X);
  std::vector<double> err;
  for (const auto& c : obs.scene.corners) {
    double best = 1e9;
    for (const auto& e : BoxEdges(s.g))
      for (const auto& p : e)
        if (const auto m = view.ProjectF(p)) best = std::min(best, (*m - c.p).norm());
    if (best < 3) err.push_back(best);
  }
  if (err.empty()) return -1;
  std::sort(err.begin(), err.end());
  return err[err.size() / 2];
}

void PrintEndpointTable() {
  const Scene& s = Frame0();
  std::printf("\nEndpoint error against the projected true edges (box at yaw 30, 2 m, default noise):\n");
  std::printf("%-22s %8s %10s %10s\n", "detector", "matched", "mean px", "p95 px");
  const std::pair<const char*, std::vector<Seg>> rows[] = {
      {"ours (split-merge)", Ours(s.f.left)}, {"cv::LSD", Lsd(s.f.left)}, {"ximgproc::FLD", Fld(s.f.left)}};
  for (const auto& [name, segs] : rows) {
    const EndpointStats st = Endpoints(segs, s);
    std::printf("%-22s %8d %10.3f %10.3f\n", name, st.matched, st.mean, st.p95);
  }
  std::printf("ours: median corner error %.3f px\n", MedianCornerError(s));
}

// Random obstacles (boxes, barriers), each seen in 6 steady frames with a slightly wrong measured
// pose (0.05 deg per axis, as the sim's steady phase), analysed and tracked. With stereo false the
// right image is dropped: the same frames analysed from the left image alone (seed 000), against the
// stereo correction of seed 001 section 3.2.
void PrintAccuracyTable(int trials, bool stereo) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> U(0, 1);
  struct Band {
    const char* name;
    double lo, hi;
    std::vector<double> dist_err, size_err;
    int cls_ok = 0, cls_n = 0, missed = 0;
  } bands[] = {{"< 2 m", 0.0, 2.0, {}, {}}, {"2-3 m", 2.0, 3.0, {}, {}}, {"3-4 m", 3.0, 4.0, {}, {}}};
  const auto robot = Johnnie();
  // WALKGUIDE_ACCURACY_LIST=ERR_M: list each trial whose size error exceeds ERR_M or whose class is wrong.
  const char* list_env = std::getenv("WALKGUIDE_ACCURACY_LIST");
  const double list_err = list_env ? std::atof(list_env) : -1.0;
  for (int t = 0; t < trials; ++t) {
    const bool barrier = U(rng) < 0.4;
    const double l = barrier ? 0.03 + 0.06 * U(rng) : 0.2 + 0.5 * U(rng);
    const double w = 0.3 + 0.7 * U(rng);
    const double h = barrier ? 0.03 + 0.06 * U(rng) : 0.15 + 0.35 * U(rng);
    const double yaw = guidance::DegToRad(barrier ? -20 + 40 * U(rng) : -60 + 120 * U(rng));
    const double d = 1.0 + 3.0 * U(rng);
    const double y = -0.3 + 0.6 * U(rng);
    auto g = EmptyArea();
    const int gray = 40 + static_cast<int>(80 * U(rng));
    const auto truth = Box(d + 0.5 * l, y, guidance::RadToDeg(yaw), l, w, h, gray);
    Add(g, truth);
    const double tilt = guidance::RadToDeg(std::atan2(1.7, d + 0.3));
    const auto X = CameraPose(1.7, tilt);
    guidance::Obstacle tobs;
    tobs.pose = {truth.x, truth.y, truth.yaw};
    tobs.length = l, tobs.width = w;
    const double true_d = gp::BaseDistance(tobs);
    const bool over = h <= robot.limits.max_step_over_height && std::min(l, w) <= robot.limits.max_step_over_length;
    gp::Tracker tracker;
    bool started = false;
    for (int k = 0; k < 6; ++k) {
      const Eigen::Isometry3d measured = Perturb(X, guidance::DegToRad(0.05), rng);
      guidance::Frame f = Render(g, X, 7000 + 10 * t + k, 2.0, 0.7, &measured);
      if (!stereo) f.right = cv::Mat();
      const gp::Observation obs = gp::Perceive(f, robot, gp::PerceptionOptions{});
      if (!started) {
        if (obs.obstacles.empty()) continue;
        tracker.Start(0, obs.obstacles);
        started = true;
        continue;
      }
      tracker.Update(f);
      tracker.AddObservation(obs);
    }
    Band* b = nullptr;
    for (auto& bb : bands)
      if (true_d >= bb.lo && true_d < bb.hi) b = &bb;
    if (!b) continue;
    const auto est = started ? tracker.Estimates() : std::vector<guidance::Obstacle>{};
    const guidance::Obstacle* best = nullptr;
    for (const auto& e : est)
      if (!best || (e.pose.p() - tobs.pose.p()).norm() < (best->pose.p() - tobs.pose.p()).norm()) best = &e;
    if (!best || (best->pose.p() - tobs.pose.p()).norm() > 0.5) {
      ++b->missed;
      ++b->cls_n;
      if (list_env) std::printf("trial %d %s at %.2f m: missed\n", t, barrier ? "barrier" : "box", true_d);
      continue;
    }
    b->dist_err.push_back(std::abs(gp::BaseDistance(*best) - true_d));
    const double dyaw = std::abs(guidance::WrapAngle(best->pose.yaw - yaw));
    const bool swapped = dyaw > 0.25 * guidance::kPi && dyaw < 0.75 * guidance::kPi;
    const double el = std::abs((swapped ? best->width : best->length) - l), ew = std::abs((swapped ? best->length : best->width) - w);
    const double err = std::max({el, ew, std::abs(best->height - h)});
    b->size_err.push_back(err);
    ++b->cls_n;
    const bool cls_ok = best->cls == (over ? guidance::ObstacleClass::kStepOver : guidance::ObstacleClass::kGoAround);
    b->cls_ok += cls_ok;
    if (list_env && (err > list_err || !cls_ok))
      std::printf("trial %d %s: %.3f x %.3f x %.3f yaw %.1f at %.2f m gray %d -> %s %.3f x %.3f x %.3f%s, error %.4f m\n", t,
                  barrier ? "barrier" : "box", l, w, h, guidance::RadToDeg(yaw), true_d, gray, guidance::Name(best->cls),
                  swapped ? best->width : best->length, swapped ? best->length : best->width, best->height,
                  best->fully_visible ? "" : " (partly seen)", err);
  }
  auto p95 = [](std::vector<double> v) {
    if (v.empty()) return -1.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(0.95 * (v.size() - 1))];
  };
  std::printf("\nAccuracy after tracking, %s (%d random boxes/barriers, 6 steady frames each, pose noise 0.05 deg):\n",
              stereo ? "stereo" : "left image only", trials);
  std::printf("%-8s %5s %7s %16s %16s %10s\n", "band", "n", "missed", "dist err p95 m", "size err p95 m", "class ok");
  for (const auto& b : bands)
    std::printf("%-8s %5d %7d %16.4f %16.4f %9.1f%%\n", b.name, b.cls_n, b.missed, p95(b.dist_err), p95(b.size_err),
                b.cls_n ? 100.0 * b.cls_ok / b.cls_n : 0.0);
}

void BM_ExtractLines(benchmark::State& st) {
  const cv::Mat& img = Frame0().f.left;
  for (auto _ : st) benchmark::DoNotOptimize(gp::ExtractLines(img, gp::LineOptions{}));
}
BENCHMARK(BM_ExtractLines)->Unit(benchmark::kMillisecond);

void BM_SingleImageAnalysis(benchmark::State& st) {
  guidance::Frame f = Frame0().f;
  f.right = cv::Mat();
  gp::PerceptionOptions o;
  o.keep_debug = false;
  const auto robot = Johnnie();
  for (auto _ : st) benchmark::DoNotOptimize(gp::Perceive(f, robot, o));
}
BENCHMARK(BM_SingleImageAnalysis)->Unit(benchmark::kMillisecond);

void BM_StereoAnalysis(benchmark::State& st) {
  const guidance::Frame& f = Frame0().f;
  gp::PerceptionOptions o;
  o.keep_debug = false;
  const auto robot = Johnnie();
  for (auto _ : st) benchmark::DoNotOptimize(gp::Perceive(f, robot, o));
}
BENCHMARK(BM_StereoAnalysis)->Unit(benchmark::kMillisecond);

void BM_TrackerUpdate(benchmark::State& st) {
  const guidance::Frame& f = Frame0().f;
  const auto obs = gp::Perceive(f, Johnnie(), gp::PerceptionOptions{});
  gp::Tracker tracker;
  tracker.Start(f.step, obs.obstacles);
  for (auto _ : st) benchmark::DoNotOptimize(tracker.Update(f));
}
BENCHMARK(BM_TrackerUpdate)->Unit(benchmark::kMillisecond);

void BM_LSD(benchmark::State& st) {
  const cv::Mat& img = Frame0().f.left;
  for (auto _ : st) benchmark::DoNotOptimize(Lsd(img));
}
BENCHMARK(BM_LSD)->Unit(benchmark::kMillisecond);

void BM_FLD(benchmark::State& st) {
  const cv::Mat& img = Frame0().f.left;
  for (auto _ : st) benchmark::DoNotOptimize(Fld(img));
}
BENCHMARK(BM_FLD)->Unit(benchmark::kMillisecond);

// Random staircases as the scenario generator makes them (2-4 steps, treads 0.3-0.4 m and a top tread
// 0.7-0.9 m deep, rises 4-12 cm, 0.9-1.4 m wide, gray 40-120), 1-4 m ahead, turned up to 10 degrees,
// seen in one frame with the camera tilted from looking at the first riser to 12 degrees lower (its
// top then often cut by the image's edge). Read whole: the class, every step and its rise within 1 cm;
// read partly: a staircase flagged partly seen with its first steps right; misread: anything else
// (a go-around box in front of the stairs keeps the robot off them). Unsafe: a staircase reported whole
// with fewer steps than it has, or a tread deeper than its own (a foot set behind it meets a riser).
// wide: turned up to 30 degrees, up to 1.6 m aside, the head panned part of the way toward it.
void PrintStairsTable(int trials, bool wide) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> U(0, 1);
  struct Band {
    const char* name;
    double lo, hi;
    int n = 0, whole = 0, partly = 0, misread = 0, unsafe = 0;
    std::vector<double> dist_err;
  } bands[] = {{"< 2 m", 0.0, 2.0}, {"2-3 m", 2.0, 3.0}, {"3-4 m", 3.0, 4.0}};
  const auto robot = Johnnie();
  // WALKGUIDE_STAIRS_LIST=1: list each misread view (truth, what was read instead).
  const bool list = std::getenv("WALKGUIDE_STAIRS_LIST") != nullptr;
  for (int t = 0; t < trials; ++t) {
    std::vector<guidance::StairStep> steps(2 + static_cast<int>(3 * U(rng)));  // 2 to 4
    for (size_t k = 0; k < steps.size(); ++k)
      steps[k] = {k + 1 == steps.size() ? 0.7 + 0.2 * U(rng) : 0.3 + 0.1 * U(rng), 0.04 + 0.08 * U(rng)};
    const double d = 1.0 + 3.0 * U(rng), y = wide ? -1.6 + 3.2 * U(rng) : -0.3 + 0.6 * U(rng),
                 yaw = wide ? -30 + 60 * U(rng) : -10 + 20 * U(rng);
    const double width = 0.9 + 0.5 * U(rng);
    auto g = EmptyArea();
    const int gray = 40 + static_cast<int>(80 * U(rng));
    Add(g, Stairs(d, y, yaw, width, steps, gray));
    guidance::Obstacle truth;  // the footprint, for the distance to its nearest point
    for (const auto& st : steps) truth.length += st.depth;
    truth.width = width;
    const double c = std::cos(guidance::DegToRad(yaw)), sn = std::sin(guidance::DegToRad(yaw));
    truth.pose = {d + 0.5 * truth.length * c, y + 0.5 * truth.length * sn, guidance::DegToRad(yaw)};
    const double true_d = gp::BaseDistance(truth);
    const double tilt = guidance::RadToDeg(std::atan2(1.7, d)) + 12 * U(rng);
    const double pan = wide ? guidance::RadToDeg(std::atan2(y, d)) * (0.5 + 0.5 * U(rng)) : 0.0;
    const gp::Observation obs = gp::Perceive(Render(g, CameraPose(1.7, tilt, pan), 9000 + t), robot, gp::PerceptionOptions{});
    Band* b = nullptr;
    for (auto& bb : bands)
      if (true_d >= bb.lo && true_d < bb.hi) b = &bb;
    if (!b) continue;
    ++b->n;
    const guidance::Obstacle* best = nullptr;
    for (const auto& o : obs.obstacles)
      if (!best || gp::BaseDistance(o) < gp::BaseDistance(*best)) best = &o;
    const bool stairs = best && best->cls == guidance::ObstacleClass::kStairs && !best->steps.empty();
    auto rises_ok = [&](size_t n) {
      for (size_t k = 0; k < n; ++k)
        if (std::abs(best->steps[k].rise - steps[k].rise) > 0.01) return false;
      return true;
    };
    if (stairs && best->fully_visible && best->steps.size() == steps.size() && rises_ok(steps.size())) {
      ++b->whole;
    } else if (stairs && !best->fully_visible && best->steps.size() <= steps.size() && rises_ok(best->steps.size())) {
      ++b->partly;
    } else {
      ++b->misread;
      if (list) {
        std::printf("stairs trial %d at %.2f m (Stairs(%.4f, %.4f, %.2f, %.4f, {", t, true_d, d, y, yaw, width);
        for (const auto& st : steps) std::printf("{%.4f, %.4f}", st.depth, st.rise);
        std::printf("}, %d), tilt %.3f, seed %d)", gray, tilt, 9000 + t);
        if (!best) std::printf(": nothing\n");
        else {
          std::printf(": %s at %.2f m, %.2fx%.2fx%.2f, %s, rises", guidance::Name(best->cls), gp::BaseDistance(*best),
                      best->length, best->width, best->height, best->fully_visible ? "whole" : "partly");
          for (const auto& st : best->steps) std::printf(" %.3f", st.rise);
          std::printf(" (%zu obstacles)\n", obs.obstacles.size());
        }
      }
    }
    if (stairs) b->dist_err.push_back(std::abs(gp::BaseDistance(*best) - true_d));
    for (const auto& o : obs.obstacles) {
      if (o.cls != guidance::ObstacleClass::kStairs || !o.fully_visible) continue;
      bool unsafe = o.steps.size() < steps.size();  // steps missing, or a tread deeper than its own
      for (size_t k = 0; k < o.steps.size() && k < steps.size(); ++k) unsafe = unsafe || o.steps[k].depth > steps[k].depth + 0.05;
      if (unsafe) ++b->unsafe;
    }
  }
  std::printf("\nStaircases, one frame each (%d random%s, the camera tilted down to 12 deg past the first riser):\n", trials,
              wide ? ", turned up to 30 deg, up to 1.6 m aside, the head panned toward them" : "");
  std::printf("%-8s %5s %7s %7s %8s %7s %16s\n", "band", "n", "whole", "partly", "misread", "unsafe", "dist err p95 m");
  for (auto& b : bands) {
    std::sort(b.dist_err.begin(), b.dist_err.end());
    const double p95 = b.dist_err.empty() ? -1.0 : b.dist_err[static_cast<size_t>(0.95 * (b.dist_err.size() - 1))];
    std::printf("%-8s %5d %7d %7d %8d %7d %16.4f\n", b.name, b.n, b.whole, b.partly, b.misread, b.unsafe, p95);
  }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core, as the guidance cycle runs
  benchmark::Initialize(&argc, argv);
  PrintEndpointTable();
  int trials = 90;
  if (const char* e = std::getenv("WALKGUIDE_ACCURACY_TRIALS")) trials = std::atoi(e);
  PrintAccuracyTable(trials, true);
  PrintAccuracyTable(trials, false);
  PrintStairsTable(3 * trials, false);
  PrintStairsTable(3 * trials, true);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
