#include "guidance/planning/guide_field.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace guidance {
namespace {

// Within `clearance` of a polygon's boundary, or on its wrong side: inside an obstacle, outside the area.
bool InBand(const Eigen::Vector2d& p, const Polygon2& poly, double clearance, bool keep_inside) {
  return PointInPolygon(poly, p) != keep_inside || DistanceToBoundary(poly, p) < clearance;
}

}  // namespace

GuideField::GuideField(const std::vector<Polygon2>& blocks, const Polygon2& area, const Eigen::Vector2d& target,
                       const std::vector<Eigen::Vector2d>& cover, const GuideFieldOptions& o)
    : target_(target) {
  Eigen::Vector2d lo = target, hi = target;
  auto hold = [&](const Eigen::Vector2d& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
  for (const auto& p : cover) hold(p);
  if (area.size() >= 3) {
    for (const auto& p : area) hold(p);
  } else {
    for (const auto& b : blocks)
      for (const auto& p : b) hold(p);
  }
  lo.array() -= o.margin, hi.array() += o.margin;
  const Eigen::Vector2d span = hi - lo;
  cell_ = std::max(o.cell, std::sqrt(span.x() * span.y() / std::max(1, o.max_cells)));
  nx_ = std::max(2, static_cast<int>(std::ceil(span.x() / cell_)) + 1);
  ny_ = std::max(2, static_cast<int>(std::ceil(span.y() / cell_)) + 1);
  origin_ = lo;

  const size_t n = static_cast<size_t>(nx_) * static_cast<size_t>(ny_);
  std::vector<double> factor(n, 1.0);
  auto centre = [&](int ix, int iy) { return Eigen::Vector2d(origin_ + cell_ * Eigen::Vector2d(ix, iy)); };
  if (area.size() >= 3)
    for (int iy = 0; iy < ny_; ++iy)
      for (int ix = 0; ix < nx_; ++ix)
        if (InBand(centre(ix, iy), area, o.clearance, true))
          factor[Index(ix, iy)] = o.inside_factor;
  for (const Polygon2& b : blocks) {  // only the cells near the block's bounds
    Eigen::Vector2d blo = b.front(), bhi = b.front();
    for (const auto& v : b) blo = blo.cwiseMin(v), bhi = bhi.cwiseMax(v);
    const Eigen::Vector2d g0 = (blo - origin_).array() / cell_ - o.clearance / cell_;
    const Eigen::Vector2d g1 = (bhi - origin_).array() / cell_ + o.clearance / cell_;
    for (int iy = std::max(0, static_cast<int>(std::floor(g0.y()))); iy <= std::min(ny_ - 1, static_cast<int>(std::ceil(g1.y()))); ++iy)
      for (int ix = std::max(0, static_cast<int>(std::floor(g0.x()))); ix <= std::min(nx_ - 1, static_cast<int>(std::ceil(g1.x()))); ++ix)
        if (InBand(centre(ix, iy), b, o.clearance, false))
          factor[Index(ix, iy)] = o.inside_factor;
  }

  // Fast marching (the eikonal equation |grad T| = factor, first order): unlike a graph's shortest
  // paths, whose directions snap to the neighbour moves, its slope points along the true path.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  value_.assign(n, kInf);
  std::vector<char> done(n, 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  // Seeds: the cells within a few steps of the target (the grid holds it), at their straight distance.
  const Eigen::Vector2d t = (target - origin_) / cell_;
  const int reach = 3;
  for (int iy = std::max(0, static_cast<int>(std::floor(t.y())) - reach + 1);
       iy <= std::min(ny_ - 1, static_cast<int>(std::floor(t.y())) + reach); ++iy)
    for (int ix = std::max(0, static_cast<int>(std::floor(t.x())) - reach + 1);
         ix <= std::min(nx_ - 1, static_cast<int>(std::floor(t.x())) + reach); ++ix) {
      const size_t i = Index(ix, iy);
      value_[i] = (origin_ + cell_ * Eigen::Vector2d(ix, iy) - target).norm() * factor[i];
      open.emplace(value_[i], static_cast<int>(i));
    }
  auto known = [&](int ix, int iy) {
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return kInf;
    const size_t i = Index(ix, iy);
    return done[i] ? value_[i] : kInf;
  };
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (done[static_cast<size_t>(i)] || d > value_[static_cast<size_t>(i)]) continue;
    done[static_cast<size_t>(i)] = 1;
    const int ix = i % nx_, iy = i / nx_;
    static constexpr int kNext[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& m : kNext) {
      const int jx = ix + m[0], jy = iy + m[1];
      if (jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
      const size_t j = Index(jx, jy);
      if (done[j]) continue;
      const double a = std::min(known(jx - 1, jy), known(jx + 1, jy));
      const double b = std::min(known(jx, jy - 1), known(jx, jy + 1));
      const double fh = factor[j] * cell_;
      double v;
      if (std::isfinite(a) && std::isfinite(b) && std::abs(a - b) < fh)
        v = 0.5 * (a + b + std::sqrt(2 * fh * fh - (a - b) * (a - b)));
      else
        v = std::min(a, b) + fh;
      if (v < value_[j]) value_[j] = v, open.emplace(v, static_cast<int>(j));
    }
  }
}

double GuideField::Interpolate(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_) / cell_;
  const int ix = std::clamp(static_cast<int>(std::floor(q.x())), 0, nx_ - 2);
  const int iy = std::clamp(static_cast<int>(std::floor(q.y())), 0, ny_ - 2);
  const double fx = std::clamp(q.x() - ix, 0.0, 1.0), fy = std::clamp(q.y() - iy, 0.0, 1.0);
  return (1 - fy) * ((1 - fx) * At(ix, iy) + fx * At(ix + 1, iy)) + fy * ((1 - fx) * At(ix, iy + 1) + fx * At(ix + 1, iy + 1));
}

double GuideField::Distance(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d hi = origin_ + cell_ * Eigen::Vector2d(nx_ - 1, ny_ - 1);
  const Eigen::Vector2d inside = p.cwiseMax(origin_).cwiseMin(hi);
  return Interpolate(inside) + (p - inside).norm();
}

Eigen::Vector2d GuideField::Direction(const Eigen::Vector2d& p) const {
  // Upwind differences one cell wide, per axis toward the lower side: on the ridge in front of an
  // obstacle, where both ways round are as long, a central slope would point straight at it.
  const double c = Distance(p);
  auto descent = [&](const Eigen::Vector2d& step) {  // how far the field falls that way (signed)
    const double minus = Distance(p - step), plus = Distance(p + step);
    if (std::min(minus, plus) >= c) return 0.0;
    return minus < plus ? minus - c : c - plus;
  };
  const Eigen::Vector2d v(descent({cell_, 0.0}), descent({0.0, cell_}));
  const double n = v.norm();
  if (n > 1e-9) return v / n;
  const Eigen::Vector2d to = target_ - p;
  return to.norm() > 1e-9 ? Eigen::Vector2d(to.normalized()) : Eigen::Vector2d(1.0, 0.0);
}

}  // namespace guidance
