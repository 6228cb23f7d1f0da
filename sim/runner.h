#pragma once
// Drives a guidance against the simulated world, one camera frame per Tick(): renders the cameras,
// executes steps with noise, applies events and operator commands, scores the run. Used by both
// guidance-sim (as fast as it can) and guidanced (paced on its own thread).
#include "guidance/core/robot.h"
#include "guidance/core/snapshot.h"
#include "guidance/core/step_source.h"
#include "sim/files/scenario.h"
#include "sim/result.h"

#include <functional>
#include <memory>
#include <string>
#include <variant>

namespace sim {

// Operator commands. Validated by the caller (the server answers 4xx before pushing); the runner
// applies them whole at the next step boundary, Stop at the next one without waiting behind others.
struct SetGoal { guidance::Goal goal; };
struct Start {};
struct Stop {};
struct Reset { Scenario scenario; guidance::RobotModel robot; };
struct AddObstacle { SimObstacle obstacle; };
struct RemoveObstacle { std::string id; };
using Command = std::variant<SetGoal, Start, Stop, Reset, AddObstacle, RemoveObstacle>;

struct RunnerOptions {
  bool autostart = true;        // walk at once (guidance-sim); guidanced waits for POST /start
  bool render_images = true;    // false only for planner-only experiments
  bool images_in_snapshot = true;  // share the latest images through the snapshot (dashboard)
  bool end_when_done = true;    // false (guidanced): after an outcome keep ticking, idle, accept commands
  std::string Validate() const { return {}; }
};

// Makes the step source for a run (the guidance); without one the runner uses the blind nominal walker.
using SourceFactory =
    std::function<std::unique_ptr<guidance::StepSource>(const Scenario&, const guidance::RobotModel&)>;

class Runner {
 public:
  Runner(Scenario scenario, guidance::RobotModel robot, RunnerOptions options = {}, SourceFactory factory = {});
  ~Runner();
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  // Advances by one camera frame (1/fps of sim time). Returns false once the run has ended
  // (only with end_when_done).
  bool Tick();
  double FramePeriod() const;  // s of sim time per Tick
  bool Finished() const;

  // Thread-safe.
  void Push(Command command);
  std::shared_ptr<const guidance::Snapshot> Latest() const;
  std::shared_ptr<const Scenario> CurrentScenario() const;
  std::shared_ptr<const guidance::RobotModel> CurrentRobot() const;
  RunResult Result() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sim
