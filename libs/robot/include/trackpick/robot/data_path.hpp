#pragma once
/// @file Locate the shipped data files (cell, arm, parts, grasps, verifier model).
#include <string>

namespace trackpick::robot {

/// Resolve `relative` (e.g. "robot/iceira_arm_one.yaml") against the data folder: first the
/// TRACKPICK_DATA environment variable (the CLI's --data sets it), then `share/trackpick/data`
/// above the executable (an install prefix, or the build tree's link to data/). Returns the first
/// existing file; @throws trackpick::Error listing where it looked.
std::string data_path(const std::string& relative);

/// The default robot description: data/robot/iceira_arm_one.yaml.
std::string default_robot_path();

}  // namespace trackpick::robot
