#pragma once
/// @file The cell's fixed obstacles as the control core's collision checks see them.
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::cell {

/// The cell's fixed obstacles (floor, conveyor body with its rails, platforms) as boxes in the
/// robot base frame, from the cell model; `T_world_base` is the robot's mounting. The order is
/// fixed (the safety file's `ignore` pairs name obstacles by index): floor, conveyor, then the
/// platforms in the cell file's order.
std::vector<control::Obstacle> cell_obstacles(const model::CellConfig& cell,
                                              const Pose& T_world_base);

}  // namespace trackpick::cell
