#include "trackpick/sim/sim_devices.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"
#include "support/alloc_guard.hpp"
#include "trackpick/sim/hold.hpp"

namespace trackpick::sim {
namespace {

using hal::Result;

TEST(SimDevices, LifecycleAndRealTimeSafeCyclicCalls) {
  World w(test::quiet_cell(), std::nullopt, false);
  SimJointGroup arm(w);
  SimGripper grip(w);
  SimConveyor conv(w);
  EXPECT_EQ(arm.read(0, 1e-3), Result::kInvalidState);
  for (hal::Device* d : std::initializer_list<hal::Device*>{&arm, &grip, &conv}) {
    ASSERT_EQ(d->configure(), Result::kOk) << d->name();
    ASSERT_EQ(d->activate(), Result::kOk) << d->name();
  }
  EXPECT_EQ(arm.dof(), 4);
  // torque, and position / velocity through the drive's own servo
  EXPECT_TRUE(arm.supports(hal::CommandMode::kTorque));
  EXPECT_TRUE(arm.supports(hal::CommandMode::kPosition));
  EXPECT_TRUE(arm.supports(hal::CommandMode::kVelocity));
  ASSERT_EQ(conv.set_speed(0.2), Result::kOk);
  conv.start();
  grip.command().activate = true;
  Eigen::VectorXd bias(4);
  std::size_t allocs = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto t = w.time_ns();
    w.arm_bias_torque(bias);
    {
      if (!trackpick::test::alloc_guard_available()) break;
      trackpick::test::AllocGuard guard;
      (void)arm.read(t, 1e-3);
      (void)grip.read(t, 1e-3);
      (void)conv.read(t, 1e-3);
      arm.command().torque = bias;
      (void)arm.write(t, 1e-3);
      (void)grip.write(t, 1e-3);
      (void)conv.write(t, 1e-3);
      allocs += guard.count();
    }
    w.step();
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_TRUE(grip.status().activated);
  EXPECT_EQ(arm.state_measured().sequence, 1000u);
  // encoder through the HAL: ~0.2 m in 1 s minus the spin-up
  EXPECT_NEAR(static_cast<double>(conv.status().encoder_counts) / conv.status().counts_per_metre,
              0.2, 0.01);
  EXPECT_DOUBLE_EQ(conv.status().counts_per_metre, 10000.0);
}

TEST(SimDevices, BadCommandsAreRejectedAndFaultsReported) {
  World w(test::quiet_cell(), std::nullopt, false);
  SimJointGroup arm(w);
  SimConveyor conv(w);
  ASSERT_EQ(arm.configure(), Result::kOk);
  ASSERT_EQ(arm.activate(), Result::kOk);
  arm.command().torque << 0, 0, 1e6, 0;
  EXPECT_EQ(arm.write(0, 1e-3), Result::kInvalidValue);
  arm.command().torque << 0, 0, std::nan(""), 0;
  EXPECT_EQ(arm.write(0, 1e-3), Result::kInvalidValue);
  arm.command().mode = hal::CommandMode::kPosition;
  arm.command().position << 0, std::nan(""), 0, 0;
  EXPECT_EQ(arm.write(0, 1e-3), Result::kInvalidValue);
  arm.command().position.setZero();
  arm.command().velocity << std::nan(""), 0, 0, 0;
  EXPECT_EQ(arm.write(0, 1e-3), Result::kInvalidValue);
  arm.command().velocity.setZero();
  conv.set_fault_plan({0.0, 0, 50'000'000LL, 1});
  ASSERT_EQ(conv.configure(), Result::kOk);
  ASSERT_EQ(conv.activate(), Result::kOk);
  ASSERT_EQ(conv.set_speed(0.3), Result::kOk);
  EXPECT_EQ(conv.set_speed(0.7), Result::kInvalidValue);
  conv.start();
  Result r = Result::kOk;
  for (int i = 0; i < 100 && r == Result::kOk; ++i) {
    r = conv.read(w.time_ns(), 1e-3);
    if (r == Result::kOk) (void)conv.write(w.time_ns(), 1e-3);
    w.step();
  }
  EXPECT_EQ(r, Result::kFault);
  EXPECT_EQ(conv.state(), hal::State::kFault);
  EXPECT_EQ(conv.fault_message(), "injected conveyor drive fault");
  EXPECT_EQ(w.belt_speed_command(), 0.0);  // a drive fault stops the belt
  EXPECT_EQ(conv.reset_fault(), Result::kOk);
}

}  // namespace
}  // namespace trackpick::sim
