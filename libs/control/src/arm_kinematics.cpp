#include "trackpick/control/arm_kinematics.hpp"

#include "trackpick/common/error.hpp"
#include "trackpick/robot/chain.hpp"
#include "trackpick/robot/dynamics.hpp"
#include "trackpick/robot/ik.hpp"
#include "trackpick/robot/kinematics.hpp"

namespace trackpick::control {

ArmKinematics::ArmKinematics(const robot::RobotModel& model) {
  if (model.dof() != kDof) {
    throw ConfigError(model.source, "joints",
                      "the control core drives " + std::to_string(kDof) +
                          " joints, the model has " + std::to_string(model.dof()));
  }
  chain_ = std::make_unique<robot::Chain<kDof>>(model);
  data_ = std::make_unique<robot::ChainData<kDof>>(*chain_);
  scratch_ = std::make_unique<robot::ChainData<kDof>>(*chain_);
  ik_ = std::make_unique<robot::IkData<kDof>>(*chain_);
  ik_tracking_ = std::make_unique<robot::IkData<kDof>>(*chain_, robot::IkOptions::tracking());
  g_base_ = robot::gravity_in_base(model);
  update(chain_->home());
}

ArmKinematics::~ArmKinematics() = default;

void ArmKinematics::update(const JointVector& q) noexcept {
  robot::forward_kinematics(*chain_, *data_, q);
  robot::tool_jacobian(*chain_, *data_);
  robot::gravity_torques(*chain_, *data_, g_base_, gravity_);
  tool_ = data_->T_base_tool;
  J_ = data_->J;
}

namespace {
void points_of(const robot::ChainData<kDof>& d, ArmPoints& out) noexcept {
  for (int i = 0; i <= kDof; ++i)
    out[static_cast<std::size_t>(i)] = d.T_base_link[static_cast<std::size_t>(i)].translation();
  out[kArmPoints - 1] = d.T_base_tool.translation();
}
}  // namespace

void ArmKinematics::arm_points(ArmPoints& out) const noexcept { points_of(*data_, out); }

Pose ArmKinematics::tool_at(const JointVector& q) noexcept {
  robot::forward_kinematics(*chain_, *scratch_, q);
  return scratch_->T_base_tool;
}

void ArmKinematics::tool_and_jacobian_at(const JointVector& q, Pose& T_base_tool,
                                         Jacobian& J) noexcept {
  robot::forward_kinematics(*chain_, *scratch_, q);
  robot::tool_jacobian(*chain_, *scratch_);
  T_base_tool = scratch_->T_base_tool;
  J = scratch_->J;
}

void ArmKinematics::arm_points_at(const JointVector& q, ArmPoints& out) noexcept {
  robot::forward_kinematics(*chain_, *scratch_, q);
  points_of(*scratch_, out);
}

IkOutcome ArmKinematics::solve(const Pose& target, const JointVector& seed, JointVector& q,
                               IkBudget budget) noexcept {
  const robot::IkResult r = robot::solve_ik(
      *chain_, budget == IkBudget::tracking ? *ik_tracking_ : *ik_, target, seed, q);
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
  const JointVector zero = JointVector::Zero();
  robot::inverse_dynamics(*chain_, *scratch_, q, qd, zero, g_base_, h);
}

JointVector ArmKinematics::inverse_dynamics(const JointVector& q, const JointVector& qd,
                                            const JointVector& qdd) noexcept {
  JointVector tau;
  robot::inverse_dynamics(*chain_, *scratch_, q, qd, qdd, g_base_, tau);
  return tau;
}

void ArmKinematics::set_payload(double mass, const Eigen::Vector3d& com_flange) noexcept {
  data_->payload_mass = mass;
  data_->payload_com_flange = com_flange;
  scratch_->payload_mass = mass;
  scratch_->payload_com_flange = com_flange;
}

JointVector ArmKinematics::lower() const noexcept { return chain_->lower(); }
JointVector ArmKinematics::upper() const noexcept { return chain_->upper(); }

}  // namespace trackpick::control
