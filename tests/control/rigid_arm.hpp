#pragma once
// In-test plant for the control core: the arm's rigid-body dynamics from the robot model (6 or 7
// joints, through control::ArmKinematics: a 6-joint arm's inert slot has unit inertia, no force)
// (M(q) qdd + h(q, qd) = tau + tau_ext - damping qd - friction), semi-implicit Euler at 1 ms in
// substeps, behind the core's JointIo and the executive's LockstepPlant. Fixed-size Eigen and
// preallocated robot data: stepping allocates nothing. Not a simulator of the cell (that is
// libs/sim); it lets the core be tested in closed loop with honest arm dynamics.
#include <Eigen/Cholesky>
#include <cmath>

#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::control::test {

class RigidArm final : public JointIo, public LockstepPlant {
 public:
  explicit RigidArm(const robot::RobotModel& model) : kin_(model) {
    for (int i = 0; i < model.dof(); ++i) {
      damping_[i] = model.joints[static_cast<std::size_t>(i)].damping;
      friction_[i] = model.joints[static_cast<std::size_t>(i)].friction;
      q_[i] = model.home[i];
    }
  }
  bool read(std::int64_t, double, JointSample& out) noexcept override {
    if (fail_reads) return false;
    out.q = q_;
    out.qd = qd_;
    out.tau = tau_;
    return true;
  }
  bool write(std::int64_t, double, const JointVector& tau) noexcept override {
    tau_ = tau;
    max_abs_tau_ = max_abs_tau_.cwiseMax(tau.cwiseAbs());
    return true;
  }
  void advance(std::int64_t dt_ns) noexcept override {
    const double dt = 1e-9 * static_cast<double>(dt_ns) / kSubsteps;
    for (int s = 0; s < kSubsteps; ++s) {
      const JointVector zero = JointVector::Zero();
      const JointVector h = kin_.inverse_dynamics(q_, qd_, zero);
      const JointMatrix M = kin_.mass_matrix(q_);
      JointVector f = tau_ + external_ - h - damping_.cwiseProduct(qd_);
      // smooth static friction (tanh over 0.05 rad/s: explicit integration stays stable for
      // the light wrist joints)
      for (int i = 0; i < kDof; ++i) f[i] -= friction_[i] * std::tanh(qd_[i] / 0.05);
      // a wrench at the tool maps to joint torques through the tool Jacobian
      if (tool_wrench_.squaredNorm() > 0) {
        Pose T;
        Jacobian J;
        kin_.tool_and_jacobian_at(q_, T, J);
        f += J.transpose() * tool_wrench_;
      }
      llt_.compute(M);
      const JointVector qdd = llt_.solve(f);
      qd_ += dt * qdd;
      q_ += dt * qd_;
    }
    t_ns_ += dt_ns;
  }
  void set_state(const JointVector& q) {
    q_ = q;
    qd_.setZero();
  }
  const JointVector& q() const { return q_; }
  const JointVector& qd() const { return qd_; }
  JointVector external_ = JointVector::Zero();  // joint torque disturbance [N m]
  Vector6d tool_wrench_ = Vector6d::Zero();     // force [N], moment [N m] at the tool, base frame
  bool fail_reads = false;
  JointVector max_abs_tau_ = JointVector::Zero();
  std::int64_t t_ns_ = 0;

 private:
  static constexpr int kSubsteps = 4;
  ArmKinematics kin_;
  Eigen::LLT<JointMatrix> llt_;
  JointVector q_ = JointVector::Zero(), qd_ = JointVector::Zero(), tau_ = JointVector::Zero();
  JointVector damping_ = JointVector::Zero(), friction_ = JointVector::Zero();
};

/// The reversing target of the TrackTarget bench and test at cycle k (time t_ns): 0.1 m above the
/// start pose S0, 0.3 m towards -x and back every second at 0.3 m/s, S0's orientation.
inline TrackTargetMsg reversing_target(const Pose& S0, int k, std::int64_t t_ns) {
  const double phase = std::fmod(1e-3 * k, 1.0);
  const double dir = (static_cast<int>(1e-3 * k) % 2 == 0) ? -1.0 : 1.0;
  const Eigen::Vector3d p =
      S0.translation() + Eigen::Vector3d(dir < 0 ? -0.3 * phase : -0.3 + 0.3 * phase, 0, 0.1);
  const Eigen::Vector3d rv = rotation_vector(S0.linear());
  TrackTargetMsg m;
  m.stamp_ns = t_ns;
  for (int i = 0; i < 3; ++i) {
    m.position[i] = p[i];
    m.rotvec[i] = rv[i];
  }
  m.velocity[0] = 0.3 * dir;
  return m;
}

}  // namespace trackpick::control::test
