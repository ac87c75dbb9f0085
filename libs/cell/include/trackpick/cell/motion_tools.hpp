#pragma once
/// @file One-off motions on a cell backend for the tools (`trackpick move`): a joint move to a
/// configuration or a move to a tool pose, with the figures of the motion. Not real-time
/// (application thread); the motion itself runs on the backend's control core.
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
  std::string error;                ///< why it failed ("" when done)
  double duration_s = 0;            ///< from the start to the skill's end [s, cell time]
  double joint_error_rad = 0;       ///< max |q - q_target| over the joints at the end (joint moves)
  double position_error_m = 0;      ///< |p - p_target| of the measured tool at the end
  double rotation_error_rad = 0;    ///< angle of R R_target^T at the end
  double peak_following_rad = 0;    ///< largest |q_ref - q| of any joint during the motion
  double peak_tool_speed_mps = 0;   ///< measured tool speed peak
  std::string faults;               ///< safety faults raised ("none")
};

/// A straight tool line (control::CartesianMove) checked before it runs: the core solves the IK
/// every cycle warm-started from the last solution, so the line is followed here the same way at
/// steps of at most 5 mm / 1 deg from `q_from`.
struct LineCheck {
  bool reachable = false;     ///< every step solved within the joint limits (less the margin), no IK jump
  /// the largest factor of the full line speed (the tool limits) at which no joint needs more than
  /// 90 % of its velocity limit anywhere on the line (near a wrist singularity the line is slowed)
  double speed_factor = 1.0;
  double fraction = 1.0;      ///< how far along the line it stays reachable (0..1)
  std::string why;            ///< what fails and where ("" when reachable)
};
/// `margin_rad` is kept from every joint limit (the safety monitor faults 1 deg before the stop).
LineCheck check_line(control::ArmKinematics& kin, const robot::RobotModel& model, const control::JointVector& q_from,
                     const Pose& T_to, const control::ToolMotionLimits& limits = {}, double margin_rad = 2.0 * M_PI / 180.0);

/// Joint move to `q_target` [rad] at `speed` in (0, 1] of the joint limits, then 50 ms of
/// settling before the final errors are measured.
/// @throws Error naming the joint and value when a target is not finite or outside its limits,
/// or when the speed is outside (0, 1].
MoveReport move_joints(CellBackend& backend, const control::JointVector& q_target, double speed, double timeout_s = 30);

/// Move the tool to `T_base_tool`. Before anything moves, the pose is checked: finite, an IK
/// solution inside the joint limits and, for `PoseMotion::line`, IK along the whole line from
/// the current pose. @throws Error "unreachable ..." naming what failed.
MoveReport move_pose(CellBackend& backend, const Pose& T_base_tool, PoseMotion how, double speed, double timeout_s = 30);

}  // namespace trackpick::cell
