#include "guidance/map/local_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace guidance {
namespace {

bool FinitePolygon(const Polygon2& p) {
  return std::all_of(p.begin(), p.end(), [](const Eigen::Vector2d& v) { return v.allFinite(); });
}

// Step-over and go-around obstacles are both boxes; perception may re-class one as it gets closer.
bool Compatible(ObstacleClass a, ObstacleClass b) {
  return (a == ObstacleClass::kStairs) == (b == ObstacleClass::kStairs);
}

// Inverse-variance fusion of two estimates (returns the fused value, updates sigma).
double Fuse(double a, double sa, double b, double sb, double* s_out, double min_sigma) {
  const double wa = 1.0 / std::max(sa * sa, 1e-18), wb = 1.0 / std::max(sb * sb, 1e-18);
  *s_out = std::max(min_sigma, 1.0 / std::sqrt(wa + wb));
  return (wa * a + wb * b) / (wa + wb);
}

Polygon2 Footprint(const Obstacle& o) { return RectangleCorners(o.pose.p(), o.pose.yaw, o.length, o.width); }

// Inside the polygon or within margin of it.
bool NearPolygon(const Polygon2& poly, const Eigen::Vector2d& p, double margin) {
  return poly.size() >= 3 && (PointInPolygon(poly, p) || DistanceToBoundary(poly, p) <= margin);
}

bool InsideWithMargin(const Polygon2& poly, const Eigen::Vector2d& p, double margin) {
  return poly.size() >= 3 && PointInPolygon(poly, p) && DistanceToBoundary(poly, p) >= margin;
}

// The midpoint of an obstacle's face across its x at the low end (a staircase's first riser).
Eigen::Vector2d FirstRiser(const Obstacle& o) {
  return o.pose.p() - 0.5 * o.length * Eigen::Vector2d(std::cos(o.pose.yaw), std::sin(o.pose.yaw));
}

// The riser of staircase t at which staircase view a begins (from a tread, the near face of what is
// seen is the next riser), and the distance between the midpoints of the two faces.
struct RiserMatch {
  size_t k = 0;
  double distance = std::numeric_limits<double>::infinity();
};
RiserMatch MatchRiser(const Obstacle& t, const Obstacle& a) {
  const Eigen::Vector2d ut(std::cos(t.pose.yaw), std::sin(t.pose.yaw));
  const Eigen::Vector2d near_a = FirstRiser(a);
  RiserMatch m;
  double x = 0.0;  // riser k's distance from the first
  for (size_t k = 0; k < std::max<size_t>(1, t.steps.size()); ++k) {
    const double d = (FirstRiser(t) + x * ut - near_a).norm();
    if (d < m.distance) m = {k, d};
    if (k < t.steps.size()) x += t.steps[k].depth;
  }
  return m;
}

// The rectangle along yaw around the footprint `before` and the view's: centre, length and width of
// track; its height becomes the larger of both.
void CoverBoth(const Polygon2& before, const Obstacle& view, double yaw, Obstacle* track) {
  Polygon2 pts = before;
  for (const auto& c : Footprint(view)) pts.push_back(c);
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-u.y(), u.x());
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (const auto& c : pts) {
    u0 = std::min(u0, c.dot(u)), u1 = std::max(u1, c.dot(u));
    v0 = std::min(v0, c.dot(v)), v1 = std::max(v1, c.dot(v));
  }
  const Eigen::Vector2d centre = 0.5 * (u0 + u1) * u + 0.5 * (v0 + v1) * v;
  track->pose.x = centre.x(), track->pose.y = centre.y();
  track->length = u1 - u0, track->width = v1 - v0;
  track->height = std::max(track->height, view.height);
}

// Every corner of `inner` lies within margin of `outer`.
bool Within(const Polygon2& inner, const Polygon2& outer, double margin) {
  return std::all_of(inner.begin(), inner.end(), [&](const Eigen::Vector2d& c) { return NearPolygon(outer, c, margin); });
}

// Some corner of the footprint lies more than margin beyond the staircase's top end, along its axis.
bool BeyondTop(const Polygon2& footprint, const Obstacle& stairs, double margin) {
  const Eigen::Vector2d u(std::cos(stairs.pose.yaw), std::sin(stairs.pose.yaw));
  const double top = stairs.pose.p().dot(u) + 0.5 * stairs.length;
  return std::any_of(footprint.begin(), footprint.end(), [&](const Eigen::Vector2d& c) { return c.dot(u) > top + margin; });
}

}  // namespace

void LocalMap::ReplaceTrack(const Obstacle& view, Obstacle* track) const {
  const int id = track->id;
  *track = view;
  track->id = id;
  track->sigma_pos = std::max(track->sigma_pos, options_.min_sigma_pos);
  track->sigma_size = std::max(track->sigma_size, options_.min_sigma_size);
  track->sigma_yaw = std::max(track->sigma_yaw, options_.min_sigma_yaw);
}

bool LocalMap::FuseStairs(const Obstacle& a, size_t k, Obstacle* track, TrackState* state) const {
  Obstacle& t = *track;
  TrackState& s = *state;
  const size_t nt = t.steps.size(), na = a.steps.size();
  const size_t common = std::min(na, nt > k ? nt - k : 0);
  const double g = options_.face_gate + options_.gate_sigmas * std::hypot(t.sigma_size, a.sigma_size);
  const double dyaw = WrapAngle(a.pose.yaw - t.pose.yaw);
  bool agree = std::abs(dyaw) <= options_.face_yaw_gate + options_.gate_sigmas * std::hypot(t.sigma_yaw, a.sigma_yaw) &&
               std::abs(a.width - t.width) <= options_.size_gate + options_.gate_sigmas * std::hypot(t.sigma_size, a.sigma_size);
  for (size_t i = 0; i < common; ++i)
    agree = agree && std::abs(a.steps[i].depth - t.steps[k + i].depth) <= g && std::abs(a.steps[i].rise - t.steps[k + i].rise) <= g;
  if (!agree) {
    // One odd view (a riser's top taken for the next riser's foot) does not change a settled profile;
    // views that keep disagreeing with it from the first riser on do replace it.
    // Never by a view of fewer steps: a staircase read whole with its upper risers missed had replaced
    // a right three-step profile by one 0.81 m tread, and a foot met the second riser
    // (generated-johnnie-2193).
    if (k != 0 || na < nt) return false;
    ++s.disagreements;
    if (!(s.full_views < options_.settled_views || s.disagreements >= options_.settled_views)) return false;
    ReplaceTrack(a, &t);
    s.full_views = 1, s.disagreements = 0;
    return true;
  }
  // The track's first riser as this view places it: its near face less the treads before riser k.
  const Eigen::Vector2d ut(std::cos(t.pose.yaw), std::sin(t.pose.yaw)), vt(-ut.y(), ut.x());
  double before = 0.0;
  for (size_t i = 0; i < k; ++i) before += t.steps[i].depth;
  const Eigen::Vector2d near_t = FirstRiser(t);
  const Eigen::Vector2d near_a = FirstRiser(a) - before * ut;
  double s_pos = 0, s_yaw = 0, s_size = 0, s_step = 0;
  const double along = Fuse(0.0, t.sigma_pos, (near_a - near_t).dot(ut), a.sigma_pos, &s_pos, options_.min_sigma_pos);
  const double across = Fuse(0.0, t.sigma_pos, (a.pose.p() - t.pose.p()).dot(vt), a.sigma_pos, &s_pos, options_.min_sigma_pos);
  if (k == 0) t.z = Fuse(t.z, t.sigma_pos, a.z, a.sigma_pos, &s_pos, options_.min_sigma_pos);
  const double yaw = WrapAngle(t.pose.yaw + Fuse(0.0, t.sigma_yaw, dyaw, a.sigma_yaw, &s_yaw, options_.min_sigma_yaw));
  for (size_t i = 0; i < common; ++i) {
    StairStep& st = t.steps[k + i];
    st.depth = Fuse(st.depth, t.sigma_size, a.steps[i].depth, a.sigma_size, &s_step, options_.min_sigma_size);
    st.rise = Fuse(st.rise, t.sigma_size, a.steps[i].rise, a.sigma_size, &s_step, options_.min_sigma_size);
  }
  // Steps beyond the track's last one: the staircase seen farther up than before.
  for (size_t i = common; i < na; ++i) t.steps.push_back(a.steps[i]);
  t.width = Fuse(t.width, t.sigma_size, a.width, a.sigma_size, &s_size, options_.min_sigma_size);
  t.length = t.height = 0.0;
  for (const auto& st : t.steps) t.length += st.depth, t.height += st.rise;
  const Eigen::Vector2d near = near_t + along * ut + across * vt;
  t.pose.yaw = yaw;
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw));
  t.pose.x = near.x() + 0.5 * t.length * u.x(), t.pose.y = near.y() + 0.5 * t.length * u.y();
  t.sigma_pos = s_pos, t.sigma_yaw = s_yaw, t.sigma_size = s_size;
  ++s.full_views;
  s.disagreements = 0;
  return true;
}

bool LocalMap::FuseNearFace(const Obstacle& a, Obstacle* track) const {
  Obstacle& t = *track;
  // The track's face whose outward normal points most towards the robot (the origin of S_F).
  const Eigen::Vector2d to_robot = -t.pose.p();
  const Eigen::Vector2d ax(std::cos(t.pose.yaw), std::sin(t.pose.yaw)), ay(-ax.y(), ax.x());
  const std::array<Eigen::Vector2d, 4> normals{ax, -ax, ay, -ay};
  const std::array<double, 4> half_t{0.5 * t.length, 0.5 * t.length, 0.5 * t.width, 0.5 * t.width};
  const std::array<double, 4> half_a{0.5 * a.length, 0.5 * a.length, 0.5 * a.width, 0.5 * a.width};
  int k = 0;
  for (int i = 1; i < 4; ++i)
    if (normals[i].dot(to_robot) - half_t[i] > normals[k].dot(to_robot) - half_t[k]) k = i;
  double face = half_t[k];  // the track's face seen: its offset from the centre along normals[k]
  const Eigen::Vector2d r = t.pose.Inverse().Apply(Eigen::Vector2d::Zero());  // the robot, track frame
  if (t.cls == ObstacleClass::kStairs && std::abs(r.y()) < 0.5 * t.width && r.x() < 0.5 * t.length) {
    // In front of a staircase or on it: the view's near face is the next riser ahead.
    double x = -0.5 * t.length;
    size_t i = 0;
    while (i < t.steps.size() && x <= r.x()) x += t.steps[i++].depth;
    if (x <= r.x() || x >= 0.5 * t.length) return false;  // on the top landing
    k = 1, face = -x;
  } else if (t.cls == ObstacleClass::kStairs && k != 1) {
    // A side or the back of a staircase toward the robot: a partial view shows a riser or a tread from
    // the side, whose outline says nothing of that face (such views had pushed a staircase 10 cm
    // sideways while the robot stood beside it, and a foot set down by its side landed on a tread).
    // Its first riser, seen at an angle from in front, is refined as any near face.
    return false;
  } else if (normals[k].dot(to_robot) <= half_t[k]) {
    return false;  // the robot stands on it
  }
  if (t.cls == ObstacleClass::kStairs) {
    // A riser is seen across the staircase. A piece centred beside it, or one longer along the climb
    // than across (a tread's side edge read as a thin box, its end 3.7 cm past the riser), shows none:
    // such a piece had moved a well-seen first riser 3 cm under the toe (generated-johnnie-2150).
    const bool beside = std::abs((a.pose.p() - t.pose.p()).dot(ay)) > 0.5 * t.width;
    const bool along_side = a.cls != ObstacleClass::kStairs && a.width < a.length;
    if (beside || along_side) return false;
  }
  const Eigen::Vector2d& n = normals[k];
  const double delta = (n.dot(a.pose.p()) + half_a[k]) - (n.dot(t.pose.p()) + face);
  const double gate = (t.cls == ObstacleClass::kStairs ? options_.stairs_face_gate : options_.face_gate) +
                      options_.gate_sigmas * std::hypot(t.sigma_pos, a.sigma_pos);
  const double dyaw = WrapAngle(a.pose.yaw - t.pose.yaw);
  const bool yaw_agrees =
      std::abs(dyaw) <= options_.face_yaw_gate + options_.gate_sigmas * std::hypot(t.sigma_yaw, a.sigma_yaw);
  if (std::abs(delta) > gate) {
    // A box's face seen close up and much sharper than the track (a first view from afar that took a
    // far edge for the base) moves the track onto it. Not a staircase: its next riser looks the same.
    if (t.cls == ObstacleClass::kStairs || !yaw_agrees || !(options_.sharper_factor * a.sigma_pos < t.sigma_pos))
      return false;
    t.pose.x += delta * n.x(), t.pose.y += delta * n.y();
    t.sigma_pos = std::max(a.sigma_pos, options_.min_sigma_pos);
    return true;
  }
  if (!yaw_agrees) return false;
  double s_pos = 0, s_yaw = 0;
  const double shift = Fuse(0.0, t.sigma_pos, delta, a.sigma_pos, &s_pos, options_.min_sigma_pos);
  t.pose.x += shift * n.x(), t.pose.y += shift * n.y();
  t.pose.yaw = WrapAngle(t.pose.yaw + Fuse(0.0, t.sigma_yaw, dyaw, a.sigma_yaw, &s_yaw, options_.min_sigma_yaw));
  t.sigma_pos = s_pos;
  t.sigma_yaw = s_yaw;
  return true;
}

std::string MapOptions::Validate() const {
  if (!(match_distance > 0) || !std::isfinite(match_distance)) return "map: match_distance must be > 0 m";
  if (!(size_gate >= 0) || !std::isfinite(size_gate)) return "map: size_gate must be >= 0 m";
  if (!(face_gate >= 0) || !std::isfinite(face_gate)) return "map: face_gate must be >= 0 m";
  if (!(face_yaw_gate >= 0) || !std::isfinite(face_yaw_gate)) return "map: face_yaw_gate must be >= 0 rad";
  if (!(stairs_face_gate >= 0) || !std::isfinite(stairs_face_gate)) return "map: stairs_face_gate must be >= 0 m";
  if (!(sharper_factor >= 1) || !std::isfinite(sharper_factor)) return "map: sharper_factor must be >= 1";
  if (!(unmeasured_sigma > 0) || !std::isfinite(unmeasured_sigma)) return "map: unmeasured_sigma must be > 0 m";
  if (!(gate_sigmas >= 0) || !std::isfinite(gate_sigmas)) return "map: gate_sigmas must be >= 0";
  if (misses_to_remove < 1) return "map: misses_to_remove must be >= 1";
  if (settled_views < 1) return "map: settled_views must be >= 1";
  if (!(view_margin >= 0) || !std::isfinite(view_margin)) return "map: view_margin must be >= 0 m";
  if (!(low_height >= 0) || !std::isfinite(low_height)) return "map: low_height must be >= 0 m";
  if (!(stairs_explained_height >= 0) || !std::isfinite(stairs_explained_height))
    return "map: stairs_explained_height must be >= 0 m";
  if (!(max_fit >= 0) || !std::isfinite(max_fit)) return "map: max_fit must be >= 0 m";
  if (!(stand_z_tolerance >= 0) || !std::isfinite(stand_z_tolerance)) return "map: stand_z_tolerance must be >= 0 m";
  if (!(min_trimmed_extent >= 0) || !std::isfinite(min_trimmed_extent)) return "map: min_trimmed_extent must be >= 0 m";
  for (double v : {odometry_sigma_per_step, odometry_sigma_yaw_per_step, odometry_sigma_per_m, odometry_sigma_yaw_per_rad,
                   odometry_sigma_yaw_per_m})
    if (!(v >= 0) || !std::isfinite(v)) return "map: odometry sigmas must be finite and >= 0";
  for (double v : {min_sigma_pos, min_sigma_size, min_sigma_yaw})
    if (!(v > 0) || !std::isfinite(v)) return "map: min sigmas must be > 0";
  return {};
}

LocalMap::LocalMap(MapOptions options) : options_(std::move(options)) {
  const std::string err = options_.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
}

void LocalMap::Clear() {
  obstacles_.clear();
  state_.clear();
  boundary_F_.clear();
}

bool MeasuresGuess(const Obstacle& view, const Obstacle& track, const MapOptions& options) {
  if (view.fully_visible || track.fully_visible || track.cls != ObstacleClass::kGoAround) return false;
  if (view.sigma_size >= options.unmeasured_sigma || track.sigma_size < options.unmeasured_sigma) return false;
  return Within(Footprint(view), Footprint(track), options.view_margin);
}

bool ExtendsPiece(const Obstacle& view, const Obstacle& track, const MapOptions& options) {
  if (view.fully_visible || track.fully_visible || view.cls != ObstacleClass::kGoAround || track.cls != ObstacleClass::kGoAround)
    return false;
  if (view.sigma_size >= options.unmeasured_sigma || track.sigma_size >= options.unmeasured_sigma) return false;
  return Within(Footprint(track), Footprint(view), options.view_margin);
}

const Obstacle* TrackUnder(const Obstacle& view, const std::vector<Obstacle>& tracks, double distance) {
  const Polygon2 base = Footprint(view);
  const Obstacle* under = nullptr;
  bool on_stairs = false;
  for (const auto& t : tracks) {
    const Polygon2 tf = Footprint(t);
    if (on_stairs || !(ConvexDistance(base, tf) < distance)) continue;
    under = &t;
    on_stairs = t.cls == ObstacleClass::kStairs && Within(base, tf, distance);
  }
  return under;
}

Obstacle TransformObstacle(const Obstacle& o_A, const Pose2& X_BA, double dz_BA) {
  Obstacle o_B = o_A;
  o_B.pose = X_BA.Compose(o_A.pose);
  o_B.z = o_A.z + dz_BA;
  return o_B;
}

MapUpdateStats LocalMap::Update(const MapObservation& obs) {
  const auto check = [](const Obstacle& o) {
    if (!FiniteObstacle(o)) throw std::invalid_argument("map: observation with a non-finite field");
    if (o.length < 0 || o.width < 0 || o.height < 0 || o.sigma_pos < 0 || o.sigma_size < 0 || o.sigma_yaw < 0)
      throw std::invalid_argument("map: observation with a negative size or sigma");
  };
  for (const auto& o : obs.obstacles) check(o);
  for (const auto& r : obs.refinements) check(r.view);
  if (!FinitePolygon(obs.visible_F) || !FinitePolygon(obs.free_region_F) || !FinitePolygon(obs.boundary_F) ||
      !std::all_of(obs.held_F.begin(), obs.held_F.end(), FinitePolygon))
    throw std::invalid_argument("map: non-finite polygon vertex");

  MapUpdateStats stats;
  std::vector<bool> matched(obstacles_.size(), false);
  for (size_t i = 0; i < obstacles_.size(); ++i)
    if (std::find(obs.confirmed_ids.begin(), obs.confirmed_ids.end(), obstacles_[i].id) != obs.confirmed_ids.end())
      matched[i] = true, state_[i].misses = 0, ++stats.confirmed;
  for (const auto& r : obs.refinements) {
    for (size_t i = 0; i < obstacles_.size(); ++i) {
      if (obstacles_[i].id != r.track_id || matched[i]) continue;
      matched[i] = true, state_[i].misses = 0;
      if (MeasuresGuess(r.view, obstacles_[i], options_)) {
        ReplaceTrack(r.view, &obstacles_[i]);
        ++stats.fused;
      } else if (ExtendsPiece(r.view, obstacles_[i], options_)) {
        CoverBoth(Footprint(obstacles_[i]), r.view, obstacles_[i].pose.yaw, &obstacles_[i]);
        ++stats.fused;
      } else {
        ++stats.confirmed;
      }
    }
  }
  // Observations taken as pieces of a settled staircase (that staircase): they say nothing of other
  // tracks in its place.
  std::vector<std::optional<Obstacle>> of_settled_stairs;
  for (const Obstacle& o : obs.obstacles) {
    of_settled_stairs.emplace_back();
    // Nearest compatible, still unmatched track inside the gate.
    int best = -1;
    bool best_on_stairs = false;
    int best_riser = -1;  // staircases: the track's riser at which the view begins
    double best_d = std::numeric_limits<double>::infinity();
    const Polygon2 of = Footprint(o);
    for (size_t i = 0; i < obstacles_.size(); ++i) {
      const Obstacle& t = obstacles_[i];
      const Polygon2 tf = Footprint(t);
      // A partial view centred on a fully seen track is a piece of it (a close-up of one step of a
      // staircase, a box cut by the image's edge), whatever class the cut outline suggests.
      // Likewise any other class's view lying wholly on a settled staircase: its treads and risers seen
      // close up or from the side read as boxes and walls, never as the staircase they are.
      // A smaller staircase lying on it is a close-up of some of its steps.
      const bool on_stairs = t.cls == ObstacleClass::kStairs && state_[i].full_views >= options_.settled_views &&
                             (o.cls != ObstacleClass::kStairs || o.length * o.width < t.length * t.width) &&
                             Within(of, tf, options_.match_distance);
      const bool piece = on_stairs || (!o.fully_visible && t.fully_visible && NearPolygon(tf, o.pose.p(), options_.match_distance));
      const double gate = options_.match_distance + options_.gate_sigmas * std::hypot(t.sigma_pos, o.sigma_pos);
      if (t.cls == ObstacleClass::kStairs && o.cls == ObstacleClass::kStairs && o.fully_visible) {
        // A full view of a staircase is of a staircase track when it begins at one of its risers (its
        // extent depends on how many steps were in view, its first riser does not). So also for a track
        // seen only in part: by centres, a far view's two steps and the whole staircase seen later had
        // stayed two tracks 0.44 m apart, the one 6 cm before the other (generated-johnnie-8).
        const RiserMatch r = MatchRiser(t, o);
        if (r.distance < gate && r.distance < best_d)
          best_d = r.distance, best = static_cast<int>(i), best_on_stairs = false, best_riser = static_cast<int>(r.k);
        else if (on_stairs && best < 0)
          best = static_cast<int>(i), best_on_stairs = true;
        continue;
      }
      if (!piece && (matched[i] || !Compatible(t.cls, o.cls))) continue;
      const double d = (t.pose.p() - o.pose.p()).norm();
      // A view lying on a settled staircase is its piece before it is any nearer track's: a phantom
      // cylinder fitted to a staircase's outline once (generated-johnnie-11) had been kept by the treads
      // seen in its place, and stood in the way for ten steps.
      const bool nearer = best_riser < 0 && (on_stairs == best_on_stairs ? d < best_d : on_stairs);
      if ((piece || d < gate) && (best < 0 || nearer))
        best_d = d, best = static_cast<int>(i), best_on_stairs = on_stairs, best_riser = -1;
    }
    const auto cls_index = static_cast<size_t>(o.cls);
    const double vote = 1.0 / std::max(o.sigma_pos * o.sigma_pos, 1e-12);
    if (best < 0) {
      Obstacle t = o;
      t.id = next_id_++;
      t.sigma_pos = std::max(t.sigma_pos, options_.min_sigma_pos);
      t.sigma_size = std::max(t.sigma_size, options_.min_sigma_size);
      t.sigma_yaw = std::max(t.sigma_yaw, options_.min_sigma_yaw);
      TrackState s;
      s.class_weight[cls_index] = vote;
      s.full_views = t.fully_visible ? 1 : 0;
      obstacles_.push_back(std::move(t));
      state_.push_back(s);
      matched.push_back(true);
      ++stats.added;
      continue;
    }
    Obstacle& t = obstacles_[static_cast<size_t>(best)];
    TrackState& s = state_[static_cast<size_t>(best)];
    if (t.cls == ObstacleClass::kStairs && s.full_views >= options_.settled_views) of_settled_stairs.back() = t;
    matched[static_cast<size_t>(best)] = true;
    s.misses = 0;
    ++stats.fused;

    // A box's axes are ambiguous by pi (and by pi/2 with length and width swapped); a staircase's are not.
    Obstacle a = o;
    double dyaw = WrapAngle(a.pose.yaw - t.pose.yaw);
    if (o.cls != ObstacleClass::kStairs || t.cls != ObstacleClass::kStairs) {
      if (std::abs(std::abs(dyaw) - kPi / 2) < kPi / 4) {
        std::swap(a.length, a.width);
        a.pose.yaw = WrapAngle(a.pose.yaw - std::copysign(kPi / 2, dyaw));
      }
      dyaw = WrapAngle(a.pose.yaw - t.pose.yaw);
      if (std::abs(dyaw) > kPi / 2) a.pose.yaw = WrapAngle(a.pose.yaw + kPi);
      dyaw = WrapAngle(a.pose.yaw - t.pose.yaw);
    }
    // Standing on a settled staircase, the camera sees its upper steps close up and from above, and the
    // heights read so had moved its top 2.2 cm above the sole standing on it (generated-johnnie-2132): the
    // feet fit it now (FitStairsToFeet), the views only confirm it.
    if (best_riser >= 0 && s.full_views >= options_.settled_views && t.z < -options_.stand_z_tolerance) {
      --stats.fused;
      ++stats.confirmed;
      continue;
    }
    if (best_riser >= 0 && !t.fully_visible) {
      // The first full view of a staircase seen in part so far replaces the lower bound, when it begins
      // at its first riser; one from its steps only confirms it.
      if (best_riser == 0) {
        ReplaceTrack(a, &t);
        s.full_views = 1, s.disagreements = 0;
        s.class_weight[cls_index] += vote;
      } else {
        --stats.fused;
        ++stats.confirmed;
      }
      continue;
    }
    if (best_riser >= 0) {
      if (FuseStairs(a, static_cast<size_t>(best_riser), &t, &s)) {
        s.class_weight[cls_index] += vote;
        if (!a.source_id.empty()) t.source_id = a.source_id;
      } else {
        --stats.fused;
        ++stats.confirmed;
      }
      continue;
    }
    if (best_on_stairs && a.fully_visible) {
      --stats.fused;  // a fully seen "box" on a settled staircase: it confirms the track, nothing more
      ++stats.confirmed;
      continue;
    }
    if (!a.fully_visible && t.fully_visible) {
      // A partial view of a fully seen obstacle: its size, class and centre rest on a cut outline, but
      // the base edge it was built on is seen, close up and sharp (seed 000, 3.D: the base edges of the
      // closest obstacle are tracked). It refines the track's face towards the robot and its yaw.
      if (!FuseNearFace(a, &t)) {
        --stats.fused;
        ++stats.confirmed;
      }
      continue;
    }
    if (a.fully_visible && t.fully_visible) {
      const double gate = options_.size_gate + options_.gate_sigmas * std::hypot(t.sigma_size, a.sigma_size);
      if (std::abs(a.length - t.length) > gate || std::abs(a.width - t.width) > gate) {
        // When unsure, the larger footprint: a piece seen at the edge leaves the track as it was, a
        // fuller view replaces a sliver.
        if (s.full_views < options_.settled_views && a.length * a.width > t.length * t.width) {
          s.full_views = 1;
          ReplaceTrack(a, &t);
        }
        --stats.fused;
        ++stats.confirmed;
        continue;
      }
    }
    double s_pos = 0, s_yaw = 0, s_size = 0;
    const Polygon2 before = Footprint(t);
    const double yaw_before = t.pose.yaw;
    t.pose.x = Fuse(t.pose.x, t.sigma_pos, a.pose.x, a.sigma_pos, &s_pos, options_.min_sigma_pos);
    t.pose.y = Fuse(t.pose.y, t.sigma_pos, a.pose.y, a.sigma_pos, &s_pos, options_.min_sigma_pos);
    t.z = Fuse(t.z, t.sigma_pos, a.z, a.sigma_pos, &s_pos, options_.min_sigma_pos);
    t.pose.yaw = WrapAngle(t.pose.yaw + Fuse(0.0, t.sigma_yaw, dyaw, a.sigma_yaw, &s_yaw, options_.min_sigma_yaw));
    if (!a.fully_visible && !t.fully_visible) {
      // Pieces of one obstacle cut by the image's edges (a wall wider than the view): it covers at least
      // all of both, so the track becomes the rectangle around them. Taken along the track's axes before
      // the yaw was fused, then turned: along the fused yaw, every view of the same piece would grow the
      // rectangle by its turn, without end.
      CoverBoth(before, a, yaw_before, &t);
    } else if (a.fully_visible) {
      if (t.fully_visible) {
        ++s.full_views;
        t.length = Fuse(t.length, t.sigma_size, a.length, a.sigma_size, &s_size, options_.min_sigma_size);
        t.width = Fuse(t.width, t.sigma_size, a.width, a.sigma_size, &s_size, options_.min_sigma_size);
        t.height = Fuse(t.height, t.sigma_size, a.height, a.sigma_size, &s_size, options_.min_sigma_size);
        if (a.steps.size() == t.steps.size()) {
          for (size_t k = 0; k < t.steps.size(); ++k) {
            double dummy = 0;
            t.steps[k].depth = Fuse(t.steps[k].depth, t.sigma_size, a.steps[k].depth, a.sigma_size, &dummy,
                                    options_.min_sigma_size);
            t.steps[k].rise = Fuse(t.steps[k].rise, t.sigma_size, a.steps[k].rise, a.sigma_size, &dummy,
                                   options_.min_sigma_size);
          }
        } else if (a.sigma_size < t.sigma_size) {
          t.steps = a.steps;
        }
        t.sigma_size = s_size;
      } else {  // first full view after partial ones: it replaces the lower bound
        s.full_views = 1;
        t.length = a.length, t.width = a.width, t.height = a.height, t.steps = a.steps;
        t.sigma_size = std::max(a.sigma_size, options_.min_sigma_size);
        t.fully_visible = true;
      }
    }
    t.sigma_pos = s_pos;
    t.sigma_yaw = s_yaw;
    s.class_weight[cls_index] += vote;
    const size_t cls_best = static_cast<size_t>(
        std::max_element(std::begin(s.class_weight), std::end(s.class_weight)) - std::begin(s.class_weight));
    t.cls = static_cast<ObstacleClass>(cls_best);
    if (!a.source_id.empty()) t.source_id = a.source_id;
  }

  // Tracks not confirmed although their place was in view: seen empty again.
  std::vector<Obstacle> kept;
  std::vector<TrackState> kept_state;
  struct Settled {
    Polygon2 footprint;
    double top;
  };
  std::vector<Settled> settled;
  for (size_t i = 0; i < obstacles_.size(); ++i)
    if (obstacles_[i].cls == ObstacleClass::kStairs && state_[i].full_views >= options_.settled_views)
      settled.push_back({Footprint(obstacles_[i]), obstacles_[i].z + obstacles_[i].height});
  std::vector<Polygon2> view_footprints;
  for (const Obstacle& o : obs.obstacles) view_footprints.push_back(Footprint(o));
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    // Another track centred on a settled staircase is a misread view of it, since objects do not stand
    // inside one another: a partly seen go-around piece (its first riser taken for a wall's face from
    // afar), or anything seen whole no higher than its top (steps seen close up or cut by the image,
    // read as a box, or as a round thing around them).
    const Obstacle& o = obstacles_[i];
    const bool misread = o.cls != ObstacleClass::kStairs &&
                         std::any_of(settled.begin(), settled.end(), [&](const Settled& st) {
                           if (!PointInPolygon(st.footprint, o.pose.p())) return false;
                           if (o.cls == ObstacleClass::kGoAround && !o.fully_visible) return true;
                           return o.z + o.height <= st.top + options_.stairs_explained_height;
                         });
    if (misread) {
      ++stats.removed;
      stats.removed_ids.push_back(o.id);
      continue;
    }
    if (!matched[i]) {
      const Polygon2 fp = Footprint(obstacles_[i]);
      const bool in_view = std::all_of(fp.begin(), fp.end(), [&](const Eigen::Vector2d& c) {
        return InsideWithMargin(obs.visible_F, c, options_.view_margin);
      });
      // Only a place wholly in view and wholly seen as floor counts: a centre "seen free" is more
      // likely a staircase's tread taken for floor (its first riser below the image) than one gone.
      const bool seen_free = std::all_of(fp.begin(), fp.end(), [&](const Eigen::Vector2d& c) {
        return InsideWithMargin(obs.free_region_F, c, options_.view_margin);
      });
      // A settled staircase goes only when seen as floor: close up, its steps fill the image and are
      // often not recognised as the staircase they are.
      const bool settled_stairs =
          obstacles_[i].cls == ObstacleClass::kStairs && state_[i].full_views >= options_.settled_views;
      // Likewise a barrier, or anything as low whatever its class (a barrier whose top face was not
      // seen reads as a thin go_around): close up, below the camera, its far edge reads as the boundary
      // and its ends as slivers, and walking on over a barrier taken for gone means walking into it.
      const bool barrier = obstacles_[i].cls == ObstacleClass::kStepOver || obstacles_[i].height <= options_.low_height;
      // Something seen there, not understood: walking into a track taken for gone is worse than one kept.
      const bool held = std::any_of(obs.held_F.begin(), obs.held_F.end(), [&](const Polygon2& h) {
        return ConvexDistance(fp, h) <= options_.view_margin;
      });
      // Its place not seen empty: this frame saw something overlapping it, taken for another track (a
      // staircase's steps read as boxes had left its far half unmapped, and a foot was set on it,
      // generated-johnnie-1003). A view of a settled staircase does so only for a track reaching beyond
      // its top: one on it is a misread view of it, one beyond may be the steps its profile lacks (the
      // whole staircase's outline seen as a box, dropped so, had left its third step unmapped, 2048).
      bool occupied = false;
      for (size_t j = 0; j < obs.obstacles.size(); ++j)
        occupied = occupied || (ConvexDistance(fp, view_footprints[j]) <= 0.0 &&
                                (!of_settled_stairs[j] || BeyondTop(fp, *of_settled_stairs[j], options_.view_margin)));
      if (in_view && seen_free) state_[i].misses = std::max(state_[i].misses + 1, options_.misses_to_remove);
      else if (in_view && !settled_stairs && !barrier && !held && !occupied) ++state_[i].misses;
      if (state_[i].misses >= options_.misses_to_remove) {
        ++stats.removed;
        stats.removed_ids.push_back(obstacles_[i].id);
        continue;
      }
    }
    kept.push_back(std::move(obstacles_[i]));
    kept_state.push_back(state_[i]);
  }
  obstacles_ = std::move(kept);
  state_ = std::move(kept_state);
  if (obs.boundary_F.size() >= 3) boundary_F_ = obs.boundary_F;
  return stats;
}

std::vector<int> LocalMap::TrimPartialUnder(const std::vector<Polygon2>& soles) {
  std::vector<int> removed;
  std::vector<Obstacle> kept;
  std::vector<TrackState> kept_state;
  for (size_t i = 0; i < obstacles_.size(); ++i) {
    Obstacle t = obstacles_[i];
    bool gone = false;
    if (t.cls == ObstacleClass::kGoAround && !t.fully_visible) {
      for (const auto& sole : soles) {
        if (ConvexDistance(Footprint(t), sole) > 0.0) continue;
        // The track in its own axes is [u0, u1] x [v0, v1]; the sole spans [su0, su1] x [sv0, sv1]
        // there. Of the four slabs beyond one of the sole's sides, the largest is kept.
        const Eigen::Vector2d u(std::cos(t.pose.yaw), std::sin(t.pose.yaw)), v(-u.y(), u.x());
        double su0 = 1e300, su1 = -1e300, sv0 = 1e300, sv1 = -1e300;
        for (const auto& c : sole) {
          const Eigen::Vector2d d = c - t.pose.p();
          su0 = std::min(su0, d.dot(u)), su1 = std::max(su1, d.dot(u));
          sv0 = std::min(sv0, d.dot(v)), sv1 = std::max(sv1, d.dot(v));
        }
        const double u0 = -0.5 * t.length, u1 = 0.5 * t.length, v0 = -0.5 * t.width, v1 = 0.5 * t.width;
        struct Slab {
          double u0, u1, v0, v1;
        };
        const Slab slabs[] = {{std::max(u0, su1), u1, v0, v1}, {u0, std::min(u1, su0), v0, v1},
                              {u0, u1, std::max(v0, sv1), v1}, {u0, u1, v0, std::min(v1, sv0)}};
        const Slab* best = nullptr;
        for (const auto& b : slabs)
          if (b.u1 - b.u0 >= options_.min_trimmed_extent && b.v1 - b.v0 >= options_.min_trimmed_extent &&
              (!best || (b.u1 - b.u0) * (b.v1 - b.v0) > (best->u1 - best->u0) * (best->v1 - best->v0)))
            best = &b;
        if (!best) {
          gone = true;
          break;
        }
        const Eigen::Vector2d centre = t.pose.p() + 0.5 * (best->u0 + best->u1) * u + 0.5 * (best->v0 + best->v1) * v;
        t.pose.x = centre.x(), t.pose.y = centre.y();
        t.length = best->u1 - best->u0, t.width = best->v1 - best->v0;
      }
    }
    if (gone) {
      removed.push_back(t.id);
      continue;
    }
    kept.push_back(t);
    kept_state.push_back(state_[i]);
  }
  obstacles_ = std::move(kept);
  state_ = std::move(kept_state);
  return removed;
}

std::vector<int> LocalMap::FitStairsToFeet(const std::vector<Sole>& soles) {
  constexpr double kClear = 0.001;  // m, beyond the sole, so that it stands inside the tread
  std::vector<int> changed;
  for (Obstacle& t : obstacles_) {
    if (t.cls != ObstacleClass::kStairs || t.steps.empty()) continue;
    bool moved = false;
    for (const Sole& sole : soles) {
      const Eigen::Vector2d u(std::cos(t.pose.yaw), std::sin(t.pose.yaw)), v(-u.y(), u.x());
      double s0 = 1e300, s1 = -1e300, lateral = 0.0;
      for (const auto& c : sole.outline) {
        const Eigen::Vector2d r = c - t.pose.p();
        s0 = std::min(s0, r.dot(u)), s1 = std::max(s1, r.dot(u));
        lateral = std::max(lateral, std::abs(r.dot(v)));
      }
      // Only a sole wholly within the staircase's width: one beside it, or across its side, tells
      // nothing of its risers.
      if (sole.outline.empty() || lateral >= 0.5 * t.width) continue;
      if (std::abs(sole.z - t.z) <= options_.stand_z_tolerance) {
        // On the floor in front of the first riser: the staircase begins beyond the toe.
        const double d = s1 + kClear - (-0.5 * t.length);
        if (d > 0 && d <= options_.max_fit && s0 < -0.5 * t.length) {
          t.pose.x += d * u.x(), t.pose.y += d * u.y();
          moved = true;
        }
        continue;
      }
      // The tread the sole stands on: k, from riser k at x_k, its top at z.
      const size_t n = t.steps.size();
      size_t k = 0;
      double x_k = -0.5 * t.length, z = t.z + t.steps[0].rise;
      while (k < n && std::abs(sole.z - z) > options_.stand_z_tolerance) {
        x_k += t.steps[k].depth;
        if (++k < n) z += t.steps[k].rise;
      }
      if (k == n) continue;  // on none of them
      // The tread is as high as the sole on it; the treads above it keep their heights.
      const double dz = sole.z - z;
      t.steps[k].rise += dz;
      if (k + 1 < n) t.steps[k + 1].rise -= dz;
      else t.height += dz;
      moved = moved || dz != 0.0;
      const double x_next = x_k + t.steps[k].depth;
      if (const double d = s1 + kClear - x_next; d > 0 && d <= options_.max_fit) {
        // The next riser lies beyond the toe: tread k is deeper, what is above it farther.
        t.steps[k].depth += d;
        t.length += d;
        t.pose.x += 0.5 * d * u.x(), t.pose.y += 0.5 * d * u.y();
        moved = true;
      }
      if (const double d = x_k - (s0 - kClear); d > 0 && d <= options_.max_fit) {
        // Riser k lies behind the heel: tread k begins earlier, the tread below it is shallower.
        t.steps[k].depth += d;
        if (k > 0) {
          t.steps[k - 1].depth -= d;
        } else {
          t.length += d;
          t.pose.x -= 0.5 * d * u.x(), t.pose.y -= 0.5 * d * u.y();
        }
        moved = true;
      }
    }
    if (moved) changed.push_back(t.id);
  }
  return changed;
}

void LocalMap::MoveToNextFoot(const Odometry& odometry) {
  const Pose2& X_F0F1 = odometry.X_F0F1;
  if (!std::isfinite(X_F0F1.x) || !std::isfinite(X_F0F1.y) || !std::isfinite(X_F0F1.yaw) ||
      !std::isfinite(odometry.dz))
    throw std::invalid_argument("map: non-finite odometry");
  const Pose2 X_F1F0 = X_F0F1.Inverse();
  const double travelled = std::hypot(X_F0F1.x, X_F0F1.y);
  // Dead-reckoning noise of this step: heading error grows with the turn and the distance.
  const double s_yaw_step = std::hypot(options_.odometry_sigma_yaw_per_step,
                                       options_.odometry_sigma_yaw_per_rad * std::abs(X_F0F1.yaw) +
                                           options_.odometry_sigma_yaw_per_m * travelled);
  const double s_pos_step = std::hypot(options_.odometry_sigma_per_step, options_.odometry_sigma_per_m * travelled);
  for (Obstacle& o : obstacles_) {
    o = TransformObstacle(o, X_F1F0, -odometry.dz);
    const double r = o.pose.p().norm();  // a heading error moves far obstacles more
    o.sigma_pos = std::sqrt(o.sigma_pos * o.sigma_pos + s_pos_step * s_pos_step + (r * s_yaw_step) * (r * s_yaw_step));
    o.sigma_yaw = std::sqrt(o.sigma_yaw * o.sigma_yaw + s_yaw_step * s_yaw_step);
  }
  for (Eigen::Vector2d& p : boundary_F_) p = X_F1F0.Apply(p);
}

}  // namespace guidance
