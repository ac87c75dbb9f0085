// The line's recovery after a safety stop as a task (see stop_recovery.hpp).
#include "trackpick/cell/stop_recovery.hpp"

#include <spdlog/spdlog.h>

#include "trackpick/control/control_core.hpp"

namespace trackpick::cell {

void count_safety_stop(RunSummary& summary, std::uint32_t faults) {
  ++summary.safety_stops;
  spdlog::warn("safety stop (faults 0x{:x}: {}); resetting", faults,
               control::describe_safety_flags(faults));
}

StopRecovery::StopRecovery(CellBackend& backend, PickPlace& pick_place, double lift_m,
                           RunSummary& summary, const grasp::Grasp& hand, double gripper_timeout_s)
    : backend_(backend),
      pick_place_(pick_place),
      lift_m_(lift_m),
      summary_(summary),
      hand_(hand),
      gripper_timeout_s_(gripper_timeout_s) {}

StopRecovery::StopRecovery(CellBackend& backend, PickPlace& pick_place, double lift_m,
                           RunSummary& summary, std::uint32_t faults)
    : backend_(backend),
      pick_place_(pick_place),
      lift_m_(lift_m),
      summary_(summary),
      s_(S::recovery),
      faults_(faults) {}

Step StopRecovery::step() {
  control::ControlCore& core = backend_.core();
  switch (s_) {
    case S::stop_belt:
      backend_.conveyor().stop();
      waits_ = 0;
      s_ = S::stopping;
      return Step::next();
    case S::stopping:  // a controlled stop runs out (at most 1 s)
      if (waits_ < 200 && core.core_state() == control::CoreState::stopping) {
        ++waits_;
        return Step::wait(0.005);
      }
      faults_ = core.faults();  // the stop's, before the reset clears them
      waits_ = 0;
      s_ = S::resetting;
      return Step::next();
    case S::resetting:
      if (waits_ < 20 && core.core_state() == control::CoreState::fault) {
        core.reset();
        ++waits_;
        return Step::wait(0.05);
      }
      s_ = S::open_hand;
      return Step::next();
    case S::open_hand:
      s_ = S::recovery;
      if (core.core_state() != control::CoreState::idle) return Step::next();
      if (!open_.start(backend_, *hand_, gripper_timeout_s_)) {
        spdlog::warn("opening the hand after the stop failed: {}", open_.failure());
        return Step::next();
      }
      s_ = S::opening;
      return Step::wait(SkillRun::poll_period_s());
    case S::opening:
      if (!open_.poll(backend_)) return Step::wait(SkillRun::poll_period_s());
      if (!open_.opened())
        spdlog::warn("opening the hand after the stop failed: {}", open_.failure());
      s_ = S::recovery;
      return Step::next();
    case S::recovery:
      count_safety_stop(summary_, faults_);
      recovery_ = pick_place_.recover_task(lift_m_, out_);
      s_ = S::recovering;
      return Step::next();
    case S::recovering: {
      const double wait = recovery_->tick();
      if (!recovery_->finished()) return Step::wait(wait);
      recovery_.reset();
      if (!out_.success) spdlog::warn("recovery after the safety stop failed: {}", out_.reason);
      return Step::done();
    }
  }
  return Step::done();
}

}  // namespace trackpick::cell
