#pragma once
// A Bullet collision world (btCollisionWorld with a btDbvtBroadphase) of oriented boxes, used to sweep the
// swing foot along its trajectory. Bullet stays behind this pimpl.
//
// Every query first runs an exact, conservative separating-axis test of the swept foot's prism (the 2D
// hull of its footprints times its z range) against each box grown by `prefilter_slack`. Boxes that test
// proves apart cannot be touched, so Bullet is asked only about the others, one object at a time
// (btCollisionWorld::objectQuerySingle and contactPairTest, the narrow phase convexSweepTest and
// contactTest run per object). The slack exceeds Bullet's convex-cast tolerance (1 mm), so the verdicts
// are those Bullet gives for the whole world; Bullet still decides every possible contact.
#include <Eigen/Core>

#include <memory>
#include <vector>

namespace guidance {

// An oriented box standing on the floor plane: footprint centre (x, y), yaw, half extents, z range.
struct CollisionBox {
  int id = -1;        // reported back on a hit (obstacle id)
  int part = 0;       // staircase block index, 0 for plain boxes
  double x = 0, y = 0, yaw = 0;
  double half_length = 0, half_width = 0;
  double z_min = 0, z_max = 0;
};

// One pose of the swept foot: sole centre (x, y, z) and yaw.
struct SweepPose {
  double x = 0, y = 0, z = 0, yaw = 0;
};

struct SweepHit {
  bool hit = false;
  int id = -1;
  int part = 0;
  double fraction = 1.0;  // along the segment that hit
  int segment = -1;
};

class CollisionWorld {
 public:
  // What the world was asked, for profiles and tests (not thread-safe counters; a world belongs to one call).
  struct Stats {
    long segments = 0;        // linear pieces asked about (sweeps and start overlaps)
    long bullet_sweeps = 0;   // objectQuerySingle calls (one per candidate box and piece)
    long bullet_contacts = 0; // contactPairTest calls
  };

  // margin: Bullet's collision margin (m), kept small because boxes get rounded edges of that radius.
  // prefilter_slack (m): how much the prefilter grows every box; must exceed Bullet's 1 mm cast tolerance.
  explicit CollisionWorld(const std::vector<CollisionBox>& boxes, double margin = 0.0005,
                          double prefilter_slack = 0.005);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  // Sweeps a box (sole at the pose's z, height `height`, half extents hl x hw) through the poses in
  // order, one linear segment each, after a discrete test of the first pose (a convex cast that starts in
  // contact can report nothing); the first hit ends the test.
  SweepHit Sweep(const std::vector<SweepPose>& path, double half_length, double half_width, double height) const;
  // The same for one segment a -> b (no allocation).
  SweepHit SweepSegment(const SweepPose& a, const SweepPose& b, double half_length, double half_width,
                        double height) const;
  // Discrete overlap of one box pose with the world (penetration only).
  SweepHit Overlap(const SweepPose& pose, double half_length, double half_width, double height) const;

  size_t size() const;
  const Stats& stats() const { return stats_; }

 private:
  SweepHit Cast(const SweepPose& a, const SweepPose& b, double half_length, double half_width, double height) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  mutable Stats stats_;
};

}  // namespace guidance
