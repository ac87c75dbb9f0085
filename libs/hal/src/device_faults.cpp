#include "trackpick/hal/device_faults.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trackpick/common/error.hpp"
#include "trackpick/hal/device_decorator.hpp"

namespace trackpick::hal {

namespace {

void check_window(const FaultWindow& w, const std::string& what) {
  if (w.on() && !(w.until_ns > w.from_ns))
    throw Error(what + ": the fault window ends (" + std::to_string(w.until_ns) +
                " ns) before it begins (" + std::to_string(w.from_ns) + " ns)");
}

}  // namespace

// ---- gripper

FaultyGripper::FaultyGripper(Gripper& inner, const GripperFaults& faults)
    : Gripper(inner.name() + "+faults"), inner_(inner), faults_(faults) {
  check_window(faults_.silent, "gripper faults of " + inner.name());
  command_ = inner_.command();
  status_ = inner_.status();
  follow_state(*this, inner_);
}

Result FaultyGripper::on_configure() { return pass_configure(inner_); }
Result FaultyGripper::on_activate() { return pass_activate(inner_); }
Result FaultyGripper::on_deactivate() { return pass_deactivate(inner_); }
Result FaultyGripper::on_reset_fault() {
  const Result r = pass_reset_fault(inner_);
  if (r == Result::kOk && fault_pending_) {
    fault_pending_ = false;
    status_.fault = false;
    ++counters_.resets;
  }
  return r;
}

Result FaultyGripper::read(TimeNs time_ns, double period_s) noexcept {
  if (state() == State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.fault_at_ns >= 0 && !counters_.fault_raised && time_ns >= faults_.fault_at_ns) {
    counters_.fault_raised = true;
    fault_pending_ = true;
    status_.fault = true;
    status_.stamp_ns = time_ns;
    return set_fault("gripper fault code (injected)");
  }
  if (faults_.silent.contains(time_ns)) {
    ++counters_.unanswered;
    return Result::kFault;  // no reply: the last status stays
  }
  const Result r = inner_.read(time_ns, period_s);
  if (r == Result::kFault) {
    const std::string& why = inner_.fault_message();
    status_ = inner_.status();
    return set_fault(why.empty() ? "wrapped gripper fault" : why.c_str());
  }
  if (r == Result::kOk) status_ = inner_.status();
  return r;
}

Result FaultyGripper::write(TimeNs time_ns, double period_s) noexcept {
  if (state() == State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.silent.contains(time_ns)) {
    ++counters_.unanswered;
    return Result::kFault;  // the request is lost
  }
  inner_.command() = command_;
  return inner_.write(time_ns, period_s);
}

// ---- conveyor

FaultyConveyor::FaultyConveyor(Conveyor& inner, const ConveyorFaults& faults)
    : Conveyor(inner.name() + "+faults"), inner_(inner), faults_(faults) {
  if (!(std::isfinite(faults_.step_factor) && faults_.step_factor >= 0.0))
    throw Error("conveyor faults of " + inner.name() + ": speed step factor " +
                std::to_string(faults_.step_factor) + " must be finite and >= 0");
  status_ = inner_.status();
  follow_state(*this, inner_);
}

Result FaultyConveyor::on_configure() { return pass_configure(inner_); }
Result FaultyConveyor::on_activate() { return pass_activate(inner_); }
Result FaultyConveyor::on_deactivate() { return pass_deactivate(inner_); }
Result FaultyConveyor::on_reset_fault() { return pass_reset_fault(inner_); }

Result FaultyConveyor::write(TimeNs time_ns, double period_s) noexcept {
  if (state() == State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  // the set-point (times a belt speed profile when one is set), then the step
  double v = drive_speed_mps(time_ns);
  if (faults_.step_at_ns >= 0 && time_ns >= faults_.step_at_ns) v *= faults_.step_factor;
  v = std::clamp(v, 0.0, inner_.max_speed_mps());
  if (v > 0.0) {
    (void)inner_.set_speed(v);
    inner_.start();
  } else {
    inner_.stop();
  }
  return inner_.write(time_ns, period_s);
}

Result FaultyConveyor::read(TimeNs time_ns, double period_s) noexcept {
  if (state() == State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  const Result r = inner_.read(time_ns, period_s);
  LightEdge e;
  while (inner_.pop_edge(e)) push_edge(e);
  if (r == Result::kFault) {
    const std::string& why = inner_.fault_message();
    return set_fault(why.empty() ? "wrapped conveyor fault" : why.c_str());
  }
  if (r != Result::kOk) return r;
  offset_ =
      faults_.glitch_at_ns >= 0 && time_ns >= faults_.glitch_at_ns ? faults_.glitch_counts : 0;
  status_ = inner_.status();
  status_.running = run_request_;  // the cell's request and set-point, not the drive's
  status_.speed_setpoint_mps = run_request_ ? speed_request_mps_ : 0.0;
  status_.encoder_counts += offset_;
  return r;
}

// ---- joint group

FaultyJointGroup::FaultyJointGroup(JointGroup& inner, const JointLinkFaults& faults)
    : JointGroup(inner.name() + "+faults"), inner_(inner), faults_(faults) {
  check_window(faults_.lost, "arm link faults of " + inner.name());
  follow_state(*this, inner_);
  if (state() != State::kUnconfigured) {
    state_ = inner_.state_measured();
    command_ = inner_.command();
  }
}

Result FaultyJointGroup::on_configure() {
  const Result r = pass_configure(inner_);
  if (r == Result::kOk) {
    allocate(inner_.dof());
    command_.mode = inner_.command().mode;
  }
  return r;
}
Result FaultyJointGroup::on_activate() { return pass_activate(inner_); }
Result FaultyJointGroup::on_deactivate() { return pass_deactivate(inner_); }
Result FaultyJointGroup::on_reset_fault() { return pass_reset_fault(inner_); }

Result FaultyJointGroup::read(TimeNs time_ns, double period_s) noexcept {
  if (state() == State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.lost.contains(time_ns)) {
    ++unanswered_;
    return Result::kFault;  // no answer: the last state stays
  }
  const Result r = inner_.read(time_ns, period_s);
  if (r == Result::kOk) state_ = inner_.state_measured();  // same sizes: no allocation
  return r;
}

Result FaultyJointGroup::write(TimeNs time_ns, double period_s) noexcept {
  if (state() == State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.lost.contains(time_ns)) {
    ++unanswered_;
    return Result::kFault;  // not delivered: the device holds its last command
  }
  inner_.command() = command_;
  return inner_.write(time_ns, period_s);
}

}  // namespace trackpick::hal
