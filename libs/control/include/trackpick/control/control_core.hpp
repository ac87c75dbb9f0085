#pragma once
/// @file The control core: the 1 kHz cycle of the executive (read devices, active skill, IK,
/// joint control, write devices), the skill switching and the fault state machine, and the
/// passive skills (Safety, RobotState) run by the passive thread.
///
/// States: idle (holding), active (a skill runs), stopping (controlled stop: the stop skill
/// brings the joints to zero velocity within their limits), fault (holding after a stop caused
/// by a safety violation; only reset() leaves it, and only once the cause is gone).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "trackpick/common/mailbox.hpp"
#include "trackpick/common/spsc_ring.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/executive.hpp"
#include "trackpick/control/joint_controller.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/control/skill.hpp"
#include "trackpick/hal/gripper.hpp"

namespace trackpick::robot {
struct RobotModel;
}

namespace trackpick::control {

class Logger;

/// The arm's joints as the core sees them. The HAL adapter (HalJointIo) and test plants
/// implement it; both calls are real-time safe and return false on a device fault.
class JointIo {
 public:
  virtual ~JointIo() = default;
  /// Latch the measured joint state at `t_ns`.
  [[nodiscard]] virtual bool read(std::int64_t t_ns, double period_s,
                                  JointSample& out) noexcept = 0;
  /// Send joint torques [N m].
  [[nodiscard]] virtual bool write(std::int64_t t_ns, double period_s,
                                   const JointVector& tau) noexcept = 0;
  /// Send the cycle's command: the joint controller's torques `tau` [N m] and the reference
  /// `ref` they track (what an arm commanded in position or velocity takes instead). The core
  /// calls this; the default sends the torques through write().
  [[nodiscard]] virtual bool write_command(std::int64_t t_ns, double period_s,
                                           const JointVector& tau,
                                           const JointReference& /*ref*/) noexcept {
    return write(t_ns, period_s, tau);
  }
};

/// State machine of the core.
enum class CoreState : std::uint32_t { idle = 0, active = 1, stopping = 2, fault = 3 };
const char* to_string(CoreState s) noexcept;

/// Robot state for the rest of the system (plain data: crosses threads through a mailbox).
struct RobotState {
  std::int64_t t_ns = 0;
  std::uint64_t seq = 0;
  double q[kDof] = {}, qd[kDof] = {}, tau[kDof] = {};  ///< measured [rad, rad/s, N m]
  double q_ref[kDof] = {}, qd_ref[kDof] = {};          ///< reference [rad, rad/s]
  double qdd_ref[kDof] = {};                           ///< reference acceleration [rad/s^2]
  double tau_cmd[kDof] = {};                           ///< commanded torque [N m]
  double tool_position[3] = {};                        ///< measured tool position, base [m]
  double tool_quaternion[4] = {1, 0, 0, 0};            ///< w x y z
  double following_error[kDof] = {};                   ///< |q_ref - q| [rad]
  double peak_following_error[kDof] = {};              ///< since the last skill start [rad]
  std::uint32_t saturated_mask = 0;
  CoreState state = CoreState::idle;
  SkillId skill = SkillId::none;
  std::uint32_t faults = 0;           ///< latched SafetyFlag bits
  std::uint64_t skills_finished = 0;  ///< skills that ended (done or failed)
  SkillStatus last_skill_status = SkillStatus::running;
  // the attached gripper (ControlCore::attach_gripper), read by the core every cycle
  bool gripper_object_detected = false;  ///< fingers stopped on an object
  bool gripper_moving = false;           ///< fingers moving to the request
  std::uint64_t gripper_commands = 0;    ///< command_gripper() commands sent
  bool gripper_fault = false;            ///< the last read or send failed
};

/// Settings of the core (gains, monitors, safety).
struct ControlCoreConfig {
  JointControllerConfig controller;
  FollowingErrorConfig following;
  SafetyConfig safety;  ///< joint limits are filled from the robot model
  JointVector stop_deceleration = JointVector::Zero();  ///< for the stopping-course prediction
                                                        ///< [rad/s^2] (model max acceleration)
  JointVector damping = JointVector::Zero();   ///< viscous friction fed forward [N m s/rad] (model)
  JointVector friction = JointVector::Zero();  ///< static friction fed forward along the
                                               ///< reference velocity [N m] (model)
  double friction_speed = 0.05;  ///< joint speed [rad/s] over which the static friction
                                 ///< feed-forward ramps in (tanh(qd_ref / friction_speed)); assumed
};

/// Controller settings for the iCeiRA arm: torque limits = table 4-3 continuous joint torques
/// (from the model); friction feed-forward from the model; PID gains assumed (acceleration
/// level, bandwidth 50 rad/s, critically damped), checked on the rigid-body test arm and the
/// simulated cell.
ControlCoreConfig default_core_config(const robot::RobotModel& model);
/// default_core_config() plus the safety geometry and tolerances of `safety_yaml`
/// (data/control/safety.yaml). @throws ConfigError naming the file and field.
ControlCoreConfig load_core_config(const robot::RobotModel& model, const std::string& safety_yaml);
/// Computed-torque PID gains of one bandwidth on every joint: kp = w^2, kd = 2 w (critically
/// damped), ki = corner kp. @pre bandwidth_radps > 0, integral_corner_radps >= 0.
void set_controller_bandwidth(JointControllerConfig& c, double bandwidth_radps,
                              double integral_corner_radps) noexcept;

/// The 1 kHz cycle and its state machine. Construct on a setup thread; afterwards the RT thread
/// runs rt_cycle() (through the Executive) and one application thread commands it.
class ControlCore : public RtCycle {
 public:
  /// `stop_skill` performs the controlled stop (from the current reference to zero velocity);
  /// `io` and `logger` (optional) must outlive the core. @throws ConfigError on a bad config.
  ControlCore(const robot::RobotModel& model, ControlCoreConfig config, JointIo& io,
              ActiveSkill& stop_skill, Logger* logger = nullptr);
  ~ControlCore() override;

  // ---- setup thread, before the executive runs ----
  /// The gripper the core drives beside the active skill (command_gripper()) and reports in the
  /// robot state; nullptr detaches. It must outlive the core.
  void attach_gripper(hal::Gripper* gripper) noexcept { gripper_ = gripper; }

  // ---- application thread (one) ----
  /// Send `cmd` to the attached gripper at the next cycle, whatever skill is active: e.g. close
  /// the fingers while TrackTarget keeps the tool matched to a moving part (a GripperAction skill
  /// would replace the motion and hold the joints). Wait-free; a newer command replaces one not
  /// yet sent. A device failure sets RobotState::gripper_fault (the arm is not stopped for it).
  /// @return false when no gripper is attached.
  bool command_gripper(const hal::GripperCommand& cmd) noexcept;
  /// Queue `skill` to run next (it replaces the running skill at the next cycle, continuing from
  /// the current reference). The skill must stay alive and untouched until it finished. First
  /// calls skill.prepare() here, with the held reference when the core is idle.
  /// @return false when the core is in fault or stopping, or the request queue is full.
  bool start(ActiveSkill& skill);
  /// Controlled stop of the running skill, then idle (no fault).
  void request_stop() noexcept;
  /// Leave the fault state: decided at the first passive safety check after the call (a cycle or
  /// two; at most kResetWaitCycles without passive skills), and only if that check finds nothing.
  /// Every reset in the fault state first re-references the hold to the measured position, so a
  /// fault that persists only because the stopped reference pushes into an obstacle (torque
  /// saturation) clears, and a repeated reset then leaves the fault state.
  /// A joint out of its soft range at the reset (past its hard limit too) gets the recovery
  /// allowance (SafetyMonitor::allow_overrun): the fault clears, and that joint may only move
  /// back toward its range until it is inside again (recovery_joints(); recovery_target()
  /// gives the configuration to move to first).
  void reset() noexcept;
  /// Joints under the recovery allowance of a reset (bit i = joint i), as the last passive
  /// check found them; 0 once every joint is back in range.
  std::uint32_t recovery_joints() const noexcept {
    return recovery_mask_.load(std::memory_order_acquire);
  }
  /// Latest robot state (published every cycle; `seq` tells its age).
  RobotState state() noexcept;
  /// Latest safety report (the check that raised the current fault).
  SafetyReport last_fault_report() noexcept;

  /// How many times reset() was called (any thread may read it).
  std::uint32_t reset_count() const noexcept { return resets_.load(std::memory_order_acquire); }
  CoreState core_state() const noexcept { return state_pub_.load(std::memory_order_acquire); }
  std::uint32_t faults() const noexcept { return faults_pub_.load(std::memory_order_acquire); }
  std::uint64_t skills_finished() const noexcept {
    return finished_pub_.load(std::memory_order_acquire);
  }

  // ---- any thread (real-time safe) ----
  /// Raise fault bits (the passive thread and the executive use it); the RT thread latches them
  /// and starts the controlled stop.
  void raise_fault(std::uint32_t flags) noexcept {
    pending_faults_.fetch_or(flags, std::memory_order_acq_rel);
  }

  // ---- RT thread ----
  void rt_cycle(const CycleTiming& timing) noexcept override;
  void on_overrun_fault(std::uint32_t consecutive) noexcept override;

  /// Passive-thread access: take the newest state (false if none since the last take).
  bool take_state_for_passive(RobotState& out) noexcept { return to_passive_.read(out); }
  /// Passive-thread access: report a safety finding.
  void report_safety(const SafetyReport& report) noexcept;
  /// Passive-thread access: the checks reported so far saw `resets` reset() calls.
  void acknowledge_reset(std::uint32_t resets) noexcept {
    reset_ack_.store(resets, std::memory_order_release);
  }
  /// Cycles a reset waits for the passive check that saw it.
  static constexpr int kResetWaitCycles = 20;

  const ControlCoreConfig& config() const noexcept { return config_; }
  ArmKinematics& rt_kinematics() noexcept { return kin_; }

 private:
  void latch(std::uint32_t flags) noexcept;
  void begin_stop() noexcept;
  /// The reference to the measured state at rest, held by the hold skill (controller reset).
  void hold_measured(const SkillContext& ctx) noexcept;
  void switch_to(ActiveSkill& skill, const SkillContext& ctx) noexcept;
  void after_update(SkillStatus status, const SkillContext& ctx) noexcept;
  void publish(const CycleTiming& t, std::int64_t compute_ns) noexcept;

  ControlCoreConfig config_;
  JointIo& io_;
  Logger* logger_;
  ArmKinematics kin_;
  ArmKinematics app_kin_;  // application thread: ActiveSkill::prepare()
  bool have_app_state_ = false;
  JointController controller_;
  FollowingErrorMonitor following_;
  ActiveSkill& stop_skill_;
  std::unique_ptr<ActiveSkill> hold_skill_;

  // RT-owned state
  JointSample meas_;
  JointSample last_valid_meas_;
  JointReference ref_;
  JointVector tau_ = JointVector::Zero();
  JointMatrix M_ = JointMatrix::Identity();
  JointVector h_ = JointVector::Zero();
  ActiveSkill* active_ = nullptr;
  SkillStatus active_status_ = SkillStatus::running;
  CoreState state_ = CoreState::idle;
  std::uint32_t latched_ = 0;
  std::uint64_t finished_ = 0;
  bool initialized_ = false;
  bool stop_is_fault_ = false;
  std::int64_t last_compute_ns_ = 0;
  bool reset_waiting_ = false;        // a reset waits for the passive check that saw it
  std::uint32_t reset_wait_for_ = 0;  // the reset count that check must have seen
  int reset_wait_cycles_ = 0;

  // cross-thread
  SpscRing<ActiveSkill*, 8> requests_;
  std::atomic<std::uint32_t> pending_faults_{0};
  std::atomic<bool> stop_request_{false};
  std::atomic<bool> reset_request_{false};
  std::atomic<std::uint32_t> resets_{
      0};  // reset() calls (the passive skills grant an overrun allowance)
  std::atomic<CoreState> state_pub_{CoreState::idle};
  std::atomic<std::uint32_t> faults_pub_{0};
  std::atomic<std::uint64_t> finished_pub_{0};
  std::atomic<std::uint32_t> passive_faults_now_{0};  // what the passive checks see right now
  std::atomic<std::uint32_t> recovery_mask_{0};       // joints under a reset's recovery allowance
  std::atomic<std::uint32_t> reset_ack_{0};           // reset() calls the passive checks saw
  hal::Gripper* gripper_ = nullptr;
  Mailbox<hal::GripperCommand> gripper_cmd_;
  std::uint64_t gripper_sent_ = 0;  // RT-owned
  bool gripper_fault_ = false;      // RT-owned
  Mailbox<RobotState> to_passive_;
  Mailbox<RobotState> to_app_;
  Mailbox<SafetyReport> fault_report_;
  RobotState app_state_;
  SafetyReport app_report_;
};

/// The passive skills (thesis §4.3.4): Safety on the latest robot state (limits, following
/// error, workspace, collisions now and on the stopping course) and the RobotState. Runs on the
/// passive thread with its own kinematics.
class PassiveSkills : public PassiveTask {
 public:
  PassiveSkills(const robot::RobotModel& model, ControlCore& core);
  void passive_tick(std::int64_t t_ns) noexcept override;
  /// Checks run so far.
  std::uint64_t checks() const noexcept { return checks_.load(std::memory_order_relaxed); }
  /// Smallest clearance seen by the collision checks [m].
  double min_clearance() const noexcept { return min_clearance_.load(std::memory_order_relaxed); }

 private:
  ControlCore& core_;
  ArmKinematics kin_;
  SafetyMonitor safety_;
  RobotState state_;
  SafetyInput input_;
  std::atomic<std::uint64_t> checks_{0};
  std::atomic<double> min_clearance_{1e9};
  std::uint32_t resets_seen_ = 0;
};

}  // namespace trackpick::control
