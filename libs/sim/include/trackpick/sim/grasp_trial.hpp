#pragma once
/// @file A simulated grasp trial for a candidate grasp (grasp generation, docs/parts.md): the
/// gantry carrier's 3-finger gripper comes straight down onto the part resting on the stopped belt
/// in the grasp's stable pose, closes, lifts and shakes it (a fast move out and back, down and up,
/// a 1.5 rad turn about the vertical and back, as the arm's base swings it to a platform); the
/// grasp holds when the part is lifted with the hand, still reported, and has slipped less than
/// the limits in the fingers, and neither the open fingers touched the part on the way down nor
/// the hand the belt or rails. Tools only (allocates; one World per trial, no rendering).
#include <string>

#include "trackpick/common/pose.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::sim {

/// The grasp tried: an operation database entry, in simulator terms.
struct TrialGrasp {
  std::string part_type;
  int stable_pose = 0;
  Pose T_part_tool = Pose::Identity();  ///< tool at the grasp, part frame (z = approach, down)
  hal::GripperMode mode = hal::GripperMode::kPinch;
  double opening_m = 0.155;  ///< before the descent
  double force_n = 40.0;
  double approach_m = 0.06;
};

struct TrialLimits {
  double max_slip_m = 0.002;    ///< part offset in the hand after the shake vs before
  double max_turn_rad = 0.035;  ///< part rotation in the hand after the shake
  double min_lift_m = 0.13;     ///< the part rises with the hand (a 0.15 m lift)
  double part_yaw_rad = 0.4;    ///< the part's yaw on the belt (away from the world axes)
};

struct TrialResult {
  bool held = false;
  std::string why;                ///< when not held
  double slip_m = 0.0;            ///< part offset in the hand after the shake [m]
  double turn_rad = 0.0;          ///< part rotation in the hand after the shake
  double peak_accel = 0.0;        ///< of the tool during the shake [m/s^2]
  double closed_opening_m = 0.0;  ///< measured when closed
  int approach_contacts = 0;      ///< open fingers or palm on the part before the close
  int collisions = 0;             ///< hand with belt, rails, floor, other parts
  double sim_time_s = 0.0;
};

/// `cell`: the cell (gripper, conveyor, data folder with the part in its parts/); the carrier
/// holds the gripper at the arm's tool depth (the robot file's, when it names one). @throws Error
/// on an unknown part type or stable pose.
TrialResult run_grasp_trial(const model::CellConfig& cell, const TrialGrasp& grasp,
                            const TrialLimits& limits = {});

}  // namespace trackpick::sim
