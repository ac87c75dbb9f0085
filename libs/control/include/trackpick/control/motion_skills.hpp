#pragma once
/// @file The motion skills, each running the online trajectory generator (thesis §4.4.2) on the
/// RT thread: JointMove (joint space), CartesianMove (6-D tool pose, phase-synchronized straight
/// line), TrackTarget (a target updated asynchronously at any rate, joined smoothly every cycle:
/// the visual-servo scheme of §4.4.2) and StopSkill (controlled stop to zero velocity).
///
/// Tool coordinates for the Cartesian OTG: x = [p; r] with p the tool position [m] and r the
/// rotation vector [rad] of R * R_ref^T, R_ref the tool orientation when the skill started.
/// Within one motion r stays small, so its rate equals the angular velocity to first order and
/// a phase-synchronized r(t) is a rotation about one fixed axis.
#include <atomic>
#include <cmath>
#include <cstdint>

#include "trackpick/common/mailbox.hpp"
#include "trackpick/control/skill.hpp"
#include "trackpick/motion/otg.hpp"

namespace trackpick::robot {
struct RobotModel;
}

namespace trackpick::control {

/// Joint limits for the OTG (from the robot model), scaled by a speed factor.
struct JointMotionLimits {
  JointVector v_max = JointVector::Zero();                                   ///< [rad/s]
  JointVector a_max = JointVector::Zero();                                   ///< [rad/s^2]
  JointVector j_max = JointVector::Zero();                                   ///< [rad/s^3]
  JointVector q_lower = JointVector::Zero(), q_upper = JointVector::Zero();  ///< [rad]
  /// Limits of `model`: velocity, acceleration, jerk and position of every joint.
  static JointMotionLimits from_model(const robot::RobotModel& model);
};

/// Cartesian limits of the tool.
struct ToolMotionLimits {
  double v_max = 0.5;    ///< tool speed [m/s] (table 4-1: ~50 cm/s)
  double a_max = 1.0;    ///< [m/s^2] (assumed: reaches 0.5 m/s in 0.5 s)
  double j_max = 10.0;   ///< [m/s^3] (assumed: 0.1 s to build up a_max)
  double w_max = 1.0;    ///< angular speed [rad/s] (assumed)
  double dw_max = 2.0;   ///< [rad/s^2] (assumed)
  double jw_max = 20.0;  ///< [rad/s^3] (assumed)
};

/// 6-D coordinates of T relative to the orientation R_ref (see file comment). Real-time safe.
Vector6d tool_coordinates(const Pose& T, const Eigen::Matrix3d& R_ref) noexcept;
/// Inverse of tool_coordinates(). Real-time safe.
Pose tool_pose_from_coordinates(const Vector6d& x, const Eigen::Matrix3d& R_ref) noexcept;

/// Joint-space point-to-point motion, time-synchronized, jerk-limited, from the current
/// reference (any velocity/acceleration) to a target configuration at rest.
class JointMove final : public ActiveSkill {
 public:
  explicit JointMove(const JointMotionLimits& limits);
  /// Application thread, before ControlCore::start(): target [rad] and speed factor (0, 1].
  /// @return false (with error()) if the target is outside the joint limits or not finite.
  bool set_target(const JointVector& q_target, double speed_factor = 1.0) noexcept;
  /// Application thread: cap the tool's linear speed [m/s] along the joint-space motion (0 = no
  /// cap; table 4-1 gives ~0.5 m/s). The planned trajectory is sampled and the whole motion slowed
  /// (time scaling of v, a, j) until its peak tool speed is within the cap. That planning (up to
  /// three plans and 31 Jacobians each) runs in prepare(), on the application thread, from the
  /// reference the core holds; start() reuses it when it starts from that very reference and
  /// plans on the RT thread only otherwise (started while another skill moves the arm).
  void set_tool_speed_limit(double v_mps) noexcept {
    tool_speed_limit_ = v_mps > 0 && std::isfinite(v_mps) ? v_mps : 0.0;
    ahead_.valid = false;
  }
  /// How the tool-speed cap slows a motion from rest.
  enum class CapMode : std::uint8_t {
    /// v, a and j x c, c^2, c^3: the uncapped path, slower everywhere
    time_scale,
    /// the velocity limits alone x c, acceleration and jerk kept: the joints accelerate as fast as
    /// they may and cruise at the cap (the quicker move; its path differs a little from the
    /// uncapped one: planned_path() is the one it takes)
    velocity,
  };
  /// Application thread, before the skill is queued (default: time_scale).
  void set_cap_mode(CapMode mode) noexcept {
    cap_mode_ = mode;
    ahead_.valid = false;
  }
  SkillId id() const noexcept override { return SkillId::joint_move; }
  void prepare(const JointReference* from, ArmKinematics& kin) noexcept override;
  bool start(const SkillContext& ctx) noexcept override;
  SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept override;
  const char* error() const noexcept override { return error_; }
  /// The motion prepare() planned with the cap (nullptr without a cap or before prepare()): the
  /// path a start from that reference follows, e.g. to check it for collisions beforehand.
  const motion::Trajectory<kDof>* planned_path() const noexcept {
    return ahead_.valid ? &ahead_plan_ : nullptr;
  }
  /// Planned duration of the motion [s] (after start()).
  double duration() const noexcept { return duration_; }
  /// Velocity scale used after the tool speed cap: speed factor x cap factor (after start()).
  double applied_speed_factor() const noexcept { return applied_speed_; }
  /// Peak tool speed of the planned motion [m/s] (sampled; after start() with a cap set).
  double planned_peak_tool_speed() const noexcept { return planned_tool_speed_; }
  /// Whether the last start() took the tool-speed cap planned by prepare() (false: it planned
  /// the cap itself on the RT thread, or no cap is set).
  bool cap_planned_ahead() const noexcept { return cap_ahead_; }

 private:
  // the OTG input of a motion from `from` to the target, without limits
  void init_input(motion::OtgInput<kDof>& in, const JointReference& from) const noexcept;
  // limits for speed factor x cap factor c
  void set_limits(motion::OtgInput<kDof>& in, double c) const noexcept;
  // the cap factor c for `in` (its limits are left at c), and the planned peak tool speed
  double plan_cap(motion::Otg<kDof>& otg, motion::OtgInput<kDof>& in,
                  motion::Trajectory<kDof>& plan, ArmKinematics& kin, double& peak) const noexcept;

  JointMotionLimits limits_;
  JointVector target_ = JointVector::Zero();
  double speed_ = 1.0;
  double applied_speed_ = 1.0;
  double tool_speed_limit_ = 0.0;
  CapMode cap_mode_ = CapMode::time_scale;
  double planned_tool_speed_ = 0.0;
  bool cap_ahead_ = false;
  motion::Trajectory<kDof> plan_;
  double duration_ = 0;
  const char* error_ = "";
  motion::Otg<kDof> otg_;
  motion::OtgInput<kDof> in_;
  motion::OtgOutput<kDof> out_;
  // written by prepare() (application thread) before the skill is queued, read by start()
  struct Ahead {
    bool valid = false;
    JointReference from;  // the reference it was planned from
    double c = 1.0;       // cap factor
    double peak = 0.0;    // planned peak tool speed [m/s]
  } ahead_;
  motion::Otg<kDof> ahead_otg_;
  motion::OtgInput<kDof> ahead_in_;
  motion::Trajectory<kDof> ahead_plan_;
};

/// Straight-line tool motion to a target pose: OTG on the 6-D tool coordinates with phase
/// synchronization (all six change their motion phase together: a straight line in position and
/// one fixed rotation axis), IK every cycle in the core. Tool speed along the line <= v_max.
class CartesianMove final : public ActiveSkill {
 public:
  /// The tool speed along the line is also capped so that no joint exceeds 90 % of its velocity
  /// limit at five points along the line (IK and Jacobian there, at start()).
  CartesianMove(const JointMotionLimits& joints, const ToolMotionLimits& limits = {});
  /// Application thread, before ControlCore::start(): target tool pose in the base frame.
  bool set_target(const Pose& T_base_tool_target, double speed_factor = 1.0) noexcept;
  SkillId id() const noexcept override { return SkillId::cartesian_move; }
  bool start(const SkillContext& ctx) noexcept override;
  SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept override;
  const char* error() const noexcept override { return error_; }
  double duration() const noexcept { return duration_; }
  /// Tool speed limit used along the line [m/s] (after start()).
  double line_speed() const noexcept { return line_speed_; }
  /// Tool pose at the start of the motion (after start()).
  const Pose& start_pose() const noexcept { return start_pose_; }

 private:
  JointMotionLimits joints_;
  ToolMotionLimits limits_;
  Pose target_ = Pose::Identity();
  Pose start_pose_ = Pose::Identity();
  Eigen::Matrix3d R_ref_ = Eigen::Matrix3d::Identity();
  double speed_ = 1.0;
  double duration_ = 0;
  double line_speed_ = 0;
  const char* error_ = "";
  motion::Otg<6> otg_;
  motion::OtgInput<6> in_;
  motion::OtgOutput<6> out_;
};

/// Largest tool speed factor (<= 1) for which the joint velocities J^+ [v; w] stay within
/// `fraction` of `v_max` at q, for a tool motion [v; w] per unit factor. Real-time safe.
double joint_speed_factor(ArmKinematics& kin, const JointVector& q, const Vector6d& twist,
                          const JointVector& v_max, double fraction) noexcept;

/// A tracking target: the state of the moving point the tool has to join — its tool pose and
/// velocity at time stamp_ns (on the core's clock) — never an aim point ahead of it. The
/// intercept is TrackTarget's (the one intercept model of the cell): senders post where the
/// target is, the skill extrapolates it to now and plans the time-optimal intercept of it.
struct TrackTargetMsg {
  std::int64_t stamp_ns = 0;
  double position[3] = {};  ///< [m], base frame
  double rotvec[3] = {};    ///< tool orientation as a rotation vector [rad], base frame
  double velocity[3] = {};  ///< linear velocity [m/s]
};

/// Follows a moving target whose pose and velocity arrive asynchronously through a lock-free
/// mailbox at any rate (e.g. 30 Hz camera, late or missing frames). Every cycle the OTG is given
/// the newest target extrapolated to now with its velocity, and joins it from the current state:
/// jerk-limited and continuous whatever the updates do. When no update arrives for `timeout`,
/// the target is frozen at its extrapolated pose at rest (smooth stop). Runs until stopped.
///
/// Intercept model: the position is planned in the frame moving with the target (its velocity
/// held constant until the next update), where the target is a point at rest; acceleration and
/// jerk limits are the same there, the speed limits shift by the target velocity. So the OTG's
/// plan is the time-optimal intercept itself, re-planned every cycle from the commanded state
/// (no lead heuristics, no back-up for a run-up, no overshoot of a joined axis); each coordinate
/// joins on its own (no synchronization).
///
/// Speed limits, every cycle: per axis V = |v_target| + r u, the target's velocity plus a
/// catch-up share along the position error (u), with r as large as the tool speed limit
/// (|V| <= v_max, table 4-1) and the joints allow: for every tool velocity inside that box no
/// joint exceeds 80 % of its velocity limit (|J^+| of the linear motion) at the reference
/// configuration and, beyond the axes' current speeds, at the one it reaches within the tool's
/// braking time (<= 0.2 s). So the tool gets what the joints give along the direction it needs, not
/// the any-direction worst case. No axis limit falls below the speed the axis reaches anyway while
/// its acceleration ramps out at the jerk limit (|v + a|a|/2j|, the braking reserve): so the
/// commanded tool speed stays within v_max in norm (the tracking cells' velocity-ratio cap) also
/// when the shares change while an axis accelerates. Acceleration and jerk are fixed per-axis
/// limits (a_max, j_max each).
class TrackTarget final : public ActiveSkill {
 public:
  TrackTarget(const JointMotionLimits& joints, const ToolMotionLimits& limits = {},
              double timeout_s = 0.5);
  /// Any thread, any rate: publish a new target (wait-free).
  void post_target(const TrackTargetMsg& msg) noexcept { mailbox_.write(msg); }
  SkillId id() const noexcept override { return SkillId::track_target; }
  bool start(const SkillContext& ctx) noexcept override;
  SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept override;
  const char* error() const noexcept override { return error_; }
  /// Targets received by the RT side so far (atomic).
  std::uint64_t targets_received() const noexcept {
    return received_.load(std::memory_order_relaxed);
  }
  /// Position lag |p_target(now) - p_reference| of the last cycle [m] (atomic).
  double lag() const noexcept { return lag_.load(std::memory_order_relaxed); }
  /// Largest tool speed [m/s] and largest per-axis jerk [m/s^3] of the commanded tool motion
  /// since start() (atomic): what the OTG made of the updates.
  double peak_speed() const noexcept { return peak_speed_.load(std::memory_order_relaxed); }
  double peak_jerk() const noexcept { return peak_jerk_.load(std::memory_order_relaxed); }
  /// Norm of the last cycle's per-axis speed limits [m/s] (atomic): the tool speed the joints
  /// and the tool limit allowed along the needed direction.
  double speed_limit() const noexcept { return speed_limit_.load(std::memory_order_relaxed); }

 private:
  void update_joint_budget(ArmKinematics& kin, const JointReference& ref) noexcept;
  void set_axis_limits(const Eigen::Vector3d& error, const Eigen::Vector3d& v_target) noexcept;
  JointMotionLimits joints_;
  ToolMotionLimits nominal_;
  ToolMotionLimits limits_;
  double timeout_s_;
  Mailbox<TrackTargetMsg> mailbox_;
  TrackTargetMsg target_;
  bool have_target_ = false;
  Eigen::Matrix3d R_ref_ = Eigen::Matrix3d::Identity();
  const char* error_ = "";
  std::atomic<std::uint64_t> received_{0};
  std::atomic<double> lag_{0};
  std::atomic<double> peak_speed_{0};
  std::atomic<double> peak_jerk_{0};
  std::atomic<double> speed_limit_{0};
  Eigen::Matrix<double, kDof, 3> p_abs_ =
      Eigen::Matrix<double, kDof, 3>::Zero();  // |J^+| linear columns
  Eigen::Matrix<double, kDof, 3> p_ahead_ =
      Eigen::Matrix<double, kDof, 3>::Zero();  // max of now and ahead
  double prev_accel_[3] = {};
  Vector6d x_ = Vector6d::Zero(), xd_ = Vector6d::Zero(),
           xdd_ = Vector6d::Zero();                       // commanded state
  Vector6d hold_ = Vector6d::Zero();                      // where to rest before the first target
  Eigen::Vector3d axis_v_max_ = Eigen::Vector3d::Zero();  // this cycle's per-axis speed limits
  motion::Otg<6> otg_;
  motion::OtgInput<6> in_;
  motion::OtgOutput<6> out_;
};

/// Controlled stop: every joint from its current reference (velocity, acceleration) to zero
/// velocity within the acceleration and jerk limits (OTG velocity interface, each joint on its
/// own: the time-optimal stop, whose distance the safety monitor's braking check predicts with
/// stopping_extent()), then done. A starting acceleration beyond the limit is cut to it.
class StopSkill final : public ActiveSkill {
 public:
  explicit StopSkill(const JointMotionLimits& limits);
  SkillId id() const noexcept override { return SkillId::stop; }
  bool start(const SkillContext& ctx) noexcept override;
  SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept override;
  const char* error() const noexcept override { return error_; }
  /// The limits it stops within (the control core hands them to the safety monitor).
  const JointMotionLimits& limits() const noexcept { return limits_; }

 private:
  JointMotionLimits limits_;
  const char* error_ = "";
  bool failed_ = false;
  motion::Otg<kDof> otg_;
  motion::OtgInput<kDof> in_;
  motion::OtgOutput<kDof> out_;
};

}  // namespace trackpick::control
