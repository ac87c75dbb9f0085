#include "trackpick/cell/lockstep_skill.hpp"

#include <algorithm>

namespace trackpick::cell {

control::SkillStatus run_skill_cycles(control::ControlCore& core, control::ActiveSkill& skill,
                                      std::uint64_t timeout_cycles,
                                      const std::function<void()>& cycle,
                                      double& peak_following_rad) {
  peak_following_rad = 0;
  const std::uint64_t finished0 = core.skills_finished();
  if (!core.start(skill)) return control::SkillStatus::failed;
  control::SkillStatus status = control::SkillStatus::running;
  bool ended = false;
  double peak = 0;
  for (std::uint64_t i = 0; i < timeout_cycles; ++i) {
    cycle();
    const control::RobotState s = core.state();
    for (double e : s.following_error) peak = std::max(peak, e);
    if (s.skills_finished > finished0) {
      // refused at start: the hold skill already ran in that cycle and reports running
      status = s.last_skill_status == control::SkillStatus::running ? control::SkillStatus::failed
                                                                    : s.last_skill_status;
      if (s.state == control::CoreState::fault) status = control::SkillStatus::failed;
      ended = true;
      break;
    }
  }
  if (!ended) {
    core.request_stop();
    status = control::SkillStatus::running;
  }
  // let a controlled stop (timeout, failure, fault) run out so the arm is at rest
  for (int i = 0; i < 5000 && core.core_state() == control::CoreState::stopping; ++i) {
    cycle();
    ended = true;
  }
  if (!ended) cycle();  // the stop request is taken at the next cycle
  for (int i = 0; i < 5000 && core.core_state() == control::CoreState::stopping; ++i) cycle();
  peak_following_rad = peak;
  return status;
}

}  // namespace trackpick::cell
