#pragma once
/// @file One-off motions on a cell backend for the tools (`trackpick move`): a joint move to a
/// configuration or a move to a tool pose, with the figures of the motion. Not real-time
/// (application thread); the motion itself runs on the backend's control core.
#include <string>

#include "trackpick/cell/backend.hpp"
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
