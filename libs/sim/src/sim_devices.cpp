#include "trackpick/sim/sim_devices.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::sim {

using hal::Result;

Result SimJointGroup::on_configure() {
  const int n = world_.arm_dof();
  allocate(n);
  limits_ = world_.arm_torque_limits();
  zero_.setZero(n);
  // the servo gains on each joint's own inertia (the configuration at configure time)
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n);
  if (n > 0) m = world_.arm_mass_matrix().diagonal();
  kp_ = m * (kServoBandwidth * kServoBandwidth);
  kd_ = m * (2.0 * kServoBandwidth);
  q_set_.setZero(n);
  q_.setZero(n);
  qd_.setZero(n);
  tau_meas_.setZero(n);
  tau_.setZero(n);
  return Result::kOk;
}

Result SimJointGroup::on_deactivate() {
  (void)world_.set_arm_torque(zero_);
  return Result::kOk;
}

Result SimJointGroup::read(hal::TimeNs time_ns, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.fault_due(time_ns)) {
    (void)world_.set_arm_torque(zero_);
    return set_fault("injected joint fault");
  }
  if (faults_.drop()) return Result::kOk;  // stale sample
  world_.arm_state(state_.position, state_.velocity, state_.torque);
  state_.stamp_ns = world_.time_ns();
  ++state_.sequence;
  return Result::kOk;
}

Result SimJointGroup::write(hal::TimeNs /*time_ns*/, double period_s) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (command_.mode != last_mode_) set_point_valid_ = false;
  last_mode_ = command_.mode;
  if (command_.mode == hal::CommandMode::kTorque) {
    const auto& tau = command_.torque;
    if (tau.size() != limits_.size() || !tau.allFinite()) return Result::kInvalidValue;
    for (Eigen::Index i = 0; i < tau.size(); ++i)
      if (std::abs(tau[i]) > limits_[i]) return Result::kInvalidValue;
    return world_.set_arm_torque(tau) ? Result::kOk : Result::kInvalidValue;
  }
  // the drive's servo: position set-point (given, or integrated from the velocity command)
  const auto& qc = command_.position;
  const auto& vc = command_.velocity;
  if (vc.size() != limits_.size() || !vc.allFinite()) return Result::kInvalidValue;
  world_.arm_state(q_, qd_, tau_meas_);
  if (command_.mode == hal::CommandMode::kPosition) {
    if (qc.size() != limits_.size() || !qc.allFinite()) return Result::kInvalidValue;
    q_set_ = qc;
  } else {
    if (!set_point_valid_) q_set_ = q_;
    q_set_ += period_s * vc;
  }
  set_point_valid_ = true;
  world_.arm_bias_torque(tau_);
  for (Eigen::Index i = 0; i < tau_.size(); ++i) {
    tau_[i] += kp_[i] * (q_set_[i] - q_[i]) + kd_[i] * (vc[i] - qd_[i]);
    tau_[i] = std::clamp(tau_[i], -limits_[i], limits_[i]);
  }
  return world_.set_arm_torque(tau_) ? Result::kOk : Result::kInvalidValue;
}

Result SimGripper::on_deactivate() {
  hal::GripperCommand c = command_;
  c.go = false;
  world_.set_gripper_command(c);
  return Result::kOk;
}

Result SimGripper::read(hal::TimeNs time_ns, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.fault_due(time_ns)) {
    status_.fault = true;
    return set_fault("injected gripper fault");
  }
  if (faults_.drop()) return Result::kOk;
  status_ = world_.gripper_status();
  return Result::kOk;
}

Result SimGripper::write(hal::TimeNs /*time_ns*/, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  world_.set_gripper_command(command_);
  return Result::kOk;
}

Result SimConveyor::on_activate() {
  counts_at_activation_ = world_.encoder_counts();
  status_.counts_per_metre = world_.config().conveyor.encoder_counts_per_metre;
  return Result::kOk;
}

Result SimConveyor::on_deactivate() {
  world_.set_belt_speed(0.0);
  return Result::kOk;
}

Result SimConveyor::read(hal::TimeNs time_ns, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (faults_.fault_due(time_ns)) {
    world_.set_belt_speed(0.0);
    return set_fault("injected conveyor drive fault");
  }
  std::int64_t stamps[8];
  bool blocked[8];
  int n = 0;
  while ((n = world_.pop_light_edges(stamps, blocked, 8)) > 0)
    for (int i = 0; i < n; ++i) push_edge({stamps[i], blocked[i]});
  if (faults_.drop()) return Result::kOk;
  status_.stamp_ns = world_.time_ns();
  status_.running = run_request_;
  status_.speed_setpoint_mps = run_request_ ? speed_request_mps_ : 0.0;
  status_.encoder_counts = world_.encoder_counts() - counts_at_activation_;
  status_.beam_blocked = world_.beam_blocked();
  return Result::kOk;
}

Result SimConveyor::write(hal::TimeNs time_ns, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  world_.set_belt_speed(drive_speed_mps(time_ns));
  return Result::kOk;
}

Result SimRgbdCamera::on_activate() {
  world_.set_camera_streaming(CameraId::kKinect, true);
  return Result::kOk;
}
Result SimRgbdCamera::on_deactivate() {
  world_.set_camera_streaming(CameraId::kKinect, false);
  return Result::kOk;
}

hal::FrameResult SimRgbdCamera::grab(hal::RgbdFrame& out) {
  if (state() == hal::State::kFault) return hal::FrameResult::kFault;
  if (!active()) return hal::FrameResult::kInvalidState;
  if (faults_.fault_due(world_.time_ns())) {
    (void)set_fault("injected camera fault");
    return hal::FrameResult::kFault;
  }
  if (world_.latest_rgbd(pending_, last_seq_)) {
    last_seq_ = pending_.sequence;
    if (faults_.drop()) {
      ++dropped_;
      has_pending_ = false;
    } else {
      has_pending_ = true;
    }
  }
  if (!has_pending_ || !faults_.deliverable(pending_.stamp_ns, world_.time_ns()))
    return hal::FrameResult::kNoNewFrame;
  out.stamp_ns = pending_.stamp_ns;
  out.sequence = pending_.sequence;
  out.frame_id = pending_.frame_id;
  out.intrinsics = pending_.intrinsics;
  out.rgb.width = pending_.rgb.width;
  out.rgb.height = pending_.rgb.height;
  out.rgb.data = pending_.rgb.data;
  out.depth.width = pending_.depth.width;
  out.depth.height = pending_.depth.height;
  out.depth.data = pending_.depth.data;
  has_pending_ = false;
  return hal::FrameResult::kNewFrame;
}

Result SimRgbCamera::on_activate() {
  world_.set_camera_streaming(CameraId::kWebcam, true);
  return Result::kOk;
}
Result SimRgbCamera::on_deactivate() {
  world_.set_camera_streaming(CameraId::kWebcam, false);
  return Result::kOk;
}

hal::FrameResult SimRgbCamera::grab(hal::RgbFrame& out) {
  if (state() == hal::State::kFault) return hal::FrameResult::kFault;
  if (!active()) return hal::FrameResult::kInvalidState;
  if (faults_.fault_due(world_.time_ns())) {
    (void)set_fault("injected camera fault");
    return hal::FrameResult::kFault;
  }
  if (world_.latest_rgb(CameraId::kWebcam, pending_, last_seq_)) {
    last_seq_ = pending_.sequence;
    has_pending_ = !faults_.drop();
  }
  if (!has_pending_ || !faults_.deliverable(pending_.stamp_ns, world_.time_ns()))
    return hal::FrameResult::kNoNewFrame;
  out.stamp_ns = pending_.stamp_ns;
  out.sequence = pending_.sequence;
  out.frame_id = pending_.frame_id;
  out.intrinsics = pending_.intrinsics;
  out.rgb.width = pending_.rgb.width;
  out.rgb.height = pending_.rgb.height;
  out.rgb.data = pending_.rgb.data;
  has_pending_ = false;
  return hal::FrameResult::kNewFrame;
}

}  // namespace trackpick::sim
