#include "guidance/planning/planner.h"

#include "guidance/planning/guide_field.h"
#include "guidance/planning/primitives.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <queue>
#include <tuple>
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
  int last_prim = -1;  // the primitive that led here (-1 at the root)
  int depth = 0;
  int target = 0;  // goal search: index of the next target (waypoints, then goal)
};

inline uint64_t Mix(uint64_t x) {  // splitmix64 finaliser
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

template <size_t N>
struct QKey {
  long long v[N];
  bool operator==(const QKey& o) const { return std::equal(std::begin(v), std::end(v), std::begin(o.v)); }
};
struct QKeyHash {
  template <size_t N>
  uint64_t operator()(const QKey<N>& k) const {
    uint64_t h = 0;
    for (long long x : k.v) h = Mix(h ^ static_cast<uint64_t>(x));
    return h;
  }
};
// Open addressing (linear probing) from quantised keys to dense indices, so that the inner loops neither
// allocate per entry nor chase list nodes: slots hold (hash, position) only, keys are kept densely.
template <typename K>
class FlatIndex {
 public:
  FlatIndex() { Reset(256); }
  // The index stored for k, or `next` stored for it when k is new; second: inserted.
  std::pair<int, bool> FindOrInsert(const K& k, int next) {
    if (2 * (keys_.size() + 1) > slots_.size()) Grow();
    const uint64_t h = QKeyHash()(k);
    for (size_t i = h & mask_;; i = (i + 1) & mask_) {
      Slot& sl = slots_[i];
      if (sl.pos < 0) {
        sl = {h, static_cast<int>(keys_.size())};
        keys_.push_back(k);
        vals_.push_back(next);
        return {next, true};
      }
      if (sl.hash == h && keys_[static_cast<size_t>(sl.pos)] == k) return {vals_[static_cast<size_t>(sl.pos)], false};
    }
  }
  int Find(const K& k) const {
    const uint64_t h = QKeyHash()(k);
    for (size_t i = h & mask_;; i = (i + 1) & mask_) {
      const Slot& sl = slots_[i];
      if (sl.pos < 0) return -1;
      if (sl.hash == h && keys_[static_cast<size_t>(sl.pos)] == k) return vals_[static_cast<size_t>(sl.pos)];
    }
  }
  void Clear() {
    keys_.clear(), vals_.clear();
    Reset(256);
  }

 private:
  struct Slot {
    uint64_t hash;
    int pos;  // into keys_, -1: empty
  };
  void Reset(size_t capacity) {
    slots_.assign(capacity, Slot{0, -1});
    mask_ = capacity - 1;
  }
  void Grow() {
    old_.swap(slots_);  // both keep their storage across calls (no fresh pages)
    Reset(2 * old_.size());
    for (const Slot& sl : old_) {
      if (sl.pos < 0) continue;
      size_t i = sl.hash & mask_;
      while (slots_[i].pos >= 0) i = (i + 1) & mask_;
      slots_[i] = sl;
    }
  }
  std::vector<Slot> slots_, old_;
  std::vector<K> keys_;
  std::vector<int> vals_;
  size_t mask_ = 0;
};

using Key = QKey<9>;
using EdgeKey = QKey<8>;
using StanceKey = QKey<3>;

// Quantised coordinate (round half away from zero, inline: keys are made in the inner loops).
inline long long Q(double v, double q) {
  const double x = v / q;
  return static_cast<long long>(x >= 0 ? x + 0.5 : x - 0.5);
}

// WrapAngle with its common case inline: a yaw already in (-pi, pi] is returned as is (so is it there).
inline double Wrap(double a) { return a > -kPi && a <= kPi ? a : WrapAngle(a); }

// The pose a primitive puts the swing foot at, from the stance pose with its yaw's cosine and sine
// precomputed (the same arithmetic as Pose2::Compose).
inline Pose2 Place(const Pose2& stance, double c, double s, const Primitive& p, double side, double stance_width) {
  const double qx = p.length, qy = side * (stance_width + p.lateral);
  return {stance.x + c * qx - s * qy, stance.y + s * qx + c * qy, Wrap(stance.yaw + p.turn)};
}

inline double SideOf(Foot swinging) { return swinging == Foot::kLeft ? 1.0 : -1.0; }

// Applies primitives and checks them, with memoised results (off for the exhaustive reference).
// Memoised check results, compact (a refusal's text is kept once, for failures only).
struct MemoStore {
  struct Cached {
    bool ok;
    Foothold foothold;  // stance: the foothold; swing: apex height in z
    int refusal;        // into refusals, -1 when ok
  };
  FlatIndex<StanceKey> stance_index;
  FlatIndex<EdgeKey> swing_index;
  std::vector<Cached> stance, swing;
  std::vector<Refusal> refusals;
  void Clear() { stance_index.Clear(), swing_index.Clear(), stance.clear(), swing.clear(), refusals.clear(); }
};
MemoStore& ThreadMemo() {
  thread_local MemoStore memo;
  return memo;
}

class Expander {
 public:
  // With cache, the memo is the thread's workspace: one cached expander per thread at a time.
  // `ahead` checks the swings of the steps after the first (Problem::ahead); null: `checker` does.
  Expander(const RobotModel& robot, const StepChecker& checker, const StepChecker* ahead, const PlannerOptions& options,
           bool cache)
      : robot_(robot), checker_(checker), ahead_(ahead != nullptr ? *ahead : checker), options_(options), cache_(cache),
        memo_(cache ? ThreadMemo() : own_) {
    memo_.Clear();
  }

  // The foothold a primitive puts the swing foot on (before any check).
  Pose2 Target(const State& s, const Primitive& p) const {
    return Place(s.stance.pose, std::cos(s.stance.pose.yaw), std::sin(s.stance.pose.yaw), p,
                 SideOf(Other(s.stance_foot)), robot_.stance_width);
  }

  struct Edge {
    bool ok = false;
    State child;
    double apex_z = 0.0;
    const Refusal* refusal = nullptr;  // valid until the next Apply (or for the expander's life with cache)
  };

  // `target` is Target(s, primitive) when the caller has it.
  Edge Apply(const State& s, int prim_index, const Pose2* target = nullptr) {
    const Primitive& p = robot_.primitives[static_cast<size_t>(prim_index)];
    Edge e;
    const Pose2 t = target != nullptr ? *target : Target(s, p);
    const StanceResult& st = Stance(t);
    if (!st.ok) {
      e.refusal = &st.refusal;
      return e;
    }
    const Foothold landing = st.foothold;
    if (auto rise = checker_.CheckRise(s.stance, landing)) {
      rise_refusal_ = *rise;
      e.refusal = &rise_refusal_;
      return e;
    }
    const SwingResult& sw = Swing(s.swing, landing, p.clearance, s.depth == 0);
    if (!sw.ok) {
      e.refusal = &sw.refusal;
      return e;
    }
    e.ok = true;
    e.apex_z = sw.apex_z;
    e.child = s;
    e.child.stance = landing;
    e.child.swing = s.stance;
    e.child.stance_foot = Other(s.stance_foot);
    e.child.last_length = p.length;
    e.child.last_prim = prim_index;
    e.child.depth = s.depth + 1;
    return e;
  }

  long checks() const { return checks_; }

 private:
  const StanceResult& Stance(const Pose2& pose) {
    ++lookups_;
    if (!cache_) return ++checks_, last_stance_ = checker_.CheckStance(pose);
    const double q = options_.key_quantum;
    const StanceKey k{{Q(pose.x, q), Q(pose.y, q), Q(pose.yaw, q)}};
    const auto [i, inserted] = stance_index_.FindOrInsert(k, static_cast<int>(stance_.size()));
    if (inserted) {
      ++checks_;
      last_stance_ = checker_.CheckStance(pose);
      stance_.push_back({last_stance_.ok, last_stance_.foothold, Keep(last_stance_.ok, last_stance_.refusal)});
      return last_stance_;
    }
    const MemoStore::Cached& c = stance_[static_cast<size_t>(i)];
    last_stance_.ok = c.ok;
    last_stance_.foothold = c.foothold;
    if (!c.ok) last_stance_.refusal = refusals_[static_cast<size_t>(c.refusal)];
    return last_stance_;
  }
  // placed: a is where the foot stands now (the root's swing foot).
  const SwingResult& Swing(const Foothold& a, const Foothold& b, double c, bool placed) {
    const StepChecker& checker = placed ? checker_ : ahead_;
    if (!cache_) return ++checks_, last_swing_ = checker.CheckSwing(a, b, c, placed);
    const double q = options_.key_quantum;
    const EdgeKey k{{Q(a.pose.x, q), Q(a.pose.y, q), Q(a.pose.yaw, q), Q(a.z, q), Q(b.pose.x, q), Q(b.pose.y, q),
                     Q(b.pose.yaw, q), (Q(c, q) * 7919 + Q(b.z, q)) * 2 + (placed ? 1 : 0)}};
    const auto [i, inserted] = swing_index_.FindOrInsert(k, static_cast<int>(swing_.size()));
    if (inserted) {
      ++checks_;
      last_swing_ = checker.CheckSwing(a, b, c, placed);
      swing_.push_back({last_swing_.ok, {{0, 0, 0}, last_swing_.apex_z, -1}, Keep(last_swing_.ok, last_swing_.refusal)});
      return last_swing_;
    }
    const MemoStore::Cached& e = swing_[static_cast<size_t>(i)];
    last_swing_.ok = e.ok;
    last_swing_.apex_z = e.foothold.z;
    if (!e.ok) last_swing_.refusal = refusals_[static_cast<size_t>(e.refusal)];
    return last_swing_;
  }

  const RobotModel& robot_;
  const StepChecker& checker_;
  const StepChecker& ahead_;
  const PlannerOptions& options_;
  bool cache_;
  long checks_ = 0, lookups_ = 0;
  MemoStore own_;
  StanceResult last_stance_;
  SwingResult last_swing_;
  Refusal rise_refusal_;
  int Keep(bool ok, const Refusal& r) {
    if (ok) return -1;
    refusals_.push_back(r);
    return static_cast<int>(refusals_.size() - 1);
  }
  // The memo lives in a per-thread workspace: its storage is reused by the next call, so a call touches no
  // fresh pages (page faults cost more than the checks on a virtual machine).
  MemoStore& memo_;
  FlatIndex<StanceKey>& stance_index_ = memo_.stance_index;
  FlatIndex<EdgeKey>& swing_index_ = memo_.swing_index;
  std::vector<MemoStore::Cached>& stance_ = memo_.stance;
  std::vector<MemoStore::Cached>& swing_ = memo_.swing;
  std::vector<Refusal>& refusals_ = memo_.refusals;
};

// Keeps the refusal met furthest along, preferring one that names an obstacle.
struct RefusalKeeper {
  Refusal best;
  double best_progress = -kInf;
  void Offer(const Refusal& r, const std::string& primitive, double progress) {
    const bool named = r.obstacle_id >= 0, best_named = best.obstacle_id >= 0;
    if (best.kind == RefusalKind::kNone || (named && !best_named) ||
        (named == best_named && progress > best_progress)) {
      best = r;
      best.primitive = primitive;
      best_progress = progress;
    }
  }
};

// ---------------------------------------------------------------------------------------------------------
// Common set-up of one call.
// The robot with only its primitives without side step or turn (straight walking); index, if given,
// receives each kept primitive's index among the robot's.
RobotModel StraightOnly(const RobotModel& robot, std::vector<int>* index = nullptr) {
  RobotModel straight = robot;
  straight.primitives.clear();
  for (size_t i = 0; i < robot.primitives.size(); ++i)
    if (const Primitive& p = robot.primitives[i]; p.lateral == 0.0 && p.turn == 0.0) {
      straight.primitives.push_back(p);
      if (index) index->push_back(static_cast<int>(i));
    }
  return straight;
}

struct Problem {
  const RobotModel& robot;
  const PlannerOptions& options;
  RobotModel straight_robot;     // straight walking: only the primitives without side step or turn
  const RobotModel* active = nullptr;
  std::unique_ptr<StepChecker> checker;
  // The swings after the first step meet the obstacles to step over grown by step_over_slack; null when
  // there are none (or no slack).
  std::unique_ptr<StepChecker> ahead;
  PrimitiveGraph graph;
  State root;
  double stance_map_z = 0.0, swing_map_z = 0.0;  // the surface the map has under each current foot
  bool goal_search = false;
  std::vector<Eigen::Vector2d> targets;

  Problem(const PlanRequest& req, const RobotModel& r, const PlannerOptions& o) : robot(r), options(o) {
    goal_search = !r.straight_only && (req.goal.has_value() || !req.waypoints.empty());
    if (goal_search) {
      active = &robot;
    } else {
      straight_robot = StraightOnly(robot);
      active = &straight_robot;
    }
    checker = std::make_unique<StepChecker>(req.obstacles, req.area_F, *active, o.check);
    if (o.step_over_slack > 0 &&
        std::any_of(req.obstacles.begin(), req.obstacles.end(), [](const Obstacle& ob) { return ob.cls == ObstacleClass::kStepOver; })) {
      std::vector<Obstacle> grown = req.obstacles;
      for (Obstacle& ob : grown)
        if (ob.cls == ObstacleClass::kStepOver) ob.sigma_pos += o.step_over_slack / o.check.k_sigma;
      ahead = std::make_unique<StepChecker>(grown, req.area_F, *active, o.check);
    }
    graph = BuildPrimitiveGraph(*active, {req.previous_step_length});
    root.stance = checker->SurfaceAt(Pose2{});
    stance_map_z = root.stance.z;
    root.stance.z = 0.0;  // S_F's origin is on the stance sole
    root.stance_foot = req.stance;
    root.last_length = req.previous_step_length;
    const Pose2 swing = req.swing_pose.value_or(
        Pose2{-req.previous_step_length, SideOf(Other(req.stance)) * robot.stance_width, 0.0});
    root.swing = checker->SurfaceAt(swing);
    swing_map_z = root.swing.z;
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

// ---------------------------------------------------------------------------------------------------------
// Straight walking (seed 001 section 4): the next obstacle in the lane, its pass line, and eq. (5).
struct Lane {
  bool has_obstacle = false;
  int obstacle_id = -1;
  double x_near = kInf;  // m, nearest point of the enlarged footprint (S_F x)
  double x_pass = -kInf; // m, every foot's heel beyond this has passed it (far edge + eps2 + k sigma)
};

double HeelX(const Foothold& f, const FootGeometry& foot) {
  // The rearmost corner of the foot rectangle.
  const double c = std::cos(f.pose.yaw), s = std::sin(f.pose.yaw);
  return f.pose.x - 0.5 * foot.length * std::abs(c) - 0.5 * foot.width * std::abs(s);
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
    if (e.first < lane.x_near || (e.first == lane.x_near && id < lane.obstacle_id)) {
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

// Seed 001's search of the primitive tree, exactly, in two phases:
// 1. The reachable state graph is built once, breadth first (so every state is first met at its least
//    depth): a state is both feet, the last step length and the standing foot; an edge is a primitive
//    whose stance and swing checks pass (memoised per foothold and per swing). Children that have passed
//    the obstacle end a sequence; those at max_steps that have not are dropped.
// 2. Eq. (5) is a ratio, solved by Dinkelbach iterations: for a trial ratio rho the best sequence
//    minimises sum(k - rho d), by dynamic programming over (state, depth) on that graph, backwards from
//    the deepest layer. The graph is a DAG (every primitive advances), so this is the minimum over all
//    sequences the enumeration visits.
// What ends a straight sequence: every heel beyond the lane's obstacle (seed 001), or, for a climb, both
// feet on one tread.
struct StraightEnd {
  Lane lane;
  int surface = -1;  // >= 0: both feet stand on this surface (1000 * staircase id + tread) instead
};

class StraightGraph {
 public:
  // `robot` holds the straight primitives searched, `graph` their successors; at most max_nodes expansions.
  StraightGraph(Problem& pb, const RobotModel& robot, const PrimitiveGraph& graph, const StraightEnd& end,
                long max_nodes, Deadline& dl, RefusalKeeper& refusals)
      : pb_(pb), robot_(robot), graph_(graph), end_(end), max_nodes_(max_nodes), dl_(dl), refusals_(refusals),
        ex_(robot, *pb.checker, pb.ahead.get(), pb.options, true) {}

  // False when the deadline or max_nodes interrupted it.
  bool Build() {
    const int max_steps = pb_.options.max_steps;
    const RobotModel& r = robot_;
    const bool on_surface = end_.surface >= 0;
    nodes_.push_back({pb_.root, 0, 0, 0});
    index_.FindOrInsert(MakeKey(pb_.root), 0);
    for (size_t i = 0; i < nodes_.size(); ++i) {
      if (dl_.Check() || expanded_ >= max_nodes_) return false;
      ++expanded_;
      const State s = nodes_[i].s;
      const int depth = nodes_[i].depth;
      nodes_[i].first_edge = static_cast<int>(edges_.size());
      const double c = std::cos(s.stance.pose.yaw), sn = std::sin(s.stance.pose.yaw);
      const double side = SideOf(Other(s.stance_foot));
      for (int j : graph_.Successors(s.last_length)) {
        const Primitive& p = r.primitives[static_cast<size_t>(j)];
        const Pose2 target = Place(s.stance.pose, c, sn, p, side, r.stance_width);
        // A child that neither passes nor may go on is dropped before any check.
        bool passed = !on_surface && HeelX({target, 0.0, -1}, r.foot) >= end_.lane.x_pass &&
                      HeelX(s.stance, r.foot) >= end_.lane.x_pass;
        if (!on_surface && !passed && depth + 1 >= max_steps) continue;
        Expander::Edge e = ex_.Apply(s, j, &target);
        if (!e.ok) {
          refusals_.Offer(*e.refusal, p.name, s.stance.pose.x);
          continue;
        }
        if (on_surface) {
          passed = e.child.stance.surface == end_.surface && s.stance.surface == end_.surface;
          if (!passed && depth + 1 >= max_steps) continue;
        }
        SEdge edge{j, -1, e.apex_z, p.cost, 0.5 * (s.last_length + p.length)};
        if (!passed) {
          const auto [child, inserted] = index_.FindOrInsert(MakeKey(e.child), static_cast<int>(nodes_.size()));
          if (inserted) {
            e.child.depth = depth + 1;
            nodes_.push_back({e.child, depth + 1, 0, 0});
          }
          edge.child = child;
        }
        edges_.push_back(edge);
      }
      nodes_[i].n_edges = static_cast<int>(edges_.size()) - nodes_[i].first_edge;
    }
    // Value slots: node i holds depths depth_i .. max_steps - 1.
    offset_.resize(nodes_.size() + 1);
    offset_[0] = 0;
    for (size_t i = 0; i < nodes_.size(); ++i) offset_[i + 1] = offset_[i] + (max_steps - nodes_[i].depth);
    value_.assign(static_cast<size_t>(offset_.back()), kInf);
    choice_.assign(static_cast<size_t>(offset_.back()), -1);
    return true;
  }

  // min over sequences of sum(k - rho d); the sequence (edge indices) in *path, empty when there is none.
  double Solve(double rho, std::vector<int>* path) {
    const int max_steps = pb_.options.max_steps;
    // Nodes are in breadth-first order, so those with depth_i <= d form a prefix.
    size_t prefix = nodes_.size();
    for (int d = max_steps - 1; d >= 0; --d) {
      while (prefix > 0 && nodes_[prefix - 1].depth > d) --prefix;
      for (size_t i = 0; i < prefix; ++i) {
        const SNode& n = nodes_[i];
        double best = kInf;
        int arg = -1;
        for (int k = n.first_edge; k < n.first_edge + n.n_edges; ++k) {
          const SEdge& e = edges_[static_cast<size_t>(k)];
          double v = e.cost - rho * e.dist;
          if (e.child >= 0) {
            if (d + 1 >= max_steps) continue;
            v += value_[Slot(e.child, d + 1)];
          }
          if (v < best) best = v, arg = k;
        }
        value_[Slot(static_cast<int>(i), d)] = best;
        choice_[Slot(static_cast<int>(i), d)] = arg;
      }
    }
    path->clear();
    const double v = value_[Slot(0, 0)];
    if (!std::isfinite(v)) return v;
    int node = 0, d = 0;
    while (node >= 0) {
      const int k = choice_[Slot(node, d)];
      path->push_back(k);
      node = edges_[static_cast<size_t>(k)].child;
      ++d;
    }
    return v;
  }

  // The steps of a path of edge indices.
  void Steps(const std::vector<int>& path, std::vector<int>* seq, std::vector<PlannedStep>* steps) const {
    seq->clear(), steps->clear();
    State s = nodes_[0].s;
    const RobotModel& r = robot_;
    for (int k : path) {
      const SEdge& e = edges_[static_cast<size_t>(k)];
      const Primitive& p = r.primitives[static_cast<size_t>(e.prim)];
      State c = s;
      c.swing = s.stance;
      c.stance = pb_.checker->CheckStance(ex_.Target(s, p)).foothold;
      c.stance_foot = Other(s.stance_foot);
      c.last_length = p.length;
      seq->push_back(e.prim);
      steps->push_back(MakeStep(s, c, p, e.prim, e.apex));
      s = c;
    }
  }

  long nodes() const { return expanded_; }
  long checks() const { return ex_.checks(); }

 private:
  struct SNode {
    State s;
    int depth;  // least depth (breadth-first)
    int first_edge, n_edges;
  };
  struct SEdge {
    int prim;
    int child;  // node index; -1: the child has passed the obstacle (the sequence ends)
    double apex;
    double cost, dist;
  };
  size_t Slot(int node, int d) const {
    return static_cast<size_t>(offset_[static_cast<size_t>(node)] + (d - nodes_[static_cast<size_t>(node)].depth));
  }
  Key MakeKey(const State& s) const {
    const double q = pb_.options.key_quantum;
    return Key{{Q(s.stance.pose.x, q), Q(s.stance.pose.y, q), Q(s.stance.pose.yaw, q), Q(s.swing.pose.x, q),
                Q(s.swing.pose.y, q), Q(s.swing.pose.yaw, q), Q(s.last_length, q),
                static_cast<long long>(s.stance_foot == Foot::kLeft), 0}};
  }

  // The graph's storage, per thread and reused by the next call (no fresh pages).
  struct Scratch {
    std::vector<SNode> nodes;
    std::vector<SEdge> edges;
    FlatIndex<Key> index;
    std::vector<int> offset;
    std::vector<double> value;
    std::vector<int> choice;
  };
  static Scratch& ThreadScratch() {
    thread_local Scratch scratch;
    scratch.nodes.clear(), scratch.edges.clear(), scratch.index.Clear(), scratch.offset.clear();
    scratch.value.clear(), scratch.choice.clear();
    return scratch;
  }

  Problem& pb_;
  const RobotModel& robot_;
  const PrimitiveGraph& graph_;
  StraightEnd end_;
  long max_nodes_;
  Deadline& dl_;
  RefusalKeeper& refusals_;
  Expander ex_;
  long expanded_ = 0;
  Scratch& scratch_ = ThreadScratch();
  std::vector<SNode>& nodes_ = scratch_.nodes;
  std::vector<SEdge>& edges_ = scratch_.edges;
  FlatIndex<Key>& index_ = scratch_.index;
  std::vector<int>& offset_ = scratch_.offset;
  std::vector<double>& value_ = scratch_.value;
  std::vector<int>& choice_ = scratch_.choice;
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
  Expander ex(*pb.active, *pb.checker, pb.ahead.get(), pb.options, false);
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
      refusals.Offer(*e.refusal, pb.active->primitives[static_cast<size_t>(best)].name, s.stance.pose.x);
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

// The sequence of least eq. (5) ratio through a straight graph, by Dinkelbach iterations on its
// sum(k - rho d). complete: the graph was built whole and the optimum proved (or no sequence exists).
struct StraightBest {
  std::vector<PlannedStep> steps;  // empty: none
  double ratio = kInf;
  bool complete = false;
};

StraightBest SolveRatio(StraightGraph& graph, const RobotModel& r, double l0, const PlannerOptions& o) {
  StraightBest best;
  if (!graph.Build()) return best;
  std::vector<int> path, seq;
  std::vector<PlannedStep> steps;
  double rho = 0.0;
  for (int it = 0; it < o.max_ratio_iterations; ++it) {
    const double v = graph.Solve(rho, &path);
    if (path.empty()) {  // no sequence at all
      best.complete = true;
      break;
    }
    graph.Steps(path, &seq, &steps);
    const double ratio = Ratio(seq, r, l0);
    if (ratio < best.ratio) best.ratio = ratio, best.steps = steps;
    // F(rho) = min(N - rho D) >= 0 means rho is the optimal ratio (Dinkelbach).
    if (it > 0 && v > -o.ratio_tolerance * std::max(1.0, std::abs(rho))) {
      best.complete = true;
      break;
    }
    rho = best.ratio;
  }
  return best;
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
  StraightGraph graph(pb, *pb.active, pb.graph, {lane, -1}, pb.options.max_nodes, dl, refusals);
  const StraightBest best = SolveRatio(graph, *pb.active, req.previous_step_length, pb.options);
  res.nodes_expanded = graph.nodes();
  res.edges_checked += graph.checks();
  if (!best.steps.empty()) {
    res.status = best.complete ? PlanResult::Status::kFound : PlanResult::Status::kDeadline;
    res.steps = best.steps;
    res.cost = best.ratio;
    res.reaches_target = true;
  } else {
    res.status = best.complete ? PlanResult::Status::kBlocked : PlanResult::Status::kDeadline;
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
  Expander ex(*pb.active, *pb.checker, pb.ahead.get(), pb.options, false);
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
        refusals.Offer(*e.refusal, p.name, s.stance.pose.x);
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
// Goal search for a robot that side-steps and turns: A* over the primitive tree with an admissible
// heuristic, collision checks made lazily when a node is taken from the open list, and duplicate states
// pruned by dominance (cheaper and not deeper).
//
// The terminal score. A sequence ends at the goal (score: sum of k) or at the horizon, where it is scored
// by sum of k + h_T(end state), with the foot-travel bound h_T:
// every step costs at least rho times the distance its swing foot travels (rho = min over primitives of
// k / longest swing travel). Both feet must get near the target, so the remaining cost is at least
// rho * X, X = max(X_mid, X_feet): X_mid = 2 * (midpoint distance - tolerance + waypoint tail) and X_feet =
// G(L) + G(R) - the feet's possible spread at the end + 2 * tail, where G is the geodesic distance of a foot
// around obstacles it can never lift over (octagons inside their enlarged footprints grown by half a foot
// width). h_T defines what the horizon-cut optimum is; the search below only bounds it.
class GoalHeuristic {
 public:
  GoalHeuristic(const Problem& pb, double tolerance) : tol_(tolerance), targets_(pb.targets) {
    const RobotModel& r = *pb.active;
    Expander ex(r, *pb.checker, nullptr, pb.options, false);  // only places footholds, checks none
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
      AddBlock({so.frame.Apply({a0, b0 - g}), so.frame.Apply({a1, b0 - g}), so.frame.Apply({a1 + g, b0}),
                so.frame.Apply({a1 + g, b1}), so.frame.Apply({a1, b1 + g}), so.frame.Apply({a0, b1 + g}),
                so.frame.Apply({a0 - g, b1}), so.frame.Apply({a0 - g, b0})});
    }
    if (blocks_.empty()) {
      usable_.assign(targets_.size(), false);
      return;
    }
    for (const auto& b : blocks_)
      for (const auto& v : b.v)
        if (!InsideAny(v)) verts_.push_back(v);
    // Geodesic from every vertex to every target (Dijkstra on the visibility graph), unless an
    // obstacle comes near the target, where the end spread would no longer bound the geodesic.
    const size_t nv = verts_.size();
    std::vector<signed char> vis(nv * nv, -1);  // vertex-vertex visibility, computed once for all targets
    auto visible = [&](size_t a, size_t b) {
      signed char& v = vis[a * nv + b];
      if (v < 0) v = vis[b * nv + a] = Visible(verts_[a], verts_[b]) ? 1 : 0;
      return v == 1;
    };
    for (const auto& t : targets_) {
      bool usable = true;
      for (const auto& b : blocks_) usable = usable && DistanceToConvex(b.v, t) > end_radius_;
      std::vector<double> d(nv, kInf);
      if (usable) {
        std::vector<bool> done(nv, false);
        for (size_t i = 0; i < nv; ++i)
          if (Visible(verts_[i], t)) d[i] = (verts_[i] - t).norm();
        for (size_t it = 0; it < nv; ++it) {
          size_t u = nv;
          for (size_t i = 0; i < nv; ++i)
            if (!done[i] && (u == nv || d[i] < d[u])) u = i;
          if (u == nv || !std::isfinite(d[u])) break;
          done[u] = true;
          for (size_t i = 0; i < nv; ++i)
            if (!done[i] && visible(u, i)) d[i] = std::min(d[i], d[u] + (verts_[u] - verts_[i]).norm());
        }
      }
      usable_.push_back(usable);
      geo_.push_back(std::move(d));
    }
  }

  // h_T of a state.
  double operator()(const State& s) const {
    if (s.target >= static_cast<int>(targets_.size())) return 0.0;
    const size_t i = static_cast<size_t>(s.target);
    double feet = 0.0;
    if (usable_[i]) feet = FeetTravel(Geodesic(s.stance.pose.p(), i), Geodesic(s.swing.pose.p(), i), i);
    return rho_ * std::max(MidTravel(s), feet);
  }

  // The parts of h_T: X_mid, the geodesic of one foot, X_feet from the feet's geodesics.
  double MidTravel(const State& s) const {
    const size_t i = static_cast<size_t>(s.target);
    return 2 * (std::max(0.0, Midpoint2Target(s, targets_[i]) - tol_) + tail_[i]);
  }
  // The same from the midpoint's distance to target i.
  double MidTravelAt(double distance, int target) const {
    return 2 * (std::max(0.0, distance - tol_) + tail_[static_cast<size_t>(target)]);
  }
  bool FeetUsable(int target) const { return usable_[static_cast<size_t>(target)]; }
  double Geodesic(const Eigen::Vector2d& x, size_t i) const {
    if (InsideAny(x)) return 0.0;  // an unchecked pose inside an obstacle: no information
    const Eigen::Vector2d& t = targets_[i];
    if (Visible(x, t)) return (x - t).norm();
    // The least |x - v| + geo(v) over the vertices x sees: try them cheapest first, so that the first
    // visible one is the answer and most visibility tests are never made.
    thread_local std::vector<std::pair<double, size_t>> via;
    via.clear();
    for (size_t k = 0; k < verts_.size(); ++k)
      if (std::isfinite(geo_[i][k])) via.emplace_back((x - verts_[k]).norm() + geo_[i][k], k);
    for (size_t n = 0; n < via.size(); ++n) {
      size_t m = n;
      for (size_t q = n + 1; q < via.size(); ++q)
        if (via[q] < via[m]) m = q;
      std::swap(via[n], via[m]);
      if (Visible(x, verts_[via[n].second])) return via[n].first;
    }
    return (x - t).norm();
  }
  double FeetTravel(double g_stance, double g_swing, size_t i) const {
    return std::max(0.0, g_stance - end_radius_) + std::max(0.0, g_swing - end_radius_) + 2 * tail_[i];
  }
  double rho() const { return rho_; }

 private:
  struct Block {
    Polygon2 v;                        // the octagon, counter-clockwise
    std::vector<Eigen::Vector2d> e;    // edges v[k+1] - v[k]
    std::vector<double> en;            // their lengths
    double x0, x1, y0, y1;             // bounds
  };
  void AddBlock(Polygon2 v) {
    Block b;
    b.x0 = b.y0 = kInf, b.x1 = b.y1 = -kInf;
    for (size_t k = 0; k < v.size(); ++k) {
      b.e.push_back(v[(k + 1) % v.size()] - v[k]);
      b.en.push_back(b.e.back().norm());
      b.x0 = std::min(b.x0, v[k].x()), b.x1 = std::max(b.x1, v[k].x());
      b.y0 = std::min(b.y0, v[k].y()), b.y1 = std::max(b.y1, v[k].y());
    }
    b.v = std::move(v);
    blocks_.push_back(std::move(b));
  }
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
    return std::any_of(blocks_.begin(), blocks_.end(), [&](const Block& b) {
      return q.x() > b.x0 && q.x() < b.x1 && q.y() > b.y0 && q.y() < b.y1 && StrictlyInside(b.v, q);
    });
  }
  static double DistanceToConvex(const Polygon2& p, const Eigen::Vector2d& q) {
    if (StrictlyInside(p, q)) return 0.0;
    return DistanceToBoundary(p, q);
  }
  // The open segment a-b passes through no block's interior (Cyrus-Beck clipping). A block whose bounds
  // the segment's bounds miss cannot be entered.
  bool Visible(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const Eigen::Vector2d d = b - a;
    const double sx0 = std::min(a.x(), b.x()), sx1 = std::max(a.x(), b.x());
    const double sy0 = std::min(a.y(), b.y()), sy1 = std::max(a.y(), b.y());
    for (const Block& blk : blocks_) {
      if (sx1 <= blk.x0 || sx0 >= blk.x1 || sy1 <= blk.y0 || sy0 >= blk.y1) continue;
      const Polygon2& p = blk.v;
      double t0 = 0.0, t1 = 1.0;
      bool outside = false;
      for (size_t k = 0; k < p.size() && !outside; ++k) {
        const Eigen::Vector2d& e = blk.e[k];
        // Inside means Cross(e, x - p_k) > eps * |e|; along the segment: num + t * den > 0.
        const double num = Cross2(e, a - p[k]) - 1e-9 * blk.en[k], den = Cross2(e, d);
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

  double tol_ = 0.15, rho_ = 1.0, end_radius_ = 0.0;
  std::vector<Eigen::Vector2d> targets_;
  std::vector<double> tail_;
  std::vector<Block> blocks_;
  Polygon2 verts_;
  std::vector<bool> usable_;
  std::vector<std::vector<double>> geo_;
};

// The search's own lower bounds (tighter than h_T, and still below every completion's score), from a
// relaxation that keeps only how far the swing foot travels per primitive. After primitive j, the swing
// foot stands at pl_j^-1 in the stance frame (pl_j: where j puts a foot), so the next primitive j' moves it
// by exactly t(sigma, j, j') = |pl_j'(sigma) - pl_j(-sigma)^-1|, sigma being the side of the foot that swings
// next (a turn is a plain yaw for both feet, so the sides differ). Per robot and grid step delta:
//   H(sigma, j, n): least cost of one or more steps after j whose travel adds up to at least n delta,
//   H(n) = min_j' k_j' + H(sigma', j', m), m = min(n - 1, floor(n - t / delta)), H(m <= 0) = 0;
// by induction H(n) <= the true least cost for travel n delta, and H is non-decreasing in n.
// Per call (they depend on rho and the horizon), for exactly r more steps:
//   K(sigma, j, r): least cost; E(sigma, j, r): least sum of k - rho t; T(sigma, j, r): most travel (<= r steps).
struct TravelTables {
  int P = 0, N = 0;
  double delta = 0.01;
  std::vector<std::vector<int>> succ;  // per primitive: the primitives that may follow it
  std::vector<double> trav;            // [(sigma * P + j) * P + j']
  std::vector<double> H;               // [(sigma * P + j) * (N + 1) + n]
  std::vector<double> kmin;            // [sigma * P + j]: the cheapest next step

  double Trav(int sigma, int j, int jn) const {
    return trav[(static_cast<size_t>(sigma) * static_cast<size_t>(P) + static_cast<size_t>(j)) * static_cast<size_t>(P) + static_cast<size_t>(jn)];
  }
  // Least cost of one or more steps after j with total travel >= X.
  double CostFor(int sigma, int j, double X) const {
    const double n = std::floor(X / delta - 1e-9);
    const size_t row = static_cast<size_t>(sigma * P + j);
    if (n < 1) return kmin[row];
    const size_t k = static_cast<size_t>(std::min<double>(n, N));
    return H[row * static_cast<size_t>(N + 1) + k];
  }
};

// The tables of one robot; built once per robot and grid (calls of a run share them).
std::shared_ptr<const TravelTables> BuildTravelTables(const RobotModel& r, const PrimitiveGraph& graph, double delta,
                                                      int cells) {
  auto tb = std::make_shared<TravelTables>();
  const int P = static_cast<int>(r.primitives.size());
  tb->P = P, tb->N = cells, tb->delta = delta;
  tb->succ.resize(static_cast<size_t>(P));
  for (int j = 0; j < P; ++j) tb->succ[static_cast<size_t>(j)] = graph.Successors(r.primitives[static_cast<size_t>(j)].length);
  tb->trav.assign(static_cast<size_t>(2 * P * P), 0.0);
  for (int sigma = 0; sigma < 2; ++sigma) {
    const double side = sigma == 0 ? 1.0 : -1.0;  // sigma 0: the left foot swings next
    for (int j = 0; j < P; ++j) {
      const Primitive& pj = r.primitives[static_cast<size_t>(j)];
      const Pose2 placed{pj.length, -side * (r.stance_width + pj.lateral), pj.turn};
      const Eigen::Vector2d swing = placed.Inverse().p();
      for (int jn = 0; jn < P; ++jn) {
        const Primitive& pn = r.primitives[static_cast<size_t>(jn)];
        const Eigen::Vector2d to(pn.length, side * (r.stance_width + pn.lateral));
        tb->trav[(static_cast<size_t>(sigma * P + j)) * static_cast<size_t>(P) + static_cast<size_t>(jn)] = (to - swing).norm();
      }
    }
  }
  const size_t stride = static_cast<size_t>(cells + 1);
  tb->H.assign(static_cast<size_t>(2 * P) * stride, 0.0);
  tb->kmin.assign(static_cast<size_t>(2 * P), kInf);
  for (int sigma = 0; sigma < 2; ++sigma)
    for (int j = 0; j < P; ++j)
      for (int jn : tb->succ[static_cast<size_t>(j)])
        tb->kmin[static_cast<size_t>(sigma * P + j)] =
            std::min(tb->kmin[static_cast<size_t>(sigma * P + j)], r.primitives[static_cast<size_t>(jn)].cost);
  for (int n = 1; n <= cells; ++n)
    for (int sigma = 0; sigma < 2; ++sigma)
      for (int j = 0; j < P; ++j) {
        double best = kInf;
        for (int jn : tb->succ[static_cast<size_t>(j)]) {
          const double t = tb->Trav(sigma, j, jn);
          const int m = std::min(n - 1, static_cast<int>(std::floor(n - t / delta - 1e-9)));
          const double rest = m <= 0 ? 0.0 : tb->H[static_cast<size_t>((1 - sigma) * P + jn) * stride + static_cast<size_t>(m)];
          best = std::min(best, r.primitives[static_cast<size_t>(jn)].cost + rest);
        }
        tb->H[static_cast<size_t>(sigma * P + j) * stride + static_cast<size_t>(n)] = best;
      }
  return tb;
}

std::shared_ptr<const TravelTables> TravelTablesFor(const RobotModel& r, const PrimitiveGraph& graph, double delta,
                                                    int cells) {
  std::vector<double> key{r.stance_width, r.limits.max_length_change, delta};
  for (const Primitive& p : r.primitives) key.insert(key.end(), {p.length, p.lateral, p.turn, p.cost});
  static std::mutex mutex;
  static std::vector<std::pair<std::vector<double>, std::shared_ptr<const TravelTables>>> cache;  // most recent last
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (size_t i = 0; i < cache.size(); ++i)
      if (cache[i].first == key && cache[i].second->N >= cells) {
        auto hit = cache[i];
        cache.erase(cache.begin() + static_cast<long>(i));
        cache.push_back(hit);
        return hit.second;
      }
  }
  auto tb = BuildTravelTables(r, graph, delta, cells);
  std::lock_guard<std::mutex> lock(mutex);
  for (size_t i = 0; i < cache.size(); ++i)
    if (cache[i].first == key) {
      cache.erase(cache.begin() + static_cast<long>(i));
      break;
    }
  if (cache.size() >= 8) cache.erase(cache.begin());
  cache.emplace_back(std::move(key), tb);
  return tb;
}

// The search heuristic h_S >= h_T for a non-terminal state reached by primitive j, r >= 1 steps before the
// horizon. Its completions either reach the goal in at most r steps, with total travel >= X (the feet and
// the midpoint must get there; X_feet as in h_T), costing at least A = H(X), or none when X > T(r); or
// are cut at the horizon after exactly r steps with score sum k + h_T(end) >= sum k + rho X_mid(end)
// >= rho X_mid + sum(k - rho t) (X_mid falls by at most the travel, and does not fall when a waypoint is
// reached), so at least B = max(K(r), rho X_mid + E(r)). h_S = max(h_T, min(A, B)).
class SearchBound {
 public:
  SearchBound(const TravelTables& tb, const RobotModel& r, double rho, int horizon) : tb_(tb), rho_(rho), R_(horizon) {
    const int P = tb.P;
    const size_t stride = static_cast<size_t>(R_ + 1);
    K_.assign(static_cast<size_t>(2 * P) * stride, 0.0);
    E_.assign(K_.size(), 0.0);
    T_.assign(K_.size(), 0.0);
    for (int n = 1; n <= R_; ++n)
      for (int sigma = 0; sigma < 2; ++sigma)
        for (int j = 0; j < P; ++j) {
          double k = kInf, e = kInf, t = -kInf;
          for (int jn : tb.succ[static_cast<size_t>(j)]) {
            const size_t prev = static_cast<size_t>((1 - sigma) * P + jn) * stride + static_cast<size_t>(n - 1);
            const double c = r.primitives[static_cast<size_t>(jn)].cost, tr = tb.Trav(sigma, j, jn);
            k = std::min(k, c + K_[prev]);
            e = std::min(e, c - rho * tr + E_[prev]);
            t = std::max(t, tr + T_[prev]);
          }
          const size_t at = static_cast<size_t>(sigma * P + j) * stride + static_cast<size_t>(n);
          K_[at] = k, E_[at] = e;
          T_[at] = std::max(t, T_[at - 1]);  // at most n steps
        }
  }
  double operator()(int sigma, int j, double X, double X_mid, int r) const {
    const size_t at = static_cast<size_t>(sigma * tb_.P + j) * static_cast<size_t>(R_ + 1) + static_cast<size_t>(r);
    const double a = X > T_[at] + 1e-9 ? kInf : tb_.CostFor(sigma, j, X);
    const double b = std::max(K_[at], rho_ * X_mid + E_[at]);
    return std::max(rho_ * X, std::min(a, b));
  }

 private:
  const TravelTables& tb_;
  double rho_;
  int R_;
  std::vector<double> K_, E_, T_;
};

struct GoalNode {
  State s;
  int parent = -1;
  int prim = -1;
  double g = 0.0;
  double apex = 0.0;
  double geo_stance = 0.0, geo_swing = 0.0;  // the feet's geodesics to s.target (when usable)
  double h_terminal = 0.0;                   // h_T(s)
  double border = 0.0;                       // the BorderPenalty part of g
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

// The child state (unchecked) a primitive leads to; c, sn: cosine and sine of the stance yaw.
State Child(const State& s, int prim, const Pose2& target, const Problem& pb, double tol) {
  const Primitive& p = pb.active->primitives[static_cast<size_t>(prim)];
  State c = s;
  c.swing = s.stance;
  c.stance.pose = target;
  c.stance_foot = Other(s.stance_foot);
  c.last_length = p.length;
  c.last_prim = prim;
  c.depth = s.depth + 1;
  c.target = AdvanceTargets(c, s.target, pb.targets, tol);
  return c;
}

// Closed set with dominance: a state already expanded at the same depth with no more cost covers it (the
// depth matters: at the horizon a sequence ends and is scored by g + h, so a shallower state is no better).
class ClosedSet {
 public:
  bool Dominated(const Key& k, double g, int depth) const {
    const int head = head_.Find(k);
    for (int i = head < 0 ? -1 : heads_[static_cast<size_t>(head)]; i >= 0; i = entries_[static_cast<size_t>(i)].next)
      if (entries_[static_cast<size_t>(i)].g <= g && entries_[static_cast<size_t>(i)].depth == depth) return true;
    return false;
  }
  void Add(const Key& k, double g, int depth) {
    const auto [head, inserted] = head_.FindOrInsert(k, static_cast<int>(heads_.size()));
    if (inserted) heads_.push_back(-1);
    entries_.push_back({g, depth, heads_[static_cast<size_t>(head)]});
    heads_[static_cast<size_t>(head)] = static_cast<int>(entries_.size() - 1);
  }
  void Clear() { head_.Clear(), heads_.clear(), entries_.clear(); }

 private:
  struct Entry {
    double g;
    int depth, next;
  };
  FlatIndex<Key> head_;      // state -> slot in heads_
  std::vector<int> heads_;   // first entry of each state's list
  std::vector<Entry> entries_;
};

Key GoalKey(const State& s, double q) {
  return Key{{Q(s.stance.pose.x, q), Q(s.stance.pose.y, q), Q(s.stance.pose.yaw, q), Q(s.swing.pose.x, q),
              Q(s.swing.pose.y, q), Q(s.swing.pose.yaw, q), Q(s.last_length, q),
              static_cast<long long>(s.stance_foot == Foot::kLeft), s.target}};
}

int SwingSide(const State& s) { return Other(s.stance_foot) == Foot::kLeft ? 0 : 1; }

// The goal search's lists, per thread, reused by the next call (no fresh pages).
struct GoalPending {
  int parent;  // index into expanded
  int prim;
  double g;
  int exact;   // index into exact_nodes once its bound is exact, -1 not yet, -2 at the goal (h = 0)
};
struct GoalOpen {
  double key, g, f;
  int pending;
  bool operator<(const GoalOpen& b) const { return key > b.key || (key == b.key && g < b.g); }  // min key, deeper
};
struct ExactBound {
  double geo_stance, geo_swing, h_terminal;
};
struct GoalScratch {
  std::vector<GoalPending> pending;
  std::vector<GoalOpen> open;
  std::vector<GoalNode> expanded;
  std::vector<ExactBound> exact_nodes;
  ClosedSet closed;
};
GoalScratch& ThreadGoalScratch() {
  thread_local GoalScratch scratch;
  return scratch;
}
// A binary heap on a reused vector (std::priority_queue's order: the top has the least key).
struct OpenList {
  std::vector<GoalOpen>& v;
  bool empty() const { return v.empty(); }
  const GoalOpen& top() const { return v.front(); }
  void push(const GoalOpen& o) {
    v.push_back(o);
    std::push_heap(v.begin(), v.end());
  }
  void pop() {
    std::pop_heap(v.begin(), v.end());
    v.pop_back();
  }
};

// The extra cost of a foothold near the walking area's edge (PlannerOptions::border_cost); >= 0, so the
// goal search's bounds stay admissible.
double BorderPenalty(const Eigen::Vector2d& p, const Polygon2& area, const PlannerOptions& o) {
  if (area.size() < 3 || !(o.border_cost > 0)) return 0.0;
  const double d = PointInPolygon(area, p) ? DistanceToBoundary(area, p) : 0.0;
  return o.border_cost * std::max(0.0, 1.0 - d / o.border_clearance);
}

// A climb (PlannerOptions::climb_max_yaw): the straight search toward both feet on the tread holding
// the target, along the stance foot's heading. Its steps index the robot's primitives.
StraightBest Climb(Problem& pb, Deadline& dl, PlanResult* res) {
  const PlannerOptions& o = pb.options;
  if (o.climb_max_nodes <= 0 || pb.root.target >= static_cast<int>(pb.targets.size())) return {};
  const Eigen::Vector2d& t = pb.targets[static_cast<size_t>(pb.root.target)];
  const int tread = pb.checker->SurfaceAt({t.x(), t.y(), 0.0}).surface;
  if (tread < 0 || (pb.root.stance.surface == tread && pb.root.swing.surface == tread)) return {};
  const auto& solids = pb.checker->solids();
  const auto stairs = std::find_if(solids.begin(), solids.end(), [&](const StepChecker::Solid& so) {
    return so.cls == ObstacleClass::kStairs && 1000 * so.id + so.part == tread;
  });
  if (stairs == solids.end() || std::abs(WrapAngle(stairs->frame.yaw - pb.root.stance.pose.yaw)) > o.climb_max_yaw)
    return {};
  std::vector<int> index;  // straight primitive -> the robot's
  const RobotModel straight = StraightOnly(pb.robot, &index);
  if (straight.primitives.empty()) return {};
  const PrimitiveGraph graph = BuildPrimitiveGraph(straight, {pb.root.last_length});
  RefusalKeeper refusals;
  StraightGraph g(pb, straight, graph, {Lane{}, tread}, std::min(o.climb_max_nodes, o.max_nodes), dl, refusals);
  StraightBest best = SolveRatio(g, straight, pb.root.last_length, o);
  res->nodes_expanded += g.nodes();
  res->edges_checked += g.checks();
  for (PlannedStep& s : best.steps) s.primitive_index = index[static_cast<size_t>(s.primitive_index)];
  return best;
}

// Weighted A* passes with decreasing weights (anytime, like ARA*): each pass orders by g + w h and
// prunes by the incumbent's cost with the admissible g + h; the pass with w = 1 proves the optimum.
// Heuristics are evaluated lazily: a child enters the open list with a cheap lower bound (exact X_mid,
// and the geodesic of its new stance foot bounded by its parent's swing foot geodesic minus the travel);
// when it comes out, its exact bound is computed and, if that is larger, it goes back in.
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
  const double rho = h.rho();
  const int n_targets = static_cast<int>(pb.targets.size());
  const double tol = req.goal_tolerance;
  // The guide of the weighted passes: a path field per target, and the heading off its direction.
  std::vector<GuideField> fields;
  const double per_metre = 2 * rho;  // the guide's cost per metre of the centre's path
  if (o.guided_passes && std::any_of(o.heuristic_weights.begin(), o.heuristic_weights.end(), [](double w) { return w > 1.0; })) {
    // Obstacles too tall for any swing to pass over: the path keeps clear of them. A low one stays
    // open to the path, since stepping over it is often the way (and the bound's straight line too).
    std::vector<Polygon2> blocks;
    for (const auto& so : pb.checker->solids())
      if (so.cls == ObstacleClass::kGoAround && so.z_top > r.limits.max_step_over_height) blocks.push_back(so.enlarged);
    for (const auto& t : pb.targets)
      fields.emplace_back(blocks, req.area_F, t, std::vector<Eigen::Vector2d>{pb.root.stance.pose.p(), pb.root.swing.pose.p()},
                          o.guide);
  }
  auto guide = [&](const Eigen::Vector2d& mid, double heading, int target) {
    if (target >= n_targets) return 0.0;
    const GuideField& f = fields[static_cast<size_t>(target)];
    const double d = f.Distance(mid);
    double v = 0.5 * per_metre * h.MidTravelAt(d, target);
    const double fade = std::clamp((d - tol) / o.guide_turn_fade, 0.0, 1.0);
    if (fade > 0 && o.guide_turn_cost > 0) {
      const Eigen::Vector2d dir = f.Direction(mid), head(std::cos(heading), std::sin(heading));
      v += o.guide_turn_cost * fade * std::abs(std::atan2(head.x() * dir.y() - head.y() * dir.x(), head.dot(dir)));
    }
    return v;
  };
  // The centre and heading of a state whose stance foot is at `stance` and swing foot at `swing`.
  auto guide_of = [&](const Pose2& stance, const Pose2& swing, int target) {
    return guide(0.5 * (stance.p() + swing.p()), stance.yaw + 0.5 * WrapAngle(swing.yaw - stance.yaw), target);
  };
  auto exact = [&](GoalNode& n, const GoalNode* parent) {  // geodesics and h_T of a node
    const State& s = n.s;
    if (s.target >= n_targets) {
      n.h_terminal = 0.0;
      return;
    }
    const size_t ti = static_cast<size_t>(s.target);
    double feet = 0.0;
    if (h.FeetUsable(s.target)) {
      n.geo_stance = h.Geodesic(s.stance.pose.p(), ti);
      n.geo_swing = parent != nullptr && parent->s.target == s.target ? parent->geo_stance
                                                                         : h.Geodesic(s.swing.pose.p(), ti);
      feet = h.FeetTravel(n.geo_stance, n.geo_swing, ti);
    }
    n.h_terminal = rho * std::max(h.MidTravel(s), feet);
  };
  GoalNode root_node{pb.root, -1, -1, 0.0, 0.0};
  exact(root_node, nullptr);
  // Grid cells for the travel tables: enough for the root's travel with room to wander.
  const double x_root = rho > 0 ? root_node.h_terminal / rho : 0.0;
  const int cells = std::clamp(static_cast<int>(std::ceil(1.5 * x_root / o.heuristic_grid)) + 16, 16,
                               o.heuristic_max_cells);
  const std::shared_ptr<const TravelTables> tables = TravelTablesFor(r, pb.graph, o.heuristic_grid, cells);
  const SearchBound bound(*tables, r, rho, o.horizon_steps);
  Expander ex(r, *pb.checker, pb.ahead.get(), o, true);
  GoalScratch& ws = ThreadGoalScratch();
  auto& pending = ws.pending;
  auto& expanded = ws.expanded;
  auto& exact_nodes = ws.exact_nodes;
  ClosedSet& closed = ws.closed;
  auto& heap = ws.open;
  double best_cost = kInf;
  bool best_reaches = false, aborted = false;
  std::vector<PlannedStep> best_steps, partial_steps;
  double partial_cost = 0.0;
  if (!req.continuation.empty()) {
    // The previous plan from here: a budget that ran out before the search found a way again (a climb's
    // footholds fit in cm) must not turn a plan into a shuffle.
    std::vector<GoalNode> chain{root_node};
    for (const int prim : req.continuation) {
      const GoalNode& par = chain.back();
      const std::vector<int>& next = pb.graph.Successors(par.s.last_length);
      if (par.s.target >= n_targets || std::find(next.begin(), next.end(), prim) == next.end()) break;
      const Primitive& p = r.primitives[static_cast<size_t>(prim)];
      const Pose2 t = ex.Target(par.s, p);
      const Expander::Edge e = ex.Apply(par.s, prim, &t);
      if (!e.ok) break;
      GoalNode node{Child(par.s, prim, t, pb, tol), static_cast<int>(chain.size() - 1), prim,
                    par.g + p.cost + BorderPenalty(t.p(), req.area_F, o), 0.0};
      node.s.stance = e.child.stance;
      node.apex = e.apex_z;
      exact(node, &par);
      chain.push_back(node);
    }
    if (chain.size() > 1 && chain.back().s.target >= n_targets) {
      best_cost = chain.back().g;
      best_steps = PathTo(chain, static_cast<int>(chain.size() - 1), r);
      best_reaches = true;
    }
  }
  // Not searched when the previous plan still reaches the target: the climb could not be taken.
  const StraightBest climb = best_reaches ? StraightBest{} : Climb(pb, dl, &res);
  for (double w : o.heuristic_weights) {
    const bool guided = w > 1.0 && !fields.empty();
    pending.clear(), expanded.clear(), exact_nodes.clear(), closed.Clear(), heap.clear();
    OpenList open{heap};
    int best_partial = -1;
    double best_partial_h = kInf;
    auto expand = [&](int ei) {
      const GoalNode& parent = expanded[static_cast<size_t>(ei)];
      const State& ps = parent.s;
      const double c = std::cos(ps.stance.pose.yaw), sn = std::sin(ps.stance.pose.yaw);
      const double side = SideOf(Other(ps.stance_foot));
      const bool feet = ps.target < n_targets && h.FeetUsable(ps.target);
      for (int i : pb.graph.Successors(ps.last_length)) {
        const Primitive& p = r.primitives[static_cast<size_t>(i)];
        const Pose2 t = Place(ps.stance.pose, c, sn, p, side, r.stance_width);
        // The child's midpoint and target (as Child and AdvanceTargets make them, without the state).
        const Eigen::Vector2d mid = 0.5 * (t.p() + ps.stance.pose.p());
        int target = ps.target;
        double dist = kInf;
        while (target < n_targets && (dist = (mid - pb.targets[static_cast<size_t>(target)]).norm()) <= tol) ++target;
        const double g = parent.g + p.cost + BorderPenalty(t.p(), req.area_F, o);
        const int depth = ps.depth + 1;
        double hv = 0.0;
        if (target < n_targets) {
          const double x_mid = h.MidTravelAt(dist, target);
          double x = x_mid;
          if (feet && target == ps.target) {
            // G(new stance) >= G(old swing) - travel: a feasible swing's straight path enters no block.
            const double travel = (t.p() - ps.swing.pose.p()).norm();
            x = std::max(x, h.FeetTravel(std::max(0.0, parent.geo_swing - travel), parent.geo_stance,
                                         static_cast<size_t>(target)));
          }
          hv = depth >= o.horizon_steps ? rho * x
                                        : bound(1 - SwingSide(ps), i, x, x_mid, o.horizon_steps - depth);
        }
        const double f = g + hv;
        if (f >= best_cost - 1e-12) continue;  // cannot beat the incumbent
        pending.push_back({ei, i, g, target >= n_targets ? -2 : -1});  // -2: at the goal, h = 0 is exact
        const double order = guided ? guide_of(t, ps.stance.pose, target) : hv;
        open.push({g + w * order, g, f, static_cast<int>(pending.size() - 1)});
      }
    };
    expanded.push_back(root_node);
    closed.Add(GoalKey(pb.root, o.key_quantum), 0.0, 0);
    expand(0);
    int found = -1;
    double found_f = kInf;
    while (!open.empty()) {
      if (dl.Check() || res.nodes_expanded >= o.max_nodes) {
        aborted = true;
        break;
      }
      const GoalOpen top = open.top();
      open.pop();
      if (top.f >= best_cost - 1e-12) continue;
      const GoalPending pd = pending[static_cast<size_t>(top.pending)];
      const GoalNode& par = expanded[static_cast<size_t>(pd.parent)];
      const Primitive& p = r.primitives[static_cast<size_t>(pd.prim)];
      const Pose2 t = ex.Target(par.s, p);
      GoalNode node{Child(par.s, pd.prim, t, pb, tol), pd.parent, pd.prim, pd.g, 0.0};
      const Key k = GoalKey(node.s, o.key_quantum);
      if (closed.Dominated(k, pd.g, node.s.depth)) continue;
      const bool terminal = node.s.target >= n_targets || node.s.depth >= o.horizon_steps;
      double hv = top.f - top.g;
      if (pd.exact == -1) {  // make the bound exact; back into the open list if it grew
        exact(node, &par);
        const double x = node.h_terminal / rho;
        hv = terminal ? node.h_terminal
                      : bound(SwingSide(node.s), pd.prim, x, h.MidTravel(node.s), o.horizon_steps - node.s.depth);
        if (pd.g + hv > top.f + 1e-12) {
          if (pd.g + hv >= best_cost - 1e-12) continue;
          exact_nodes.push_back({node.geo_stance, node.geo_swing, node.h_terminal});
          pending.push_back({pd.parent, pd.prim, pd.g, static_cast<int>(exact_nodes.size() - 1)});
          open.push({guided ? top.key : pd.g + w * hv, pd.g, pd.g + hv, static_cast<int>(pending.size() - 1)});
          continue;
        }
      } else if (pd.exact >= 0) {
        const ExactBound& xb = exact_nodes[static_cast<size_t>(pd.exact)];
        node.geo_stance = xb.geo_stance, node.geo_swing = xb.geo_swing, node.h_terminal = xb.h_terminal;
      }
      Expander::Edge e = ex.Apply(par.s, pd.prim, &t);  // lazy: checked only when taken from the open list
      if (!e.ok) {
        refusals.Offer(*e.refusal, p.name, -par.h_terminal);
        continue;
      }
      node.s.stance = e.child.stance;
      node.apex = e.apex_z;
      node.border = par.border + (pd.g - par.g - p.cost);  // what expand added to g for this foothold
      closed.Add(k, pd.g, node.s.depth);
      expanded.push_back(node);
      const int ei = static_cast<int>(expanded.size() - 1);
      // The partial sequence kept for a deadline: the one that got closest (by the pass's order: a guided
      // key is g + w guide), its edge penalties counted.
      const double reach = (guided ? (top.key - pd.g) / w : node.h_terminal) + node.border;
      if (reach < best_partial_h) best_partial_h = reach, best_partial = ei;
      if (terminal) {
        found = ei;
        found_f = pd.g + hv;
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
        const GoalNode& bp = expanded[static_cast<size_t>(best_partial)];
        partial_cost = bp.g + bp.h_terminal;
      }
      break;
    }
  }
  res.edges_checked += ex.checks();
  // A search cut by the budget that reached no target: the climb beats its partial sequence (a search
  // that finished proved its own optimum, as PlanStepsExhaustive does).
  if (aborted && !best_reaches && !climb.steps.empty()) {
    res.status = climb.complete ? PlanResult::Status::kFound : PlanResult::Status::kDeadline;
    res.steps = climb.steps;
    res.cost = climb.ratio;
    res.reaches_target = false;
    return res;
  }
  if (!best_steps.empty()) {
    res.status = aborted ? PlanResult::Status::kDeadline : PlanResult::Status::kFound;
    if (aborted) res.refusal = refusals.best;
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
  Expander ex(r, *pb.checker, pb.ahead.get(), pb.options, false);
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
        refusals.Offer(*e.refusal, p.name, -h(cur.s));
        continue;
      }
      State c = e.child;
      c.target = AdvanceTargets(c, cur.s.target, pb.targets, req.goal_tolerance);
      const int parent = static_cast<int>(path.size() - 1);
      path.push_back({c, parent, static_cast<int>(i), cur.g + p.cost + BorderPenalty(c.stance.pose.p(), req.area_F, pb.options), e.apex_z});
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
  // A current foot inside an obstacle: the map contradicts where the robot stands. No step can be checked
  // from there (every swing would start in contact), so it stands and names the obstacle; the next call,
  // with a corrected map, plans again.
  for (const auto& [foot, which] : {std::pair{&pb.root.stance, Name(req.stance)}, std::pair{&pb.root.swing, Name(Other(req.stance))}}) {
    const int i = pb.checker->InsideSolid(*foot, options.inside_tolerance);
    if (i < 0) continue;
    const StepChecker::Solid& s = pb.checker->solids()[static_cast<size_t>(i)];
    res.status = PlanResult::Status::kBlocked;
    res.refusal = {RefusalKind::kStance, s.id, "",
                   std::string("the current ") + which + " foot stands inside obstacle " + std::to_string(s.id) +
                       " (the map contradicts the feet)"};
    res.planning_ms = MsSince(t0);
    return res;
  }
  // A current sole off the surface the map has under it: the map contradicts the feet (see inside above).
  for (const auto& [foot, map_z, which] : {std::tuple{&pb.root.stance, pb.stance_map_z, Name(req.stance)},
                                           std::tuple{&pb.root.swing, pb.swing_map_z, Name(Other(req.stance))}}) {
    const double dz = foot->z - map_z;
    if (!(std::abs(dz) > options.surface_tolerance)) continue;
    char gap[32];
    std::snprintf(gap, sizeof gap, "%.3f", std::abs(dz));
    res.status = PlanResult::Status::kBlocked;
    res.refusal = {RefusalKind::kStance, foot->surface >= 0 ? foot->surface / 1000 : -1, "",
                   std::string("the current ") + which + " foot stands " + gap + " m " +
                       (dz > 0 ? "above" : "below") + " the surface the map has under it (the map contradicts the feet)"};
    res.planning_ms = MsSince(t0);
    return res;
  }
  Deadline dl{t0, req.deadline_ms, std::max(1, options.deadline_check_interval)};
  res = body(pb, dl);
  // No sequence with the slack before a barrier: the plain margins decide (the step taken meets them anyway).
  if (res.status == PlanResult::Status::kBlocked && res.steps.empty() && pb.ahead) {
    pb.ahead.reset();
    res = body(pb, dl);
  }
  // Whether the first swing lifts straight up (the search keeps only whether a swing is clear; only the
  // foot standing now may lift so, so the later steps never do).
  if (!res.steps.empty()) {
    PlannedStep& first = res.steps.front();
    first.vertical_lift = pb.checker->CheckSwing(pb.root.swing, {first.pose, first.z, first.surface}, first.clearance, true).vertical_lift;
  }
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
  if (!(climb_max_yaw >= 0) || !std::isfinite(climb_max_yaw)) return "planner: climb_max_yaw must be finite and >= 0 rad";
  if (climb_max_nodes < 0) return "planner: climb_max_nodes must be >= 0";
  if (!(key_quantum > 0) || key_quantum > 1e-3) return "planner: key_quantum must be in (0, 1e-3]";
  if (!(ratio_tolerance >= 0)) return "planner: ratio_tolerance must be >= 0";
  if (max_ratio_iterations < 1) return "planner: max_ratio_iterations must be >= 1";
  if (!(border_clearance > 0) || !std::isfinite(border_clearance)) return "planner: border_clearance must be > 0 m";
  if (!(border_cost >= 0) || !std::isfinite(border_cost)) return "planner: border_cost must be >= 0";
  if (!(step_over_slack >= 0) || step_over_slack > 0.1) return "planner: step_over_slack must be in [0, 0.1] m";
  if (!(heuristic_grid >= 1e-4) || heuristic_grid > 0.1) return "planner: heuristic_grid must be in [1e-4, 0.1] m";
  if (heuristic_max_cells < 16 || heuristic_max_cells > 100000)
    return "planner: heuristic_max_cells must be in [16, 100000]";
  if (!(inside_tolerance >= 0) || inside_tolerance > 0.05) return "planner: inside_tolerance must be in [0, 0.05] m";
  if (!(surface_tolerance > 0) || !std::isfinite(surface_tolerance)) return "planner: surface_tolerance must be > 0 m";
  if (!(guide.clearance >= 0) || guide.clearance > 1.0) return "planner: guide.clearance must be in [0, 1] m";
  if (!(guide.cell >= 0.01) || guide.cell > 0.5) return "planner: guide.cell must be in [0.01, 0.5] m";
  if (!(guide.inside_factor >= 1) || !std::isfinite(guide.inside_factor))
    return "planner: guide.inside_factor must be finite and >= 1";
  if (guide.max_cells < 100 || guide.max_cells > 1000000) return "planner: guide.max_cells must be in [100, 1000000]";
  if (!(guide.margin >= 0) || guide.margin > 10) return "planner: guide.margin must be in [0, 10] m";
  if (!(guide_turn_cost >= 0) || !std::isfinite(guide_turn_cost)) return "planner: guide_turn_cost must be >= 0";
  if (!(guide_turn_fade > 0) || !std::isfinite(guide_turn_fade)) return "planner: guide_turn_fade must be > 0 m";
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
  for (size_t i = 0; i < req.continuation.size(); ++i)
    if (req.continuation[i] < 0 || static_cast<size_t>(req.continuation[i]) >= robot.primitives.size())
      return "request: continuation " + std::to_string(i) + " is no primitive index (0 to " +
             std::to_string(robot.primitives.size()) + ")";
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
