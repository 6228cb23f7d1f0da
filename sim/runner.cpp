#include "sim/runner.h"

#include "sim/evaluate.h"
#include "sim/nominal_walker.h"
#include "sim/render/render.h"
#include "sim/world.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>

namespace sim {

using guidance::Mode;
using guidance::StepCommand;
using Clock = std::chrono::steady_clock;

static double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Runner::Impl {
  RunnerOptions options;
  std::shared_ptr<const Scenario> scenario;
  std::shared_ptr<const guidance::RobotModel> robot;
  std::unique_ptr<World> world;
  std::unique_ptr<guidance::StepSource> source;
  SourceFactory factory;

  // Run state, touched by the loop thread only.
  double t = 0.0;
  int step = 0;                 // executed steps
  Mode mode = Mode::kIdle;
  bool standing = true;
  double boundary_t = 0.0;      // sim time of the next step boundary
  double step_start_t = 0.0;
  StepCommand command;
  bool ended = false;
  int last_estimate_step = -1;
  int published_step = -1;  // what latest_result was copied at
  size_t published_stops = 0;
  std::string published_outcome;
  std::vector<bool> event_done;
  RunResult result;
  std::vector<double> perception_ms, planning_ms, cycle_ms;
  Clock::time_point wall_start = Clock::now();
  struct PendingApproach { std::string obstacle; std::string action; double planned_gap; };
  std::optional<PendingApproach> approach;
  std::shared_ptr<const cv::Mat> left, right;
  Eigen::Isometry3d image_X_FC = Eigen::Isometry3d::Identity();
  unsigned long image_seq = 0, seq = 0;

  // Shared with other threads.
  mutable std::mutex mu;
  std::deque<Command> queue;
  bool stop_requested = false;
  std::shared_ptr<const guidance::Snapshot> latest;
  RunResult latest_result;

  void Init(Scenario s, guidance::RobotModel r) {
    auto sc = std::make_shared<const Scenario>(std::move(s));
    auto rb = std::make_shared<const guidance::RobotModel>(std::move(r));
    world = std::make_unique<World>(*sc, *rb);
    const guidance::Pose2 start{sc->start_x, sc->start_y, sc->start_yaw};
    source = factory ? factory(*sc, *rb) : std::make_unique<NominalWalker>(*rb, start);
    source->SetGoal({sc->goal_x, sc->goal_y, sc->goal_tolerance});
    // The robot stands through one step period first: the guidance sees the scene before it walks.
    t = 0.0, step = 0, standing = true, boundary_t = rb->cycle.duration_s, step_start_t = 0.0, ended = false;
    mode = options.autostart ? Mode::kWalking : Mode::kIdle;
    event_done.assign(sc->events.size(), false);
    result = RunResult{};
    result.scenario = sc->name;
    result.seed = sc->noise.seed;
    perception_ms.clear(), planning_ms.clear(), cycle_ms.clear();
    approach.reset();
    last_estimate_step = -1;
    published_step = -1, published_stops = 0, published_outcome.clear();
    wall_start = Clock::now();
    {
      std::lock_guard lock(mu);
      scenario = sc;
      robot = rb;
    }
    Publish();
  }

  double StepDuration() const { return robot->cycle.duration_s; }

  void ApplyEvents(bool at_step_boundary) {
    for (size_t i = 0; i < scenario->events.size(); ++i) {
      if (event_done[i]) continue;
      const Event& e = scenario->events[i];
      const bool due = (e.at_step && at_step_boundary && step >= *e.at_step) || (e.at_time_s && t >= *e.at_time_s);
      if (!due) continue;
      event_done[i] = true;
      if (e.add) world->AddObstacle(*e.add);
      if (e.remove) world->RemoveObstacle(*e.remove);
    }
  }

  void Apply(Command& c) {
    std::visit(
        [&](auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, SetGoal>) {
            auto s = std::make_shared<Scenario>(*scenario);
            s->goal_x = v.goal.x, s->goal_y = v.goal.y, s->goal_tolerance = v.goal.tolerance;
            std::lock_guard lock(mu);
            scenario = s;
            source->SetGoal(v.goal);
            if (mode == Mode::kReached) mode = Mode::kIdle;
          } else if constexpr (std::is_same_v<T, Start>) {
            if (mode != Mode::kFailed) mode = Mode::kWalking;
          } else if constexpr (std::is_same_v<T, Stop>) {
            if (mode == Mode::kWalking || mode == Mode::kBlocked)
              result.stops.push_back({step, "operator", "", std::nullopt});
            if (mode != Mode::kFailed) mode = Mode::kStopped;
          } else if constexpr (std::is_same_v<T, Reset>) {
            Init(std::move(v.scenario), std::move(v.robot));
          } else if constexpr (std::is_same_v<T, AddObstacle>) {
            world->AddObstacle(v.obstacle);
          } else if constexpr (std::is_same_v<T, RemoveObstacle>) {
            world->RemoveObstacle(v.id);
          }
        },
        c);
  }

  void DrainCommands() {
    std::deque<Command> todo;
    {
      std::lock_guard lock(mu);
      todo.swap(queue);
      stop_requested = false;
    }
    for (auto& c : todo) Apply(c);
  }

  void End(const std::string& outcome) {
    result.outcome = outcome;
    ended = options.end_when_done;
    if (outcome == "reached_goal") mode = Mode::kReached;
    else if (outcome == "blocked") mode = Mode::kBlocked;
    else if (outcome == "stopped_by_operator") mode = Mode::kStopped;
    else if (outcome != "step_limit") mode = Mode::kFailed;
    else mode = Mode::kIdle;
    if (!options.end_when_done) {
      // The daemon stays up: the robot stands until the operator resets or sets a new goal.
      standing = true;
    }
  }

  // The true obstacle a believed one (S_F) stands for: the nearest true base within 0.5 m of its centre.
  const SimObstacle* Match(const guidance::Obstacle& est) const {
    const Eigen::Isometry3d X_WF = world->StanceFootWorld();
    const Eigen::Vector2d c_W = X_WF.translation().head<2>() + X_WF.linear().topLeftCorner<2, 2>() * est.pose.p();
    const SimObstacle* best = nullptr;
    double best_d = 0.5;
    for (const auto& o : world->obstacles()) {
      const double d = DistanceToBase(o, c_W);
      if (d < best_d) best_d = d, best = &o;
    }
    return best;
  }

  std::string MatchId(int map_id) const {
    for (const auto& est : source->MapInFoot())
      if (est.id == map_id)
        if (const SimObstacle* o = Match(est)) return o->id;
    return {};
  }

  // The truth's judgement of arrival: the point between both soles within the goal's tolerance.
  bool AtGoal() const {
    return (world->Centre() - Eigen::Vector2d(scenario->goal_x, scenario->goal_y)).norm() <= scenario->goal_tolerance;
  }

  // Floor distance from the stance foot's origin to a base polygon given in S_F (0 inside).
  static double DistanceFromOrigin(const guidance::Polygon2& poly) {
    return guidance::PointInPolygon(poly, {0, 0}) ? 0.0 : guidance::DistanceToBoundary(poly, {0, 0});
  }

  void RecordEstimates() {
    if (step == last_estimate_step) return;  // one entry per step, also while standing
    last_estimate_step = step;
    const auto map = source->MapInFoot();
    const Eigen::Isometry3d X_WF = world->StanceFootWorld();
    const guidance::Pose2 X_FW = guidance::Pose2::From3d(X_WF).Inverse();
    for (const auto& est : map) {
      EstimateRecord e;
      e.step = step;
      e.cls = guidance::Name(est.cls);
      const auto poly = guidance::RectangleCorners(est.pose.p(), est.pose.yaw, est.length, est.width);
      e.distance = DistanceFromOrigin(poly);
      e.size = {est.length, est.width, est.height};
      if (const SimObstacle* o = Match(est)) {
        const auto tru = TrueObstacle(*o, *robot);
        e.obstacle = o->id;
        e.true_class = guidance::Name(tru.cls);
        guidance::Polygon2 tpoly;
        for (const auto& p : BaseFootprint(*o)) tpoly.push_back(X_FW.Apply(p));
        e.true_distance = DistanceFromOrigin(tpoly);
        e.true_size = {tru.length, tru.width, tru.height};
      }
      if (e.obstacle.empty()) e.true_class = "none";
      result.estimates.push_back(e);
    }
  }

  void BeginStepOrStand() {
    DrainCommands();
    if (ended) return;
    ApplyEvents(true);
    step_start_t = t;  // a stand lasts one step period too, with its own steady phase
    if (mode != Mode::kWalking && mode != Mode::kBlocked) {
      standing = true;
      boundary_t = t + StepDuration();
      return;
    }
    guidance::CycleTiming timing;
    const auto t0 = Clock::now();
    command = source->NextStep(world->stance(), &timing);
    planning_ms.push_back(timing.planning_ms >= 0 ? timing.planning_ms : MsSince(t0));
    RecordEstimates();
    if (command.kind == StepCommand::Kind::kStep) {
      if (mode == Mode::kBlocked && !result.stops.empty() && !result.stops.back().resumed_step)
        result.stops.back().resumed_step = step;
      mode = Mode::kWalking;
      approach.reset();
      if (command.approach_obstacle >= 0) {
        for (const auto& est : source->MapInFoot())
          if (est.id == command.approach_obstacle)
            if (const SimObstacle* o = Match(est))
              approach = PendingApproach{o->id, o->kind == SimObstacle::Kind::kStairs ? "climb" : "step_over",
                                         command.approach_gap};
      }
      world->BeginStep(command);
      standing = false;
      boundary_t = t + StepDuration();
    } else {
      standing = true;
      boundary_t = t + StepDuration();
      if (command.reason == "reached_goal") {
        // The guidance believes it has arrived; the truth decides (else it stands until the limits).
        if (AtGoal()) End("reached_goal");
        return;
      }
      if (mode != Mode::kBlocked) {
        mode = Mode::kBlocked;
        result.stops.push_back({step, command.reason, MatchId(command.blocking_obstacle), std::nullopt});
      }
    }
  }

  void FinishStep() {
    const StepOutcome out = world->EndStep();
    FootholdRecord f;
    f.step = step;
    f.foot = guidance::Name(command.swing);
    f.x = out.landed.pose.x, f.y = out.landed.pose.y, f.z = out.landed.z, f.yaw = out.landed.pose.yaw;
    f.planned_x = out.planned.pose.x, f.planned_y = out.planned.pose.y, f.planned_z = out.planned.z;
    f.planned_yaw = out.planned.pose.yaw;
    f.primitive = command.primitive;
    result.footholds.push_back(f);
    if (approach) {
      // Signed error along the walking direction: where the toe landed relative to the true near
      // edge, minus where it was meant to land relative to the estimated edge (seed 000 Fig. 8). Both
      // gaps are taken straight ahead of the toe: to the nearest corner of a 1.2 m wide riser, a foot
      // landing turned by 0.7 deg had counted as 7 mm off.
      for (const auto& o : world->obstacles()) {
        if (o.id != approach->obstacle) continue;
        const Eigen::Vector2d dir(std::cos(out.landed.pose.yaw), std::sin(out.landed.pose.yaw));
        const Eigen::Vector2d toe = out.landed.pose.p() + 0.5 * robot->foot.length * dir;
        const double true_gap = guidance::DistanceAhead(BaseFootprint(o), toe, dir);
        result.approach.push_back({o.id, approach->action, approach->planned_gap - true_gap});
      }
      approach.reset();
    }
    ++step;
    if (out.violation) {
      result.collisions.push_back({step - 1, out.violation->obstacle, out.violation->part});
      End(out.violation->part == "area" ? "left_area" : "collision");
      return;
    }
    source->OnStepDone(out.odometry);
    if (AtGoal()) End("reached_goal");
  }

  void CheckLimits() {
    if (ended || mode == Mode::kReached || mode == Mode::kFailed) return;
    if (step >= scenario->max_steps || t >= scenario->max_time_s) {
      if (!options.end_when_done) return;
      End(mode == Mode::kBlocked ? "blocked" : mode == Mode::kStopped ? "stopped_by_operator" : "step_limit");
    }
  }

  void Frame(double phase) {
    const bool steady = world->Steady(phase);
    const bool for_guidance = (mode == Mode::kWalking || mode == Mode::kBlocked) && source->WantsFrame(steady);
    const bool for_display = options.images_in_snapshot;
    if (!options.render_images || !(for_guidance || for_display)) return;
    const auto t0 = Clock::now();
    const auto cams = world->FrameCameras(phase);
    RenderOptions ro;
    ro.image_sigma = scenario->noise.image_sigma;
    ro.blur_sigma = scenario->noise.blur_sigma;
    ro.extra_blur = steady ? 0.0 : 0.8;
    const auto images = RenderStereo(world->geometry(), world->Camera(), cams.X_WC, ro, world->NextImageSeed());
    if (images.empty()) return;  // a camera pose the renderer refuses gives no frame
    if (for_guidance) {
      guidance::Frame f;
      f.t = t, f.step = step, f.phase = phase, f.steady = steady;
      f.left = images.left, f.right = images.right;
      f.X_FC = cams.X_FC;
      f.camera = world->Camera();
      const auto timing = source->OnFrame(f);
      if (timing.perception_ms >= 0) perception_ms.push_back(timing.perception_ms);
    }
    if (for_display) {
      left = std::make_shared<const cv::Mat>(images.left);
      right = std::make_shared<const cv::Mat>(images.right);
      image_X_FC = cams.X_FC;
      ++image_seq;
    }
    cycle_ms.push_back(MsSince(t0));
  }

  void Publish() {
    auto s = std::make_shared<guidance::Snapshot>();
    s->seq = ++seq;
    s->t = t;
    s->step = step;
    s->mode = mode;
    s->phase = std::clamp((t - step_start_t) / StepDuration(), 0.0, 1.0);
    s->steady = world->Steady(s->phase);
    s->scenario = scenario->name;
    s->outcome = result.outcome;
    if (source) source->FillSnapshot(*s);
    s->goal = guidance::Goal{scenario->goal_x, scenario->goal_y, scenario->goal_tolerance};
    if (world) {
      const double phase = standing ? 0.0 : std::clamp((t - step_start_t) / StepDuration(), 0.0, 1.0);
      guidance::TruthView truth;
      for (const auto& o : world->obstacles()) {
        truth.obstacles.push_back(TrueObstacle(o, *robot));
        truth.kinds.push_back(Name(o.kind));
      }
      auto& r = truth.robot;
      r.stance = world->stance();
      r.stance_pose = world->stance_foot().pose;
      r.stance_z = world->stance_foot().z;
      r.swing = world->SwingPosition(phase, &r.swing_yaw);
      r.pan = world->pan(), r.tilt = world->tilt();
      // The believed swing foot: the true one relative to the true stance foot, put on the belief.
      const guidance::Pose2 rel = r.stance_pose.Inverse().Compose({r.swing.x(), r.swing.y(), r.swing_yaw});
      const guidance::Pose2 sw = s->robot.stance_pose.Compose(rel);
      s->robot.swing = {sw.x, sw.y, r.swing.z()};
      s->robot.swing_yaw = sw.yaw;
      s->robot.pan = r.pan, s->robot.tilt = r.tilt;
      s->truth = std::move(truth);
    }
    s->left = left, s->right = right, s->image_seq = image_seq, s->image_X_FC = image_X_FC;
    if (world) s->camera = world->Camera();
    // The result grows with the run: copy it when it can have changed (a step, a stop, the end),
    // not on every frame.
    const bool result_changed = step != published_step || result.stops.size() != published_stops || ended ||
                                result.outcome != published_outcome;
    std::optional<RunResult> snapshot_result;
    if (result_changed) {
      snapshot_result = result;
      Finalise(*snapshot_result);
      published_step = step, published_stops = result.stops.size(), published_outcome = result.outcome;
    }
    std::lock_guard lock(mu);
    latest = std::move(s);
    if (snapshot_result) latest_result = std::move(*snapshot_result);
  }

  void Finalise(RunResult& r) const {
    r.steps = step;
    r.sim_time_s = t;
    r.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
    r.perception_ms = ComputePercentiles(perception_ms);
    r.planning_ms = ComputePercentiles(planning_ms);
    r.cycle_ms = ComputePercentiles(cycle_ms);
  }

  bool Tick() {
    if (ended) return false;
    if (t >= boundary_t - 1e-9) {
      if (!standing) FinishStep();
      if (!ended) BeginStepOrStand();
    } else {
      bool stop;
      {
        std::lock_guard lock(mu);
        stop = stop_requested;
      }
      if (stop && standing) BeginStepOrStand();  // standing: honour a stop at once
    }
    if (!ended) {
      t += 1.0 / scenario->camera.fps;
      ApplyEvents(false);
      Frame(std::clamp((t - step_start_t) / StepDuration(), 0.0, 1.0));
      CheckLimits();
    }
    Publish();
    return !ended;
  }
};

Runner::Runner(Scenario scenario, guidance::RobotModel robot, RunnerOptions options, SourceFactory factory)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->factory = std::move(factory);
  impl_->Init(std::move(scenario), std::move(robot));
}

Runner::~Runner() = default;

bool Runner::Tick() { return impl_->Tick(); }
double Runner::FramePeriod() const { return 1.0 / impl_->scenario->camera.fps; }
bool Runner::Finished() const { return impl_->ended; }

void Runner::Push(Command command) {
  std::lock_guard lock(impl_->mu);
  if (std::holds_alternative<Stop>(command)) impl_->stop_requested = true;
  impl_->queue.push_back(std::move(command));
}

std::shared_ptr<const guidance::Snapshot> Runner::Latest() const {
  std::lock_guard lock(impl_->mu);
  return impl_->latest;
}

std::shared_ptr<const Scenario> Runner::CurrentScenario() const {
  std::lock_guard lock(impl_->mu);
  return impl_->scenario;
}

std::shared_ptr<const guidance::RobotModel> Runner::CurrentRobot() const {
  std::lock_guard lock(impl_->mu);
  return impl_->robot;
}

RunResult Runner::Result() const {
  std::lock_guard lock(impl_->mu);
  return impl_->latest_result;
}

}  // namespace sim
