#include "trackpick/sim/hold.hpp"

#include "trackpick/common/error.hpp"

namespace trackpick::sim {

namespace {
Eigen::VectorXd default_kp(const World& w) {
  if (!w.has_arm()) return Eigen::Vector4d(4000, 4000, 4000, 100);
  return 20.0 * w.arm_torque_limits();
}
Eigen::VectorXd default_kd(const World& w) {
  if (!w.has_arm()) return Eigen::Vector4d(300, 300, 300, 2);
  return 0.1 * w.arm_torque_limits();
}
}  // namespace

HoldController::HoldController(World& world)
    : HoldController(world, default_kp(world), default_kd(world)) {}

HoldController::HoldController(World& world, const Eigen::VectorXd& kp, const Eigen::VectorXd& kd)
    : world_(world), kp_(kp), kd_(kd) {
  const int n = world.arm_dof();
  if (kp.size() != n || kd.size() != n)
    throw Error("HoldController: gains need one value per joint");
  target_.setZero(n);
  q_.setZero(n);
  qd_.setZero(n);
  tau_.setZero(n);
  bias_.setZero(n);
  world.arm_state(target_, qd_, tau_);
}

void HoldController::apply() {
  world_.arm_state(q_, qd_, tau_);
  world_.arm_bias_torque(bias_);
  tau_ = bias_ + kp_.cwiseProduct(target_ - q_) - kd_.cwiseProduct(qd_);
  (void)world_.set_arm_torque(tau_);
}

}  // namespace trackpick::sim
