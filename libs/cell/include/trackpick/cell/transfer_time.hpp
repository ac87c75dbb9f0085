#pragma once
/// @file How long a transfer move will take, before it is started: the continuous line sends the
/// arm to wait ahead of a part that keeps moving while the arm gets there, so the meeting point
/// must lie as far on as the belt carries the part meanwhile.
#include "trackpick/control/types.hpp"

namespace trackpick::robot {
class RobotModel;
}
namespace trackpick::control {
class ArmKinematics;
}

namespace trackpick::cell {

/// The duration [s] of a joint move from rest at `q_from` to rest at `q_to` at `speed_factor`
/// of the joint limits (the time-optimal synchronized profile of the trajectory generator, as
/// control::JointMove plans it), slowed as JointMove slows a move whose tool would go faster than
/// `tool_speed_mps` (0: no cap; CellBackend::tool_speed_limit() as the cell's moves are capped).
/// NaN when the generator finds no profile.
double joint_transfer_time_s(const robot::RobotModel& model, control::ArmKinematics& kin,
                             const control::JointVector& q_from, const control::JointVector& q_to,
                             double speed_factor, double tool_speed_mps);

}  // namespace trackpick::cell
