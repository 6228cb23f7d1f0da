#pragma once
// The local environment map (seed 000 section 2, seed 001 section 2: the set R^Q of all obstacles that
// appeared on the walking trail, plus the walking area's boundary as last seen), kept in the current
// stance foot frame S_F and moved into the next foot frame after every step by dead reckoning.
#include "guidance/core/types.h"
#include "guidance/geometry/polygon.h"

#include <string>
#include <vector>

namespace guidance {

struct MapOptions {
  // Association: an observation belongs to a track when their base centres are closer than this plus
  // gate_sigmas times the combined position uncertainty (m), and their classes are compatible. Full
  // views of staircases are matched by their first riser against the track's risers instead.
  double match_distance = 0.25;  // m
  double gate_sigmas = 3.0;      // 1
  // Two full views of one obstacle agree in size within this plus gate_sigmas times their combined size
  // uncertainty (m). An observation on a track that disagrees more confirms the track is there; the
  // larger footprint of the two is kept (a piece seen at the image's edge does not shrink a track).
  double size_gate = 0.10;       // m
  // ... unless the track's size already rests on this many agreeing full views: then one odd view (a
  // box's outline taken for a round one from an oblique angle) only confirms it.
  int settled_views = 3;
  // A partial view of a fully seen track moves the track's face towards the robot onto the face it
  // saw when the two lie within this plus gate_sigmas times their position uncertainty (m), and their
  // yaws within face_yaw_gate plus gate_sigmas times their yaw uncertainty.
  // Staircases: the steps of two full views agree in depth and rise within face_gate plus gate_sigmas
  // times their size uncertainty; settled_views successive disagreeing views replace the profile, views
  // of fewer steps never (their upper risers may be missed).
  double face_gate = 0.05;       // m
  double face_yaw_gate = 0.05;   // rad
  // face_gate for a staircase's riser: its partial views show any of its edges where a riser is expected
  // (a tread's front, the end of its side), and one 5 cm off had moved a well-seen first riser under a foot.
  double stairs_face_gate = 0.02;  // m
  // Beyond the gate, a box's (not a staircase's) partial view this many times sharper in position than
  // the track moves the track's near face onto the one it saw.
  double sharper_factor = 2.0;   // 1
  // A view's sigma_size from which its size counts as not measured (no top seen, a side guessed).
  double unmeasured_sigma = 0.25;  // m
  // Removal: a track whose footprint lies inside the visible region (shrunk by view_margin) but which
  // no observation confirmed for misses_to_remove successive updates is removed; with its base centre
  // inside the free region as well (seen obstacle-free floor) one miss is enough. An update in which
  // a view overlaps the track (taken for another track) is no miss: its place was not seen empty; a
  // settled staircase's views count so only for tracks reaching beyond its top. More frames than one step's
  // steady phase holds (about 7): a dropout of perception over a step does not erase a staircase.
  int misses_to_remove = 8;
  double view_margin = 0.05;     // m, tolerance for the visible region's edge
  // Barriers and tracks at most this high are removed only when seen as floor, never by misses: close
  // up they are not recognised (seed 000: a barrier below the camera).
  double low_height = 0.15;      // m
  // A fully seen track centred on a settled staircase and reaching at most this much (m) above its top
  // lies within it: a misread view of its steps. A taller one is something it does not explain (a riser
  // it lacks, read as a wall) and stays.
  double stairs_explained_height = 0.03;
  // FitStairsToFeet: a riser under a sole moves by at most max_fit; a sole stands on a tread when its
  // height is within stand_z_tolerance of the tread's.
  double max_fit = 0.03;            // m
  double stand_z_tolerance = 0.02;  // m
  // TrimPartialUnder: a partly seen piece cut back by a sole to less than this across goes.
  double min_trimmed_extent = 0.02;  // m
  // Uncertainty growth per step by odometry noise (seed 000 section 2, dead reckoning): a part every step
  // brings whatever its length (where the foot landed is measured, not known: 5 mm and 0.3 deg on the
  // simulated robots), and parts growing with the distance and the turn, added in quadrature. With the
  // length-bound parts alone, a staircase walked up to blind over its last three steps had drifted
  // 2.5 cm, six times its sigma, and a foot set on its second tread met the third riser.
  double odometry_sigma_per_step = 0.005;      // m of position sigma per step
  double odometry_sigma_yaw_per_step = 0.0052;  // rad of yaw sigma per step (0.3 deg)
  double odometry_sigma_per_m = 0.01;          // m of position sigma per m travelled
  double odometry_sigma_yaw_per_rad = 0.02;    // rad of yaw sigma per rad turned
  double odometry_sigma_yaw_per_m = 0.005;     // rad of yaw sigma per m travelled
  // A fused sigma never falls below this, so that one lucky frame cannot make a track overconfident.
  double min_sigma_pos = 0.002;   // m
  double min_sigma_size = 0.002;  // m
  double min_sigma_yaw = 0.002;   // rad

  std::string Validate() const;
};

// What one scene analysis delivered, all in the current S_F.
struct MapObservation {
  std::vector<Obstacle> obstacles;  // reconstructed obstacles with their 1-sigma uncertainties
  Polygon2 visible_F;               // the camera's field of view on the floor (where obstacles would be seen)
  Polygon2 free_region_F;           // obstacle-free floor seen (may be empty)
  Polygon2 boundary_F;              // walking area boundary seen (empty: keep the previous one)
  // Tracks seen where they are but not measured (a view over them too poor to fuse): they count as
  // matched, so they are not taken for gone, and nothing of them changes.
  std::vector<int> confirmed_ids;
  // Measured partial views of partly seen tracks whose size was a guess (MeasuresGuess): each replaces
  // the track it names, when that still holds; or that cover a measured partly seen track
  // (ExtendsPiece): the track grows to cover the view as well.
  struct Refinement {
    int track_id = -1;
    Obstacle view;
  };
  std::vector<Refinement> refinements;
  // Places where something was seen but not understood (perception's rejected hypotheses): a track
  // touching one is not confirmed, but not missed either.
  std::vector<Polygon2> held_F;
};

struct MapUpdateStats {
  int added = 0;
  int fused = 0;
  int confirmed = 0;  // matched a track but only confirmed it (a size disagreement, or a partial view of a full track)
  int removed = 0;
  std::vector<int> removed_ids;
};

class LocalMap {
 public:
  explicit LocalMap(MapOptions options = {});

  // Fuses one frame's observations (inverse-variance weighting, so the uncertainty shrinks with every
  // confirming observation), keeps obstacles out of view, removes those whose place is seen empty again.
  // Throws std::invalid_argument on non-finite input (a broken precondition of the caller).
  MapUpdateStats Update(const MapObservation& observation);

  // Moves everything into the new stance foot frame: X_F1 = X_F0F1^-1 * X_F0, z -= dz; the uncertainty
  // grows by the odometry noise of the step.
  void MoveToNextFoot(const Odometry& odometry);

  // Cuts the partly seen go-around tracks that overlap a sole (S_F) back to the largest part beyond the
  // sole: a foot stands there, so that part is floor, but the rest of the piece may be a real obstacle
  // whose near side the view got wrong. A track left thinner than min_trimmed_extent goes. Fully seen
  // and other tracks stay. Returns the ids removed.
  std::vector<int> TrimPartialUnder(const std::vector<Polygon2>& soles);

  // A sole standing on a staircase's tread k (its height within stand_z_tolerance of the tread's) lies
  // between risers k and k+1, a sole on the floor in front of the first: the feet are where they are,
  // so a riser mapped under a heel or a toe by up to max_fit (m) was measured wrong and moves clear of
  // the sole (the tread's depth changes, not the risers elsewhere), and the tread's height becomes the
  // sole's (the tread above keeps its own). Returns the ids changed.
  struct Sole {
    Polygon2 outline;  // S_F
    double z = 0.0;    // m, height of the surface it stands on, S_F
  };
  std::vector<int> FitStairsToFeet(const std::vector<Sole>& soles);

  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const Polygon2& boundary() const { return boundary_F_; }
  const MapOptions& options() const { return options_; }
  void Clear();

 private:
  // The track becomes the view: its id stays, its sigmas are at least the minimum ones.
  void ReplaceTrack(const Obstacle& view, Obstacle* track) const;
  // Fuses a partial view's near face and yaw into a full track; false when they do not agree.
  bool FuseNearFace(const Obstacle& partial, Obstacle* track) const;

  struct TrackState {
    int misses = 0;
    double class_weight[3] = {0, 0, 0};  // inverse-variance votes per ObstacleClass
    int full_views = 0;                  // full views fused into the size
    int disagreements = 0;               // staircases: successive full views at odds with the profile
  };
  // Fuses a full view of a staircase that begins at the track's riser k: the steps both saw, steps
  // beyond the track's last, the first riser's place. False when they disagree (the view only confirms).
  bool FuseStairs(const Obstacle& view, size_t k, Obstacle* track, TrackState* state) const;
  MapOptions options_;
  std::vector<Obstacle> obstacles_;
  std::vector<TrackState> state_;  // parallel to obstacles_
  Polygon2 boundary_F_;
  int next_id_ = 0;
};

// A measured partial view lying within (view_margin) a partly seen track whose size was a guess
// (sigma_size >= unmeasured_sigma): a sharper view of the same piece, which may replace the guess.
bool MeasuresGuess(const Obstacle& view, const Obstacle& track, const MapOptions& options);

// A measured partial go-around view that covers (view_margin) a measured partly seen go-around track:
// more of the same piece (a wider part of a staircase seen from its side first), which the track grows
// to cover.
bool ExtendsPiece(const Obstacle& view, const Obstacle& track, const MapOptions& options);

// The track whose footprint lies within `distance` (m) of the view's: a staircase the view lies on
// (within `distance`) before any other, since such a piece is the staircase's (a phantom cylinder fitted to
// a staircase's outline once had been confirmed by every tread seen in its place, generated-johnnie-11),
// else the last one. nullptr: none.
const Obstacle* TrackUnder(const Obstacle& view, const std::vector<Obstacle>& tracks, double distance);

// Maps an obstacle given in frame A into frame B, with X_BA the pose of A in B (exact inverse pairs).
Obstacle TransformObstacle(const Obstacle& o_A, const Pose2& X_BA, double dz_BA);

}  // namespace guidance
