#pragma once
/// @file The cell's application runtime. A scenario's work is a set of tasks — state machines
/// over explicit data (one per part in flight, the arm's current job) — that never block and
/// never let time pass themselves: each tick runs the current state's handler, which either
/// moves on to the next state at once or asks for cell time to pass. The runtime alone advances
/// the backend (the simulated cell steps in lockstep, a real cell sleeps) and ticks every task
/// that is due, in the shape of MuJoCo's mj_step or ros2_control's update(time, period).
#include <cstdint>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/control/skill.hpp"

namespace trackpick::cell {

/// What a state handler asks of the runtime.
struct Step {
  double wait_s = 0;      ///< > 0: let this much cell time pass before the next handler call [s]
  bool finished = false;  ///< the task is done (no more calls)
  /// Call the (new) state's handler again at once, in the same tick.
  static Step next() noexcept { return {0.0, false}; }
  /// Let `seconds` of cell time pass first.
  static Step wait(double seconds) noexcept { return {seconds, false}; }
  static Step done() noexcept { return {0.0, true}; }
};

/// A state machine the runtime ticks.
class CellTask {
 public:
  virtual ~CellTask() = default;
  /// Run the handlers due now until one asks for time or the task finished (a bound of 10 000
  /// state changes in one tick catches a machine that cycles without waiting).
  /// @return the cell time to wait before the next tick [s] (0 once finished).
  /// @throws Error on a machine that does not wait.
  double tick();
  bool finished() const noexcept { return finished_; }

 private:
  /// The current state's handler.
  virtual Step step() = 0;
  bool finished_ = false;
};

/// Ticks tasks on a backend's clock.
class CellRuntime {
 public:
  explicit CellRuntime(CellBackend& backend) noexcept : backend_(backend) {}
  /// Tick `task` until it finished; the backend's time passes only here.
  void run(CellTask& task);
  /// Tick every task until all finished: at each turn the backend advances to the earliest
  /// wake-up, then every task due by then is ticked (in the order given).
  void run(const std::vector<CellTask*>& tasks);
  /// The same with `services` beside them (a watch of the light sensor): ticked as the tasks
  /// are, before them at the same time, for as long as a task runs.
  void run(const std::vector<CellTask*>& tasks, const std::vector<CellTask*>& services);

 private:
  CellBackend& backend_;
};

/// A skill run to its end without blocking, as CellBackend::run_skill does it blocking: started
/// on the core, polled every control cycle until it finished, failed or timed out (then stopped);
/// a controlled stop that follows is waited out so the arm is at rest. The skill must outlive the
/// run (the core may still execute it until then).
class SkillRun {
 public:
  /// Start `skill`; false when the core refused it (status() failed).
  bool start(CellBackend& backend, control::ActiveSkill& skill, double timeout_s);
  /// One poll after the cycle the caller waited (Step::wait(poll_period_s())); true once the run
  /// is over (status() then holds the result).
  bool poll(CellBackend& backend);
  control::SkillStatus status() const noexcept { return status_; }
  /// The control cycle the run is polled at [s].
  static constexpr double poll_period_s() noexcept { return 0.001; }

 private:
  enum class Phase : std::uint8_t { running, drain_stop, extra_cycle, drain_again, over };
  Phase phase_ = Phase::over;
  control::SkillStatus status_ = control::SkillStatus::failed;
  std::uint64_t finished0_ = 0;
  std::uint64_t cycles_ = 0, limit_ = 0;
  int drained_ = 0;
  bool ended_ = false;
};

}  // namespace trackpick::cell
