#pragma once
/// @file One-off motions on a cell backend for the tools (`trackpick move`): a joint move to a
/// configuration or a move to a tool pose, with the figures of the motion; and the IK choices
/// the cells share (the tool-down seeds, the quickest solution to reach). Not real-time
/// (application thread); the motion itself runs on the backend's control core.
#include <array>
#include <limits>
#include <string>

#include "trackpick/cell/backend.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/control/types.hpp"

namespace trackpick::cell {

/// How a tool pose is reached.
enum class PoseMotion : std::uint8_t {
  line,         ///< CartesianMove: straight line, one rotation axis
  joint_space,  ///< JointMove to an IK solution of the pose
};

/// Figures of one motion.
struct MoveReport {
  control::SkillStatus status = control::SkillStatus::failed;
  std::string error;               ///< why it failed ("" when done)
  double duration_s = 0;           ///< from the start to the skill's end [s, cell time]
  double joint_error_rad = 0;      ///< max |q - q_target| over the joints at the end (joint moves)
  double position_error_m = 0;     ///< |p - p_target| of the measured tool at the end
  double rotation_error_rad = 0;   ///< angle of R R_target^T at the end
  double peak_following_rad = 0;   ///< largest |q_ref - q| of any joint during the motion
  double peak_tool_speed_mps = 0;  ///< measured tool speed peak
  std::string faults;              ///< safety faults raised ("none")
};

/// A straight tool line (control::CartesianMove) checked before it runs: the core solves the IK
/// every cycle warm-started from the last solution, so the line is followed here the same way at
/// steps of at most 5 mm / 1 deg from `q_from`. A line is also unreachable where the joints would
/// allow less than 2 % of the full line speed (the tool limits) anywhere on it, each joint at 90 %
/// of its velocity limit (it passes through a singularity). The speed the line then runs at is
/// CartesianMove's own (its joint check at five points along the line).
struct LineCheck {
  bool reachable =
      false;  ///< every step solved within the joint limits (less the margin), no IK jump
  double fraction = 1.0;  ///< how far along the line it stays reachable (0..1)
  std::string why;        ///< what fails and where ("" when reachable)
  /// The joints at the line's end as the core's IK follows it there (when every step solved)
  control::JointVector q_end = control::JointVector::Zero();
};
/// Why a step of an IK chain (ik_chain_step()) stopped it.
enum class IkStepStop : std::uint8_t {
  none,   ///< the step is fine
  no_ik,  ///< the IK did not converge
  limit,  ///< a joint within the margin of its limit
  jump,   ///< a joint moved more than the jump allowed: another IK branch, not a motion
};

/// One step of a chain of tool poses.
struct IkStep {
  IkStepStop stop = IkStepStop::none;
  int joint = -1;     ///< the joint (0-based) that stopped it (limit, jump)
  double dq_rad = 0;  ///< its move over the step (jump) [rad]
};

/// One step of a chain of tool poses followed the way the core's per-cycle IK follows a motion:
/// `T_base_tool` solved warm-started from `q` into `next`; the joints are checked in order, each
/// for `margin_rad` inside its limits and then for a move of at most `max_jump_rad`, and the first
/// that fails is named. Used by check_line() and by the tracking cell's belt-track check.
IkStep ik_chain_step(control::ArmKinematics& kin, const robot::RobotModel& model,
                     const Pose& T_base_tool, const control::JointVector& q,
                     control::JointVector& next, double margin_rad, double max_jump_rad);

/// `margin_rad` is kept from every joint limit (the safety monitor faults 1 deg before the stop).
LineCheck check_line(control::ArmKinematics& kin, const robot::RobotModel& model,
                     const control::JointVector& q_from, const Pose& T_to,
                     const control::ToolMotionLimits& limits = {},
                     double margin_rad = 2.0 * M_PI / 180.0);

/// Joint move to `q_target` [rad] at `speed` in (0, 1] of the joint limits, then 50 ms of
/// settling before the final errors are measured.
/// @throws Error naming the joint and value when a target is not finite or outside its limits,
/// or when the speed is outside (0, 1].
MoveReport move_joints(CellBackend& backend, const control::JointVector& q_target, double speed,
                       double timeout_s = 30);

/// Move the tool to `T_base_tool`. Before anything moves, the pose is checked: finite, an IK
/// solution inside the joint limits and, for `PoseMotion::line`, IK along the whole line from
/// the current pose. @throws Error "unreachable ..." naming what failed.
MoveReport move_pose(CellBackend& backend, const Pose& T_base_tool, PoseMotion how, double speed,
                     double timeout_s = 30);

/// Joint angles of a robot state [rad].
control::JointVector measured_q(const control::RobotState& s) noexcept;

/// One IK solution of a tool pose and the seed it came from (-1: the start configuration,
/// 0..8: the tool-down postures of tool_down_solutions()).
struct SeededIk {
  control::JointVector q = control::JointVector::Zero();  ///< [rad]
  int seed = -1;
};

/// The IK solutions tool_down_solutions() found, in the order of their seeds.
struct ToolDownSolutions {
  static constexpr int kMaxSeeds = 10;
  std::array<SeededIk, kMaxSeeds> solutions{};
  int count = 0;
  const SeededIk* begin() const noexcept { return solutions.data(); }
  const SeededIk* end() const noexcept { return solutions.data() + count; }
};

/// IK seed number `k` of an arm from its model (any arm but the iCeiRA arm, whose tool-down
/// postures are known): k = 0 the model's home posture, k > 0 a low-discrepancy (Halton) sample
/// of the joint ranges (clamped to +-180 deg); joint 1 then turned so that the seed's tool points
/// at `azimuth` [rad] about the base z axis. Deterministic; no allocation.
control::JointVector model_seed(control::ArmKinematics& kin, const robot::RobotModel& model,
                                double azimuth, int k) noexcept;

/// Every converged IK solution of the tool-down pose `T_base_tool`, solved from `q_from` and from 9
/// seeds: for the 7-joint iCeiRA arm its tool-down postures (joint 2 at 5/20/35 deg, joint 4 at
/// 60/87.5/115 deg, joint 6 = 180 deg less both, clamped to [20, 95] deg; joint 1 at the pose's
/// azimuth, joint 7 against the tool's yaw), for any other arm model_seed() 0..8.
/// The last joint of each is wound by whole turns into the turn closest to `q_from`'s inside its
/// limits.
/// The limits of the other joints are not checked (each caller has its own margins); unlike
/// solve_via_point() every solution is kept, not only the closest.
ToolDownSolutions tool_down_solutions(control::ArmKinematics& kin, const robot::RobotModel& model,
                                      const Pose& T_base_tool, const control::JointVector& q_from);

/// Rest-to-rest time of a joint move from `from` to `to` [s]: the slowest joint's at its velocity
/// and acceleration limits (jerk neglected).
double joint_move_time(const control::JointMotionLimits& limits, const control::JointVector& from,
                       const control::JointVector& to) noexcept;

/// Choice among candidate targets: the quickest to reach of the clear ones (strictly the least
/// move time; the first on a tie), else the highest-scored of the others (the first on a tie).
template <class Candidate>
struct QuickestChoice {
  Candidate best{}, fallback{};
  bool have_best = false, have_fallback = false;
  double best_time_s = std::numeric_limits<double>::infinity();
  double fallback_score = -std::numeric_limits<double>::infinity();

  void offer(const Candidate& c, double move_time_s, bool clear, double score) {
    if (clear) {
      if (move_time_s < best_time_s) best_time_s = move_time_s, best = c, have_best = true;
    } else if (score > fallback_score) {
      fallback_score = score, fallback = c, have_fallback = true;
    }
  }
  bool found() const noexcept { return have_best || have_fallback; }
  const Candidate& chosen() const noexcept { return have_best ? best : fallback; }
};

}  // namespace trackpick::cell
