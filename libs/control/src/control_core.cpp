#include "trackpick/control/control_core.hpp"

#include <algorithm>
#include <cmath>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::control {

const char* to_string(SkillId id) noexcept {
  switch (id) {
    case SkillId::none:
      return "none";
    case SkillId::hold:
      return "hold";
    case SkillId::stop:
      return "stop";
    case SkillId::joint_move:
      return "joint_move";
    case SkillId::cartesian_move:
      return "cartesian_move";
    case SkillId::track_target:
      return "track_target";
    case SkillId::gripper:
      return "gripper";
    case SkillId::hand_guide:
      return "hand_guide";
  }
  return "unknown";
}

const char* to_string(CoreState s) noexcept {
  switch (s) {
    case CoreState::idle:
      return "idle";
    case CoreState::active:
      return "active";
    case CoreState::stopping:
      return "stopping";
    case CoreState::fault:
      return "fault";
  }
  return "unknown";
}

namespace {

// holds the reference it found at start, at zero velocity
class HoldSkill final : public ActiveSkill {
 public:
  SkillId id() const noexcept override { return SkillId::hold; }
  bool start(const SkillContext& ctx) noexcept override {
    q_ = ctx.last_ref->q;
    return true;
  }
  SkillStatus update(const SkillContext&, SkillOutput& out) noexcept override {
    out.cartesian = false;
    out.joint.q = q_;
    out.joint.qd.setZero();
    out.joint.qdd.setZero();
    return SkillStatus::running;
  }

 private:
  JointVector q_ = JointVector::Zero();
};

// the model's n values into the first n slots, `fill` in the inert ones
JointVector to_vector(const Eigen::VectorXd& v, double fill) {
  JointVector out = JointVector::Constant(fill);
  for (Eigen::Index i = 0; i < v.size(); ++i) out[i] = v[i];
  return out;
}

}  // namespace

ControlCoreConfig default_core_config(const robot::RobotModel& model) {
  const int n = model.dof();
  if (n < kMinDof || n > kMaxDof) {
    throw ConfigError(model.source, "joints",
                      "the control core drives " + std::to_string(kMinDof) + " or " +
                          std::to_string(kMaxDof) + " joints, the model has " + std::to_string(n));
  }
  ControlCoreConfig c;
  // torque limits: continuous joint torque of table 4-3 (gear ratio x motor nominal torque); an
  // inert slot gets 1 N m, which it never uses (its reference and state stay 0)
  c.controller.torque_limit = to_vector(model.torque_limits(), 1.0);
  // computed-torque PID: every joint a critically damped loop of bandwidth kBandwidth (assumed:
  // 1/20 of the 1 kHz rate leaves margin for the one-cycle delay), integral corner 2 rad/s;
  // the integral may supply up to 20 % of the torque range (friction, model error)
  constexpr double kBandwidth = 50.0;  // [rad/s]
  ArmKinematics kin(model);
  const JointVector home = to_vector(model.home, 0.0);
  const JointMatrix M = kin.mass_matrix(home);
  for (int i = 0; i < kDof; ++i) {
    c.controller.kp[i] = kBandwidth * kBandwidth;
    c.controller.kd[i] = 2.0 * kBandwidth;
    c.controller.ki[i] = 2.0 * c.controller.kp[i];
    c.controller.integral_limit[i] = 0.2 * c.controller.torque_limit[i] / M(i, i);
    if (i >= n) continue;
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    c.damping[i] = j.damping;
    c.friction[i] = j.friction;
  }
  c.safety.q_lower = to_vector(model.lower_limits(), -kInertLimit);
  c.safety.q_upper = to_vector(model.upper_limits(), kInertLimit);
  c.safety.v_max = to_vector(model.velocity_limits(), 1.0);
  c.safety.tau_max = c.controller.torque_limit;
  for (int i = 0; i < kDof; ++i) {
    const double a = i < n ? model.joints[static_cast<std::size_t>(i)].max_acceleration : 1.0;
    const double jerk = i < n ? model.joints[static_cast<std::size_t>(i)].max_jerk : 1.0;
    c.stop_deceleration[i] = a;
    // the braking check: the limits of the StopSkill on JointMotionLimits::from_model (the core
    // takes them from its stop skill itself when it is a StopSkill)
    c.safety.stop_acceleration[i] = a;
    c.safety.stop_jerk[i] = jerk;
  }
  return c;
}

ControlCoreConfig load_core_config(const robot::RobotModel& model, const std::string& safety_yaml) {
  ControlCoreConfig c = default_core_config(model);
  SafetyConfig geo = SafetyConfig::load_file(safety_yaml);
  geo.q_lower = c.safety.q_lower;
  geo.q_upper = c.safety.q_upper;
  geo.v_max = c.safety.v_max;
  geo.tau_max = c.safety.tau_max;
  geo.stop_acceleration = c.safety.stop_acceleration;
  geo.stop_jerk = c.safety.stop_jerk;
  geo.validate(safety_yaml);
  c.safety = geo;
  return c;
}

void set_controller_bandwidth(JointControllerConfig& c, double w, double corner) noexcept {
  for (int i = 0; i < kDof; ++i) {
    c.kp[i] = w * w;
    c.kd[i] = 2.0 * w;
    c.ki[i] = corner * c.kp[i];
  }
}

ControlCore::ControlCore(const robot::RobotModel& model, ControlCoreConfig config, JointIo& io,
                         ActiveSkill& stop_skill, Logger* logger)
    : config_(std::move(config)),
      io_(io),
      logger_(logger),
      kin_(model),
      app_kin_(model),
      controller_(config_.controller),
      following_(config_.following),
      stop_skill_(stop_skill),
      hold_skill_(std::make_unique<HoldSkill>()) {
  // the braking check predicts the stop this core performs: with its own limits
  if (const auto* stop = dynamic_cast<const StopSkill*>(&stop_skill)) {
    config_.safety.stop_acceleration = stop->limits().a_max;
    config_.safety.stop_jerk = stop->limits().j_max;
  }
  config_.safety.validate("control core safety config");
  if (!(config_.friction_speed > 0))
    throw ConfigError("control core config", "friction_speed", "must be > 0");
}

ControlCore::~ControlCore() = default;

bool ControlCore::start(ActiveSkill& skill) {
  const CoreState s = core_state();
  if (s == CoreState::fault || s == CoreState::stopping) return false;
  // idle: the hold skill keeps the last reference, which the skill will start from
  const RobotState st = state();
  if (have_app_state_ && st.state == CoreState::idle) {
    JointReference from;
    for (int i = 0; i < kDof; ++i) {
      from.q[i] = st.q_ref[i];
      from.qd[i] = st.qd_ref[i];
      from.qdd[i] = st.qdd_ref[i];
    }
    skill.prepare(&from, app_kin_);
  } else {
    skill.prepare(nullptr, app_kin_);
  }
  return requests_.push(&skill);
}

bool ControlCore::command_gripper(const hal::GripperCommand& cmd) noexcept {
  if (gripper_ == nullptr) return false;
  gripper_cmd_.write(cmd);
  return true;
}

void ControlCore::request_stop() noexcept { stop_request_.store(true, std::memory_order_release); }
void ControlCore::reset() noexcept {
  resets_.fetch_add(1, std::memory_order_acq_rel);
  reset_request_.store(true, std::memory_order_release);
}

RobotState ControlCore::state() noexcept {
  if (to_app_.read(app_state_)) have_app_state_ = true;
  return app_state_;
}

SafetyReport ControlCore::last_fault_report() noexcept {
  (void)fault_report_.read(app_report_);
  return app_report_;
}

void ControlCore::report_safety(const SafetyReport& report) noexcept {
  recovery_mask_.store(report.recovery_mask, std::memory_order_release);
  passive_faults_now_.store(report.flags, std::memory_order_release);
  if (report.flags != 0) {
    fault_report_.write(report);
    raise_fault(report.flags);
  }
}

void ControlCore::on_overrun_fault(std::uint32_t) noexcept { raise_fault(kOverrun); }

void ControlCore::latch(std::uint32_t flags) noexcept { latched_ |= flags; }

void ControlCore::hold_measured(const SkillContext& ctx) noexcept {
  ref_.q = meas_.q;
  ref_.qd.setZero();
  ref_.qdd.setZero();
  active_ = hold_skill_.get();
  (void)active_->start(ctx);
  controller_.reset();
}

void ControlCore::switch_to(ActiveSkill& skill, const SkillContext& ctx) noexcept {
  if (active_ != nullptr && active_ != hold_skill_.get() && active_ != &skill) {
    // the replaced skill ends here (preempted)
    ++finished_;
  }
  active_ = &skill;
  active_status_ = SkillStatus::running;
  following_.reset();
  if (!skill.start(ctx)) {
    // refused to start: hold where we are
    active_status_ = SkillStatus::failed;
    ++finished_;
    active_ = hold_skill_.get();
    (void)active_->start(ctx);
    state_ = CoreState::idle;
  }
}

void ControlCore::begin_stop() noexcept {
  state_ = CoreState::stopping;
  active_ = &stop_skill_;
  active_status_ = SkillStatus::running;
}

void ControlCore::rt_cycle(const CycleTiming& timing) noexcept {
  const std::int64_t start_ns = monotonic_ns();
  const double dt = 1e-9 * static_cast<double>(timing.period_ns);

  // 1. read devices
  if (!io_.read(timing.t_ns, dt, meas_)) latch(kDeviceFault);
  if (!meas_.q.allFinite() || !meas_.qd.allFinite() || !meas_.tau.allFinite()) {
    latch(kInvalidState);
    meas_ = last_valid_meas_;
  } else {
    last_valid_meas_ = meas_;
  }
  kin_.update(meas_.q);
  if (gripper_ != nullptr) gripper_fault_ = gripper_->read(timing.t_ns, dt) != hal::Result::kOk;

  SkillContext ctx;
  ctx.t_ns = timing.t_ns;
  ctx.dt = dt;
  ctx.meas = &meas_;
  ctx.last_ref = &ref_;
  ctx.T_base_tool = &kin_.tool();
  ctx.J = &kin_.jacobian();
  ctx.gravity = &kin_.gravity();
  ctx.kinematics = &kin_;

  if (!initialized_) {
    hold_measured(ctx);  // first cycle: hold where the arm is
    initialized_ = true;
  }

  // 2. faults raised by other threads; requests of the application
  if (reset_request_.exchange(false, std::memory_order_acq_rel) && state_ == CoreState::fault) {
    // the servo comes back on where the arm IS: a stop that ended pressed against an obstacle
    // (the reference inside it) would otherwise keep the drives saturated, and the torque check
    // failing, for ever; holding the measured position ends the push, so a later reset succeeds
    hold_measured(ctx);
    reset_waiting_ = true;
    reset_wait_for_ = resets_.load(std::memory_order_acquire);
    reset_wait_cycles_ = 0;
  }
  // the reset decides on the first passive check that saw it (it grants the recovery allowance
  // of a joint out of range first), or after kResetWaitCycles without passive skills; the ack
  // is read before the pending faults, so every fault raised before that check is latched now
  // and cleared with the reset
  bool reset_decides = false;
  if (reset_waiting_) {
    const auto acked = static_cast<std::int32_t>(reset_ack_.load(std::memory_order_acquire) -
                                                 reset_wait_for_) >= 0;
    reset_decides =
        state_ == CoreState::fault && (acked || ++reset_wait_cycles_ >= kResetWaitCycles);
    if (reset_decides || state_ != CoreState::fault) reset_waiting_ = false;
  }
  latch(pending_faults_.exchange(0, std::memory_order_acq_rel));
  if (reset_decides && passive_faults_now_.load(std::memory_order_acquire) == 0) {
    latched_ = 0;
    state_ = CoreState::idle;
    following_.reset();
  }
  ActiveSkill* requested = nullptr;
  while (requests_.pop(requested)) {
    if (state_ == CoreState::idle || state_ == CoreState::active) {
      switch_to(*requested, ctx);
      if (active_ == requested) state_ = CoreState::active;
    } else {
      ++finished_;  // refused: stopping or fault
    }
  }
  if (latched_ != 0 && (state_ == CoreState::idle || state_ == CoreState::active)) {
    if (state_ == CoreState::active) ++finished_;
    stop_is_fault_ = true;
    begin_stop();
    (void)stop_skill_.start(ctx);
  } else if (stop_request_.exchange(false, std::memory_order_acq_rel) &&
             state_ == CoreState::active) {
    ++finished_;
    stop_is_fault_ = false;
    begin_stop();
    (void)stop_skill_.start(ctx);
  }

  // 3. active skill
  SkillOutput out;
  out.joint = ref_;
  const SkillStatus status = active_->update(ctx, out);
  active_status_ = status;

  // 4. IK for Cartesian references
  JointReference next = out.joint;
  if (out.cartesian) {
    JointVector q;
    // bounded per-cycle solve from the last reference (one cycle's motion away): a failure costs
    // at most 12 iterations, and is a fault (the controlled stop), never a jump to a restart
    if (kin_.solve(out.cart.T_base_tool, ref_.q, q, IkBudget::tracking) == IkOutcome::ok) {
      next.q = q;
      next.qd = (q - ref_.q) / dt;
      next.qdd = (next.qd - ref_.qd) / dt;
    } else {
      latch(kIkFailure);
      next = ref_;
      next.qdd.setZero();
    }
  }
  ref_ = next;

  after_update(status, ctx);

  // 5. joint control: computed torque with the model's dynamics and friction
  kin_.dynamics(meas_.q, meas_.qd, M_, h_);
  for (int i = 0; i < kDof; ++i) {
    h_[i] += config_.damping[i] * ref_.qd[i] +
             config_.friction[i] * std::tanh(ref_.qd[i] / config_.friction_speed) +
             out.tau_extra[i];
  }
  if (out.compliant) {
    (void)controller_.update_compliant(ref_, meas_, M_, h_, dt, out.compliant_stiffness, tau_);
  } else {
    (void)controller_.update(ref_, meas_, M_, h_, dt, tau_);
  }
  if (following_.update(ref_, meas_) != FollowingFault::none && !out.compliant)
    latch(kFollowingError);

  // 6. write devices
  if (!io_.write_command(timing.t_ns, dt, tau_, ref_)) latch(kDeviceFault);
  hal::GripperCommand gcmd;
  if (gripper_ != nullptr && gripper_cmd_.read(gcmd)) {
    gripper_->command() = gcmd;
    gripper_fault_ = gripper_->write(timing.t_ns, dt) != hal::Result::kOk;
    ++gripper_sent_;
  }

  publish(timing, last_compute_ns_);
  last_compute_ns_ = monotonic_ns() - start_ns;
}

// the state transitions after the active skill's update: a stop that ended holds (or faults), a
// skill that failed brings a controlled stop, one that finished holds
void ControlCore::after_update(SkillStatus status, const SkillContext& ctx) noexcept {
  if (status != SkillStatus::running) {
    if (state_ == CoreState::stopping) {
      state_ = stop_is_fault_ ? CoreState::fault : CoreState::idle;
      active_ = hold_skill_.get();
      (void)active_->start(ctx);
    } else if (state_ == CoreState::active) {
      ++finished_;
      if (status == SkillStatus::failed) {
        // the skill's reason is in its error(); the arm may be moving: controlled stop
        stop_is_fault_ = false;
        begin_stop();
        (void)stop_skill_.start(ctx);
      } else {
        state_ = CoreState::idle;
        active_ = hold_skill_.get();
        (void)active_->start(ctx);
      }
    }
  }
}

void ControlCore::publish(const CycleTiming& t, std::int64_t compute_ns) noexcept {
  RobotState s;
  s.t_ns = t.t_ns;
  s.seq = t.seq;
  for (int i = 0; i < kDof; ++i) {
    s.q[i] = meas_.q[i];
    s.qd[i] = meas_.qd[i];
    s.tau[i] = meas_.tau[i];
    s.q_ref[i] = ref_.q[i];
    s.qd_ref[i] = ref_.qd[i];
    s.qdd_ref[i] = ref_.qdd[i];
    s.tau_cmd[i] = tau_[i];
    s.following_error[i] = following_.error()[i];
    s.peak_following_error[i] = following_.peak()[i];
  }
  const Pose& T = kin_.tool();
  const Eigen::Quaterniond qt(T.linear());
  for (int k = 0; k < 3; ++k) s.tool_position[k] = T.translation()[k];
  s.tool_quaternion[0] = qt.w();
  s.tool_quaternion[1] = qt.x();
  s.tool_quaternion[2] = qt.y();
  s.tool_quaternion[3] = qt.z();
  s.saturated_mask = controller_.saturated_mask();
  s.state = state_;
  s.skill = active_->id();
  s.faults = latched_;
  s.skills_finished = finished_;
  s.last_skill_status = active_status_;
  if (gripper_ != nullptr) {
    const hal::GripperStatus& g = gripper_->status();
    s.gripper_object_detected = g.object_detected;
    s.gripper_moving = g.moving;
  }
  s.gripper_commands = gripper_sent_;
  s.gripper_fault = gripper_fault_;
  to_passive_.write(s);
  to_app_.write(s);
  state_pub_.store(state_, std::memory_order_release);
  faults_pub_.store(latched_, std::memory_order_release);
  finished_pub_.store(finished_, std::memory_order_release);

  if (logger_ != nullptr) {
    LogRecord r;
    r.t_ns = t.t_ns;
    r.seq = t.seq;
    for (int i = 0; i < kDof; ++i) {
      r.q[i] = s.q[i];
      r.qd[i] = s.qd[i];
      r.q_cmd[i] = s.q_ref[i];
      r.qd_cmd[i] = s.qd_ref[i];
      r.tau_cmd[i] = s.tau_cmd[i];
      r.tau[i] = s.tau[i];
    }
    for (int k = 0; k < 3; ++k) r.tool_pose[k] = s.tool_position[k];
    for (int k = 0; k < 4; ++k) r.tool_pose[3 + k] = s.tool_quaternion[k];
    r.following_error = following_.error().maxCoeff();
    r.skill_id = static_cast<std::uint32_t>(s.skill);
    r.skill_status = static_cast<std::uint32_t>(active_status_);
    r.safety_flags = latched_;
    r.compute_ns = static_cast<std::uint32_t>(compute_ns);
    r.jitter_ns = static_cast<std::int32_t>(t.jitter_ns);
    r.core_state = static_cast<std::uint32_t>(state_);
    (void)logger_->push(r);
  }
}

PassiveSkills::PassiveSkills(const robot::RobotModel& model, ControlCore& core)
    : core_(core), kin_(model), safety_(core.config().safety) {}

void PassiveSkills::passive_tick(std::int64_t) noexcept {
  if (!core_.take_state_for_passive(state_)) return;
  JointVector q, qd, q_stop;
  for (int i = 0; i < kDof; ++i) {
    q[i] = state_.q[i];
    qd[i] = state_.qd[i];
    input_.meas.q[i] = state_.q[i];
    input_.meas.qd[i] = state_.qd[i];
    input_.meas.tau[i] = state_.tau[i];
  }
  input_.saturated_mask = state_.saturated_mask;
  // a reset with a joint out of range (a stop or a push left it there, or it started there): it
  // may be moved back in; this check then tells the core whether the reset clears the fault
  const std::uint32_t resets = core_.reset_count();
  if (!q.allFinite() || !qd.allFinite()) {
    core_.report_safety(safety_.check(input_));  // reports invalid_state
    core_.acknowledge_reset(resets);
    return;
  }
  if (resets != resets_seen_ && core_.core_state() == CoreState::fault) safety_.allow_overrun(q);
  resets_seen_ = resets;
  for (int i = 0; i < kDof; ++i) {
    input_.ref.q[i] = state_.q_ref[i];
    input_.ref.qd[i] = state_.qd_ref[i];
    input_.ref.qdd[i] = state_.qdd_ref[i];
  }
  input_.have_ref =
      input_.ref.q.allFinite() && input_.ref.qd.allFinite() && input_.ref.qdd.allFinite();
  kin_.arm_points_at(q, input_.points);
  // stopping course: where each joint ends when braking at its deceleration limit
  const JointVector& dec = core_.config().stop_deceleration;
  input_.have_stop_points = (dec.array() > 0).all();
  if (input_.have_stop_points) {
    for (int i = 0; i < kDof; ++i) q_stop[i] = q[i] + qd[i] * std::abs(qd[i]) / (2 * dec[i]);
    kin_.arm_points_at(q_stop, input_.stop_points);
  }
  const SafetyReport r = safety_.check(input_);
  checks_.fetch_add(1, std::memory_order_relaxed);
  if (r.min_clearance < min_clearance_.load(std::memory_order_relaxed)) {
    min_clearance_.store(r.min_clearance, std::memory_order_relaxed);
  }
  core_.report_safety(r);
  core_.acknowledge_reset(resets);
}

}  // namespace trackpick::control
