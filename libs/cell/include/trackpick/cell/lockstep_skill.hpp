#pragma once
/// @file A skill run cycle by cycle by a backend that drives its control core in lockstep (the
/// simulated cell, the cell over the real drivers in lockstep with the robot's states).
#include <cstdint>
#include <functional>

#include "trackpick/control/control_core.hpp"
#include "trackpick/control/skill.hpp"

namespace trackpick::cell {

/// The bandwidth and integral corner [rad/s] of the computed-torque PID tuned for the simulated
/// arm (sim_backend.cpp: the tuning and its following errors); the cell over the real drivers
/// uses them for the same arm served by the plant server.
inline constexpr double kSimArmBandwidthRadps = 200.0;
inline constexpr double kSimArmIntegralCornerRadps = 2.0;

/// Start `skill` on `core`, then call `cycle` (one control cycle and what the backend does with
/// it) until the core reports the skill ended (done or failed), a fault, or `timeout_cycles`
/// passed (then request_stop()); then let the controlled stop run out (at most 5 s of cycles)
/// so the arm is at rest. `peak_following_rad` gets the largest following error of any joint.
/// @return the final status (running on timeout, failed when refused or on a fault).
control::SkillStatus run_skill_cycles(control::ControlCore& core, control::ActiveSkill& skill,
                                      std::uint64_t timeout_cycles,
                                      const std::function<void()>& cycle,
                                      double& peak_following_rad);

}  // namespace trackpick::cell
