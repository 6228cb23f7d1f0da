#pragma once
// What a driver (sim::Runner, or a real robot's adapter) needs of whatever chooses the steps:
// the guidance of seed 000 Fig. 1, or the sim's nominal walker used as a baseline.
#include "guidance/core/snapshot.h"
#include "guidance/core/types.h"

#include <vector>

namespace guidance {

struct CycleTiming {
  double perception_ms = -1.0;  // < 0: no analysis in this call
  double planning_ms = -1.0;
};

class StepSource {
 public:
  virtual ~StepSource() = default;
  // Whether the driver should render and hand over a frame at this point of the step.
  virtual bool WantsFrame(bool steady) const { return steady; }
  // A new camera frame taken during the current step.
  virtual CycleTiming OnFrame(const Frame& frame) = 0;
  // Asked at every step boundary: the next step (or stand), in the current stance foot frame.
  virtual StepCommand NextStep(Foot stance, CycleTiming* timing) = 0;
  // The step has ended; odometry gives the new stance foot in the old one.
  virtual void OnStepDone(const Odometry& odometry) = 0;
  virtual void SetGoal(const Goal& goal) = 0;
  // Obstacles the guidance believes in, in the current stance foot frame S_F.
  virtual std::vector<Obstacle> MapInFoot() const = 0;
  // Fills the belief part of a snapshot (robot, map, plan, lines, free region) in S_0.
  virtual void FillSnapshot(Snapshot& snapshot) const = 0;
};

}  // namespace guidance
