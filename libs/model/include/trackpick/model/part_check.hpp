#pragma once
/// @file Whether the cell can handle a part: its mass against the arm's payload and the grip
/// force the fingers can hold it with, its size against the gripper's opening range (20-155 mm,
/// Table 4-4) in each resting pose, and its footprint against the belt. These limits replace the
/// thesis parts' own range (225-350 g) as the test of a new part.
#include <string>
#include <vector>

#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"

namespace trackpick::model {

/// What the arm and the gripper can hold.
struct HandlingLimits {
  double max_payload_kg = 0.0;  ///< the robot file's max_payload (0: not given, not checked)
  double min_grip_m = 0.020;    ///< Table 4-4: object size 20-155 mm
  double max_grip_m = 0.155;
  double max_force_n = 60.0;  ///< Table 4-4: grip force 15-60 N
  double pad_friction = 0.4;  ///< the cell file's gripper.pad_friction
  /// Friction hold against the weight with this factor for the transfer's accelerations and the
  /// lift-and-shake check (assumed).
  double hold_factor = 2.0;
  double belt_width_m = 0.0;  ///< between the rails (0: not checked)
};

/// The limits of a cell: its gripper and belt, and the arm's payload [kg].
HandlingLimits handling_limits(const CellConfig& cell, double max_payload_kg);

/// Grip widths of a part resting in one pose: the narrowest and widest extent of its footprint
/// over horizontal directions, and its height.
struct PoseGrip {
  double min_width_m = 0.0;
  double max_width_m = 0.0;
  double height_m = 0.0;
  bool graspable = false;  ///< some horizontal direction's width lies in the grip range
};
std::vector<PoseGrip> pose_grips(const PartType& part, const HandlingLimits& limits);

/// The grip force for `part` [N]: what holds its weight `hold_factor` times by the pads' friction
/// on both sides (m g hold_factor / (2 pad_friction)), at least `min_force_n` (the grasps' usual
/// force) and at most the gripper's max_force_n.
double grip_force_n(const PartType& part, const HandlingLimits& limits, double min_force_n = 40.0);

/// Why the cell cannot handle `part`, one sentence each naming the value and the limit; empty
/// when it can.
std::vector<std::string> handling_problems(const PartType& part, const HandlingLimits& limits);

}  // namespace trackpick::model
