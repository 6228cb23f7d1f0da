#pragma once
// The simulated world's true state: obstacles, the biped's feet and head, the clock, and the noisy
// measurements a real robot would give (camera pose from encoders and inclination, odometry).
#include "guidance/core/types.h"
#include "sim/evaluate.h"
#include "sim/files/scenario.h"
#include "sim/geometry.h"

#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sim {

struct StepOutcome {
  FootPlacement planned;      // S_0
  FootPlacement landed;       // S_0, true
  guidance::Odometry odometry;  // measured
  std::optional<Violation> violation;
};

class World {
 public:
  World(Scenario scenario, guidance::RobotModel robot);

  const Scenario& scenario() const { return scenario_; }
  const guidance::RobotModel& robot() const { return robot_; }
  const std::vector<SimObstacle>& obstacles() const { return obstacles_; }
  const SceneGeometry& geometry() const { return geometry_; }

  // Obstacle changes (events and operator commands). Add replaces an obstacle with the same id.
  void AddObstacle(const SimObstacle& o);
  bool RemoveObstacle(const std::string& id);

  guidance::Foot stance() const { return stance_; }
  const FootPlacement& stance_foot() const { return feet_[Index(stance_)]; }
  const FootPlacement& swing_foot() const { return feet_[Index(guidance::Other(stance_))]; }
  // Where the swing foot is at `phase` of the current step (S_0, sole centre), and its yaw.
  Eigen::Vector3d SwingPosition(double phase, double* yaw = nullptr) const;
  // Mid-point of both soles on the floor plane.
  Eigen::Vector2d Centre() const;

  // Begins a step toward `command.target` (in the true stance foot frame). Returns the step's truth.
  void BeginStep(const guidance::StepCommand& command);
  bool stepping() const { return stepping_; }
  // Ends the step: the foot lands with placement noise, support is checked, stance changes.
  StepOutcome EndStep();

  // True and measured camera pose at `phase` of the current step (or standing when not stepping).
  struct CameraPoses {
    Eigen::Isometry3d X_WC;  // true left camera pose, head vibration included
    Eigen::Isometry3d X_FC;  // as measured (encoders, inclination), in the stance foot frame
  };
  // Draws this frame's head vibration and measurement error (one call per camera frame).
  CameraPoses FrameCameras(double phase);
  Eigen::Isometry3d StanceFootWorld() const;                 // X_WF
  bool Steady(double phase) const;
  void SetHead(double pan, double tilt);
  double pan() const { return pan_; }
  double tilt() const { return tilt_; }
  guidance::StereoCamera Camera() const;
  std::uint64_t NextImageSeed() { return rng_(); }

 private:
  static int Index(guidance::Foot f) { return f == guidance::Foot::kLeft ? 0 : 1; }
  void Rebuild();
  Eigen::Isometry3d CameraAt(double phase) const;

  Scenario scenario_;
  guidance::RobotModel robot_;
  std::vector<SimObstacle> obstacles_;
  SceneGeometry geometry_;
  FootPlacement feet_[2];
  guidance::Foot stance_ = guidance::Foot::kRight;
  bool stepping_ = false;
  guidance::StepCommand command_;
  FootPlacement swing_from_, swing_to_planned_;
  double pan_ = 0.0, tilt_ = 0.0;
  std::mt19937_64 rng_;
};

}  // namespace sim
