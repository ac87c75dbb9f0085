#pragma once
// A small in-test plant: 7 decoupled rigid joints (inertia, viscous and Coulomb friction, a
// pendulum-like gravity load), integrated with 1 ms semi-implicit Euler substeps. Lets the
// control tests exercise real closed-loop behaviour before the MuJoCo cell exists.
#include <cmath>

#include "trackpick/control/types.hpp"

namespace trackpick::control::test {

struct FakeArm {
  JointVector inertia = JointVector::Constant(0.5);      // [kg m^2]
  JointVector damping = JointVector::Constant(0.5);      // [N m s/rad]
  JointVector coulomb = JointVector::Zero();             // [N m]
  JointVector gravity_load = JointVector::Constant(20);  // m g l [N m]
  JointVector polarity = JointVector::Ones();            // -1 = reversed wiring (§6.3.3 case 1)
  JointVector external = JointVector::Zero();            // external torque [N m]
  JointVector q = JointVector::Zero(), qd = JointVector::Zero(), tau_applied = JointVector::Zero();

  // gravity torque the model predicts (what a controller feeds forward)
  JointVector gravity(const JointVector& at) const {
    return gravity_load.cwiseProduct(at.array().sin().matrix());
  }
  void step(const JointVector& tau_cmd, double dt, int substeps = 4) {
    tau_applied = polarity.cwiseProduct(tau_cmd);
    const double h = dt / substeps;
    for (int s = 0; s < substeps; ++s) {
      for (int i = 0; i < kDof; ++i) {
        double t =
            tau_applied[i] + external[i] - gravity_load[i] * std::sin(q[i]) - damping[i] * qd[i];
        if (std::abs(qd[i]) > 1e-6) {
          t -= coulomb[i] * (qd[i] > 0 ? 1 : -1);
        } else if (std::abs(t) <= coulomb[i]) {
          t = 0;  // static friction holds
        } else {
          t -= coulomb[i] * (t > 0 ? 1 : -1);
        }
        qd[i] += h * t / inertia[i];
        q[i] += h * qd[i];
      }
    }
  }
  JointSample sample() const {
    JointSample s;
    s.q = q;
    s.qd = qd;
    s.tau = tau_applied;
    return s;
  }
};

// minimum-jerk reference from a to b over T seconds (a test reference, not a trajectory generator)
inline JointReference min_jerk(const JointVector& a, const JointVector& b, double T, double t) {
  const double s = std::clamp(t / T, 0.0, 1.0);
  const double p = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
  const double v = (30 * s * s - 60 * s * s * s + 30 * s * s * s * s) / T;
  const double acc = (60 * s - 180 * s * s + 120 * s * s * s) / (T * T);
  JointReference r;
  r.q = a + p * (b - a);
  r.qd = v * (b - a);
  r.qdd = acc * (b - a);
  return r;
}

}  // namespace trackpick::control::test
