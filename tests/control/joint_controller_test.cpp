#include "trackpick/control/joint_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fake_arm.hpp"
#include "support/alloc_guard.hpp"
#include "trackpick/common/error.hpp"

namespace tc = trackpick::control;
using tc::JointVector;

namespace {

// acceleration-level gains: bandwidth 63 rad/s, near-critical damping
tc::JointControllerConfig gains() {
  tc::JointControllerConfig c;
  c.kp.setConstant(4000);
  c.kd.setConstant(120);
  c.ki.setConstant(0);
  c.integral_limit.setConstant(20);
  c.torque_limit.setConstant(100);
  return c;
}

// the fake arm's model terms: diagonal inertia, gravity as the bias torque
tc::JointMatrix mass(const tc::test::FakeArm& arm) { return arm.inertia.asDiagonal(); }

struct RunResult {
  JointVector peak_error = JointVector::Zero();
  JointVector final_error = JointVector::Zero();
  double peak_torque = 0;
  int saturated_cycles = 0;
};

RunResult run(tc::JointController& ctl, tc::test::FakeArm& arm, const JointVector& goal, double T,
              double t_end, bool gravity_ff) {
  RunResult r;
  const JointVector start = arm.q;
  const double dt = 1e-3;
  for (int k = 0; k < static_cast<int>(t_end / dt); ++k) {
    const auto ref = tc::test::min_jerk(start, goal, T, k * dt);
    const auto meas = arm.sample();
    const JointVector ff = gravity_ff ? arm.gravity(meas.q) : JointVector::Zero();
    JointVector tau;
    const auto res = ctl.update(ref, meas, mass(arm), ff, dt, tau);
    EXPECT_NE(res, tc::ControlResult::invalid_input);
    r.saturated_cycles += res == tc::ControlResult::saturated ? 1 : 0;
    r.peak_torque = std::max(r.peak_torque, tau.cwiseAbs().maxCoeff());
    arm.step(tau, dt);
    r.peak_error = r.peak_error.cwiseMax((ref.q - arm.q).cwiseAbs());
    r.final_error = (ref.q - arm.q).cwiseAbs();
  }
  return r;
}

}  // namespace

TEST(JointController, GravityFeedForwardTracksWithinTuningGoal) {
  tc::JointController ctl(gains());
  tc::test::FakeArm arm;
  const JointVector goal = JointVector::LinSpaced(-1.0, 1.2);
  const auto with_ff = run(ctl, arm, goal, 2.0, 2.5, true);
  // 0.5 deg following-error goal of the issue (fake arm, min-jerk reference, no friction)
  EXPECT_LT(with_ff.peak_error.maxCoeff(), 0.5 * M_PI / 180);
  EXPECT_LT(with_ff.final_error.maxCoeff(), 1e-4);

  tc::JointController ctl2(gains());
  tc::test::FakeArm arm2;
  const auto without = run(ctl2, arm2, goal, 2.0, 2.5, false);
  // gravity load 20 N m over 0.5 x 4000 -> ~0.01 rad static sag without feed-forward
  EXPECT_GT(without.final_error.maxCoeff(), 5e-3);
  EXPECT_GT(without.peak_error.maxCoeff(), 3 * with_ff.peak_error.maxCoeff());
}

TEST(JointController, IntegralRemovesStaticErrorWithoutWindup) {
  auto cfg = gains();
  cfg.ki.setConstant(40000);
  cfg.integral_limit.setConstant(60);
  tc::JointController ctl(cfg);
  tc::test::FakeArm arm;
  const JointVector goal = JointVector::Constant(0.8);
  const auto r = run(ctl, arm, goal, 1.0, 4.0, false);
  EXPECT_LT(r.final_error.maxCoeff(), 2e-4);
}

TEST(JointController, TorqueNeverExceedsTheLimit) {
  auto cfg = gains();
  cfg.torque_limit = (JointVector() << 171, 171, 69, 69, 34, 34, 14.5).finished();
  cfg.ki.setConstant(10000);
  cfg.integral_limit.setConstant(100);
  tc::JointController ctl(cfg);
  tc::test::FakeArm arm;
  arm.gravity_load.setConstant(10);  // joint 7 can hold it (14.5 N m)
  // a step of 1 rad: the PD asks far more than the limits
  tc::JointReference ref;
  ref.q.setConstant(1.0);
  const double dt = 1e-3;
  int saturated = 0;
  double q_max = 0;
  for (int k = 0; k < 3000; ++k) {
    const auto meas = arm.sample();
    JointVector tau;
    const auto res = ctl.update(ref, meas, mass(arm), arm.gravity(meas.q), dt, tau);
    saturated += res == tc::ControlResult::saturated ? 1 : 0;
    for (int i = 0; i < tc::kDof; ++i) ASSERT_LE(std::abs(tau[i]), cfg.torque_limit[i]);
    arm.step(tau, dt);
    q_max = std::max(q_max, arm.q.maxCoeff());
  }
  EXPECT_GT(saturated, 0);
  EXPECT_EQ(ctl.saturated_mask(), 0u);  // settled: nothing clipped any more
  EXPECT_LT(q_max, 1.3) << q_max;
  EXPECT_NEAR(arm.q.minCoeff(), 1.0, 1e-3);
}

TEST(JointController, NoIntegralWindupWhileSaturated) {
  auto cfg = gains();
  cfg.ki.setConstant(10000);
  cfg.integral_limit.setConstant(100);
  tc::JointController ctl(cfg);
  tc::test::FakeArm arm;
  arm.coulomb.setConstant(1e4);  // jammed: the step error persists, torque stays clipped
  tc::JointReference ref;
  ref.q.setConstant(1.0);
  JointVector tau;
  for (int k = 0; k < 1000; ++k) {
    ASSERT_EQ(ctl.update(ref, arm.sample(), mass(arm), arm.gravity(arm.q), 1e-3, tau),
              tc::ControlResult::saturated);
    arm.step(tau, 1e-3);
  }
  // one second of clipped output built no integral: with zero error the torque is the
  // feed-forward alone
  ref.q = arm.q;
  const JointVector ff = arm.gravity(arm.q);
  EXPECT_EQ(ctl.update(ref, arm.sample(), mass(arm), ff, 1e-3, tau), tc::ControlResult::ok);
  EXPECT_LT((tau - ff).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(JointController, NanInputGivesInvalidAndBoundedTorque) {
  tc::JointController ctl(gains());
  tc::JointReference ref;
  tc::JointSample meas;
  ref.q[3] = std::numeric_limits<double>::quiet_NaN();
  JointVector ff = JointVector::Constant(500);  // beyond the limit: clipped
  JointVector tau;
  const tc::JointMatrix M = tc::JointMatrix::Identity();
  EXPECT_EQ(ctl.update(ref, meas, M, ff, 1e-3, tau), tc::ControlResult::invalid_input);
  EXPECT_TRUE(tau.allFinite());
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), 100.0);
  ff[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ctl.update(tc::JointReference{}, meas, M, ff, 1e-3, tau),
            tc::ControlResult::invalid_input);
  EXPECT_EQ(tau, JointVector::Zero());
}

TEST(JointController, BadGainsAreRefused) {
  auto cfg = gains();
  cfg.kp[2] = -1;
  EXPECT_THROW(tc::JointController{cfg}, trackpick::Error);
  cfg = gains();
  cfg.torque_limit[6] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(tc::JointController{cfg}, trackpick::Error);
}

TEST(FollowingErrorMonitor, ReversedPolarityIsDetected) {
  tc::JointController ctl(gains());
  tc::FollowingErrorMonitor mon{tc::FollowingErrorConfig{}};
  tc::test::FakeArm arm;
  arm.polarity[4] = -1;  // §6.3.3 case 1/3: the drive turns the wrong way
  const JointVector start = arm.q;
  const JointVector goal = JointVector::Constant(0.5);
  int fault_at = -1;
  tc::FollowingFault fault = tc::FollowingFault::none;
  for (int k = 0; k < 2000 && fault == tc::FollowingFault::none; ++k) {
    const auto ref = tc::test::min_jerk(start, goal, 1.0, k * 1e-3);
    const auto meas = arm.sample();
    JointVector tau;
    (void)ctl.update(ref, meas, mass(arm), arm.gravity(meas.q), 1e-3, tau);
    arm.step(tau, 1e-3);
    fault = mon.update(ref, arm.sample());
    fault_at = k;
  }
  EXPECT_EQ(fault, tc::FollowingFault::reversed);
  EXPECT_EQ(mon.fault_joint(), 4);
  // detected before the error reaches the magnitude bound
  EXPECT_LT(mon.peak()[4], mon.config().max_error[4]);
  EXPECT_LT(fault_at, 500);
}

TEST(FollowingErrorMonitor, BlockedJointGivesTooLarge) {
  tc::JointController ctl(gains());
  tc::FollowingErrorMonitor mon{tc::FollowingErrorConfig{}};
  tc::test::FakeArm arm;
  arm.coulomb[1] = 1e4;  // joint 2 jammed
  const JointVector start = arm.q;
  const JointVector goal = JointVector::Constant(0.5);
  tc::FollowingFault fault = tc::FollowingFault::none;
  for (int k = 0; k < 2000 && fault == tc::FollowingFault::none; ++k) {
    const auto ref = tc::test::min_jerk(start, goal, 1.0, k * 1e-3);
    JointVector tau;
    (void)ctl.update(ref, arm.sample(), mass(arm), arm.gravity(arm.q), 1e-3, tau);
    arm.step(tau, 1e-3);
    fault = mon.update(ref, arm.sample());
  }
  EXPECT_EQ(fault, tc::FollowingFault::too_large);
  EXPECT_EQ(mon.fault_joint(), 1);
}

TEST(FollowingErrorMonitor, HealthyMotionRaisesNothing) {
  tc::JointController ctl(gains());
  tc::FollowingErrorMonitor mon{tc::FollowingErrorConfig{}};
  tc::test::FakeArm arm;
  const JointVector start = arm.q;
  const JointVector goal = JointVector::LinSpaced(1.0, -1.0);
  for (int k = 0; k < 2500; ++k) {
    const auto ref = tc::test::min_jerk(start, goal, 2.0, k * 1e-3);
    JointVector tau;
    (void)ctl.update(ref, arm.sample(), mass(arm), arm.gravity(arm.q), 1e-3, tau);
    arm.step(tau, 1e-3);
    ASSERT_EQ(mon.update(ref, arm.sample()), tc::FollowingFault::none) << "cycle " << k;
  }
  EXPECT_GT(mon.peak().maxCoeff(), 0);
}

TEST(JointController, UpdateIsAllocationFree) {
  tc::JointController ctl(gains());
  tc::FollowingErrorMonitor mon{tc::FollowingErrorConfig{}};
  tc::test::FakeArm arm;
  const JointVector start = arm.q, goal = JointVector::Constant(0.3);
  trackpick::test::AllocGuard guard;
  for (int k = 0; k < 5000; ++k) {
    const auto ref = tc::test::min_jerk(start, goal, 1.0, k * 1e-3);
    const auto meas = arm.sample();
    JointVector tau;
    (void)ctl.update(ref, meas, mass(arm), arm.gravity(meas.q), 1e-3, tau);
    (void)mon.update(ref, meas);
    arm.step(tau, 1e-3);
  }
  if (trackpick::test::alloc_guard_available()) {
    EXPECT_EQ(guard.count(), 0u);
  }
}
