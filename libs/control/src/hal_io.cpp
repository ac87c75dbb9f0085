#include "trackpick/control/hal_io.hpp"

#include <cmath>
#include <string>

#include "trackpick/common/error.hpp"

namespace trackpick::control {

const char* to_string(hal::CommandMode mode) noexcept {
  switch (mode) {
    case hal::CommandMode::kTorque:
      return "torque";
    case hal::CommandMode::kPosition:
      return "position";
    case hal::CommandMode::kVelocity:
      return "velocity";
  }
  return "unknown";
}

hal::CommandMode parse_command_mode(const std::string& name) {
  for (hal::CommandMode m :
       {hal::CommandMode::kTorque, hal::CommandMode::kPosition, hal::CommandMode::kVelocity})
    if (name == to_string(m)) return m;
  throw Error("command mode '" + name + "': expected torque, position or velocity");
}

HalJointIo::HalJointIo(hal::JointGroup& joints, HalJointIoConfig config)
    : joints_(joints), config_(config), n_(joints.dof()) {
  if (n_ < kMinDof || n_ > kMaxDof) {
    throw Error("joint group '" + joints.name() + "' has " + std::to_string(n_) +
                " joints, the control core drives " + std::to_string(kMinDof) + " or " +
                std::to_string(kMaxDof));
  }
  if (!joints.supports(config_.mode)) {
    throw Error("joint group '" + joints.name() + "' does not take " + to_string(config_.mode) +
                " commands");
  }
  if (!(config_.velocity_position_gain >= 0 && config_.velocity_position_gain < 1000))
    throw Error("velocity_position_gain must be in [0, 1000) 1/s");
  joints_.command().mode = config_.mode;
}

bool HalJointIo::read(std::int64_t t_ns, double period_s, JointSample& out) noexcept {
  if (joints_.read(t_ns, period_s) != hal::Result::kOk) return false;
  const hal::JointState& s = joints_.state_measured();
  if (s.sequence == last_sequence_) ++stale_;
  last_sequence_ = s.sequence;
  for (int i = 0; i < n_; ++i) {
    out.q[i] = s.position[i];
    out.qd[i] = s.velocity[i];
    out.tau[i] = s.torque[i];
  }
  for (int i = n_; i < kMaxDof; ++i) out.q[i] = out.qd[i] = out.tau[i] = 0;  // inert slots
  q_measured_ = out.q;
  return true;
}

bool HalJointIo::write(std::int64_t t_ns, double period_s, const JointVector& tau) noexcept {
  if (config_.mode != hal::CommandMode::kTorque) return false;
  hal::JointCommand& c = joints_.command();
  for (int i = 0; i < n_; ++i) c.torque[i] = tau[i];
  return joints_.write(t_ns, period_s) == hal::Result::kOk;
}

bool HalJointIo::write_command(std::int64_t t_ns, double period_s, const JointVector& tau,
                               const JointReference& ref) noexcept {
  hal::JointCommand& c = joints_.command();
  c.mode = config_.mode;
  switch (config_.mode) {
    case hal::CommandMode::kTorque:
      for (int i = 0; i < n_; ++i) c.torque[i] = tau[i];
      break;
    case hal::CommandMode::kPosition:
      // the drive's position loop tracks the reference; its velocity is the feed-forward
      for (int i = 0; i < n_; ++i) {
        c.position[i] = ref.q[i];
        c.velocity[i] = ref.qd[i];
        c.torque[i] = 0;
      }
      break;
    case hal::CommandMode::kVelocity:
      for (int i = 0; i < n_; ++i) {
        c.position[i] = ref.q[i];
        c.velocity[i] = ref.qd[i] + config_.velocity_position_gain * (ref.q[i] - q_measured_[i]);
        c.torque[i] = 0;
      }
      break;
  }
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
