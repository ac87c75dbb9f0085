#include "trackpick/control/hal_io.hpp"

#include <cmath>
#include <string>

#include "trackpick/common/error.hpp"

namespace trackpick::control {

HalJointIo::HalJointIo(hal::JointGroup& joints) : joints_(joints) {
  if (joints.dof() != kDof) {
    throw Error("joint group '" + joints.name() + "' has " + std::to_string(joints.dof()) +
                " joints, the control core drives " + std::to_string(kDof));
  }
  if (!joints.supports(hal::CommandMode::kTorque)) {
    throw Error("joint group '" + joints.name() + "' does not take torque commands");
  }
  joints_.command().mode = hal::CommandMode::kTorque;
}

bool HalJointIo::read(std::int64_t t_ns, double period_s, JointSample& out) noexcept {
  if (joints_.read(t_ns, period_s) != hal::Result::kOk) return false;
  const hal::JointState& s = joints_.state_measured();
  if (s.sequence == last_sequence_) ++stale_;
  last_sequence_ = s.sequence;
  for (int i = 0; i < kDof; ++i) {
    out.q[i] = s.position[i];
    out.qd[i] = s.velocity[i];
    out.tau[i] = s.torque[i];
  }
  return true;
}

bool HalJointIo::write(std::int64_t t_ns, double period_s, const JointVector& tau) noexcept {
  hal::JointCommand& c = joints_.command();
  for (int i = 0; i < kDof; ++i) c.torque[i] = tau[i];
  return joints_.write(t_ns, period_s) == hal::Result::kOk;
}

GripperAction::GripperAction(hal::Gripper& gripper, double timeout_s)
    : gripper_(gripper), timeout_s_(timeout_s) {
  if (!(timeout_s > 0)) throw Error("gripper action: timeout must be > 0");
}

bool GripperAction::set_request(bool close, hal::GripperMode mode, double force_n,
                                std::uint8_t speed) noexcept {
  if (!(force_n >= hal::kGripperMinForceN && force_n <= hal::kGripperMaxForceN)) {
    error_ = "grip force outside 15-60 N (Table 4-4)";
    return false;
  }
  request_.activate = true;
  request_.mode = mode;
  request_.position = close ? 255 : 0;
  request_.speed = speed;
  request_.force =
      static_cast<std::uint8_t>(std::lround(255.0 * (force_n - hal::kGripperMinForceN) /
                                            (hal::kGripperMaxForceN - hal::kGripperMinForceN)));
  request_.go = true;
  error_ = "";
  return true;
}

bool GripperAction::set_opening(double opening_m, hal::GripperMode mode, double force_n,
                                std::uint8_t speed) noexcept {
  if (!(opening_m >= 0.0 && opening_m <= hal::kGripperMaxWidthM)) {
    error_ = "gripper opening outside 0-155 mm (Table 4-4)";
    return false;
  }
  if (!set_request(false, mode, force_n, speed)) return false;
  request_.position = hal::gripper_position_for_opening(opening_m);
  return true;
}

bool GripperAction::start(const SkillContext& ctx) noexcept {
  hold_q_ = ctx.last_ref->q;
  start_ns_ = ctx.t_ns;
  settle_cycles_ = 0;
  object_.store(false, std::memory_order_release);
  gripper_.command() = request_;
  return true;
}

SkillStatus GripperAction::update(const SkillContext& ctx, SkillOutput& out) noexcept {
  out.cartesian = false;
  out.joint.q = hold_q_;
  out.joint.qd.setZero();
  out.joint.qdd.setZero();
  const double dt = ctx.dt;
  if (gripper_.read(ctx.t_ns, dt) != hal::Result::kOk ||
      gripper_.write(ctx.t_ns, dt) != hal::Result::kOk) {
    error_ = "gripper device fault";
    return SkillStatus::failed;
  }
  const hal::GripperStatus& s = gripper_.status();
  if (s.fault) {
    error_ = "gripper reports a fault";
    return SkillStatus::failed;
  }
  // settled: activated, no mode change, not moving, for a few cycles (status lags the command)
  const bool settled = s.activated && !s.mode_changing && !s.moving;
  settle_cycles_ = settled ? settle_cycles_ + 1 : 0;
  if (settle_cycles_ >= 20 && 1e-9 * static_cast<double>(ctx.t_ns - start_ns_) > 0.05) {
    object_.store(s.object_detected, std::memory_order_release);
    return SkillStatus::done;
  }
  if (1e-9 * static_cast<double>(ctx.t_ns - start_ns_) > timeout_s_) {
    error_ = "gripper did not settle before the timeout";
    return SkillStatus::failed;
  }
  return SkillStatus::running;
}

}  // namespace trackpick::control
