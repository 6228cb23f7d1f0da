#pragma once
// A Bullet collision world (btCollisionWorld with a btDbvtBroadphase) of oriented boxes, used to sweep the
// swing foot along its trajectory. Bullet stays behind this pimpl.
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
  // margin: Bullet's collision margin (m), kept small because boxes get rounded edges of that radius.
  explicit CollisionWorld(const std::vector<CollisionBox>& boxes, double margin = 0.0005);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  // Sweeps a box (sole at the pose's z, height `height`, half extents hl x hw) through the poses in
  // order with convexSweepTest, one linear segment each; the first hit ends the test.
  SweepHit Sweep(const std::vector<SweepPose>& path, double half_length, double half_width, double height) const;
  // Discrete overlap of one box pose with the world (contactTest).
  SweepHit Overlap(const SweepPose& pose, double half_length, double half_width, double height) const;

  size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace guidance
