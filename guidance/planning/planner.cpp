#include "guidance/planning/planner.h"

#include "guidance/planning/primitives.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <unordered_map>

namespace guidance {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------------------------------
// Search state: where both feet stand, which one stands, the last step length (for the graph's edges).
struct State {
  Foothold stance, swing;
  Foot stance_foot = Foot::kLeft;
  double last_length = 0.0;
  int depth = 0;
  int target = 0;  // goal search: index of the next target (waypoints, then goal)
};

struct Key {
  long long v[9];
  bool operator==(const Key& o) const { return std::equal(std::begin(v), std::end(v), std::begin(o.v)); }
};
struct KeyHash {
  size_t operator()(const Key& k) const {
    size_t h = 1469598103934665603ull;
    for (long long x : k.v) h = (h ^ static_cast<size_t>(x)) * 1099511628211ull;
    return h;
  }
};

long long Q(double v, double q) { return std::llround(v / q); }

struct EdgeKey {
  long long v[8];
  bool operator==(const EdgeKey& o) const { return std::equal(std::begin(v), std::end(v), std::begin(o.v)); }
};
struct EdgeKeyHash {
  size_t operator()(const EdgeKey& k) const {
    size_t h = 1469598103934665603ull;
    for (long long x : k.v) h = (h ^ static_cast<size_t>(x)) * 1099511628211ull;
    return h;
  }
};

// Applies primitives and checks them, with memoised results (off for the exhaustive reference).
class Expander {
 public:
  Expander(const RobotModel& robot, const StepChecker& checker, const PlannerOptions& options, bool cache)
      : robot_(robot), checker_(checker), options_(options), cache_(cache) {}

  // The foothold a primitive puts the swing foot on (before any check).
  Pose2 Target(const State& s, const Primitive& p) const {
    const double side = Other(s.stance_foot) == Foot::kLeft ? 1.0 : -1.0;
    return s.stance.pose.Compose({p.length, side * (robot_.stance_width + p.lateral), p.turn});
  }

  struct Edge {
    bool ok = false;
    State child;
    double apex_z = 0.0;
    Refusal refusal;
  };

  Edge Apply(const State& s, int prim_index) {
    const Primitive& p = robot_.primitives[static_cast<size_t>(prim_index)];
    Edge e;
    const Pose2 target = Target(s, p);
    const StanceResult st = Stance(target);
    if (!st.ok) {
      e.refusal = st.refusal;
      e.refusal.primitive = p.name;
      return e;
    }
    const SwingResult sw = Swing(s.swing, st.foothold, p.clearance);
    if (!sw.ok) {
      e.refusal = sw.refusal;
      e.refusal.primitive = p.name;
      return e;
    }
    e.ok = true;
    e.apex_z = sw.apex_z;
    e.child = s;
    e.child.stance = st.foothold;
    e.child.swing = s.stance;
    e.child.stance_foot = Other(s.stance_foot);
    e.child.last_length = p.length;
    e.child.depth = s.depth + 1;
    return e;
  }

  long checks() const { return checks_; }

 private:
  StanceResult Stance(const Pose2& pose) {
    if (!cache_) return ++checks_, checker_.CheckStance(pose);
    const double q = options_.key_quantum;
    const EdgeKey k{{Q(pose.x, q), Q(pose.y, q), Q(pose.yaw, q), 0, 0, 0, 0, 0}};
    auto it = stance_cache_.find(k);
    if (it != stance_cache_.end()) return it->second;
    ++checks_;
    return stance_cache_.emplace(k, checker_.CheckStance(pose)).first->second;
  }
  SwingResult Swing(const Foothold& a, const Foothold& b, double c) {
    if (!cache_) return ++checks_, checker_.CheckSwing(a, b, c);
    const double q = options_.key_quantum;
    const EdgeKey k{{Q(a.pose.x, q), Q(a.pose.y, q), Q(a.pose.yaw, q), Q(a.z, q), Q(b.pose.x, q), Q(b.pose.y, q),
                     Q(b.pose.yaw, q), Q(c, q) * 7919 + Q(b.z, q)}};
    auto it = swing_cache_.find(k);
    if (it != swing_cache_.end()) return it->second;
    ++checks_;
    return swing_cache_.emplace(k, checker_.CheckSwing(a, b, c)).first->second;
  }

  const RobotModel& robot_;
  const StepChecker& checker_;
  const PlannerOptions& options_;
  bool cache_;
  long checks_ = 0;
  std::unordered_map<EdgeKey, StanceResult, EdgeKeyHash> stance_cache_;
  std::unordered_map<EdgeKey, SwingResult, EdgeKeyHash> swing_cache_;
};

// Keeps the refusal met furthest along, preferring one that names an obstacle.
struct RefusalKeeper {
  Refusal best;
  double best_progress = -kInf;
  void Offer(const Refusal& r, double progress) {
    const bool named = r.obstacle_id >= 0, best_named = best.obstacle_id >= 0;
    if (best.kind == RefusalKind::kNone || (named && !best_named) ||
        (named == best_named && progress > best_progress)) {
      best = r;
      best_progress = progress;
    }
  }
};

bool FiniteObstacle(const Obstacle& o) {
  bool ok = std::isfinite(o.pose.x) && std::isfinite(o.pose.y) && std::isfinite(o.pose.yaw) && std::isfinite(o.z) &&
            std::isfinite(o.length) && std::isfinite(o.width) && std::isfinite(o.height) &&
            std::isfinite(o.sigma_pos) && std::isfinite(o.sigma_size) && std::isfinite(o.sigma_yaw);
  for (const auto& s : o.steps) ok = ok && std::isfinite(s.depth) && std::isfinite(s.rise);
  return ok;
}

// ---------------------------------------------------------------------------------------------------------
// Common set-up of one call.
struct Problem {
  const RobotModel& robot;
  const PlannerOptions& options;
  RobotModel straight_robot;     // straight walking: only the primitives without side step or turn
  const RobotModel* active = nullptr;
  std::unique_ptr<StepChecker> checker;
  PrimitiveGraph graph;
  State root;
  bool goal_search = false;
  std::vector<Eigen::Vector2d> targets;

  Problem(const PlanRequest& req, const RobotModel& r, const PlannerOptions& o) : robot(r), options(o) {
    goal_search = !r.straight_only && (req.goal.has_value() || !req.waypoints.empty());
    if (goal_search) {
      active = &robot;
    } else {
      straight_robot = robot;
      straight_robot.primitives.clear();
      for (const Primitive& p : robot.primitives)
        if (p.lateral == 0.0 && p.turn == 0.0) straight_robot.primitives.push_back(p);
      active = &straight_robot;
    }
    checker = std::make_unique<StepChecker>(req.obstacles, req.area_F, *active, o.check);
    graph = BuildPrimitiveGraph(*active, {req.previous_step_length});
    root.stance = checker->SurfaceAt(Pose2{});
    root.stance.z = 0.0;  // S_F's origin is on the stance sole
    root.stance_foot = req.stance;
    root.last_length = req.previous_step_length;
    const double side = Other(req.stance) == Foot::kLeft ? 1.0 : -1.0;
    const Pose2 swing = req.swing_pose.value_or(Pose2{-req.previous_step_length, side * robot.stance_width, 0.0});
    root.swing = checker->SurfaceAt(swing);
    if (req.swing_z) root.swing.z = *req.swing_z;
    targets = req.waypoints;
    if (req.goal) targets.push_back(*req.goal);
  }
};

double Midpoint2Target(const State& s, const Eigen::Vector2d& t) {
  return (0.5 * (s.stance.pose.p() + s.swing.pose.p()) - t).norm();
}

// Advances the target index past every target the feet's midpoint has reached.
int AdvanceTargets(const State& s, int target, const std::vector<Eigen::Vector2d>& targets, double tol) {
  while (target < static_cast<int>(targets.size()) && Midpoint2Target(s, targets[static_cast<size_t>(target)]) <= tol)
    ++target;
  return target;
}

PlannedStep MakeStep(const State& parent, const State& child, const Primitive& p, int index, double apex_z) {
  PlannedStep st;
  st.foot = Other(parent.stance_foot);
  st.pose = child.stance.pose;
  st.z = child.stance.z;
  st.primitive = p.name;
  st.primitive_index = index;
  st.clearance = p.clearance;
  st.apex_z = apex_z;
  st.surface = child.stance.surface;
  return st;
}

// ---------------------------------------------------------------------------------------------------------
// Straight walking (seed 001 section 4): the next obstacle in the lane, its pass line, and eq. (5).
struct Lane {
  bool has_obstacle = false;
  int obstacle_id = -1;
  double x_near = kInf;  // m, nearest point of the enlarged footprint (S_F x)
  double x_pass = -kInf; // m, every foot's heel beyond this has passed it (far edge + eps2 + k sigma)
};

double HeelX(const Foothold& f, const FootGeometry& foot) {
  const Polygon2 c = RectangleCorners(f.pose.p(), f.pose.yaw, foot.length, foot.width);
  double x = kInf;
  for (const auto& v : c) x = std::min(x, v.x());
  return x;
}

Lane NextObstacle(const Problem& pb) {
  Lane lane;
  const RobotModel& r = *pb.active;
  const double rear = std::min(HeelX(pb.root.stance, r.foot), HeelX(pb.root.swing, r.foot));
  const double y0 = std::min({0.0, pb.root.swing.pose.y, -r.stance_width, r.stance_width}) - 0.5 * r.foot.width -
                    pb.options.corridor_margin;
  const double y1 = std::max({0.0, pb.root.swing.pose.y, -r.stance_width, r.stance_width}) + 0.5 * r.foot.width +
                    pb.options.corridor_margin;
  const Polygon2 strip{{rear, y0}, {1e4, y0}, {1e4, y1}, {rear, y1}};
  // Per obstacle (a staircase is several solids): nearest and farthest x of the enlarged footprint.
  std::unordered_map<int, std::pair<double, double>> extent;
  for (const auto& s : pb.checker->solids()) {
    if (!ConvexOverlap(strip, s.enlarged)) continue;
    auto& e = extent.try_emplace(s.id, kInf, -kInf).first->second;
    for (const auto& v : s.enlarged) e.first = std::min(e.first, v.x()), e.second = std::max(e.second, v.x());
  }
  for (const auto& [id, e] : extent) {
    if (e.second <= rear) continue;
    if (e.first < lane.x_near) {
      lane.has_obstacle = true;
      lane.obstacle_id = id;
      lane.x_near = e.first;
      lane.x_pass = e.second;
    }
  }
  return lane;
}

bool Passed(const State& s, const Lane& lane, const FootGeometry& foot) {
  return HeelX(s.stance, foot) >= lane.x_pass && HeelX(s.swing, foot) >= lane.x_pass;
}

// Eq. (5): sum of costs over the distance sum((l_{i-1} + l_i) / 2), l_0 from the start node.
double Ratio(const std::vector<int>& seq, const RobotModel& r, double l0) {
  double k = 0, d = 0, prev = l0;
  for (int i : seq) {
    const Primitive& p = r.primitives[static_cast<size_t>(i)];
    k += p.cost;
    d += 0.5 * (prev + p.length);
    prev = p.length;
  }
  return d > 0 ? k / d : kInf;
}

struct Deadline {
  Clock::time_point t0;
  double ms;
  int interval;
  int counter = 0;
  bool expired = false;
  bool Check() {
    if (expired) return true;
    if (ms <= 0) return false;
    if (++counter % interval != 0) return false;
    expired = MsSince(t0) >= ms;
    return expired;
  }
};

// Memoised depth-first search with Dinkelbach's parametric form of eq. (5): for a trial ratio rho the
// best completion from a state minimises sum(k - rho * d); equal states share their subtree's value.
class StraightSearch {
 public:
  StraightSearch(Problem& pb, const Lane& lane, Deadline& dl, RefusalKeeper& refusals)
      : pb_(pb), lane_(lane), dl_(dl), refusals_(refusals), ex_(*pb.active, *pb.checker, pb.options, true) {
    // Every step advances by at least l_min, so the obstacle is passed after at most n steps: when that is
    // within max_steps the depth limit never binds and equal states at different depths share a value.
    double l_min = kInf;
    for (const auto& p : pb.active->primitives) l_min = std::min(l_min, p.length);
    if (l_min > 0) {
      const double rear = std::min(pb.root.stance.pose.x, pb.root.swing.pose.x);
      const double n = std::ceil((lane.x_pass + 0.5 * pb.active->foot.length - rear) / l_min) + 2;
      depth_in_key_ = n > pb.options.max_steps;
    }
  }

  // Returns false when the deadline interrupted it; seq empty: no sequence.
  bool Solve(double rho, std::vector<int>* seq, std::vector<State>* states, std::vector<double>* apex) {
    rho_ = rho;
    memo_.clear();
    aborted_ = false;
    const double v = Value(pb_.root);
    if (aborted_) return false;
    seq->clear(), states->clear(), apex->clear();
    if (!std::isfinite(v)) return true;
    State s = pb_.root;
    states->push_back(s);
    while (true) {
      const Entry& e = memo_.at(MakeKey(s));
      if (e.prim < 0) break;
      seq->push_back(e.prim);
      apex->push_back(e.apex);
      s = e.child;
      states->push_back(s);
      if (Passed(s, lane_, pb_.active->foot)) break;
    }
    value_ = v;
    return true;
  }
  double value() const { return value_; }
  long nodes() const { return nodes_; }
  long checks() const { return ex_.checks(); }

 private:
  struct Entry {
    double v = kInf;
    int prim = -1;
    double apex = 0;
    State child;
  };
  Key MakeKey(const State& s) const {
    const double q = pb_.options.key_quantum;
    return Key{{Q(s.stance.pose.x, q), Q(s.stance.pose.y, q), Q(s.stance.pose.yaw, q), Q(s.swing.pose.x, q),
                Q(s.swing.pose.y, q), Q(s.swing.pose.yaw, q), Q(s.last_length, q),
                static_cast<long long>(s.stance_foot == Foot::kLeft), depth_in_key_ ? s.depth : 0}};
  }
  double Value(const State& s) {
    const Key k = MakeKey(s);
    if (auto it = memo_.find(k); it != memo_.end()) return it->second.v;
    if (dl_.Check() || nodes_ >= pb_.options.max_nodes) {
      aborted_ = true;
      return kInf;
    }
    ++nodes_;
    Entry best;
    for (int i : pb_.graph.Successors(s.last_length)) {
      const Primitive& p = pb_.active->primitives[static_cast<size_t>(i)];
      Expander::Edge e = ex_.Apply(s, i);
      if (!e.ok) {
        refusals_.Offer(e.refusal, s.stance.pose.x);
        continue;
      }
      const double step = p.cost - rho_ * 0.5 * (s.last_length + p.length);
      double rest = 0.0;
      if (!Passed(e.child, lane_, pb_.active->foot)) {
        if (e.child.depth >= pb_.options.max_steps) continue;
        rest = Value(e.child);
        if (aborted_) return kInf;
      }
      if (step + rest < best.v) best = Entry{step + rest, i, e.apex_z, e.child};
    }
    memo_[k] = best;
    return best.v;
  }

  Problem& pb_;
  const Lane& lane_;
  Deadline& dl_;
  RefusalKeeper& refusals_;
  Expander ex_;
  double rho_ = 0.0;
  double value_ = kInf;
  bool aborted_ = false;
  bool depth_in_key_ = true;
  long nodes_ = 0;
  std::unordered_map<Key, Entry, KeyHash> memo_;
};

std::vector<PlannedStep> ToSteps(const std::vector<int>& seq, const std::vector<State>& states,
                                 const std::vector<double>& apex, const RobotModel& r) {
  std::vector<PlannedStep> out;
  for (size_t i = 0; i < seq.size(); ++i)
    out.push_back(MakeStep(states[i], states[i + 1], r.primitives[static_cast<size_t>(seq[i])], seq[i], apex[i]));
  return out;
}

// Nominal walking (seed 001 section 4): the step length nearest l_n that the graph allows after l_0.
bool Nominal(Problem& pb, const PlanRequest& req, PlanResult* res, RefusalKeeper& refusals) {
  Expander ex(*pb.active, *pb.checker, pb.options, false);
  State s = pb.root;
  std::vector<int> seq;
  std::vector<State> states{s};
  std::vector<double> apex;
  for (int n = 0; n < pb.options.nominal_steps; ++n) {
    int best = -1;
    for (int i : pb.graph.Successors(s.last_length)) {
      const double d = std::abs(pb.active->primitives[static_cast<size_t>(i)].length - pb.active->nominal_step_length);
      if (best < 0 || d < std::abs(pb.active->primitives[static_cast<size_t>(best)].length - pb.active->nominal_step_length) - 1e-12)
        best = i;
    }
    if (best < 0) break;
    Expander::Edge e = ex.Apply(s, best);
    if (!e.ok) {
      refusals.Offer(e.refusal, s.stance.pose.x);
      break;
    }
    seq.push_back(best);
    apex.push_back(e.apex_z);
    s = e.child;
    states.push_back(s);
  }
  res->edges_checked += ex.checks();
  if (seq.empty()) return false;
  res->status = PlanResult::Status::kNominal;
  res->steps = ToSteps(seq, states, apex, *pb.active);
  res->cost = Ratio(seq, *pb.active, req.previous_step_length);
  res->reaches_target = true;
  return true;
}

PlanResult PlanStraight(Problem& pb, const PlanRequest& req, Deadline& dl) {
  PlanResult res;
  RefusalKeeper refusals;
  const Lane lane = NextObstacle(pb);
  const double d_s = pb.options.nominal_distance_factor * pb.active->nominal_step_length;
  if (!lane.has_obstacle || lane.x_near > d_s) {
    if (Nominal(pb, req, &res, refusals)) return res;
    if (!lane.has_obstacle) {
      res.status = PlanResult::Status::kBlocked;
      res.refusal = refusals.best;
      return res;
    }
  }
  StraightSearch search(pb, lane, dl, refusals);
  std::vector<int> best_seq, seq;
  std::vector<State> best_states, states;
  std::vector<double> best_apex, apex;
  double rho = 0.0, best_ratio = kInf;
  bool complete = false;
  for (int it = 0; it < pb.options.max_ratio_iterations; ++it) {
    if (!search.Solve(rho, &seq, &states, &apex)) break;  // deadline
    if (seq.empty()) {  // no sequence at all: blocked
      complete = true;
      break;
    }
    const double ratio = Ratio(seq, *pb.active, req.previous_step_length);
    if (ratio < best_ratio) best_ratio = ratio, best_seq = seq, best_states = states, best_apex = apex;
    // F(rho) = min(N - rho D) >= 0 means rho is the optimal ratio (Dinkelbach).
    if (it > 0 && search.value() > -pb.options.ratio_tolerance * std::max(1.0, std::abs(rho))) {
      complete = true;
      break;
    }
    rho = best_ratio;
  }
  res.nodes_expanded = search.nodes();
  res.edges_checked += search.checks();
  if (!best_seq.empty()) {
    res.status = complete ? PlanResult::Status::kFound : PlanResult::Status::kDeadline;
    res.steps = ToSteps(best_seq, best_states, best_apex, *pb.active);
    res.cost = best_ratio;
    res.reaches_target = true;
  } else {
    res.status = complete ? PlanResult::Status::kBlocked : PlanResult::Status::kDeadline;
    res.refusal = refusals.best;
    if (res.status == PlanResult::Status::kBlocked && res.refusal.kind == RefusalKind::kNone)
      res.refusal.detail = "no sequence passes obstacle " + std::to_string(lane.obstacle_id) + " within " +
                           std::to_string(pb.options.max_steps) + " steps";
  }
  return res;
}

PlanResult PlanStraightExhaustive(Problem& pb, const PlanRequest& req) {
  PlanResult res;
  RefusalKeeper refusals;
  const Lane lane = NextObstacle(pb);
  const double d_s = pb.options.nominal_distance_factor * pb.active->nominal_step_length;
  if (!lane.has_obstacle || lane.x_near > d_s) {
    if (Nominal(pb, req, &res, refusals)) return res;
    if (!lane.has_obstacle) {
      res.status = PlanResult::Status::kBlocked;
      res.refusal = refusals.best;
      return res;
    }
  }
  Expander ex(*pb.active, *pb.checker, pb.options, false);
  std::vector<int> seq, best;
  std::vector<State> states{pb.root}, best_states;
  std::vector<double> apex, best_apex;
  double best_ratio = kInf;
  std::function<void(const State&)> dfs = [&](const State& s) {
    ++res.nodes_expanded;
    for (size_t i = 0; i < pb.active->primitives.size(); ++i) {
      const Primitive& p = pb.active->primitives[i];
      if (std::abs(p.length - s.last_length) > pb.active->limits.max_length_change + 1e-9) continue;
      Expander::Edge e = ex.Apply(s, static_cast<int>(i));
      if (!e.ok) {
        refusals.Offer(e.refusal, s.stance.pose.x);
        continue;
      }
      seq.push_back(static_cast<int>(i));
      states.push_back(e.child);
      apex.push_back(e.apex_z);
      if (Passed(e.child, lane, pb.active->foot)) {
        const double r = Ratio(seq, *pb.active, req.previous_step_length);
        if (r < best_ratio) best_ratio = r, best = seq, best_states = states, best_apex = apex;
      } else if (e.child.depth < pb.options.max_steps) {
        dfs(e.child);
      }
      seq.pop_back(), states.pop_back(), apex.pop_back();
    }
  };
  dfs(pb.root);
  res.edges_checked = ex.checks();
  if (best.empty()) {
    res.status = PlanResult::Status::kBlocked;
    res.refusal = refusals.best;
  } else {
    res.status = PlanResult::Status::kFound;
    res.steps = ToSteps(best, best_states, best_apex, *pb.active);
    res.cost = best_ratio;
    res.reaches_target = true;
  }
  return res;
}

// ---------------------------------------------------------------------------------------------------------
// Goal search for a robot that side-steps and turns: A* over the primitive tree with an admissible,
// consistent heuristic, collision checks made lazily when a node is taken from the open list, and
// duplicate states pruned by dominance (cheaper and not deeper).
// Foot-travel lower bound: every step costs at least rho times the distance its swing foot travels
// (rho = min over primitives of k / longest swing travel). Both feet must get near the target, so the
// remaining cost is at least rho * max(2 * (midpoint distance - tolerance), G(L) + G(R)), where G is the
// geodesic distance of a foot around obstacles it can never lift over (octagons inside their enlarged
// footprints grown by half a foot width), minus the spread the feet may have at the end.
// Admissible; A* re-expands a state reached more cheaply, so optimality does not need consistency.
class GoalHeuristic {
 public:
  GoalHeuristic(const Problem& pb, double tolerance) : tol_(tolerance), targets_(pb.targets) {
    const RobotModel& r = *pb.active;
    Expander ex(r, *pb.checker, pb.options, false);
    std::vector<double> travel(r.primitives.size(), 1e-6);
    double spread = (pb.root.stance.pose.p() - pb.root.swing.pose.p()).norm();
    for (size_t j = 0; j < r.primitives.size(); ++j) {
      travel[j] = std::max(travel[j], (ex.Target(pb.root, r.primitives[j]).p() - pb.root.swing.pose.p()).norm());
      State s0;
      spread = std::max(spread, ex.Target(s0, r.primitives[j]).p().norm());
    }
    for (Foot first : {Foot::kLeft, Foot::kRight})
      for (size_t i = 0; i < r.primitives.size(); ++i) {
        State s;
        s.stance_foot = first;
        State s2;
        s2.stance.pose = ex.Target(s, r.primitives[i]);
        s2.stance_foot = Other(first);
        for (size_t j = 0; j < r.primitives.size(); ++j) {
          if (std::abs(r.primitives[j].length - r.primitives[i].length) > r.limits.max_length_change + 1e-9) continue;
          travel[j] = std::max(travel[j], ex.Target(s2, r.primitives[j]).p().norm());
        }
      }
    rho_ = kInf;
    for (size_t j = 0; j < r.primitives.size(); ++j) rho_ = std::min(rho_, r.primitives[j].cost / travel[j]);
    end_radius_ = tol_ + 0.5 * spread;
    tail_.assign(targets_.size() + 1, 0.0);
    for (size_t i = targets_.size(); i-- > 1;)
      tail_[i - 1] = tail_[i] + std::max(0.0, (targets_[i] - targets_[i - 1]).norm() - 2 * tol_);
    // Obstacles no swing can pass over.
    double c_max = 0.0;
    for (const auto& p : r.primitives) c_max = std::max(c_max, p.clearance);
    double cap = pb.checker->floor_z();
    for (const auto& so : pb.checker->solids())
      if (so.cls != ObstacleClass::kGoAround) cap = std::max(cap, so.z_top_enlarged);
    cap += c_max;
    const double g = 0.5 * r.foot.width * (1 - 1e-9);
    for (const auto& so : pb.checker->solids()) {
      if (so.cls != ObstacleClass::kGoAround || so.z_top_enlarged <= cap) continue;
      const double a0 = so.exmin, a1 = so.exmax, b0 = so.eymin, b1 = so.eymax;
      blocks_.push_back({so.frame.Apply({a0, b0 - g}), so.frame.Apply({a1, b0 - g}), so.frame.Apply({a1 + g, b0}),
                         so.frame.Apply({a1 + g, b1}), so.frame.Apply({a1, b1 + g}), so.frame.Apply({a0, b1 + g}),
                         so.frame.Apply({a0 - g, b1}), so.frame.Apply({a0 - g, b0})});
    }
    if (blocks_.empty()) return;
    for (const auto& b : blocks_)
      for (const auto& v : b)
        if (!InsideAny(v)) verts_.push_back(v);
    // Geodesic from every vertex to every target (Dijkstra on the visibility graph), unless an
    // obstacle comes near the target, where the end spread would no longer bound the geodesic.
    for (const auto& t : targets_) {
      bool usable = true;
      for (const auto& b : blocks_) usable = usable && DistanceToConvex(b, t) > end_radius_;
      std::vector<double> d(verts_.size(), kInf);
      if (usable) {
        std::vector<bool> done(verts_.size(), false);
        for (size_t i = 0; i < verts_.size(); ++i)
          if (Visible(verts_[i], t)) d[i] = (verts_[i] - t).norm();
        for (size_t it = 0; it < verts_.size(); ++it) {
          size_t u = verts_.size();
          for (size_t i = 0; i < verts_.size(); ++i)
            if (!done[i] && (u == verts_.size() || d[i] < d[u])) u = i;
          if (u == verts_.size() || !std::isfinite(d[u])) break;
          done[u] = true;
          for (size_t i = 0; i < verts_.size(); ++i)
            if (!done[i] && Visible(verts_[u], verts_[i])) d[i] = std::min(d[i], d[u] + (verts_[u] - verts_[i]).norm());
        }
      }
      usable_.push_back(usable);
      geo_.push_back(std::move(d));
    }
  }

  double operator()(const State& s) const {
    if (s.target >= static_cast<int>(targets_.size())) return 0.0;
    const size_t i = static_cast<size_t>(s.target);
    const double mid = 2 * (std::max(0.0, Midpoint2Target(s, targets_[i]) - tol_) + tail_[i]);
    double feet = 0.0;
    if (!blocks_.empty() && usable_[i])
      feet = std::max(0.0, Geodesic(s.stance.pose.p(), i) - end_radius_) +
             std::max(0.0, Geodesic(s.swing.pose.p(), i) - end_radius_) + 2 * tail_[i];
    return rho_ * std::max(mid, feet);
  }

 private:
  static double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
  // Strictly inside a convex polygon (counter-clockwise), by more than a hair.
  static bool StrictlyInside(const Polygon2& p, const Eigen::Vector2d& q) {
    for (size_t k = 0; k < p.size(); ++k) {
      const Eigen::Vector2d e = p[(k + 1) % p.size()] - p[k];
      if (Cross2(e, q - p[k]) <= 1e-9 * e.norm()) return false;
    }
    return true;
  }
  bool InsideAny(const Eigen::Vector2d& q) const {
    return std::any_of(blocks_.begin(), blocks_.end(), [&](const Polygon2& b) { return StrictlyInside(b, q); });
  }
  static double DistanceToConvex(const Polygon2& p, const Eigen::Vector2d& q) {
    if (StrictlyInside(p, q)) return 0.0;
    return DistanceToBoundary(p, q);
  }
  // The open segment a-b passes through a block's interior (Cyrus-Beck clipping).
  bool Visible(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const Eigen::Vector2d d = b - a;
    for (const Polygon2& p : blocks_) {
      double t0 = 0.0, t1 = 1.0;
      bool outside = false;
      for (size_t k = 0; k < p.size() && !outside; ++k) {
        const Eigen::Vector2d e = p[(k + 1) % p.size()] - p[k];
        const double en = e.norm();
        // Inside means Cross(e, x - p_k) > eps * |e|; along the segment: num + t * den > 0.
        const double num = Cross2(e, a - p[k]) - 1e-9 * en, den = Cross2(e, d);
        if (std::abs(den) < 1e-15) {
          if (num <= 0) outside = true;
        } else if (den > 0) {
          t0 = std::max(t0, -num / den);
        } else {
          t1 = std::min(t1, -num / den);
        }
        if (t0 >= t1) outside = true;
      }
      if (!outside) return false;
    }
    return true;
  }
  double Geodesic(const Eigen::Vector2d& x, size_t i) const {
    if (InsideAny(x)) return 0.0;  // an unchecked pose inside an obstacle: no information
    const Eigen::Vector2d& t = targets_[i];
    if (Visible(x, t)) return (x - t).norm();
    double best = kInf;
    for (size_t k = 0; k < verts_.size(); ++k) {
      const double via = (x - verts_[k]).norm() + geo_[i][k];
      if (via < best && Visible(x, verts_[k])) best = via;
    }
    return std::isfinite(best) ? best : (x - t).norm();
  }

  double tol_ = 0.15, rho_ = 1.0, end_radius_ = 0.0;
  std::vector<Eigen::Vector2d> targets_;
  std::vector<double> tail_;
  std::vector<Polygon2> blocks_;
  Polygon2 verts_;
  std::vector<bool> usable_;
  std::vector<std::vector<double>> geo_;
};

struct GoalNode {
  State s;
  int parent = -1;
  int prim = -1;
  double g = 0.0;
  double apex = 0.0;
};

std::vector<PlannedStep> PathTo(const std::vector<GoalNode>& nodes, int i, const RobotModel& r) {
  std::vector<PlannedStep> out;
  for (; nodes[static_cast<size_t>(i)].parent >= 0; i = nodes[static_cast<size_t>(i)].parent) {
    const GoalNode& n = nodes[static_cast<size_t>(i)];
    out.push_back(MakeStep(nodes[static_cast<size_t>(n.parent)].s, n.s, r.primitives[static_cast<size_t>(n.prim)],
                           n.prim, n.apex));
  }
  std::reverse(out.begin(), out.end());
  return out;
}

// The child state (unchecked) a primitive leads to.
State Child(const Expander& ex, const State& s, const Primitive& p, const Problem& pb, double tol) {
  State c = s;
  c.swing = s.stance;
  c.stance.pose = ex.Target(s, p);
  c.stance_foot = Other(s.stance_foot);
  c.last_length = p.length;
  c.depth = s.depth + 1;
  c.target = AdvanceTargets(c, s.target, pb.targets, tol);
  return c;
}

// Closed set with dominance: a state already expanded at the same depth with no more cost covers it (the
// depth matters: at the horizon a sequence ends and is scored by g + h, so a shallower state is no better).
class ClosedSet {
 public:
  bool Dominated(const Key& k, double g, int depth) const {
    auto it = head_.find(k);
    for (int i = it == head_.end() ? -1 : it->second; i >= 0; i = entries_[static_cast<size_t>(i)].next)
      if (entries_[static_cast<size_t>(i)].g <= g && entries_[static_cast<size_t>(i)].depth == depth) return true;
    return false;
  }
  void Add(const Key& k, double g, int depth) {
    auto [it, inserted] = head_.try_emplace(k, -1);
    entries_.push_back({g, depth, it->second});
    it->second = static_cast<int>(entries_.size() - 1);
  }
  void Clear() { head_.clear(), entries_.clear(); }

 private:
  struct Entry {
    double g;
    int depth, next;
  };
  std::unordered_map<Key, int, KeyHash> head_;
  std::vector<Entry> entries_;
};

Key GoalKey(const State& s, double q) {
  return Key{{Q(s.stance.pose.x, q), Q(s.stance.pose.y, q), Q(s.stance.pose.yaw, q), Q(s.swing.pose.x, q),
              Q(s.swing.pose.y, q), Q(s.swing.pose.yaw, q), Q(s.last_length, q),
              static_cast<long long>(s.stance_foot == Foot::kLeft), s.target}};
}

// Weighted A* passes with decreasing weights (anytime, like ARA*): each pass orders by g + w h and
// prunes by the incumbent's cost with the admissible g + h; the pass with w = 1 proves the optimum.
PlanResult PlanGoal(Problem& pb, const PlanRequest& req, Deadline& dl) {
  PlanResult res;
  RefusalKeeper refusals;
  const RobotModel& r = *pb.active;
  const PlannerOptions& o = pb.options;
  pb.root.target = AdvanceTargets(pb.root, 0, pb.targets, req.goal_tolerance);
  if (pb.root.target >= static_cast<int>(pb.targets.size())) {
    res.status = PlanResult::Status::kFound;
    res.reaches_target = true;
    return res;
  }
  const GoalHeuristic h(pb, req.goal_tolerance);
  Expander ex(r, *pb.checker, o, true);
  const int n_targets = static_cast<int>(pb.targets.size());
  struct Pending {
    int parent;  // index into expanded
    int prim;
    double g;
  };
  struct Open {
    double key, g, f;
    int pending;
    bool operator<(const Open& b) const { return key > b.key || (key == b.key && g < b.g); }  // min key, deeper
  };
  std::vector<Pending> pending;
  std::vector<GoalNode> expanded;
  ClosedSet closed;
  double best_cost = kInf;
  bool best_reaches = false, aborted = false, proven = false;
  std::vector<PlannedStep> best_steps, partial_steps;
  double partial_cost = 0.0;
  for (double w : o.heuristic_weights) {
    pending.clear(), expanded.clear(), closed.Clear();
    std::priority_queue<Open> open;
    int best_partial = -1;
    double best_partial_h = kInf;
    auto expand = [&](int ei) {
      const State parent = expanded[static_cast<size_t>(ei)].s;
      const double g0 = expanded[static_cast<size_t>(ei)].g;
      for (int i : pb.graph.Successors(parent.last_length)) {
        const Primitive& p = r.primitives[static_cast<size_t>(i)];
        const State c = Child(ex, parent, p, pb, req.goal_tolerance);
        const double g = g0 + p.cost, hv = h(c), f = g + hv;
        if (f >= best_cost - 1e-12) continue;  // cannot beat the incumbent
        pending.push_back({ei, i, g});
        open.push({g + w * hv, g, f, static_cast<int>(pending.size() - 1)});
      }
    };
    expanded.push_back({pb.root, -1, -1, 0.0, 0.0});
    closed.Add(GoalKey(pb.root, o.key_quantum), 0.0, 0);
    expand(0);
    int found = -1;
    double found_f = kInf;
    while (!open.empty()) {
      if (dl.Check() || res.nodes_expanded >= o.max_nodes) {
        aborted = true;
        break;
      }
      const Open top = open.top();
      open.pop();
      if (top.f >= best_cost - 1e-12) continue;
      const Pending pd = pending[static_cast<size_t>(top.pending)];
      const State& par = expanded[static_cast<size_t>(pd.parent)].s;
      State c = Child(ex, par, r.primitives[static_cast<size_t>(pd.prim)], pb, req.goal_tolerance);
      const Key k = GoalKey(c, o.key_quantum);
      if (closed.Dominated(k, pd.g, c.depth)) continue;
      Expander::Edge e = ex.Apply(par, pd.prim);  // lazy: checked only when taken from the open list
      if (!e.ok) {
        refusals.Offer(e.refusal, -h(par));
        continue;
      }
      c.stance = e.child.stance;
      closed.Add(k, pd.g, c.depth);
      expanded.push_back({c, pd.parent, pd.prim, pd.g, e.apex_z});
      const int ei = static_cast<int>(expanded.size() - 1);
      const double hv = top.f - top.g;
      if (hv < best_partial_h) best_partial_h = hv, best_partial = ei;
      if (c.target >= n_targets || c.depth >= o.horizon_steps) {
        found = ei;
        found_f = top.f;
        break;
      }
      ++res.nodes_expanded;
      expand(ei);
    }
    if (found >= 0 && found_f < best_cost) {
      best_cost = found_f;
      best_steps = PathTo(expanded, found, r);
      best_reaches = expanded[static_cast<size_t>(found)].s.target >= n_targets;
    }
    if (aborted) {
      if (best_partial >= 0) {
        partial_steps = PathTo(expanded, best_partial, r);
        partial_cost = expanded[static_cast<size_t>(best_partial)].g + best_partial_h;
      }
      break;
    }
    if (w <= 1.0) proven = true;
  }
  res.edges_checked = ex.checks();
  if (!best_steps.empty()) {
    res.status = aborted || !proven ? (aborted ? PlanResult::Status::kDeadline : PlanResult::Status::kFound)
                                    : PlanResult::Status::kFound;
    res.steps = best_steps;
    res.cost = best_cost;
    res.reaches_target = best_reaches;
    return res;
  }
  if (!aborted) {
    res.status = PlanResult::Status::kBlocked;
    res.refusal = refusals.best;
    if (res.refusal.kind == RefusalKind::kNone) res.refusal.detail = "no feasible step";
    return res;
  }
  // Deadline before any complete sequence: the checked partial sequence that got closest (each step safe).
  res.status = PlanResult::Status::kDeadline;
  res.refusal = refusals.best;
  res.steps = partial_steps;
  res.cost = partial_cost;
  return res;
}

PlanResult PlanGoalExhaustive(Problem& pb, const PlanRequest& req) {
  PlanResult res;
  RefusalKeeper refusals;
  const RobotModel& r = *pb.active;
  pb.root.target = AdvanceTargets(pb.root, 0, pb.targets, req.goal_tolerance);
  if (pb.root.target >= static_cast<int>(pb.targets.size())) {
    res.status = PlanResult::Status::kFound;
    res.reaches_target = true;
    return res;
  }
  const GoalHeuristic h(pb, req.goal_tolerance);
  Expander ex(r, *pb.checker, pb.options, false);
  const int n_targets = static_cast<int>(pb.targets.size());
  std::vector<GoalNode> path{{pb.root, -1, -1, 0.0, 0.0}};
  std::vector<GoalNode> best_path;
  double best = kInf;
  bool best_reaches = false;
  std::function<void()> dfs = [&]() {
    const GoalNode cur = path.back();
    ++res.nodes_expanded;
    for (size_t i = 0; i < r.primitives.size(); ++i) {
      const Primitive& p = r.primitives[i];
      if (std::abs(p.length - cur.s.last_length) > r.limits.max_length_change + 1e-9) continue;
      Expander::Edge e = ex.Apply(cur.s, static_cast<int>(i));
      if (!e.ok) {
        refusals.Offer(e.refusal, -h(cur.s));
        continue;
      }
      State c = e.child;
      c.target = AdvanceTargets(c, cur.s.target, pb.targets, req.goal_tolerance);
      const int parent = static_cast<int>(path.size() - 1);
      path.push_back({c, parent, static_cast<int>(i), cur.g + p.cost, e.apex_z});
      if (c.target >= n_targets || c.depth >= pb.options.horizon_steps) {
        const double f = path.back().g + h(c);
        if (f < best) best = f, best_path = path, best_reaches = c.target >= n_targets;
      } else {
        dfs();
      }
      path.pop_back();
    }
  };
  dfs();
  res.edges_checked = ex.checks();
  if (best_path.empty()) {
    res.status = PlanResult::Status::kBlocked;
    res.refusal = refusals.best;
    return res;
  }
  res.status = PlanResult::Status::kFound;
  res.steps = PathTo(best_path, static_cast<int>(best_path.size() - 1), r);
  res.cost = best;
  res.reaches_target = best_reaches;
  return res;
}

template <typename F>
PlanResult Run(const PlanRequest& req, const RobotModel& robot, const PlannerOptions& options, F&& body) {
  const auto t0 = Clock::now();
  PlanResult res;
  std::string err = options.Validate();
  if (err.empty()) err = ValidateRequest(req, robot);
  if (!err.empty()) {
    res.status = PlanResult::Status::kInvalidInput;
    res.message = err;
    res.planning_ms = MsSince(t0);
    return res;
  }
  Problem pb(req, robot, options);
  Deadline dl{t0, req.deadline_ms, std::max(1, options.deadline_check_interval)};
  res = body(pb, dl);
  res.planning_ms = MsSince(t0);
  return res;
}

}  // namespace

const char* Name(PlanResult::Status s) {
  switch (s) {
    case PlanResult::Status::kFound: return "found";
    case PlanResult::Status::kNominal: return "nominal";
    case PlanResult::Status::kDeadline: return "deadline";
    case PlanResult::Status::kBlocked: return "blocked";
    case PlanResult::Status::kInvalidInput: return "invalid_input";
  }
  return "?";
}

std::string PlannerOptions::Validate() const {
  if (std::string e = check.Validate(); !e.empty()) return e;
  if (max_steps < 1 || max_steps > 200) return "planner: max_steps must be in [1, 200]";
  if (horizon_steps < 1 || horizon_steps > 200) return "planner: horizon_steps must be in [1, 200]";
  if (!(nominal_distance_factor >= 0) || !std::isfinite(nominal_distance_factor))
    return "planner: nominal_distance_factor must be >= 0";
  if (nominal_steps < 1) return "planner: nominal_steps must be >= 1";
  if (!(corridor_margin >= 0) || !std::isfinite(corridor_margin)) return "planner: corridor_margin must be >= 0 m";
  if (deadline_check_interval < 1) return "planner: deadline_check_interval must be >= 1";
  if (max_nodes < 1) return "planner: max_nodes must be >= 1";
  if (!(key_quantum > 0) || key_quantum > 1e-3) return "planner: key_quantum must be in (0, 1e-3]";
  if (!(ratio_tolerance >= 0)) return "planner: ratio_tolerance must be >= 0";
  if (max_ratio_iterations < 1) return "planner: max_ratio_iterations must be >= 1";
  if (heuristic_weights.empty()) return "planner: heuristic_weights must not be empty";
  for (size_t i = 0; i < heuristic_weights.size(); ++i) {
    if (!(heuristic_weights[i] >= 1.0) || !std::isfinite(heuristic_weights[i]))
      return "planner: heuristic_weights must be finite and >= 1";
    if (i > 0 && heuristic_weights[i] > heuristic_weights[i - 1])
      return "planner: heuristic_weights must not increase";
  }
  return {};
}

std::string ValidateRequest(const PlanRequest& req, const RobotModel& robot) {
  if (std::string e = ValidatePrimitives(robot); !e.empty()) return e;
  if (!(robot.foot.length > 0) || !(robot.foot.width > 0) || !(robot.foot.height > 0) ||
      !std::isfinite(robot.foot.length + robot.foot.width + robot.foot.height))
    return "robot: foot length, width and height must be > 0";
  if (!std::isfinite(robot.stance_width) || robot.stance_width < 0) return "robot: stance_width must be >= 0";
  if (!std::isfinite(robot.nominal_step_length)) return "robot: nominal_step_length must be finite";
  const SecurityMargins& m = robot.margins;
  for (double v : {m.eps1, m.eps2, m.delta_b, m.delta_a})
    if (!std::isfinite(v) || v < 0) return "robot: security margins must be finite and >= 0";
  if (!std::isfinite(req.previous_step_length)) return "request: previous_step_length is not finite";
  if (req.swing_pose && !(std::isfinite(req.swing_pose->x) && std::isfinite(req.swing_pose->y) &&
                          std::isfinite(req.swing_pose->yaw)))
    return "request: swing_pose is not finite";
  if (req.swing_z && !std::isfinite(*req.swing_z)) return "request: swing_z is not finite";
  if (req.goal && !req.goal->allFinite()) return "request: goal is not finite";
  if (!(req.goal_tolerance > 0) || !std::isfinite(req.goal_tolerance)) return "request: goal_tolerance must be > 0";
  for (size_t i = 0; i < req.waypoints.size(); ++i)
    if (!req.waypoints[i].allFinite()) return "request: waypoint " + std::to_string(i) + " is not finite";
  for (size_t i = 0; i < req.obstacles.size(); ++i) {
    const Obstacle& o = req.obstacles[i];
    const std::string where = "request: obstacle " + std::to_string(i) + " (id " + std::to_string(o.id) + "): ";
    if (!FiniteObstacle(o)) return where + "non-finite field";
    if (!(o.length > 0) || !(o.width > 0) || o.height < 0) return where + "length and width must be > 0, height >= 0";
    if (o.sigma_pos < 0 || o.sigma_size < 0 || o.sigma_yaw < 0) return where + "negative sigma";
    if (o.cls == ObstacleClass::kStairs) {
      if (o.steps.empty() && !(o.height > 0)) return where + "staircase without steps or height";
      for (const auto& st : o.steps)
        if (!(st.depth > 0) || st.rise < 0) return where + "stair step depth must be > 0 and rise >= 0";
    }
  }
  if (!req.area_F.empty() && req.area_F.size() < 3) return "request: area_F needs at least 3 vertices (or none)";
  for (const auto& v : req.area_F)
    if (!v.allFinite()) return "request: area_F vertex is not finite";
  if (!std::isfinite(req.deadline_ms)) return "request: deadline_ms is not finite";
  return {};
}

PlanResult PlanSteps(const PlanRequest& request, const RobotModel& robot, const PlannerOptions& options) {
  return Run(request, robot, options, [&](Problem& pb, Deadline& dl) {
    return pb.goal_search ? PlanGoal(pb, request, dl) : PlanStraight(pb, request, dl);
  });
}

PlanResult PlanStepsExhaustive(const PlanRequest& request, const RobotModel& robot, const PlannerOptions& options) {
  return Run(request, robot, options, [&](Problem& pb, Deadline&) {
    return pb.goal_search ? PlanGoalExhaustive(pb, request) : PlanStraightExhaustive(pb, request);
  });
}

StepCommand ToStepCommand(const PlanResult& result) {
  StepCommand cmd;
  if (result.steps.empty()) {
    cmd.kind = StepCommand::Kind::kStand;
    switch (result.status) {
      case PlanResult::Status::kBlocked: cmd.reason = "no_feasible_sequence"; break;
      case PlanResult::Status::kDeadline: cmd.reason = "planning_deadline"; break;
      case PlanResult::Status::kInvalidInput: cmd.reason = "invalid_input"; break;
      default: cmd.reason = "reached_goal"; break;
    }
    if (!result.refusal.detail.empty()) cmd.reason += ": " + result.refusal.detail;
    return cmd;
  }
  const PlannedStep& s = result.steps.front();
  cmd.kind = StepCommand::Kind::kStep;
  cmd.swing = s.foot;
  cmd.target = s.pose;
  cmd.target_z = s.z;
  cmd.clearance = s.clearance;
  cmd.primitive = s.primitive;
  return cmd;
}

}  // namespace guidance
