#include "trackpick/control/joint_controller.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trackpick/common/error.hpp"

namespace trackpick::control {
namespace {

void require_nonnegative(const JointVector& v, const char* name) {
  for (int i = 0; i < kDof; ++i) {
    if (!std::isfinite(v[i]) || v[i] < 0) {
      throw Error(std::string("joint controller: ") + name + "[" + std::to_string(i) +
                  "] = " + std::to_string(v[i]) + " must be finite and >= 0");
    }
  }
}

}  // namespace

JointController::JointController(const JointControllerConfig& config) : config_(config) {
  require_nonnegative(config.kp, "kp");
  require_nonnegative(config.kd, "kd");
  require_nonnegative(config.ki, "ki");
  require_nonnegative(config.integral_limit, "integral_limit");
  require_nonnegative(config.torque_limit, "torque_limit");
}

ControlResult JointController::update(const JointReference& ref, const JointSample& meas,
                                      const JointMatrix& M, const JointVector& h, double dt,
                                      JointVector& tau) noexcept {
  return run(ref, meas, M, h, dt, config_.kp, config_.kd, true, tau);
}

ControlResult JointController::update_compliant(const JointReference& ref, const JointSample& meas,
                                                const JointMatrix& M, const JointVector& h,
                                                double dt, const JointVector& stiffness,
                                                JointVector& tau) noexcept {
  if (!stiffness.allFinite() || !meas.q.allFinite() || !meas.qd.allFinite() || !ref.q.allFinite() ||
      !ref.qd.allFinite()) {
    return update(ref, meas, M, h, dt, tau);  // reports the invalid input with bounded torque
  }
  JointVector pd;
  for (int i = 0; i < kDof; ++i) {
    const double m = std::max(M(i, i), 1e-9);
    const double k = stiffness[i] > 0 ? stiffness[i] : m * config_.kp[i];
    const double zeta = config_.kp[i] > 0 ? config_.kd[i] / (2.0 * std::sqrt(config_.kp[i])) : 1.0;
    pd[i] = k * (ref.q[i] - meas.q[i]) + 2.0 * zeta * std::sqrt(k * m) * (ref.qd[i] - meas.qd[i]);
  }
  // run() with zero acceleration gains: M (qdd_ref + ki int) + h + pd, validation and saturation;
  // the integral stays as it is
  const JointVector zero = JointVector::Zero();
  return run(ref, meas, M, h + pd, dt, zero, zero, false, tau);
}

ControlResult JointController::run(const JointReference& ref, const JointSample& meas,
                                   const JointMatrix& M, const JointVector& h, double dt,
                                   const JointVector& kp, const JointVector& kd, bool integrate,
                                   JointVector& tau) noexcept {
  saturated_mask_ = 0;
  const bool h_ok = h.allFinite();
  if (!ref.q.allFinite() || !ref.qd.allFinite() || !ref.qdd.allFinite() || !meas.q.allFinite() ||
      !meas.qd.allFinite() || !M.allFinite() || !h_ok || !std::isfinite(dt) || dt <= 0) {
    if (h_ok) {
      tau = h.cwiseMax(-config_.torque_limit).cwiseMin(config_.torque_limit);
    } else {
      tau.setZero();
    }
    return ControlResult::invalid_input;
  }
  const JointVector e = ref.q - meas.q;
  JointVector a;
  for (int i = 0; i < kDof; ++i) {
    const double i_term = config_.ki[i] * integral_[i];
    a[i] = ref.qdd[i] + kp[i] * e[i] + kd[i] * (ref.qd[i] - meas.qd[i]) + i_term;
  }
  tau.noalias() = M * a;
  tau += h;
  bool saturated = false;
  for (int i = 0; i < kDof; ++i) {
    const double lim = config_.torque_limit[i];
    if (tau[i] > lim || tau[i] < -lim) {
      tau[i] = std::clamp(tau[i], -lim, lim);
      saturated = true;
      saturated_mask_ |= 1u << i;
      // anti-windup: integrate only when it drives the output back inside the limit
      if (integrate && (tau[i] > 0) != (e[i] > 0)) integral_[i] += e[i] * dt;
    } else if (integrate) {
      integral_[i] += e[i] * dt;
    }
    if (config_.ki[i] > 0) {
      const double imax = config_.integral_limit[i] / config_.ki[i];
      integral_[i] = std::clamp(integral_[i], -imax, imax);
    } else {
      integral_[i] = 0;
    }
  }
  return saturated ? ControlResult::saturated : ControlResult::ok;
}

FollowingErrorMonitor::FollowingErrorMonitor(const FollowingErrorConfig& config) : config_(config) {
  require_nonnegative(config.max_error, "following max_error");
  if (config.reverse_cycles < 1) throw Error("following monitor: reverse_cycles must be >= 1");
}

void FollowingErrorMonitor::reset() noexcept {
  error_.setZero();
  peak_.setZero();
  reverse_count_.setZero();
  fault_joint_ = -1;
}

FollowingFault FollowingErrorMonitor::update(const JointReference& ref,
                                             const JointSample& meas) noexcept {
  FollowingFault fault = FollowingFault::none;
  for (int i = 0; i < kDof; ++i) {
    const double e = std::abs(ref.q[i] - meas.q[i]);
    if (!std::isfinite(e)) {
      fault_joint_ = i;
      return FollowingFault::too_large;
    }
    const bool growing = e > error_[i];
    error_[i] = e;
    peak_[i] = std::max(peak_[i], e);
    // moving away from the reference, against the commanded motion, while the error grows:
    // the drive pushes the wrong way (a joint leading its decelerating reference moves away
    // from it too, but along the commanded velocity)
    const double signed_e = ref.q[i] - meas.q[i], vm = meas.qd[i], vc = ref.qd[i];
    const bool against_command = std::abs(vc) < config_.reverse_min_speed || (vc > 0) != (vm > 0);
    const bool opposite = std::abs(vm) > config_.reverse_min_speed &&
                          e > config_.reverse_min_error && (vm > 0) != (signed_e > 0) &&
                          against_command;
    reverse_count_[i] = (opposite && growing) ? reverse_count_[i] + 1 : 0;
    if (fault == FollowingFault::none) {
      if (reverse_count_[i] >= config_.reverse_cycles) {
        fault = FollowingFault::reversed;
        fault_joint_ = i;
      } else if (e > config_.max_error[i]) {
        fault = FollowingFault::too_large;
        fault_joint_ = i;
      }
    }
  }
  return fault;
}

}  // namespace trackpick::control
