#include "trackpick/control/arm_kinematics.hpp"

#include <algorithm>

#include "trackpick/common/error.hpp"
#include "trackpick/robot/chain.hpp"
#include "trackpick/robot/dynamics.hpp"
#include "trackpick/robot/ik.hpp"
#include "trackpick/robot/kinematics.hpp"

namespace trackpick::control {

// The run-time chain of a 6-joint arm and its buffers (sized once here: no allocation later).
struct ArmKinematics::RunTime {
  explicit RunTime(const robot::RobotModel& model)
      : chain(model),
        data(chain),
        scratch(chain),
        ik(chain),
        ik_tracking(chain, robot::IkOptions::tracking()),
        q(Eigen::VectorXd::Zero(model.dof())),
        qd(q),
        qdd(q),
        tau(q),
        seed(q),
        out(q) {}
  robot::ChainX chain;
  robot::ChainData<Eigen::Dynamic> data, scratch;
  robot::IkData<Eigen::Dynamic> ik, ik_tracking;
  Eigen::VectorXd q, qd, qdd, tau, seed, out;

  // the first n slots of a joint vector into a run-time buffer, and back (inert slots zero)
  static void in(const JointVector& v, Eigen::VectorXd& x) noexcept {
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = v[i];
  }
  static void out_to(const Eigen::VectorXd& x, JointVector& v) noexcept {
    v.setZero();
    for (Eigen::Index i = 0; i < x.size(); ++i) v[i] = x[i];
  }
  static void jacobian_to(const robot::JacobianN<Eigen::Dynamic>& Jx, Jacobian& J) noexcept {
    J.setZero();
    for (Eigen::Index i = 0; i < Jx.cols(); ++i) J.col(i) = Jx.col(i);
  }
};

ArmKinematics::ArmKinematics(const robot::RobotModel& model) : n_(model.dof()) {
  if (n_ < kMinDof || n_ > kMaxDof) {
    throw ConfigError(model.source, "joints",
                      "the control core drives " + std::to_string(kMinDof) + " or " +
                          std::to_string(kMaxDof) + " joints, the model has " + std::to_string(n_));
  }
  g_base_ = robot::gravity_in_base(model);
  if (n_ == kMaxDof) {
    chain_ = std::make_unique<robot::Chain<kDof>>(model);
    data_ = std::make_unique<robot::ChainData<kDof>>(*chain_);
    scratch_ = std::make_unique<robot::ChainData<kDof>>(*chain_);
    ik_ = std::make_unique<robot::IkData<kDof>>(*chain_);
    ik_tracking_ = std::make_unique<robot::IkData<kDof>>(*chain_, robot::IkOptions::tracking());
    update(chain_->home());
  } else {
    rt_ = std::make_unique<RunTime>(model);
    JointVector home;
    RunTime::out_to(rt_->chain.home(), home);
    update(home);
  }
}

ArmKinematics::~ArmKinematics() = default;

void ArmKinematics::update(const JointVector& q) noexcept {
  if (rt_) {
    RunTime& r = *rt_;
    RunTime::in(q, r.q);
    robot::forward_kinematics(r.chain, r.data, r.q);
    robot::tool_jacobian(r.chain, r.data);
    robot::gravity_torques(r.chain, r.data, g_base_, r.tau);
    tool_ = r.data.T_base_tool;
    RunTime::jacobian_to(r.data.J, J_);
    RunTime::out_to(r.tau, gravity_);
    return;
  }
  robot::forward_kinematics(*chain_, *data_, q);
  robot::tool_jacobian(*chain_, *data_);
  robot::gravity_torques(*chain_, *data_, g_base_, gravity_);
  tool_ = data_->T_base_tool;
  J_ = data_->J;
}

namespace {
// base, link frames 1..n (the last is the flange), the flange again up to kMaxDof, the tool
template <class Data>
void points_of(const Data& d, int n, ArmPoints& out) noexcept {
  for (int i = 0; i <= kMaxDof; ++i)
    out[static_cast<std::size_t>(i)] =
        d.T_base_link[static_cast<std::size_t>(std::min(i, n))].translation();
  out[kArmPoints - 1] = d.T_base_tool.translation();
}
}  // namespace

void ArmKinematics::arm_points(ArmPoints& out) const noexcept {
  if (rt_)
    points_of(rt_->data, n_, out);
  else
    points_of(*data_, n_, out);
}

Pose ArmKinematics::tool_at(const JointVector& q) noexcept {
  if (rt_) {
    RunTime::in(q, rt_->q);
    robot::forward_kinematics(rt_->chain, rt_->scratch, rt_->q);
    return rt_->scratch.T_base_tool;
  }
  robot::forward_kinematics(*chain_, *scratch_, q);
  return scratch_->T_base_tool;
}

void ArmKinematics::tool_and_jacobian_at(const JointVector& q, Pose& T_base_tool,
                                         Jacobian& J) noexcept {
  if (rt_) {
    RunTime& r = *rt_;
    RunTime::in(q, r.q);
    robot::forward_kinematics(r.chain, r.scratch, r.q);
    robot::tool_jacobian(r.chain, r.scratch);
    T_base_tool = r.scratch.T_base_tool;
    RunTime::jacobian_to(r.scratch.J, J);
    return;
  }
  robot::forward_kinematics(*chain_, *scratch_, q);
  robot::tool_jacobian(*chain_, *scratch_);
  T_base_tool = scratch_->T_base_tool;
  J = scratch_->J;
}

void ArmKinematics::arm_points_at(const JointVector& q, ArmPoints& out) noexcept {
  if (rt_) {
    RunTime::in(q, rt_->q);
    robot::forward_kinematics(rt_->chain, rt_->scratch, rt_->q);
    points_of(rt_->scratch, n_, out);
    return;
  }
  robot::forward_kinematics(*chain_, *scratch_, q);
  points_of(*scratch_, n_, out);
}

IkOutcome ArmKinematics::solve(const Pose& target, const JointVector& seed, JointVector& q,
                               IkBudget budget) noexcept {
  robot::IkResult r;
  if (rt_) {
    RunTime& rt = *rt_;
    RunTime::in(seed, rt.seed);
    r = robot::solve_ik(rt.chain, budget == IkBudget::tracking ? rt.ik_tracking : rt.ik, target,
                        rt.seed, rt.out);
    RunTime::out_to(rt.out, q);
  } else {
    r = robot::solve_ik(*chain_, budget == IkBudget::tracking ? *ik_tracking_ : *ik_, target, seed,
                        q);
  }
  switch (r.status) {
    case robot::IkStatus::ok:
      return IkOutcome::ok;
    case robot::IkStatus::unreachable:
      return IkOutcome::unreachable;
    case robot::IkStatus::not_converged:
      return IkOutcome::not_converged;
    case robot::IkStatus::invalid_input:
      return IkOutcome::invalid_input;
  }
  return IkOutcome::invalid_input;
}

JointMatrix ArmKinematics::mass_matrix(const JointVector& q) noexcept {
  JointMatrix M;
  if (rt_) {
    RunTime& r = *rt_;
    M.setIdentity();  // the inert slots: unit inertia, decoupled
    RunTime::in(q, r.q);
    r.qd.setZero();
    const Eigen::Vector3d no_gravity = Eigen::Vector3d::Zero();
    for (int i = 0; i < n_; ++i) {
      r.qdd.setZero();
      r.qdd[i] = 1;
      robot::inverse_dynamics(r.chain, r.scratch, r.q, r.qd, r.qdd, no_gravity, r.tau);
      M.col(i).head(n_) = r.tau;
      M.col(i).tail(kMaxDof - n_).setZero();
    }
    return M;
  }
  const JointVector zero = JointVector::Zero();
  const Eigen::Vector3d no_gravity = Eigen::Vector3d::Zero();
  JointVector tau, unit;
  for (int i = 0; i < kDof; ++i) {
    unit = JointVector::Unit(i);
    robot::inverse_dynamics(*chain_, *scratch_, q, zero, unit, no_gravity, tau);
    M.col(i) = tau;
  }
  return M;
}

void ArmKinematics::dynamics(const JointVector& q, const JointVector& qd, JointMatrix& M,
                             JointVector& h) noexcept {
  M = mass_matrix(q);
  if (rt_) {
    RunTime& r = *rt_;
    RunTime::in(q, r.q);
    RunTime::in(qd, r.qd);
    r.qdd.setZero();
    robot::inverse_dynamics(r.chain, r.scratch, r.q, r.qd, r.qdd, g_base_, r.tau);
    RunTime::out_to(r.tau, h);
    return;
  }
  const JointVector zero = JointVector::Zero();
  robot::inverse_dynamics(*chain_, *scratch_, q, qd, zero, g_base_, h);
}

JointVector ArmKinematics::inverse_dynamics(const JointVector& q, const JointVector& qd,
                                            const JointVector& qdd) noexcept {
  JointVector tau;
  if (rt_) {
    RunTime& r = *rt_;
    RunTime::in(q, r.q);
    RunTime::in(qd, r.qd);
    RunTime::in(qdd, r.qdd);
    robot::inverse_dynamics(r.chain, r.scratch, r.q, r.qd, r.qdd, g_base_, r.tau);
    RunTime::out_to(r.tau, tau);
    return tau;
  }
  robot::inverse_dynamics(*chain_, *scratch_, q, qd, qdd, g_base_, tau);
  return tau;
}

void ArmKinematics::set_payload(double mass, const Eigen::Vector3d& com_flange) noexcept {
  if (rt_) {
    for (auto* d : {&rt_->data, &rt_->scratch}) {
      d->payload_mass = mass;
      d->payload_com_flange = com_flange;
    }
    return;
  }
  data_->payload_mass = mass;
  data_->payload_com_flange = com_flange;
  scratch_->payload_mass = mass;
  scratch_->payload_com_flange = com_flange;
}

JointVector ArmKinematics::lower() const noexcept {
  if (!rt_) return chain_->lower();
  JointVector v;
  RunTime::out_to(rt_->chain.lower(), v);
  return v;
}

JointVector ArmKinematics::upper() const noexcept {
  if (!rt_) return chain_->upper();
  JointVector v;
  RunTime::out_to(rt_->chain.upper(), v);
  return v;
}

}  // namespace trackpick::control
