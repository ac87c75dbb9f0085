#pragma once
/// @file The robot model as the control core uses it: forward kinematics, tool Jacobian,
/// gravity torques, IK and the arm's collision points, on preallocated data for one thread.
#include <memory>

#include "trackpick/control/safety.hpp"
#include "trackpick/control/types.hpp"

namespace trackpick::robot {
struct RobotModel;
template <int N>
class Chain;
template <int N>
struct ChainData;
template <int N>
struct IkData;
}  // namespace trackpick::robot

namespace trackpick::control {

/// Result of ArmKinematics::solve().
enum class [[nodiscard]] IkOutcome : std::uint8_t{ok, unreachable, not_converged, invalid_input};

/// Iteration budget of ArmKinematics::solve(): `full` = the default IK options (seeded restarts,
/// up to 1500 iterations: for planning, off the 1 kHz cycle or once per motion); `tracking` =
/// robot::IkOptions::tracking() (no restarts, 12 iterations from the seed: the bounded per-cycle
/// solve of a reference that moved by one cycle's motion).
enum class IkBudget : std::uint8_t { full, tracking };

/// Kinematics of the arm on preallocated data (one instance per thread). Every call after
/// construction is real-time safe (no allocation, no throw). The arm has dof() = 6 or 7 joints:
/// a 7-joint arm runs on the fixed-size Chain<7>, a 6-joint arm on the run-time chain with
/// buffers sized at construction. Joint vectors have kMaxDof slots; for a 6-joint arm slot 7 is
/// inert: its inputs are ignored, its outputs are zero (Jacobian column, gravity, torques; the IK
/// returns 0 there) and its mass-matrix diagonal is 1 (M stays invertible).
class ArmKinematics {
 public:
  /// @throws ConfigError if the model does not have kMinDof..kMaxDof joints.
  explicit ArmKinematics(const robot::RobotModel& model);
  ~ArmKinematics();
  ArmKinematics(const ArmKinematics&) = delete;
  ArmKinematics& operator=(const ArmKinematics&) = delete;

  /// Forward kinematics, tool Jacobian and gravity torques at q (the "current" state).
  void update(const JointVector& q) noexcept;
  const Pose& tool() const noexcept { return tool_; }
  const Jacobian& jacobian() const noexcept { return J_; }
  const JointVector& gravity() const noexcept { return gravity_; }
  /// Collision points (base, link origins 1..7, tool; a 6-joint arm repeats its flange as point
  /// 7) of the last update().
  void arm_points(ArmPoints& out) const noexcept;

  /// Tool pose at q without changing the current state.
  Pose tool_at(const JointVector& q) noexcept;
  /// Tool pose and Jacobian at q without changing the current state.
  void tool_and_jacobian_at(const JointVector& q, Pose& T_base_tool, Jacobian& J) noexcept;
  /// Collision points at q without changing the current state.
  void arm_points_at(const JointVector& q, ArmPoints& out) noexcept;

  /// IK for the tool pose `target` (base frame) starting at `seed`; q = seed on failure.
  IkOutcome solve(const Pose& target, const JointVector& seed, JointVector& q,
                  IkBudget budget = IkBudget::full) noexcept;

  /// Joint-space mass matrix at q [kg m^2] (recursive Newton-Euler, one column per joint).
  JointMatrix mass_matrix(const JointVector& q) noexcept;
  /// Mass matrix M(q) and bias torque h = C(q, qd) qd + g(q) at the measured state [N m].
  void dynamics(const JointVector& q, const JointVector& qd, JointMatrix& M,
                JointVector& h) noexcept;
  /// Inverse dynamics tau = M qdd + C qd + g at (q, qd, qdd) [N m] (payload included).
  JointVector inverse_dynamics(const JointVector& q, const JointVector& qd,
                               const JointVector& qdd) noexcept;

  /// Payload held by the gripper (added to gravity): mass [kg], COM in the flange frame [m].
  void set_payload(double mass, const Eigen::Vector3d& com_flange) noexcept;

  /// Joints of the arm (6 or 7); slots dof()..kMaxDof-1 of every joint vector are inert.
  int dof() const noexcept { return n_; }
  /// Position limits (0 in the inert slots).
  JointVector lower() const noexcept;
  JointVector upper() const noexcept;

 private:
  struct RunTime;  // the run-time chain of an arm with fewer than kMaxDof joints
  int n_ = kMaxDof;
  std::unique_ptr<RunTime> rt_;
  std::unique_ptr<robot::Chain<kDof>> chain_;
  std::unique_ptr<robot::ChainData<kDof>> data_;
  std::unique_ptr<robot::ChainData<kDof>> scratch_;
  std::unique_ptr<robot::IkData<kDof>> ik_;
  std::unique_ptr<robot::IkData<kDof>> ik_tracking_;  // IkOptions::tracking()
  Eigen::Vector3d g_base_;
  Pose tool_ = Pose::Identity();
  Jacobian J_ = Jacobian::Zero();
  JointVector gravity_ = JointVector::Zero();
};

}  // namespace trackpick::control
