#pragma once
/// @file A group of actuated joints (the arm). Cyclic use at 1 kHz: read(time, period) latches
/// the measured state, the controller fills the command, write(time, period) sends it.
#include <Eigen/Core>

#include <cstdint>

#include "trackpick/hal/device.hpp"

namespace trackpick::hal {

/// What the joints take as command. Our controller uses kTorque (joint-side torque [N m]);
/// devices with internal servos may accept position/velocity.
enum class CommandMode : std::uint8_t { kTorque, kPosition, kVelocity };

/// Measured joint state, latched by read(). Joint-side (after the gear), SI units.
struct JointState {
  TimeNs stamp_ns = 0;         ///< time the state was measured (common clock)
  Eigen::VectorXd position;    ///< [rad]
  Eigen::VectorXd velocity;    ///< [rad/s]
  Eigen::VectorXd torque;      ///< measured joint torque [N m] (motor current * k_t * gear)
  std::uint64_t sequence = 0;  ///< increments on every successful read
};

/// Joint command, sent by write(). Only the field matching mode is used.
struct JointCommand {
  CommandMode mode = CommandMode::kTorque;
  Eigen::VectorXd torque;    ///< [N m] joint side
  Eigen::VectorXd position;  ///< [rad]
  Eigen::VectorXd velocity;  ///< [rad/s]
};

/// A group of joints. Buffers are sized in configure(); read/write are real-time safe
/// (no allocation, no locks, no exceptions).
class JointGroup : public Device {
 public:
  using Device::Device;
  /// Number of joints (valid after configure()).
  virtual int dof() const noexcept = 0;
  /// Whether the device accepts commands of `mode`.
  virtual bool supports(CommandMode mode) const noexcept = 0;
  /// Latch the measured state at `time_ns`; `period_s` is the time since the last read [s].
  virtual Result read(TimeNs time_ns, double period_s) noexcept = 0;
  /// Send command() to the device. Out-of-range or non-finite values -> kInvalidValue and the
  /// previous command stays (a torque device then holds zero torque only on fault).
  virtual Result write(TimeNs time_ns, double period_s) noexcept = 0;

  const JointState& state_measured() const noexcept { return state_; }
  JointCommand& command() noexcept { return command_; }
  const JointCommand& command() const noexcept { return command_; }

 protected:
  /// Size state and command for n joints (call from on_configure()).
  void allocate(int n) {
    state_.position.setZero(n);
    state_.velocity.setZero(n);
    state_.torque.setZero(n);
    command_.torque.setZero(n);
    command_.position.setZero(n);
    command_.velocity.setZero(n);
  }
  JointState state_;
  JointCommand command_;
};

}  // namespace trackpick::hal
