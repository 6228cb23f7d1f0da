#include "guidance/cycle/guidance.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace guidance {

std::string GuidanceOptions::Validate() const {
  for (const std::string& e : {perception.Validate(), map.Validate(), planner.Validate(), gaze.Validate()})
    if (!e.empty()) return e;
  if (!(deadline_ms > 0)) return "deadline_ms: must be > 0";
  if (!(max_deadline_ms >= deadline_ms)) return "max_deadline_ms: must be >= deadline_ms";
  if (budget_nodes < 0) return "budget_nodes: must be >= 0";
  if (max_untrusted_steps < 1) return "max_untrusted_steps: must be >= 1";
  if (!(arrival_fraction > 0 && arrival_fraction <= 1)) return "arrival_fraction: must be in (0, 1]";
  if (!(boundary_gain >= 0 && boundary_gain <= 1)) return "boundary_gain: must be in [0, 1]";
  if (!(boundary_max_offset >= 0 && boundary_max_yaw >= 0)) return "boundary_max_*: must be >= 0";
  if (!(boundary_gate >= 0 && boundary_gate_per_m >= 0 && boundary_gate_max >= 0))
    return "boundary_gate, boundary_gate_per_m, boundary_gate_max: must be >= 0";
  if (!(max_view_range > 0)) return "max_view_range: must be > 0";
  if (!(boundary_explained_distance >= 0)) return "boundary_explained_distance: must be >= 0";
  if (!(unexplained_depth > 0 && unexplained_height > 0)) return "unexplained_depth, unexplained_height: must be > 0";
  if (!(unexplained_min_length > 0)) return "unexplained_min_length: must be > 0";
  if (!(unexplained_track_distance >= 0)) return "unexplained_track_distance: must be >= 0";
  if (max_steps_without_progress < 1) return "max_steps_without_progress: must be >= 1";
  if (cut_search_patience < 0) return "cut_search_patience: must be >= 0";
  if (!(progress_min >= 0)) return "progress_min: must be >= 0";
  return {};
}

namespace {

double Side(Foot swing) { return swing == Foot::kLeft ? 1.0 : -1.0; }

Polygon2 Transform(const Polygon2& poly, const Pose2& X) {
  Polygon2 out;
  out.reserve(poly.size());
  for (const auto& p : poly) out.push_back(X.Apply(p));
  return out;
}

}  // namespace

Guidance::Guidance(RobotModel robot, Mission mission, GuidanceOptions options)
    : robot_(std::move(robot)), mission_(std::move(mission)), options_(std::move(options)), map_(options_.map) {
  const double h = 0.5 * robot_.stance_width;
  stance_ = mission_.first_stance;
  X_WF_ = mission_.start.Compose({0, stance_ == Foot::kRight ? -h : h, 0});
  swing_F_ = {0, Side(Other(stance_)) * robot_.stance_width, 0};
  limit_scale_ = 1.0;
}

void Guidance::SetGoal(const Goal& goal) {
  const bool same = goal.x == mission_.goal.x && goal.y == mission_.goal.y;
  mission_.goal = goal;
  if (!same) next_waypoint_ = mission_.waypoints.size();  // an operator's goal: go there directly
  progress_target_ = static_cast<size_t>(-1);
}

Polygon2 Guidance::ToFoot(const Polygon2& poly_W) const { return Transform(poly_W, X_WF_.Inverse()); }

Polygon2 Guidance::VisibleFloor(const Frame& f) const {
  // The floor inside the view frustum, cut at max_view_range: convex, so the hull of the image
  // border's floor points (and of range-limited points along rays that miss) is the region.
  const auto& K = f.camera.intrinsics;
  const Eigen::Vector3d o = f.X_FC.translation();
  Polygon2 pts;
  const int n = 12;
  for (int i = 0; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    for (const Eigen::Vector2d& uv : {Eigen::Vector2d(s * (K.width - 1), 0), Eigen::Vector2d(s * (K.width - 1), K.height - 1),
                                     Eigen::Vector2d(0, s * (K.height - 1)), Eigen::Vector2d(K.width - 1, s * (K.height - 1))}) {
      const auto hit = BackProjectToPlane(K, f.X_FC, uv, 0.0);
      const Eigen::Vector3d d = f.X_FC.linear() * PixelRay(K, uv);
      Eigen::Vector2d flat = d.head<2>();
      if (flat.norm() < 1e-9) continue;
      flat.normalize();
      if (hit && (hit->head<2>() - o.head<2>()).norm() <= options_.max_view_range) pts.push_back(hit->head<2>());
      else if (d.z() < 0 || hit) pts.push_back(o.head<2>() + options_.max_view_range * flat);
    }
  }
  return pts.size() >= 3 ? ConvexHull(pts) : Polygon2{};
}

std::array<Polygon2, 2> Guidance::Feet() const {
  return {RectangleCorners({0, 0}, 0, robot_.foot.length, robot_.foot.width),
          RectangleCorners(swing_F_.p(), swing_F_.yaw, robot_.foot.length, robot_.foot.width)};
}

MapObservation Guidance::Plausible(const std::vector<Obstacle>& observed) const {
  // The feet stand where they stand: an observation whose base covers a foot is wrong (typically an
  // obstacle cut by the image's lower edge). Perception marks a height it could not measure with a large
  // sigma: over a known track that is a poorer view of the same obstacle (near stairs, typically), not a
  // new one. A partial view over a known box adds nothing the map has not: it would only spoil its size
  // and faces. Over a staircase it shows the next riser, which the map takes from it. Any of these, when
  // it lies on a known track, still says the obstacle is there: the track is confirmed, not measured.
  // Two exceptions name their track (MapObservation::refinements): a measured piece within a guessed
  // one replaces it, and one covering a measured piece is more of it (a staircase seen first from its
  // side), which the track grows to cover.
  const auto feet = Feet();
  MapObservation m;
  for (const auto& o : observed) {
    const Polygon2 base = RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width);
    const bool on_feet = ConvexDistance(base, feet[0]) == 0.0 || ConvexDistance(base, feet[1]) == 0.0;
    const Obstacle* track = TrackUnder(o, map_.obstacles(), 0.1);
    const bool vague = o.sigma_size >= options_.map.unmeasured_sigma;
    const bool useful = !vague && (o.fully_visible || (track && track->cls == ObstacleClass::kStairs));
    if (!on_feet && track && (MeasuresGuess(o, *track, options_.map) || ExtendsPiece(o, *track, options_.map))) {
      m.refinements.push_back({track->id, o});
    } else if (!on_feet && (!track || useful)) {
      m.obstacles.push_back(o);
    } else if (track && std::find(m.confirmed_ids.begin(), m.confirmed_ids.end(), track->id) == m.confirmed_ids.end()) {
      m.confirmed_ids.push_back(track->id);
    }
  }
  return m;
}

std::vector<Obstacle> Guidance::UnexplainedBoundary(const Observation& obs) const {
  // Perception knows the boundary only as a dark edge reaching the image's border; the guidance knows
  // where the area's edges are. A wall across the view looks the same, and walking on would walk into
  // it: an edge that no known edge explains is an obstacle's near face until its place is seen free.
  std::vector<Obstacle> out;
  if (mission_.area.size() < 3) return out;
  const Eigen::Vector2d camera_F = last_X_FC_.translation().head<2>();
  Eigen::Vector2d view_F = last_X_FC_.linear().col(2).head<2>();  // the optical axis on the floor
  if (view_F.norm() < 1e-9) return out;
  const auto feet = Feet();
  std::vector<std::array<Eigen::Vector2d, 2>> edges = obs.boundary_F;
  edges.insert(edges.end(), obs.edge_like_F.begin(), obs.edge_like_F.end());
  for (const auto& e : edges) {
    const Eigen::Vector2d a = X_WF_.Apply(e[0]), b = X_WF_.Apply(e[1]);
    const double len = (b - a).norm();
    if (len < options_.unexplained_min_length) continue;
    if (!PointInPolygon(mission_.area, 0.5 * (a + b))) continue;  // beyond the area: never walked on
    bool explained = false;
    for (size_t i = 0; i < mission_.area.size() && !explained; ++i) {
      const Eigen::Vector2d p = mission_.area[i], q = mission_.area[(i + 1) % mission_.area.size()];
      explained = DistancePointSegment(a, p, q) <= options_.boundary_explained_distance &&
                  DistancePointSegment(b, p, q) <= options_.boundary_explained_distance;
    }
    if (explained) continue;
    // Near a barrier, a staircase or a fully seen box: a close-up of its faces or risers cut by the
    // image's edges, often misplaced (the map refines the track from what perception reports). Wall
    // tracks are partly seen boxes, so the next piece of a wall still adds to it.
    bool on_track = false;
    const Eigen::Vector2d mid_F = 0.5 * (e[0] + e[1]);
    for (size_t i = 0; i < map_.obstacles().size() && !on_track; ++i) {
      const Obstacle& t = map_.obstacles()[i];
      if (t.cls == ObstacleClass::kGoAround && !t.fully_visible) continue;
      const Polygon2 fp = RectangleCorners(t.pose.p(), t.pose.yaw, t.length, t.width);
      on_track = PointInPolygon(fp, mid_F) || DistanceToBoundary(fp, mid_F) <= options_.unexplained_track_distance;
    }
    // Behind the camera's floor point (a hypothesis around the robot itself): no face it walks into.
    const bool behind = (mid_F - camera_F).dot(view_F) <= 0;
    if (on_track || behind) continue;
    Obstacle o;
    o.cls = ObstacleClass::kGoAround;
    const Eigen::Vector2d along = (e[1] - e[0]) / len;
    Eigen::Vector2d away(-along.y(), along.x());
    if (away.dot(mid_F - camera_F) < 0) away = -away;
    const Eigen::Vector2d centre = mid_F + 0.5 * options_.unexplained_depth * away;
    o.pose = {centre.x(), centre.y(), std::atan2(away.y(), away.x())};
    o.length = options_.unexplained_depth, o.width = len, o.height = options_.unexplained_height;
    o.sigma_pos = o.sigma_yaw = 0.02;
    o.sigma_size = options_.map.unmeasured_sigma;
    o.fully_visible = false;
    const Polygon2 base = RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width);
    if (ConvexDistance(base, feet[0]) == 0.0 || ConvexDistance(base, feet[1]) == 0.0) continue;  // stepped over
    out.push_back(o);
  }
  return out;
}

int Guidance::OutdatedFrom() const {
  if (plan_.steps.empty()) return -1;
  const StepChecker checker(map_.obstacles(), mission_.area.size() >= 3 ? ToFoot(mission_.area) : Polygon2{}, robot_,
                            options_.planner.check);
  const Pose2 X_FP = X_WF_.Inverse().Compose(plan_X_WF_);  // the planning stance frame, seen from now
  for (size_t i = 0; i < plan_.steps.size(); ++i)
    if (!checker.CheckStance(X_FP.Compose(plan_.steps[i].pose)).ok) return static_cast<int>(i);
  return -1;
}

CycleTiming Guidance::OnFrame(const Frame& frame) {
  CycleTiming timing;
  if (!frame.steady) return timing;
  const Observation obs = Perceive(frame, robot_, options_.perception);
  timing.perception_ms = obs.timing.total_ms;
  lines_ = obs.segments;
  last_X_FC_ = frame.X_FC;
  last_fy_ = frame.camera.intrinsics.fy;
  last_height_ = frame.camera.intrinsics.height;
  if (!obs.flags.Trusted()) return timing;  // nothing from an untrusted frame enters the map
  free_region_F_ = obs.free_region;
  MapObservation m = Plausible(obs.obstacles);
  for (Obstacle& o : UnexplainedBoundary(obs)) m.obstacles.push_back(std::move(o));
  m.visible_F = VisibleFloor(frame);
  m.free_region_F = obs.free_region;
  m.held_F = obs.rejected_F;
  for (const auto& e : obs.boundary_F) m.boundary_F.insert(m.boundary_F.end(), {e[0], e[1]});
  map_.Update(m);
  plan_outdated_from_ = OutdatedFrom();
  if (!trusted_this_step_) CorrectFromBoundary(obs);
  trusted_this_step_ = true;
  return timing;
}

double Guidance::BoundaryGate() const {
  return std::min(options_.boundary_gate + options_.boundary_gate_per_m * walked_since_correction_, options_.boundary_gate_max);
}

void Guidance::CorrectFromBoundary(const Observation& obs) {
  // Seed 000 section 2: the walking direction is corrected from the seen boundary of the walking
  // area. Each seen edge is matched to the known edge it most likely is; the mean yaw and offset
  // disagreement, when small, corrects the believed pose.
  if (mission_.area.size() < 3 || options_.boundary_gain <= 0) return;
  double sum_yaw = 0, n_yaw = 0;
  Eigen::Vector2d sum_off = Eigen::Vector2d::Zero();
  double n_off = 0;
  for (const auto& e : obs.boundary_F) {
    const Eigen::Vector2d a = X_WF_.Apply(e[0]), b = X_WF_.Apply(e[1]);
    if ((b - a).norm() < 0.3) continue;  // short pieces say little about direction
    const Eigen::Vector2d mid = 0.5 * (a + b);
    const double seen_dir = std::atan2(b.y() - a.y(), b.x() - a.x());
    int best = -1;
    double best_d = options_.boundary_max_offset;
    double best_dyaw = 0;
    for (size_t i = 0; i < mission_.area.size(); ++i) {
      const Eigen::Vector2d p = mission_.area[i], q = mission_.area[(i + 1) % mission_.area.size()];
      double dyaw = WrapAngle(std::atan2(q.y() - p.y(), q.x() - p.x()) - seen_dir);
      if (std::abs(dyaw) > kPi / 2) dyaw = WrapAngle(dyaw + kPi);  // edges have no direction
      if (std::abs(dyaw) > options_.boundary_max_yaw) continue;
      const double d = DistancePointSegment(mid, p, q);
      if (d < best_d) best = static_cast<int>(i), best_d = d, best_dyaw = dyaw;
    }
    if (best < 0) continue;
    const Eigen::Vector2d p = mission_.area[best], q = mission_.area[(best + 1) % mission_.area.size()];
    const Eigen::Vector2d t = (q - p).normalized();
    const Eigen::Vector2d nrm(-t.y(), t.x());
    const double off = (p - mid).dot(nrm);  // move the seen edge onto the known one along its normal
    if (std::abs(off) > BoundaryGate()) continue;
    sum_yaw += best_dyaw, n_yaw += 1;
    sum_off += off * nrm, n_off += 1;
  }
  if (n_yaw == 0) return;
  const double dyaw = options_.boundary_gain * sum_yaw / n_yaw;
  const Eigen::Vector2d doff = options_.boundary_gain * sum_off / n_off;
  // Rotate about the camera's floor point (what was seen), then shift.
  const Eigen::Vector2d pivot = X_WF_.Apply(last_X_FC_.translation().head<2>());
  const Pose2 R{0, 0, dyaw};
  const Eigen::Vector2d p = pivot + R.Apply(X_WF_.p() - pivot) + doff;
  X_WF_ = {p.x(), p.y(), WrapAngle(X_WF_.yaw + dyaw)};
  walked_since_correction_ = 0.0;
}

StepCommand Guidance::NextStep(Foot stance, CycleTiming* timing) {
  stance_ = stance;
  StepCommand c;
  c.kind = StepCommand::Kind::kStand;
  c.pan = gaze_.pan, c.tilt = gaze_.tilt;

  // Targets in S_F; a waypoint counts as visited once the robot's centre is near it.
  const Eigen::Vector2d centre_F = 0.5 * swing_F_.p();
  const Pose2 X_FW = X_WF_.Inverse();
  while (next_waypoint_ < mission_.waypoints.size() &&
         (X_FW.Apply(mission_.waypoints[next_waypoint_]) - centre_F).norm() < 2 * mission_.goal.tolerance)
    ++next_waypoint_;
  const Eigen::Vector2d goal_F = X_FW.Apply({mission_.goal.x, mission_.goal.y});
  std::vector<Eigen::Vector2d> waypoints_F;
  for (size_t i = next_waypoint_; i < mission_.waypoints.size(); ++i) waypoints_F.push_back(X_FW.Apply(mission_.waypoints[i]));
  const Eigen::Vector2d target_F = waypoints_F.empty() ? goal_F : waypoints_F.front();

  // Head: look where the next step's information comes from (held during the coming step).
  const Eigen::Vector3d camera_F(0.5 * swing_F_.x + robot_.head.forward, 0.5 * swing_F_.y, robot_.head.height);
  const double vfov = last_fy_ > 0 ? 2.0 * std::atan(0.5 * last_height_ / last_fy_) : DegToRad(42.0);
  gaze_ = ChooseGaze(map_.obstacles(), target_F, camera_F, vfov, robot_.head, options_.gaze);
  c.pan = gaze_.pan, c.tilt = gaze_.tilt;

  untrusted_steps_ = trusted_this_step_ ? 0 : untrusted_steps_ + 1;
  trusted_this_step_ = false;
  const double tolerance = options_.arrival_fraction * mission_.goal.tolerance;
  if ((goal_F - centre_F).norm() <= tolerance && waypoints_F.empty()) {
    c.reason = "reached_goal";
    plan_ = {};
    plan_.status = PlanResult::Status::kFound;
    return last_command_ = c;
  }
  if (untrusted_steps_ >= options_.max_untrusted_steps) {
    c.reason = "perception_failure";
    return last_command_ = c;
  }
  if (progress_target_ != next_waypoint_) {
    progress_target_ = next_waypoint_;
    best_target_distance_ = 1e300;
    steps_without_progress_ = 0;
  }
  const double target_distance = (target_F - centre_F).norm();
  if (target_distance < best_target_distance_ - options_.progress_min) {
    best_target_distance_ = target_distance;
    steps_without_progress_ = 0;
  } else if (last_command_.kind == StepCommand::Kind::kStep) {
    ++steps_without_progress_;
  }

  {
    // The feet stand where they stand: a riser or a tread mapped a little off under one moves to fit it.
    const auto feet = Feet();
    map_.FitStairsToFeet({{feet[0], 0.0}, {feet[1], swing_z_F_}});
  }
  PlanRequest req;
  req.stance = stance;
  req.previous_step_length = previous_length_;
  req.swing_pose = swing_F_;
  req.swing_z = swing_z_F_;
  req.goal = goal_F;
  req.goal_tolerance = tolerance;
  req.waypoints = waypoints_F;
  req.obstacles = map_.obstacles();
  if (mission_.area.size() >= 3) req.area_F = ToFoot(mission_.area);
  req.continuation = continuation_;
  PlannerOptions planner = options_.planner;
  // The area is where the believed pose puts it: the feet keep inside it by what the odometry can have
  // drifted since the last correction from the seen boundary.
  planner.check.area_margin = std::max(planner.check.area_margin, BoundaryGate());
  if (options_.budget_nodes > 0) {
    req.deadline_ms = 0.0;
    planner.max_nodes = static_cast<long>(options_.budget_nodes * limit_scale_);
  } else {
    req.deadline_ms = options_.deadline_ms * limit_scale_;
  }
  plan_ = PlanSteps(req, robot_, planner);
  plan_X_WF_ = X_WF_, plan_stance_z_W_ = stance_z_W_;
  plan_outdated_from_ = -1;
  if (timing) timing->planning_ms = plan_.planning_ms;
  continuation_.clear();
  if (plan_.reaches_target)
    for (size_t i = 1; i < plan_.steps.size(); ++i) continuation_.push_back(plan_.steps[i].primitive_index);

  using S = PlanResult::Status;
  if (plan_.steps.empty()) {
    if (plan_.status == S::kDeadline) {
      // Stand and search longer next time.
      limit_scale_ = std::min(options_.max_deadline_ms / options_.deadline_ms, 2 * limit_scale_);
      c.reason = "planning_deadline";
    } else if (plan_.status == S::kInvalidInput) {
      c.reason = "invalid_input";
    } else {
      c.reason = "no_feasible_sequence";
      c.blocking_obstacle = plan_.refusal.obstacle_id;
    }
    return last_command_ = c;
  }
  if (plan_.status == S::kDeadline && !plan_.reaches_target && steps_without_progress_ >= options_.cut_search_patience)
    limit_scale_ = std::min(options_.max_deadline_ms / options_.deadline_ms, 2 * limit_scale_);
  else
    limit_scale_ = 1.0;
  if (steps_without_progress_ >= options_.max_steps_without_progress) {
    if (!plan_.reaches_target) {
      c.reason = "no_progress";
      double nearest = 1e300;  // what it is stuck at: the mapped obstacle nearest the robot
      const Polygon2 centre{centre_F};
      for (const auto& o : map_.obstacles()) {
        const double d = ConvexDistance(RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width), centre);
        if (d < nearest) nearest = d, c.blocking_obstacle = o.id;
      }
      return last_command_ = c;
    }
    steps_without_progress_ = 0;
    best_target_distance_ = target_distance;
  }
  const PlannedStep& s = plan_.steps.front();
  c.kind = StepCommand::Kind::kStep;
  c.swing = s.foot;
  c.target = s.pose;
  c.target_z = s.z;
  c.clearance = s.clearance;
  c.swing_height = s.apex_z;
  c.primitive = s.primitive;
  // The executed swing is the planner's profile: Delta_b and Delta_a scaled down together on short steps.
  const double length = (s.pose.p() - swing_F_.p()).norm();
  const double db = robot_.margins.delta_b, da = robot_.margins.delta_a;
  const double scale = db + da > length ? length / (db + da) : 1.0;
  c.lift_run = db * scale, c.lower_run = da * scale;
  if (s.vertical_lift) c.lift_run = 0.0, c.lower_run = std::min(da, length);  // SwingProfile's vertical lift
  planned_length_ = s.primitive_index >= 0 && s.primitive_index < static_cast<int>(robot_.primitives.size())
                        ? robot_.primitives[s.primitive_index].length
                        : s.pose.x;

  // The last foot before an obstacle to stride over or climb: its planned gap to the near edge.
  if (plan_.steps.size() >= 2) {
    const PlannedStep& next = plan_.steps[1];
    const Eigen::Vector2d d(std::cos(s.pose.yaw), std::sin(s.pose.yaw));
    const Eigen::Vector2d toe = s.pose.p() + 0.5 * robot_.foot.length * d;
    const Eigen::Vector2d heel_next = next.pose.p() - 0.5 * robot_.foot.length * d;
    for (const auto& o : map_.obstacles()) {
      if (o.cls == ObstacleClass::kGoAround) continue;
      const Polygon2 base = RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width);
      bool ahead = false;  // the toe's line meets it: the foot stands before it, not beside it
      const double gap = DistanceAhead(base, toe, d, &ahead);
      if (ahead && gap >= 0 && DistanceAhead(base, heel_next, d) < 0) {
        c.approach_obstacle = o.id;
        c.approach_gap = gap;
      }
    }
  }
  return last_command_ = c;
}

void Guidance::OnStepDone(const Odometry& odometry) {
  map_.MoveToNextFoot(odometry);
  X_WF_ = X_WF_.Compose(odometry.X_F0F1);
  walked_since_correction_ += 0.5 * odometry.X_F0F1.p().norm();  // about the robot centre's travel
  stance_z_W_ += odometry.dz;
  swing_F_ = odometry.X_F0F1.Inverse();  // the old stance foot, seen from the new one
  swing_z_F_ = -odometry.dz;
  previous_length_ = planned_length_;
  stance_ = Other(stance_);
  const auto feet = Feet();
  map_.TrimPartialUnder({feet[0], feet[1]});
}

void Guidance::FillSnapshot(Snapshot& s) const {
  s.robot.stance = stance_;
  s.robot.stance_pose = X_WF_;
  s.robot.stance_z = stance_z_W_;
  s.robot.gaze_reason = gaze_.reason;
  s.robot.camera = X_WF_.To3d(stance_z_W_) * last_X_FC_.translation();
  s.map.clear();
  for (const auto& o : map_.obstacles()) s.map.push_back(TransformObstacle(o, X_WF_, stance_z_W_));
  s.boundary_seen = Transform(map_.boundary(), X_WF_);
  s.free_region = Transform(free_region_F_, X_WF_);
  s.lines = lines_;
  auto& p = s.plan;
  p.status = Name(plan_.status);
  if (last_command_.kind == StepCommand::Kind::kStand) p.status = last_command_.reason;
  p.footholds.clear();
  // In the frame it was planned in: after a step the robot has moved on, the plan not yet.
  for (const auto& st : plan_.steps)
    p.footholds.push_back({st.foot, plan_X_WF_.Compose(st.pose), st.z + plan_stance_z_W_, st.primitive});
  p.cost = plan_.cost;
  p.nodes_expanded = plan_.nodes_expanded;
  p.planning_ms = plan_.planning_ms;
  p.within_deadline = plan_.status != PlanResult::Status::kDeadline;
  p.refusal = plan_.refusal.detail;
  p.outdated_from = plan_outdated_from_;
}

}  // namespace guidance
