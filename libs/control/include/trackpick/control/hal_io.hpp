#pragma once
/// @file The control core on the HAL: a JointIo over a hal::JointGroup (torque mode) and the
/// GripperAction skill over a hal::Gripper.
#include <atomic>
#include <string>

#include "trackpick/control/control_core.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/hal/joint_group.hpp"

namespace trackpick::control {

/// How HalJointIo commands the joint group.
struct HalJointIoConfig {
  /// The group's command interface: kTorque sends the joint controller's torques (the arm's
  /// drives run current loops: a Franka, an iiwa in torque mode, the simulated arm); kPosition
  /// sends the reference position with its velocity as feed-forward and bypasses the joint
  /// controller (the drive closes the position loop: UR servoj, a ros2_control position arm, KUKA
  /// FRI position); kVelocity sends the reference velocity plus a position correction (UR
  /// speedj, a ros2_control velocity arm).
  hal::CommandMode mode = hal::CommandMode::kTorque;
  /// kVelocity: the velocity command is qd_ref + gain (q_ref - q) [1/s] (the drift of an
  /// integrated velocity pulled back to the reference).
  double velocity_position_gain = 20.0;
};

/// Name of a command mode ("torque", "position", "velocity").
const char* to_string(hal::CommandMode mode) noexcept;
/// Parse "torque" | "position" | "velocity"; @throws Error naming the value otherwise.
hal::CommandMode parse_command_mode(const std::string& name);

/// JointIo over an active hal::JointGroup of 6 or 7 joints (the inert slot of a 6-joint group
/// reads 0), commanded in torque, position or velocity (HalJointIoConfig). Real-time safe.
class HalJointIo final : public JointIo {
 public:
  /// @throws Error if the group does not have kMinDof..kMaxDof joints or does not take commands
  /// of the configured mode.
  explicit HalJointIo(hal::JointGroup& joints, HalJointIoConfig config = {});
  bool read(std::int64_t t_ns, double period_s, JointSample& out) noexcept override;
  /// Torque mode only (the core calls write_command()); other modes: false.
  bool write(std::int64_t t_ns, double period_s, const JointVector& tau) noexcept override;
  bool write_command(std::int64_t t_ns, double period_s, const JointVector& tau,
                     const JointReference& ref) noexcept override;
  hal::CommandMode mode() const noexcept { return config_.mode; }
  /// Reads that returned a stale sample (same sequence number as the previous read).
  std::uint64_t stale_reads() const noexcept { return stale_; }

 private:
  hal::JointGroup& joints_;
  HalJointIoConfig config_;
  int n_;
  JointVector q_measured_ = JointVector::Zero();  // of the last read (kVelocity's correction)
  std::uint64_t last_sequence_ = 0;
  std::uint64_t stale_ = 0;
};

/// Open or close the gripper (mode, force, speed) and report whether an object was grasped
/// (Robotiq semantics, thesis §4.1.3). The arm holds its reference meanwhile. The skill drives
/// the gripper device itself on the RT thread (read status, write command every cycle).
class GripperAction final : public ActiveSkill {
 public:
  /// `timeout_s`: the action fails if the fingers have not settled by then (assumed 3 s: the
  /// slowest full stroke at 22 mm/s takes ~7 s for 155 mm, the default speed is faster).
  explicit GripperAction(hal::Gripper& gripper, double timeout_s = 3.0);
  /// Application thread, before start(): close (true) or open, with mode, force [N] (15-60,
  /// Table 4-4) and speed register (0-255).
  bool set_request(bool close, hal::GripperMode mode, double force_n,
                   std::uint8_t speed = 255) noexcept;
  /// Application thread, before start(): move the fingers to `opening_m` [m] (0-0.155) with mode,
  /// force and speed (e.g. the pre-grasp opening of a taught grasp).
  bool set_opening(double opening_m, hal::GripperMode mode, double force_n,
                   std::uint8_t speed = 255) noexcept;
  SkillId id() const noexcept override { return SkillId::gripper; }
  bool start(const SkillContext& ctx) noexcept override;
  SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept override;
  const char* error() const noexcept override { return error_; }
  /// Fingers stopped on an object (valid once the skill is done; atomic).
  bool object_detected() const noexcept { return object_.load(std::memory_order_acquire); }

 private:
  hal::Gripper& gripper_;
  double timeout_s_;
  hal::GripperCommand request_;
  JointVector hold_q_ = JointVector::Zero();
  std::int64_t start_ns_ = 0;
  int settle_cycles_ = 0;
  const char* error_ = "";
  std::atomic<bool> object_{false};
};

}  // namespace trackpick::control
