#pragma once
// Accurate obstacle localisation of seed 000 section 3.D: the visible base edges of the obstacles found
// by scene analysis are tracked from frame to frame during a step (S_F does not move while the stance
// foot stands), their pose measured in every steady-phase frame by eqs. (1)-(3) and averaged. Each
// estimate carries an uncertainty that shrinks with the number of frames.
#include "guidance/core/types.h"
#include "guidance/perception/perception.h"

#include <map>
#include <string>
#include <vector>

namespace guidance::perception {

struct TrackerOptions {
  int samples_per_edge = 24;         // search lines along each predicted base edge
  double search_px = 6.0;            // half length of each search line, along the edge's image normal
  double min_gradient = 15.0;        // gray levels per px: weaker maxima are not edges
  double end_margin = 0.12;          // fraction of the edge left out at each end (corners are rounded)
  double max_residual_px = 0.8;      // edge points farther from the fitted line are outliers
  int min_inliers = 8;               // fewer: the edge is not measured in this frame
  bool steady_only = true;           // measure only in the steady phase of the step (seed 000, 3.D)
  bool obstacle_darker = true;       // polarity: the floor is brighter than the obstacle's base
  double associate_m = 0.25;         // analyses' obstacles within this of a track update it
  double min_sigma_m = 0.001;        // floor on the reported position uncertainty
  double pose_sigma_rad = 0.0009;    // per-frame camera orientation error (for the sigma before 3 frames)
  std::string Validate() const;
};

struct TrackUpdate {
  int tracks_measured = 0;  // tracks with at least one edge measured in this frame
  int edges_measured = 0;
  double ms = 0.0;
};

class Tracker {
 public:
  explicit Tracker(TrackerOptions options = {});
  // Starts a step: the obstacles of a scene analysis, in this step's S_F.
  void Start(int step, const std::vector<Obstacle>& obstacles);
  // Measures the tracked base edges in one frame of the same step.
  TrackUpdate Update(const Frame& frame);
  // A further scene analysis of the same step: sizes and classes are averaged, new obstacles added.
  // Only fully seen views measure the size, and once one has been seen only they vote for the class:
  // a cut outline is a lower bound and says go_around whatever the obstacle is.
  void AddObservation(const Observation& obs);
  // The averaged estimates (S_F of the current step).
  std::vector<Obstacle> Estimates() const;
  int step() const { return step_; }
  int frames() const { return frames_; }

 private:
  struct Track {
    Obstacle current;
    std::vector<Eigen::Vector3d> poses;  // measured (x, y, yaw) per frame, the analysis first
    int size_n = 0;  // fully seen views averaged into the size (0: the size is the first view's bound)
    double length = 0, width = 0, height = 0;
    std::vector<StairStep> steps;
    std::map<ObstacleClass, int> votes;       // every view
    std::map<ObstacleClass, int> full_votes;  // fully seen views
  };
  static Track NewTrack(const Obstacle& ob);
  void Refresh(Track& t) const;
  TrackerOptions o_;
  int step_ = -1;
  int frames_ = 0;
  std::vector<Track> tracks_;
};

}  // namespace guidance::perception

namespace guidance {
using perception::Tracker;
using perception::TrackerOptions;
using perception::TrackUpdate;
}  // namespace guidance
