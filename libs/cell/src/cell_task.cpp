#include "trackpick/cell/cell_task.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "trackpick/common/error.hpp"
#include "trackpick/control/control_core.hpp"

namespace trackpick::cell {

double CellTask::tick() {
  if (finished_) return 0.0;
  for (int i = 0; i < 10000; ++i) {
    const Step s = step();
    if (s.finished) {
      finished_ = true;
      return 0.0;
    }
    if (s.wait_s > 0) return s.wait_s;
  }
  throw Error("cell task: 10000 state changes without waiting for time to pass");
}

void CellRuntime::run(CellTask& task) {
  for (double wait = task.tick(); !task.finished(); wait = task.tick()) backend_.advance(wait);
}

void CellRuntime::run(const std::vector<CellTask*>& tasks) { run(tasks, {}); }

void CellRuntime::run(const std::vector<CellTask*>& primary,
                      const std::vector<CellTask*>& services) {
  std::vector<CellTask*> tasks(services);
  tasks.insert(tasks.end(), primary.begin(), primary.end());
  const std::size_t first = services.size();  // the tasks the run waits for
  std::vector<double> wake(tasks.size(), backend_.time_s());
  auto all_done = [&] {
    return std::all_of(tasks.begin() + static_cast<std::ptrdiff_t>(first), tasks.end(),
                       [](const CellTask* t) { return t->finished(); });
  };
  while (!all_done()) {
    double now = backend_.time_s();
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      if (tasks[i]->finished() || wake[i] > now + 1e-9) continue;
      wake[i] = now + tasks[i]->tick();
    }
    if (all_done()) return;  // no time passes after the last task's end
    double next = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < tasks.size(); ++i)
      if (!tasks[i]->finished()) next = std::min(next, wake[i]);
    if (!std::isfinite(next)) return;
    if (next > now + 1e-9) {
      backend_.advance(next - now);
      // a wait the backend's clock cannot resolve (under half its step): the tasks due then are
      // ticked now, as advance() alone would have rounded the wait to nothing
      if (backend_.time_s() <= now)
        for (std::size_t i = 0; i < tasks.size(); ++i)
          if (!tasks[i]->finished() && wake[i] <= next + 1e-9) wake[i] = now;
    }
  }
}

bool SkillRun::start(CellBackend& backend, control::ActiveSkill& skill, double timeout_s) {
  control::ControlCore& core = backend.core();
  finished0_ = core.skills_finished();
  cycles_ = 0;
  drained_ = 0;
  ended_ = false;
  limit_ = static_cast<std::uint64_t>(std::llround(timeout_s / poll_period_s()));
  if (!core.start(skill)) {
    status_ = control::SkillStatus::failed;
    phase_ = Phase::over;
    return false;
  }
  limit_ = std::max<std::uint64_t>(limit_, 1);
  status_ = control::SkillStatus::running;
  phase_ = Phase::running;
  return true;
}

bool SkillRun::poll(CellBackend& backend) {
  control::ControlCore& core = backend.core();
  switch (phase_) {
    case Phase::running: {
      ++cycles_;
      const control::RobotState s = core.state();
      if (s.skills_finished > finished0_) {
        // refused at start: the hold skill already ran in that cycle and reports running
        status_ = s.last_skill_status == control::SkillStatus::running
                      ? control::SkillStatus::failed
                      : s.last_skill_status;
        if (s.state == control::CoreState::fault) status_ = control::SkillStatus::failed;
        ended_ = true;
        phase_ = Phase::drain_stop;
      } else if (cycles_ >= limit_) {
        core.request_stop();
        status_ = control::SkillStatus::running;
        phase_ = Phase::drain_stop;
      } else {
        return false;
      }
      [[fallthrough]];
    }
    case Phase::drain_stop:
      // let a controlled stop (timeout, failure, fault) run out so the arm is at rest
      if (core.core_state() == control::CoreState::stopping && drained_ < 5000) {
        ++drained_;
        ended_ = true;
        return false;
      }
      if (!ended_) {
        phase_ = Phase::extra_cycle;  // the stop request is taken at the next cycle
        return false;
      }
      phase_ = Phase::over;
      return true;
    case Phase::extra_cycle:
      drained_ = 0;
      phase_ = Phase::drain_again;
      [[fallthrough]];
    case Phase::drain_again:
      if (core.core_state() == control::CoreState::stopping && drained_ < 5000) {
        ++drained_;
        return false;
      }
      phase_ = Phase::over;
      return true;
    case Phase::over:
      return true;
  }
  return true;
}

}  // namespace trackpick::cell
