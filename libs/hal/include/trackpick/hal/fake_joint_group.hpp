#pragma once
/// @file A joint group without hardware or physics, for tests of code above the HAL: each joint
/// is a unit-inertia double integrator (torque mode) or follows the command exactly
/// (position/velocity mode). Faults can be injected.
#include "trackpick/hal/fault.hpp"
#include "trackpick/hal/joint_group.hpp"

namespace trackpick::hal {

class FakeJointGroup final : public JointGroup {
 public:
  /// `inertia` [kg m^2] of every joint in torque mode; `torque_limit` [N m] (|tau| above ->
  /// kInvalidValue).
  FakeJointGroup(std::string name, int dof, double inertia = 1.0, double torque_limit = 1e3);
  int dof() const noexcept override { return dof_; }
  bool supports(CommandMode) const noexcept override { return true; }
  Result read(TimeNs time_ns, double period_s) noexcept override;
  Result write(TimeNs time_ns, double period_s) noexcept override;
  /// Plan faults (a fault at plan.fault_at_ns; dropped reads return the previous state).
  void set_fault_plan(const FaultPlan& plan) { faults_.set_plan(plan); }

 private:
  Result on_configure() override;
  int dof_;
  double inertia_;
  double torque_limit_;
  Eigen::VectorXd q_, v_, tau_;
  FaultInjector faults_;
};

}  // namespace trackpick::hal
