// The timed device fault decorators (hal/device_faults.hpp, issue #29): a gripper that does not
// answer in its window and answers again after it, a gripper fault code latched until reset, an
// encoder that jumps, a belt speed that steps, an arm link lost and back; outside the faults every
// command, status and state passes through unchanged.
#include "trackpick/hal/device_faults.hpp"

#include <gtest/gtest.h>

#include "support/alloc_guard.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/hal/fake_joint_group.hpp"

namespace trackpick::hal {
namespace {

constexpr TimeNs kMs = 1'000'000;

// a gripper whose status echoes the last command it received (position, activation)
class EchoGripper final : public Gripper {
 public:
  EchoGripper() : Gripper("echo_gripper") {}
  Result read(TimeNs t, double) noexcept override {
    if (state() == State::kFault) return Result::kFault;
    if (!active()) return Result::kInvalidState;
    status_.stamp_ns = t;
    status_.activated = received_.activate;
    status_.position = received_.position;
    ++reads;
    return Result::kOk;
  }
  Result write(TimeNs, double) noexcept override {
    if (state() == State::kFault) return Result::kFault;
    if (!active()) return Result::kInvalidState;
    received_ = command_;
    ++writes;
    return Result::kOk;
  }
  int reads = 0, writes = 0;

 private:
  GripperCommand received_;
};

// a belt whose encoder counts integrate the commanded drive speed, with a light-sensor edge queue
class TestConveyor final : public Conveyor {
 public:
  TestConveyor() : Conveyor("test_conveyor") {}
  double max_speed_mps() const noexcept override { return 0.5; }
  Result read(TimeNs t, double) noexcept override {
    if (!active()) return Result::kInvalidState;
    status_.stamp_ns = t;
    status_.running = run_request_;
    status_.speed_setpoint_mps = run_request_ ? speed_request_mps_ : 0.0;
    status_.counts_per_metre = 10000.0;
    status_.encoder_counts = static_cast<std::int64_t>(travel_m * 10000.0);
    if (edge_due) {
      push_edge({t, true});
      edge_due = false;
    }
    return Result::kOk;
  }
  Result write(TimeNs t, double period_s) noexcept override {
    if (!active()) return Result::kInvalidState;
    drive_mps = drive_speed_mps(t);
    travel_m += drive_mps * period_s;
    return Result::kOk;
  }
  double drive_mps = 0, travel_m = 0;
  bool edge_due = false;
};

template <class D>
void bring_up(D& d) {
  ASSERT_EQ(d.configure(), Result::kOk);
  ASSERT_EQ(d.activate(), Result::kOk);
}

TEST(FaultyGripper, DoesNotAnswerInItsWindowAndAnswersAgainAfterIt) {
  EchoGripper g;
  bring_up(g);
  GripperFaults f;
  f.silent = {100 * kMs, 300 * kMs};
  FaultyGripper fg(g, f);
  ASSERT_TRUE(fg.active()) << "starts in the wrapped gripper's state";
  fg.command().activate = true;
  fg.command().position = 40;
  ASSERT_EQ(fg.write(50 * kMs, 1e-3), Result::kOk);
  ASSERT_EQ(fg.read(51 * kMs, 1e-3), Result::kOk);
  EXPECT_EQ(fg.status().position, 40);
  EXPECT_EQ(fg.status().stamp_ns, 51 * kMs);
  // silent: a request is lost, the status is the last reply, the device stays active
  fg.command().position = 200;
  EXPECT_EQ(fg.write(100 * kMs, 1e-3), Result::kFault);
  EXPECT_EQ(fg.read(101 * kMs, 1e-3), Result::kFault);
  EXPECT_EQ(fg.read(299 * kMs, 1e-3), Result::kFault);
  EXPECT_EQ(fg.status().position, 40);
  EXPECT_EQ(fg.status().stamp_ns, 51 * kMs);
  EXPECT_EQ(fg.state(), State::kActive);
  EXPECT_EQ(g.writes, 1);
  EXPECT_EQ(fg.counters().unanswered, 3u);
  // after it: the request goes through again
  ASSERT_EQ(fg.write(300 * kMs, 1e-3), Result::kOk);
  ASSERT_EQ(fg.read(301 * kMs, 1e-3), Result::kOk);
  EXPECT_EQ(fg.status().position, 200);
  EXPECT_FALSE(fg.status().fault);
}

TEST(FaultyGripper, AFaultCodeLatchesUntilResetAndFiresOnce) {
  EchoGripper g;
  bring_up(g);
  GripperFaults f;
  f.fault_at_ns = 200 * kMs;
  FaultyGripper fg(g, f);
  ASSERT_EQ(fg.read(199 * kMs, 1e-3), Result::kOk);
  EXPECT_EQ(fg.read(200 * kMs, 1e-3), Result::kFault);
  EXPECT_TRUE(fg.status().fault);
  EXPECT_EQ(fg.state(), State::kFault);
  EXPECT_NE(fg.fault_message().find("fault code"), std::string::npos);
  EXPECT_EQ(fg.write(201 * kMs, 1e-3), Result::kFault);
  EXPECT_EQ(fg.read(5000 * kMs, 1e-3), Result::kFault) << "latched";
  ASSERT_EQ(fg.reset_fault(), Result::kOk);
  EXPECT_FALSE(fg.status().fault);
  ASSERT_EQ(fg.activate(), Result::kOk);
  EXPECT_EQ(fg.read(5001 * kMs, 1e-3), Result::kOk) << "the fault fires once";
  EXPECT_EQ(fg.counters().resets, 1u);
  EXPECT_TRUE(fg.counters().fault_raised);
  EXPECT_EQ(g.state(), State::kActive) << "the wrapped gripper never faulted";
}

TEST(FaultyGripper, AReversedWindowIsRefused) {
  EchoGripper g;
  GripperFaults f;
  f.silent = {300 * kMs, 100 * kMs};
  EXPECT_THROW(FaultyGripper(g, f), Error);
}

TEST(FaultyConveyor, TheEncoderJumpsAndStaysOffAndEdgesPassThrough) {
  TestConveyor c;
  bring_up(c);
  ConveyorFaults f;
  f.glitch_at_ns = 500 * kMs;
  f.glitch_counts = -3000;
  FaultyConveyor fc(c, f);
  ASSERT_TRUE(fc.active());
  ASSERT_EQ(fc.set_speed(0.1), Result::kOk);
  fc.start();
  std::int64_t before = 0;
  for (TimeNs t = 0; t < 1000 * kMs; t += kMs) {
    ASSERT_EQ(fc.write(t, 1e-3), Result::kOk);
    if (t == 300 * kMs) c.edge_due = true;
    ASSERT_EQ(fc.read(t + kMs, 1e-3), Result::kOk);
    if (t + kMs == 499 * kMs) before = fc.status().encoder_counts;
    EXPECT_EQ(fc.status().encoder_counts,
              c.status().encoder_counts + (t + kMs >= 500 * kMs ? -3000 : 0));
  }
  EXPECT_NEAR(static_cast<double>(before), 0.499 * 0.1 * 10000.0, 2.0);
  EXPECT_EQ(fc.encoder_offset(), -3000);
  EXPECT_DOUBLE_EQ(fc.status().speed_setpoint_mps, 0.1);
  EXPECT_TRUE(fc.status().running);
  LightEdge e;
  ASSERT_TRUE(fc.pop_edge(e)) << "the light sensor's edge reaches the cell";
  EXPECT_EQ(e.stamp_ns, 301 * kMs);
  EXPECT_FALSE(c.pop_edge(e));
}

TEST(FaultyConveyor, TheBeltSpeedStepsWhileTheStatusKeepsTheSetPoint) {
  TestConveyor c;
  bring_up(c);
  ConveyorFaults f;
  f.step_at_ns = 200 * kMs;
  f.step_factor = 1.5;
  FaultyConveyor fc(c, f);
  ASSERT_EQ(fc.set_speed(0.1), Result::kOk);
  fc.start();
  ASSERT_EQ(fc.write(199 * kMs, 1e-3), Result::kOk);
  EXPECT_NEAR(c.drive_mps, 0.1, 1e-12);
  ASSERT_EQ(fc.write(200 * kMs, 1e-3), Result::kOk);
  EXPECT_NEAR(c.drive_mps, 0.15, 1e-12);
  ASSERT_EQ(fc.read(200 * kMs, 1e-3), Result::kOk);
  EXPECT_DOUBLE_EQ(fc.status().speed_setpoint_mps, 0.1);
  ASSERT_EQ(fc.set_speed(0.4), Result::kOk);  // 0.6 clamped to the belt's 0.5 m/s
  ASSERT_EQ(fc.write(300 * kMs, 1e-3), Result::kOk);
  EXPECT_NEAR(c.drive_mps, 0.5, 1e-12);
  fc.stop();
  ASSERT_EQ(fc.write(400 * kMs, 1e-3), Result::kOk);
  EXPECT_EQ(c.drive_mps, 0.0);
  ASSERT_EQ(fc.read(400 * kMs, 1e-3), Result::kOk);
  EXPECT_FALSE(fc.status().running);
  // a stall: factor 0
  ConveyorFaults stall;
  stall.step_at_ns = 0;
  stall.step_factor = 0.0;
  FaultyConveyor fs(c, stall);
  ASSERT_EQ(fs.set_speed(0.1), Result::kOk);
  fs.start();
  ASSERT_EQ(fs.write(kMs, 1e-3), Result::kOk);
  EXPECT_EQ(c.drive_mps, 0.0);
  ConveyorFaults bad;
  bad.step_factor = -1;
  EXPECT_THROW(FaultyConveyor(c, bad), Error);
}

TEST(FaultyJointGroup, TheLinkIsLostInItsWindowAndTheStateAndCommandsPassOtherwise) {
  FakeJointGroup j("arm", 7);
  bring_up(j);
  JointLinkFaults f;
  f.lost = {10 * kMs, 20 * kMs};
  FaultyJointGroup fj(j, f);
  ASSERT_TRUE(fj.active());
  ASSERT_EQ(fj.dof(), 7);
  EXPECT_TRUE(fj.supports(CommandMode::kTorque));
  fj.command().mode = CommandMode::kTorque;
  fj.command().torque.setConstant(1.0);
  std::uint64_t seq = 0;
  Eigen::VectorXd q_lost;
  for (TimeNs t = 0; t < 30 * kMs; t += kMs) {
    const bool lost = t >= 10 * kMs && t < 20 * kMs;
    EXPECT_EQ(fj.read(t, 1e-3), lost ? Result::kFault : Result::kOk) << t;
    EXPECT_EQ(fj.write(t, 1e-3), lost ? Result::kFault : Result::kOk) << t;
    if (!lost) {
      EXPECT_EQ(fj.state_measured().sequence, j.state_measured().sequence);
      EXPECT_EQ(fj.state_measured().position, j.state_measured().position);
      EXPECT_EQ(j.command().torque, fj.command().torque);
      seq = fj.state_measured().sequence;
    } else {
      EXPECT_EQ(fj.state_measured().sequence, seq) << "the last state received stays";
    }
    if (t == 9 * kMs) q_lost = fj.state_measured().position;
  }
  EXPECT_EQ(fj.unanswered(), 20u);
  EXPECT_EQ(fj.state(), State::kActive);
  EXPECT_GT((fj.state_measured().position - q_lost).norm(), 0.0) << "the arm moved on";
}

// the 1 kHz path: read() and write() of every decorator, in and out of their faults, allocate
// nothing (the fault message buffer was reserved at configure)
TEST(DeviceFaults, ReadAndWriteAllocateNothing) {
  EchoGripper g;
  bring_up(g);
  GripperFaults gf;
  gf.silent = {100 * kMs, 200 * kMs};
  gf.fault_at_ns = 300 * kMs;
  FaultyGripper fg(g, gf);
  TestConveyor c;
  bring_up(c);
  ConveyorFaults cf;
  cf.glitch_at_ns = 100 * kMs;
  cf.glitch_counts = 50;
  cf.step_at_ns = 200 * kMs;
  cf.step_factor = 1.3;
  FaultyConveyor fc(c, cf);
  ASSERT_EQ(fc.set_speed(0.1), Result::kOk);
  fc.start();
  FakeJointGroup j("arm", 7);
  bring_up(j);
  JointLinkFaults jf;
  jf.lost = {100 * kMs, 200 * kMs};
  FaultyJointGroup fj(j, jf);
  fj.command().mode = CommandMode::kTorque;
  int faults = 0;
  trackpick::test::AllocGuard guard;
  for (TimeNs t = 0; t < 400 * kMs; t += kMs) {
    faults += fg.read(t, 1e-3) != Result::kOk;
    faults += fg.write(t, 1e-3) != Result::kOk;
    faults += fc.write(t, 1e-3) != Result::kOk;
    faults += fc.read(t, 1e-3) != Result::kOk;
    faults += fj.read(t, 1e-3) != Result::kOk;
    faults += fj.write(t, 1e-3) != Result::kOk;
  }
  if (trackpick::test::alloc_guard_available()) {
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_GT(faults, 0) << "the faults were on the path measured";
  EXPECT_EQ(fg.state(), State::kFault);
}

}  // namespace
}  // namespace trackpick::hal
