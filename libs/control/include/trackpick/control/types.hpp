#pragma once
/// @file Fixed-size types of the 1 kHz control core. A joint vector has kMaxDof slots; the arm
/// uses the first n = ArmKinematics::dof() of them (6 or 7, from the robot model) and the slots
/// past n stay zero (an inert joint: no motion, no torque), so the 1 kHz path keeps fixed-size,
/// allocation-free Eigen types for any supported arm.
#include <Eigen/Core>
#include <cstdint>

#include "trackpick/common/pose.hpp"

namespace trackpick::control {

/// Most arm joints the control core drives (the 7-DoF iCeiRA arm one, thesis Table 4-1).
inline constexpr int kMaxDof = 7;
/// Fewest arm joints the control core drives (a 6-DoF industrial arm).
inline constexpr int kMinDof = 6;
/// Slots of a JointVector (= kMaxDof; the arm's own joint count is ArmKinematics::dof()).
inline constexpr int kDof = kMaxDof;
/// Position limits of an inert slot (past the arm's joints) [rad]: a range about its fixed 0, so
/// every limit check passes there.
inline constexpr double kInertLimit = 3.141592653589793;
/// Control period [ns]: the RT thread runs at 1 kHz (thesis §4.2, §4.3.5).
inline constexpr std::int64_t kPeriodNs = 1'000'000;

using JointVector = Eigen::Matrix<double, kDof, 1>;
using JointMatrix = Eigen::Matrix<double, kDof, kDof>;
using Jacobian = Eigen::Matrix<double, 6, kDof>;

/// Measured joint state read from the devices at the start of a cycle. SI units.
struct JointSample {
  JointVector q = JointVector::Zero();    ///< positions [rad]
  JointVector qd = JointVector::Zero();   ///< velocities [rad/s]
  JointVector tau = JointVector::Zero();  ///< measured joint torques [N m]
};

/// Joint-space reference for the joint controller (what the OTG/IK produced this cycle).
struct JointReference {
  JointVector q = JointVector::Zero();    ///< [rad]
  JointVector qd = JointVector::Zero();   ///< [rad/s]
  JointVector qdd = JointVector::Zero();  ///< [rad/s^2]
};

/// Cartesian reference of the tool frame in the base frame: pose, twist (linear [m/s], angular
/// [rad/s]) and acceleration.
struct CartesianReference {
  Pose T_base_tool = Pose::Identity();
  Vector6d twist = Vector6d::Zero();
  Vector6d accel = Vector6d::Zero();
};

}  // namespace trackpick::control
