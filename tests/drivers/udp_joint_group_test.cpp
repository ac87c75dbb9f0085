// Arm streaming over UDP: the datagram codec, and the driver against an emulated robot
// controller on loopback (peers/arm_peer.py): position and velocity streaming, sequence
// numbers, the robot's watchdog stop, time-out, disconnect mid-motion, malformed datagrams,
// and an allocation-free cycle.
#include "trackpick/drivers/udp_joint_group.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>

#include "peer_process.hpp"
#include "support/alloc_guard.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/control/executive.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::drivers {
namespace {

using hal::CommandMode;
using hal::Result;
using hal::State;
namespace as = arm_stream;

// ---------------------------------------------------------------- datagram codec (pure)

as::State sample_state(int dof) {
  as::State s;
  s.dof = dof;
  s.flags = as::kFlagCommandsAccepted;
  s.supported_modes = as::mode_bit(as::StreamMode::kPosition);
  s.sequence = 0xFFFFFFFE;
  s.robot_time_ns = 1'234'567'890'123;
  for (int j = 0; j < dof; ++j) {
    const auto i = static_cast<std::size_t>(j);
    s.position[i] = 0.1 * j - 0.3;
    s.velocity[i] = -0.01 * j;
    s.torque[i] = 3.5 * j;
  }
  return s;
}

TEST(ArmStreamCodec, StateRoundTripsForSixAndSevenJoints) {
  for (int dof : {6, 7}) {
    const as::State s = sample_state(dof);
    std::array<std::uint8_t, as::kMaxStateBytes> buf{};
    const int n = as::encode_state(s, buf);
    ASSERT_EQ(n, as::state_bytes(dof));
    EXPECT_EQ(buf[0], 'T');  // magic reads "TPAS" on the wire
    EXPECT_EQ(buf[3], 'S');
    as::State back;
    ASSERT_EQ(as::parse_state(std::span(buf.data(), static_cast<std::size_t>(n)), back),
              as::ParseResult::kOk);
    EXPECT_EQ(back.dof, dof);
    EXPECT_EQ(back.sequence, s.sequence);
    EXPECT_EQ(back.robot_time_ns, s.robot_time_ns);
    EXPECT_EQ(back.flags, s.flags);
    EXPECT_EQ(back.supported_modes, s.supported_modes);
    EXPECT_EQ(back.position, s.position);
    EXPECT_EQ(back.velocity, s.velocity);
    EXPECT_EQ(back.torque, s.torque);
  }
}

TEST(ArmStreamCodec, CommandRoundTripsAndEchoesTheStateSequence) {
  as::Command c;
  c.dof = 6;
  c.mode = as::StreamMode::kVelocity;
  c.sequence = 42;
  c.state_sequence = 41;
  c.value[5] = -1.25;
  c.velocity_ff[2] = 0.5;
  std::array<std::uint8_t, as::kMaxCommandBytes> buf{};
  const int n = as::encode_command(c, buf);
  ASSERT_EQ(n, as::command_bytes(6));
  as::Command back;
  ASSERT_EQ(as::parse_command(std::span(buf.data(), static_cast<std::size_t>(n)), back),
            as::ParseResult::kOk);
  EXPECT_EQ(back.mode, as::StreamMode::kVelocity);
  EXPECT_EQ(back.sequence, 42u);
  EXPECT_EQ(back.state_sequence, 41u);
  EXPECT_EQ(back.value, c.value);
  EXPECT_EQ(back.velocity_ff, c.velocity_ff);
  buf[7] = 9;  // undefined mode
  EXPECT_EQ(as::parse_command(std::span(buf.data(), static_cast<std::size_t>(n)), back),
            as::ParseResult::kBadMode);
}

TEST(ArmStreamCodec, RejectsMalformedDatagramsByName) {
  const as::State s = sample_state(6);
  std::array<std::uint8_t, as::kMaxStateBytes + 8> buf{};
  const auto n = static_cast<std::size_t>(as::encode_state(s, buf));
  as::State out;
  out.sequence = 7;  // sentinel: untouched on error
  const auto parse = [&](std::size_t len) {
    return as::parse_state(std::span(buf.data(), len), out);
  };
  EXPECT_EQ(parse(10), as::ParseResult::kTooShort);
  EXPECT_EQ(parse(n - 1), as::ParseResult::kLengthMismatch);
  EXPECT_EQ(parse(n + 8), as::ParseResult::kLengthMismatch);
  auto b = buf;
  b[6] = 8;
  EXPECT_EQ(as::parse_state(std::span(b.data(), n), out), as::ParseResult::kBadDof);
  b = buf;
  b[4] = 2;
  EXPECT_EQ(as::parse_state(std::span(b.data(), n), out), as::ParseResult::kBadVersion);
  b = buf;
  b[3] = 'C';  // a command's magic: wrong direction
  EXPECT_EQ(as::parse_state(std::span(b.data(), n), out), as::ParseResult::kBadMagic);
  as::State bad = s;
  bad.velocity[2] = std::numeric_limits<double>::quiet_NaN();
  (void)as::encode_state(bad, buf);
  EXPECT_EQ(parse(n), as::ParseResult::kNotFinite);
  EXPECT_EQ(out.sequence, 7u);
  EXPECT_NE(std::string(as::describe(as::ParseResult::kLengthMismatch)).find("malformed"),
            std::string::npos);
}

TEST(ArmStreamCodec, SequenceComparisonWraps) {
  EXPECT_TRUE(as::newer(1, 0));
  EXPECT_TRUE(as::newer(0, 0xFFFFFFFF));
  EXPECT_FALSE(as::newer(5, 5));
  EXPECT_FALSE(as::newer(0xFFFFFFFF, 0));
}

// ---------------------------------------------------------------- driver against the peer

class ArmPeer : public ::testing::Test {
 protected:
  void start(int dof, int configured_dof = -1) {
    peer_ = std::make_unique<test::PeerProcess>(std::vector<std::string>{
        test::peer_python(), test::peer_script("arm_peer.py"), "--dof", std::to_string(dof),
        "--period-ms", "2", "--watchdog-ms", "300", "--decel", "5", "--vmax", "2"});
    UdpJointGroupConfig c;
    c.port = peer_->port();
    c.dof = configured_dof > 0 ? configured_dof : dof;
    c.watchdog_s = 1.0;  // generous: a loaded test machine must not trip it
    c.connect_timeout_s = 5.0;
    arm_ = std::make_unique<UdpJointGroup>("arm", c);
  }
  void activate() {
    ASSERT_EQ(arm_->configure(), Result::kOk) << arm_->fault_message();
    ASSERT_EQ(arm_->activate(), Result::kOk) << arm_->fault_message();
  }
  Result cycle(bool write = true) {
    const Result r = arm_->read(monotonic_ns(), 0.001);
    if (r != Result::kOk || !write) return r;
    return arm_->write(monotonic_ns(), 0.001);
  }
  template <typename Pred>
  bool cycle_until(Pred done, bool write = true) {
    for (int i = 0; i < 10000; ++i) {
      if (cycle(write) != Result::kOk) return false;
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  bool cycle_until_fault(bool write = true) {
    for (int i = 0; i < 10000; ++i) {
      if (cycle(write) == Result::kFault) return arm_->state() == State::kFault;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  // Stream joint 0 at `speed` rad/s in velocity mode until the arm moves at it.
  void move_joint0(double speed) {
    auto& c = arm_->command();
    c.mode = CommandMode::kVelocity;
    c.velocity.setZero();
    c.velocity[0] = speed;
    ASSERT_TRUE(cycle_until([&] {
      return std::abs(arm_->state_measured().velocity[0] - speed) < 1e-9;
    })) << arm_->fault_message();
  }
  std::unique_ptr<test::PeerProcess> peer_;
  std::unique_ptr<UdpJointGroup> arm_;
};

TEST_F(ArmPeer, SixJointArmFollowsPositionCommands) {
  start(6);
  activate();
  EXPECT_EQ(arm_->dof(), 6);
  EXPECT_TRUE(arm_->supports(CommandMode::kPosition));
  EXPECT_TRUE(arm_->supports(CommandMode::kVelocity));
  EXPECT_FALSE(arm_->supports(CommandMode::kTorque));
  auto& c = arm_->command();
  c.mode = CommandMode::kPosition;
  c.velocity.setZero();
  // a ramp to 0.3 rad on joint 3, in steps well inside the step limit
  const std::uint64_t seq0 = arm_->state_measured().sequence;
  ASSERT_TRUE(cycle_until([&] {
    c.position[3] = std::min(0.3, arm_->state_measured().position[3] + 0.01);
    return std::abs(arm_->state_measured().position[3] - 0.3) < 1e-9;
  })) << arm_->fault_message();
  EXPECT_NEAR(arm_->state_measured().position[0], 0.0, 1e-12);
  EXPECT_GT(arm_->state_measured().sequence, seq0);
  EXPECT_EQ(arm_->stale_states(), 0u);
  // a jump beyond the step limit is refused, nothing is sent
  c.position[1] = 1.0;
  EXPECT_EQ(arm_->write(monotonic_ns(), 0.001), Result::kInvalidValue);
  c.position[1] = 0.0;
  // torque is not offered by this robot
  c.mode = CommandMode::kTorque;
  EXPECT_EQ(arm_->write(monotonic_ns(), 0.001), Result::kInvalidValue);
  EXPECT_EQ(arm_->deactivate(), Result::kOk);
}

TEST_F(ArmPeer, SevenJointArmStreamsVelocityAndDropsOldDatagrams) {
  start(7);
  activate();
  move_joint0(0.5);
  const double q0 = arm_->state_measured().position[0];
  peer_->send("reorder");
  ASSERT_TRUE(cycle_until([&] { return arm_->stale_states() > 0; })) << arm_->fault_message();
  EXPECT_GT(arm_->state_measured().position[0], q0);  // kept moving forward
  EXPECT_EQ(arm_->state(), State::kActive);
}

TEST_F(ArmPeer, CyclicReadWriteAllocateNothing) {
  if (!test::alloc_guard_available()) GTEST_SKIP() << "allocation guard unavailable";
  start(7);
  activate();
  auto& c = arm_->command();
  c.mode = CommandMode::kPosition;
  c.velocity.setZero();
  std::size_t allocations = 0;
  for (int i = 0; i < 500; ++i) {
    {
      test::AllocGuard guard;
      c.position[2] = 0.05 * std::sin(0.01 * i);
      const Result r = cycle();
      allocations += guard.count();
      ASSERT_EQ(r, Result::kOk) << arm_->fault_message();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(allocations, 0u);
}

// the real-time cycle between two control periods: the emulated robot's own time goes on
class WallClockPlant final : public control::LockstepPlant {
 public:
  void advance(std::int64_t) noexcept override {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
};

// Acceptance 4 of the real-devices issue: the whole 1 kHz cycle of the control core (read, skill,
// OTG, joint control, safety, write) over the streaming driver in position mode, a JointMove from
// start to end, for the 6-joint UR5e and the 7-joint iCeiRA arm.
TEST_F(ArmPeer, TheControlCoreCycleInPositionModeAllocatesNothing) {
  if (!test::alloc_guard_available()) GTEST_SKIP() << "allocation guard unavailable";
  for (const std::string& file : {std::string("robot/ur5e.urdf"), robot::default_robot_path()}) {
    const robot::RobotModel model =
        robot::load_robot(file.rfind("robot/", 0) == 0 ? robot::data_path(file) : file);
    SCOPED_TRACE(model.name);
    start(model.dof());
    activate();
    control::HalJointIoConfig io_config;
    io_config.mode = CommandMode::kPosition;
    control::HalJointIo io(*arm_, io_config);
    const control::JointMotionLimits limits = control::JointMotionLimits::from_model(model);
    control::StopSkill stop(limits);
    // no cell obstacles: the emulated robot starts at q = 0
    control::ControlCore core(model, control::default_core_config(model), io, stop);
    control::ExecutiveConfig ec;
    ec.request_realtime = false;
    ec.lock_memory = false;
    control::Executive exec(core, nullptr, nullptr, ec);
    WallClockPlant plant;
    exec.run_lockstep(20, &plant);
    control::JointVector target = control::JointVector::Zero();
    target[0] = 0.15;
    target[2] = -0.1;
    control::JointMove move(limits);
    ASSERT_TRUE(move.set_target(target, 0.3));
    ASSERT_TRUE(core.start(move));
    std::size_t allocations = 0;
    for (int k = 0; k < 5000 && core.skills_finished() == 0; ++k) {
      test::AllocGuard guard;
      exec.run_lockstep(1, &plant);
      allocations += guard.count();
    }
    exec.run_lockstep(50, &plant);
    EXPECT_EQ(core.skills_finished(), 1u);
    EXPECT_EQ(core.faults(), 0u) << control::describe_safety_flags(core.faults());
    EXPECT_NEAR(arm_->state_measured().position[0], 0.15, 1e-3);
    EXPECT_NEAR(arm_->state_measured().position[2], -0.1, 1e-3);
    EXPECT_EQ(allocations, 0u);
    EXPECT_EQ(arm_->deactivate(), Result::kOk);
  }
}

TEST_F(ArmPeer, MissedCommandsStopTheArmUnderControl) {
  start(6);
  activate();
  move_joint0(1.0);
  // the controller misses its deadlines: reads go on, commands stop
  ASSERT_TRUE(cycle_until_fault(/*write=*/false));
  EXPECT_NE(arm_->fault_message().find("watchdog (commands missed)"), std::string::npos)
      << arm_->fault_message();
  // the robot stopped at its deceleration limit, from the speed it had
  const std::string stopped = peer_->wait_line("STOPPED", 10.0);
  ASSERT_FALSE(stopped.empty());
  double from = 0, peak = 0;
  ASSERT_EQ(std::sscanf(stopped.c_str(), "STOPPED from=%lf peak_decel=%lf", &from, &peak), 2);
  EXPECT_NEAR(from, 1.0, 1e-6);
  EXPECT_GT(peak, 0.0);
  EXPECT_LE(peak, 5.0 + 1e-6);
  // reset acknowledges the stop; the arm then follows again
  ASSERT_EQ(arm_->reset_fault(), Result::kOk) << arm_->fault_message();
  ASSERT_EQ(arm_->activate(), Result::kOk) << arm_->fault_message();
  EXPECT_EQ(arm_->robot_state().flags & as::kFlagWatchdogStop, 0);
  move_joint0(0.2);
}

TEST_F(ArmPeer, DisconnectDuringAMotionIsANamedFault) {
  start(6);
  activate();
  move_joint0(0.5);
  peer_->send("exit");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_NE(arm_->fault_message().find("disconnected"), std::string::npos) << arm_->fault_message();
  EXPECT_EQ(arm_->read(monotonic_ns(), 0.001), Result::kFault);
  EXPECT_EQ(arm_->write(monotonic_ns(), 0.001), Result::kFault);
}

TEST_F(ArmPeer, SilentRobotIsATimeout) {
  start(6);
  activate();
  move_joint0(0.5);
  peer_->send("stall");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_NE(arm_->fault_message().find("time-out"), std::string::npos) << arm_->fault_message();
  peer_->kill();
}

TEST_F(ArmPeer, MalformedStateIsANamedFault) {
  start(6);
  activate();
  peer_->send("malformed");
  arm_->command().mode = CommandMode::kPosition;
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_NE(arm_->fault_message().find("malformed datagram (length"), std::string::npos)
      << arm_->fault_message();
}

TEST_F(ArmPeer, JointCountMismatchFailsConfigure) {
  start(6, /*configured_dof=*/7);
  EXPECT_EQ(arm_->configure(), Result::kFault);
  EXPECT_NE(arm_->fault_message().find("joint count"), std::string::npos) << arm_->fault_message();
}

TEST_F(ArmPeer, NoRobotFailsConfigureNamed) {
  start(6);
  peer_->kill();
  EXPECT_EQ(arm_->configure(), Result::kFault);
  const std::string& m = arm_->fault_message();
  EXPECT_TRUE(m.find("disconnected") != std::string::npos ||
              m.find("time-out") != std::string::npos)
      << m;
}

}  // namespace
}  // namespace trackpick::drivers
