#pragma once
/// @file Timed device fault decorators (issue #29): any Gripper, Conveyor or JointGroup wrapped so
/// that at a given time it stops answering for a while, reports a fault code, its encoder jumps,
/// its belt speed steps, or its link is lost. Used to qualify a cell (`trackpick run --faults
/// gripper_silent=20/2,...`): the wrapped device is the one the cell and the control core see.
/// read()/write() are real-time safe (no allocation, locks or exceptions): the decorators pass the
/// command and status by value and compare the cycle's time against preset windows.
#include "trackpick/hal/conveyor.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/hal/joint_group.hpp"

namespace trackpick::hal {

/// A time window [from_ns, until_ns) on the devices' clock; off when from_ns < 0.
struct FaultWindow {
  TimeNs from_ns = -1;
  TimeNs until_ns = -1;
  bool on() const noexcept { return from_ns >= 0; }
  bool contains(TimeNs t) const noexcept { return on() && t >= from_ns && t < until_ns; }
};

/// What a gripper decorator injects. All off by default.
struct GripperFaults {
  /// No answer: read() and write() return Result::kFault (a timed-out exchange; the device stays
  /// active, status() keeps the last reply, the command is not delivered).
  FaultWindow silent;
  /// A fault code at this time (-1: never): status().fault is set and the device latches
  /// State::kFault until reset_fault() (then activate() again); once per run.
  TimeNs fault_at_ns = -1;
  bool any() const noexcept { return silent.on() || fault_at_ns >= 0; }
};

/// Counters of a gripper decorator.
struct GripperFaultCounters {
  std::uint64_t unanswered = 0;  ///< reads and writes that returned no answer
  bool fault_raised = false;     ///< the fault code was reported
  std::uint64_t resets = 0;      ///< reset_fault() calls that cleared it
};

/// A gripper whose exchanges fail as `faults` says. The wrapped gripper must outlive it; the
/// lifecycle is passed on (the decorator starts in the wrapped gripper's state).
class FaultyGripper final : public Gripper {
 public:
  /// @throws Error when a window is empty or reversed.
  FaultyGripper(Gripper& inner, const GripperFaults& faults);
  Result read(TimeNs time_ns, double period_s) noexcept override;
  Result write(TimeNs time_ns, double period_s) noexcept override;
  const GripperFaults& faults() const noexcept { return faults_; }
  const GripperFaultCounters& counters() const noexcept { return counters_; }

 private:
  Result on_configure() override;
  Result on_activate() override;
  Result on_deactivate() override;
  Result on_reset_fault() override;
  Gripper& inner_;
  GripperFaults faults_;
  GripperFaultCounters counters_;
  bool fault_pending_ = false;  // the fault code fired and is not reset yet
};

/// What a conveyor decorator injects. All off by default.
struct ConveyorFaults {
  /// The encoder jumps by `glitch_counts` at this time and stays off by them (a burst of
  /// miscounted pulses; -1: never).
  TimeNs glitch_at_ns = -1;
  std::int64_t glitch_counts = 0;
  /// From this time the drive runs at `step_factor` × the commanded speed (clamped to the belt's
  /// limit; the status keeps the set-point; -1: never). 0 stalls the belt.
  TimeNs step_at_ns = -1;
  double step_factor = 1.0;
  bool any() const noexcept { return glitch_at_ns >= 0 || step_at_ns >= 0; }
};

/// A conveyor whose encoder glitches and whose belt speed steps as `faults` says. The wrapped
/// conveyor must outlive it; lifecycle, set-point, start/stop and light-sensor edges are passed
/// on. A belt speed profile (set_speed_faults) is applied by the decorator (its drive command is
/// the wrapped conveyor's set-point).
class FaultyConveyor final : public Conveyor {
 public:
  /// @throws Error when the step factor is negative or not finite.
  FaultyConveyor(Conveyor& inner, const ConveyorFaults& faults);
  double max_speed_mps() const noexcept override { return inner_.max_speed_mps(); }
  Result read(TimeNs time_ns, double period_s) noexcept override;
  Result write(TimeNs time_ns, double period_s) noexcept override;
  const ConveyorFaults& faults() const noexcept { return faults_; }
  /// The encoder offset applied by the last read() [counts].
  std::int64_t encoder_offset() const noexcept { return offset_; }

 private:
  Result on_configure() override;
  Result on_activate() override;
  Result on_deactivate() override;
  Result on_reset_fault() override;
  Conveyor& inner_;
  ConveyorFaults faults_;
  std::int64_t offset_ = 0;
};

/// What a joint group decorator injects. Off by default.
struct JointLinkFaults {
  /// The link is lost: read() and write() return Result::kFault (no answer: the state stays the
  /// last one received, the command is not delivered; the device holds what it was last sent),
  /// and it is back after the window.
  FaultWindow lost;
  bool any() const noexcept { return lost.on(); }
};

/// A joint group whose link drops as `faults` says. The wrapped group must outlive it; the
/// lifecycle is passed on (the decorator starts in the wrapped group's state).
class FaultyJointGroup final : public JointGroup {
 public:
  /// @throws Error when the window is empty or reversed.
  FaultyJointGroup(JointGroup& inner, const JointLinkFaults& faults);
  int dof() const noexcept override { return inner_.dof(); }
  bool supports(CommandMode mode) const noexcept override { return inner_.supports(mode); }
  Result read(TimeNs time_ns, double period_s) noexcept override;
  Result write(TimeNs time_ns, double period_s) noexcept override;
  const JointLinkFaults& faults() const noexcept { return faults_; }
  /// Reads and writes that got no answer.
  std::uint64_t unanswered() const noexcept { return unanswered_; }

 private:
  Result on_configure() override;
  Result on_activate() override;
  Result on_deactivate() override;
  Result on_reset_fault() override;
  JointGroup& inner_;
  JointLinkFaults faults_;
  std::uint64_t unanswered_ = 0;
};

}  // namespace trackpick::hal
