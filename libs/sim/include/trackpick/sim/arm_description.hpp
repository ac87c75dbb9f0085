#pragma once
/// @file What the simulator needs of an arm, filled from the robot model (libs/robot) so the
/// MJCF is generated from the one robot description. Link frame i = parent link frame *
/// T_before * Rot(axis, q) * T_after.
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"

namespace trackpick::sim {

struct ArmJointDescription {
  std::string name;
  Pose T_before = Pose::Identity();  ///< parent link frame -> joint frame (fixed)
  Pose T_after = Pose::Identity();   ///< joint frame after motion -> link frame (fixed)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< in the joint frame
  bool prismatic = false;                           ///< slide joint [m] instead of a hinge [rad]
  bool limited = true;                              ///< false for continuous joints
  double lower_rad = -3.14, upper_rad = 3.14;
  double max_torque_nm = 100.0;  ///< joint-side torque limit (motor torque x gear ratio)
  double damping_nms = 0.0;      ///< viscous [N m s/rad]
  double friction_nm = 0.0;      ///< Coulomb [N m]
  double armature_kgm2 = 0.0;    ///< reflected rotor inertia (rotor J x gear^2)
  // the link moved by this joint, in its link frame
  double mass_kg = 1.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity() * 1e-3;  ///< about the COM [kg m^2]
  double visual_radius_m = 0.05;  ///< for the capsule drawn from this link to the next
};

struct ArmDescription {
  std::string name;
  Pose T_world_base = Pose::Identity();
  double base_mass_kg = 5.0;
  std::vector<ArmJointDescription> joints;
  Pose T_last_flange = Pose::Identity();  ///< last link frame -> flange
  Pose T_flange_tool = Pose::Identity();  ///< flange -> tool centre point (between the pads)
  double tool_mass_kg = 0.0;              ///< gripper mass from the robot model (0: use the cell's)
  Eigen::Vector3d tool_com = Eigen::Vector3d::Zero();      ///< gripper COM, flange frame [m]
  Eigen::Matrix3d tool_inertia = Eigen::Matrix3d::Zero();  ///< about the COM, flange axes
                                                           ///< [kg m^2] (zero: not given)
  std::vector<double> home;  ///< initial joint positions (the model's home)
};

}  // namespace trackpick::sim

namespace trackpick::robot {
struct RobotModel;
}

namespace trackpick::sim {

/// The simulator's view of a robot model (libs/robot): same transforms, limits, inertias and
/// drives. `rotor_inertia_kgm2` adds the reflected motor inertia J N^2 as MuJoCo armature.
ArmDescription arm_description(const robot::RobotModel& model, double rotor_inertia_kgm2 = 0.0);

}  // namespace trackpick::sim
