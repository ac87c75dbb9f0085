#pragma once
/// @file An arm streamed over UDP (arm_stream.hpp) behind hal::JointGroup: joint position,
/// velocity (or torque, when the robot offers it) commands at the cycle rate.
///
/// Lifecycle: configure() opens a UDP socket towards the robot, says hello (a kStop command)
/// and waits, bounded by connect_timeout_s, for the first state: it fixes the joint count (it
/// must match the configured one) and the command modes the robot accepts. activate() waits for
/// a fresh state and sets the command to hold the measured position. read() drains the socket
/// without blocking and keeps the newest state (older or repeated sequence numbers are dropped
/// and counted, gaps counted as lost); write() sends one command answering that state.
/// deactivate() sends kStop (the robot stops under its own deceleration limit).
///
/// Faults (latched, named; on each the driver also sends kStop so the arm stops under control):
/// no state for watchdog_s ("time-out"), the robot's port unreachable ("disconnected"), a
/// datagram that does not parse ("malformed ..."), the robot reporting a watchdog stop (our
/// commands were missed) or a protective stop. reset_fault() reconnects and acknowledges a
/// watchdog stop.
///
/// read() and write() are real-time safe: two non-blocking system calls, no allocation, no
/// lock, no exception.
#include <cstdint>
#include <string>

#include "trackpick/drivers/arm_stream.hpp"
#include "trackpick/hal/joint_group.hpp"

namespace trackpick::drivers {

struct UdpJointGroupConfig {
  std::string host = "127.0.0.1";  ///< IPv4 address of the robot controller
  int port = 30200;
  int dof = 7;                         ///< joints expected (6 or 7 for the supported arms; 1..7)
  double watchdog_s = 0.02;            ///< no state for this long is a fault [s]
  double connect_timeout_s = 1.0;      ///< configure/activate/reset wait for a state [s]
  double max_position_step_rad = 0.2;  ///< a position command this far from the measured
                                       ///< position is refused (kInvalidValue)
};

class UdpJointGroup final : public hal::JointGroup {
 public:
  /// @throws Error on bad settings.
  UdpJointGroup(std::string name, UdpJointGroupConfig config);
  ~UdpJointGroup() override;

  int dof() const noexcept override { return config_.dof; }
  bool supports(hal::CommandMode mode) const noexcept override;
  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;

  /// Block (setup and lockstep drivers only, not the 1 kHz cycle) until a datagram from the
  /// robot is waiting or `timeout_s` passed; true when one is waiting. read() then takes it.
  bool wait_readable(double timeout_s) const noexcept;
  /// The last state datagram (flags, robot time, sequence).
  const arm_stream::State& robot_state() const noexcept { return latest_; }
  /// State datagrams skipped by the sequence numbers (lost on the way).
  std::uint64_t lost_states() const noexcept { return lost_; }
  /// State datagrams dropped as older than, or equal to, one already taken.
  std::uint64_t stale_states() const noexcept { return stale_; }
  /// Commands the socket could not take at once (dropped, not retried).
  std::uint64_t unsent_commands() const noexcept { return unsent_; }

 protected:
  hal::Result on_configure() override;
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  hal::Result on_reset_fault() override;

 private:
  hal::Result open_and_hello();
  /// Wait (setup only) for a state newer than the one we have; kOk or a fault.
  hal::Result wait_for_state();
  /// Drain the socket; kOk with `got` telling whether a new state arrived.
  hal::Result drain(bool& got) noexcept;
  hal::Result send_command(arm_stream::StreamMode mode) noexcept;
  hal::Result fault_and_stop(const char* message) noexcept;
  void close_socket() noexcept;

  UdpJointGroupConfig config_;
  int fd_ = -1;
  bool have_state_ = false;
  arm_stream::State latest_;
  arm_stream::Command out_;
  std::uint32_t command_sequence_ = 0;
  std::int64_t last_state_ns_ = 0;
  std::uint64_t lost_ = 0, stale_ = 0, unsent_ = 0;
};

}  // namespace trackpick::drivers
