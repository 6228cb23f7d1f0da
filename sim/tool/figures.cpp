// guidance-sim figures: the seeds' figures from batch results (walk-result/1 JSONL):
//   fig6_distance.png / fig6_size.png  estimation error against true distance (seed 001 Fig. 6)
//   fig8_foot_error.png                histogram of the foot positioning error (seed 000 Fig. 8)
// and a table of the numbers by distance band on stdout (markdown).
#include "sim/tool/args.h"
#include "sim/tool/verbs.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace sim::tool {

namespace {

struct Point {
  double x, y;
};

// A plain scatter or bar plot with labelled axes, drawn with OpenCV.
class Plot {
 public:
  Plot(double x0, double x1, double y0, double y1, const std::string& title, const std::string& xl, const std::string& yl)
      : x0_(x0), x1_(x1), y0_(y0), y1_(y1), img_(480, 720, CV_8UC3, cv::Scalar(255, 255, 255)) {
    cv::rectangle(img_, {kL, kT}, {W() - kR, H() - kB}, cv::Scalar(0, 0, 0), 1);
    cv::putText(img_, title, {kL, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img_, xl, {W() / 2 - 80, H() - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img_, yl, {8, kT - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (int i = 0; i <= 5; ++i) {
      const double xv = x0 + (x1 - x0) * i / 5, yv = y0 + (y1 - y0) * i / 5;
      char b[32];
      std::snprintf(b, sizeof b, "%.3g", xv);
      cv::putText(img_, b, {X(xv) - 12, H() - kB + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      std::snprintf(b, sizeof b, "%.3g", yv);
      cv::putText(img_, b, {6, Y(yv) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::line(img_, {kL, Y(yv)}, {W() - kR, Y(yv)}, cv::Scalar(225, 225, 225), 1);
    }
    if (y0 < 0 && y1 > 0) cv::line(img_, {kL, Y(0)}, {W() - kR, Y(0)}, cv::Scalar(120, 120, 120), 1);
  }
  void Dots(const std::vector<Point>& pts, const cv::Scalar& c) {
    for (const auto& p : pts) cv::circle(img_, {X(p.x), Y(std::clamp(p.y, y0_, y1_))}, 2, c, cv::FILLED, cv::LINE_AA);
  }
  void Bar(double xa, double xb, double h, const cv::Scalar& c) {
    cv::rectangle(img_, {X(xa) + 1, Y(h)}, {X(xb) - 1, Y(0)}, c, cv::FILLED);
  }
  void HLine(double y, const cv::Scalar& c) { cv::line(img_, {kL, Y(y)}, {W() - kR, Y(y)}, c, 1, cv::LINE_AA); }
  void VLine(double x, const cv::Scalar& c) { cv::line(img_, {X(x), kT}, {X(x), H() - kB}, c, 1, cv::LINE_AA); }
  void Legend(int row, const std::string& text, const cv::Scalar& c) {
    cv::circle(img_, {W() - kR - 200, kT + 16 + 18 * row}, 4, c, cv::FILLED);
    cv::putText(img_, text, {W() - kR - 190, kT + 21 + 18 * row}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  bool Write(const std::filesystem::path& p) const { return cv::imwrite(p.string(), img_); }

 private:
  static constexpr int kL = 60, kR = 20, kT = 45, kB = 45;
  int W() const { return img_.cols; }
  int H() const { return img_.rows; }
  int X(double x) const { return kL + static_cast<int>(std::lround((x - x0_) / (x1_ - x0_) * (W() - kL - kR))); }
  int Y(double y) const { return H() - kB - static_cast<int>(std::lround((y - y0_) / (y1_ - y0_) * (H() - kT - kB))); }
  double x0_, x1_, y0_, y1_;
  cv::Mat img_;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int Figures(const std::vector<std::string>& in) {
  const Args a = Args::Parse(in, {"--out"}, {});
  if (!a.error.empty()) return Fail(a.error);
  if (a.positional.empty()) return Fail("figures: expects RESULTS.jsonl files");
  const std::filesystem::path out = a.Get("--out", ".");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return Fail(out.string() + ": " + ec.message());

  std::vector<Point> dist_err, size_err;
  std::vector<double> foot_err;
  long runs = 0;
  for (const auto& f : a.positional) {
    std::ifstream file(f);
    if (!file) return Fail(f + ": cannot read");
    long line_no = 0;
    for (std::string line; std::getline(file, line);) {
      ++line_no;
      if (line.empty()) continue;
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.is_object() || j.value("schema", "") != "walk-result/1")
        return Fail(f + ":" + std::to_string(line_no) + ": not a walk-result/1 line");
      ++runs;
      for (const auto& e : j["estimates"]) {
        if (e["obstacle"].get<std::string>().empty() || e["class"] == "stairs") continue;
        const double td = e["true_distance"];
        dist_err.push_back({td, e["distance"].get<double>() - td});
        // Size: the dimension that decides stepping over (seed 001 Fig. 6 shows width and height).
        size_err.push_back({td, e["size"]["height"].get<double>() - e["true_size"]["height"].get<double>()});
      }
      for (const auto& ap : j["approach"]) foot_err.push_back(ap["foot_error"]);
    }
  }
  const cv::Scalar blue(200, 90, 30), red(40, 40, 220);
  Plot d(0, 5, -0.10, 0.10, "Distance estimation error (seed 001 Fig. 6, left)", "true distance [m]",
         "estimated - true [m]");
  d.Dots(dist_err, blue);
  d.HLine(0.05, red), d.HLine(-0.05, red);
  d.Legend(0, "+-5 cm: seed 001 below 2 m", red);
  Plot s(0, 5, -0.05, 0.05, "Height estimation error (seed 001 Fig. 6, right)", "true distance [m]", "estimated - true [m]");
  s.Dots(size_err, blue);
  s.HLine(0.02, red), s.HLine(-0.02, red);
  s.Legend(0, "+-2 cm: seed 001 below 2 m", red);
  Plot h(-0.04, 0.04, 0, std::max<double>(1, foot_err.size() / 3.0), "Foot positioning error before barrier and stairs (seed 000 Fig. 8)",
         "foot error [m]", "runs");
  const int bins = 16;
  std::vector<int> count(bins, 0);
  for (double e : foot_err) count[std::clamp(static_cast<int>((e + 0.04) / 0.08 * bins), 0, bins - 1)]++;
  for (int b = 0; b < bins; ++b) h.Bar(-0.04 + 0.08 * b / bins, -0.04 + 0.08 * (b + 1) / bins, count[b], blue);
  h.VLine(-0.03, red), h.VLine(0.03, red);
  h.Legend(0, "+-30 mm: seed 000 bounds", red);
  for (const auto& [plot, name] : {std::pair{&d, "fig6_distance.png"}, std::pair{&s, "fig6_size.png"}, std::pair{&h, "fig8_foot_error.png"}})
    if (!plot->Write(out / name)) return Fail((out / name).string() + ": cannot write");

  std::printf("%ld runs, %zu obstacle estimates, %zu approaches\n\n", runs, dist_err.size(), foot_err.size());
  std::printf("| true distance | estimates | 95%% abs distance error | 95%% abs height error |\n|---|---|---|---|\n");
  for (const auto& [lo, hi] : {std::pair{0.0, 1.0}, std::pair{1.0, 2.0}, std::pair{2.0, 3.0}, std::pair{3.0, 4.0}}) {
    std::vector<double> de, se;
    for (size_t i = 0; i < dist_err.size(); ++i)
      if (dist_err[i].x >= lo && dist_err[i].x < hi) de.push_back(std::abs(dist_err[i].y)), se.push_back(std::abs(size_err[i].y));
    std::printf("| %.0f-%.0f m | %zu | %.4f m | %.4f m |\n", lo, hi, de.size(), Quantile(de, 0.95), Quantile(se, 0.95));
  }
  std::vector<double> abs_foot;
  for (double e : foot_err) abs_foot.push_back(std::abs(e));
  std::printf("\nfoot positioning error: max |e| = %.4f m, 95%% |e| = %.4f m over %zu approaches\n",
              abs_foot.empty() ? 0.0 : *std::max_element(abs_foot.begin(), abs_foot.end()), Quantile(abs_foot, 0.95),
              abs_foot.size());
  return 0;
}

}  // namespace sim::tool
