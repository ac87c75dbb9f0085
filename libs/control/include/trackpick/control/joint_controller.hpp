#pragma once
/// @file Per-joint PID position control with torque feed-forward (gravity from the robot model),
/// torques saturated to the drive limits (thesis Table 4-3), and the following-error monitor
/// (thesis §6.3.3).
#include <cstdint>

#include "trackpick/control/types.hpp"

namespace trackpick::control {

/// Gains and limits of the joint controller, per joint. The PID acts on the joint acceleration
/// (computed-torque form), so the gains do not depend on the joint's inertia: kp [1/s^2],
/// kd [1/s], ki [1/s^3].
struct JointControllerConfig {
  JointVector kp = JointVector::Zero();
  JointVector kd = JointVector::Zero();
  JointVector ki = JointVector::Zero();
  JointVector integral_limit = JointVector::Zero();  ///< bound of the integral term [rad/s^2]
  JointVector torque_limit = JointVector::Zero();    ///< |tau| bound [N m] (Table 4-3 limits)
};

/// Outcome of one controller update.
enum class [[nodiscard]] ControlResult : std::uint8_t{
    ok,            ///< torques computed within the limits
    saturated,     ///< at least one joint torque was clipped to its limit
    invalid_input  ///< NaN/inf in the reference, the measurement or the model terms: the bias
                   ///< torque h only (or zero torque if that is invalid too)
};

/// Per-joint PID with model feed-forward (computed torque):
///   a   = qdd_ref + kp e + kd de + ki int(e)          (per joint, e = q_ref - q)
///   tau = M(q) a + h(q, qd)                           (h: Coriolis, gravity, friction)
/// clipped to |tau| <= torque_limit. With M diagonal and h = gravity this is a per-joint PID
/// with gravity feed-forward; with the full mass matrix the joints are decoupled. The integral
/// is clamped and frozen while the output saturates (anti-windup). update() is real-time safe.
class JointController {
 public:
  JointController() = default;
  /// @throws trackpick::Error if a gain or limit is negative or not finite.
  explicit JointController(const JointControllerConfig& config);

  /// Forget the integral (call when a new motion or a hold begins).
  void reset() noexcept { integral_.setZero(); }

  /// One cycle: M mass matrix [kg m^2], h bias torque [N m] at the measured state, dt [s].
  ControlResult update(const JointReference& ref, const JointSample& meas, const JointMatrix& M,
                       const JointVector& h, double dt, JointVector& tau) noexcept;
  /// One compliant cycle (hand guiding): a PD at the torque level with a diagonal joint
  /// stiffness, so the tool's compliance J K^-1 J^T is symmetric and positive definite (a push
  /// always yields along itself; a computed-torque PD with joint-dependent gains does not):
  ///   tau = M (qdd_ref + ki int(e)) + h + K e + D de,  K_i = stiffness[i] [N m/rad] or, when 0,
  ///   M_ii kp_i (as stiff as the normal gains), D_i = 2 zeta_i sqrt(K_i M_ii) with the damping
  ///   ratio zeta_i of the configured kp/kd.
  /// The integral is frozen (it keeps compensating what it learned while holding and does not
  /// absorb the push).
  ControlResult update_compliant(const JointReference& ref, const JointSample& meas,
                                 const JointMatrix& M, const JointVector& h, double dt,
                                 const JointVector& stiffness, JointVector& tau) noexcept;

  const JointControllerConfig& config() const noexcept { return config_; }
  /// Joints clipped in the last update (bit i = joint i).
  std::uint32_t saturated_mask() const noexcept { return saturated_mask_; }

 private:
  ControlResult run(const JointReference& ref, const JointSample& meas, const JointMatrix& M,
                    const JointVector& h, double dt, const JointVector& kp, const JointVector& kd,
                    bool integrate, JointVector& tau) noexcept;
  JointControllerConfig config_;
  JointVector integral_ = JointVector::Zero();  // int(e) dt [rad s]
  std::uint32_t saturated_mask_ = 0;
};

/// Following-error checks (thesis §6.3.3: a large error means bad gains or too fast a command,
/// cases 2 and 4; motion against the command means reversed wiring or polarity, cases 1 and 3).
struct FollowingErrorConfig {
  JointVector max_error = JointVector::Constant(0.05);  ///< |q_cmd - q| bound [rad] (assumed:
                                                        ///< 2.9 deg, 6x the 0.5 deg tuning goal)
  double reverse_min_speed = 0.05;    ///< [rad/s] joint speed above which its direction is judged
                                      ///< (assumed: well above encoder noise)
  double reverse_min_error = 0.0087;  ///< [rad] error below which no reversal is judged (assumed:
                                      ///< the 0.5 deg tuning goal; a joint leading its slowly
                                      ///< accelerating reference by less is following well)
  int reverse_cycles = 10;            ///< consecutive cycles moving away from the reference with a
                                      ///< growing error (assumed: 10 ms, longer than the overshoot
                                      ///< of a well-damped joint at that speed)
};

/// What the following-error monitor found.
enum class [[nodiscard]] FollowingFault : std::uint8_t{none, too_large, reversed};

/// Tracks the following error per joint, its peak, and detects the §6.3.3 fault cases.
/// update() is real-time safe.
class FollowingErrorMonitor {
 public:
  FollowingErrorMonitor() = default;
  explicit FollowingErrorMonitor(const FollowingErrorConfig& config);
  void reset() noexcept;
  /// One cycle; on a fault, fault_joint() names the joint.
  FollowingFault update(const JointReference& ref, const JointSample& meas) noexcept;
  /// Current |q_cmd - q| per joint [rad].
  const JointVector& error() const noexcept { return error_; }
  /// Peak |q_cmd - q| per joint since reset [rad].
  const JointVector& peak() const noexcept { return peak_; }
  int fault_joint() const noexcept { return fault_joint_; }
  const FollowingErrorConfig& config() const noexcept { return config_; }

 private:
  FollowingErrorConfig config_;
  JointVector error_ = JointVector::Zero();
  JointVector peak_ = JointVector::Zero();
  Eigen::Matrix<int, kDof, 1> reverse_count_ = Eigen::Matrix<int, kDof, 1>::Zero();
  int fault_joint_ = -1;
};

}  // namespace trackpick::control
