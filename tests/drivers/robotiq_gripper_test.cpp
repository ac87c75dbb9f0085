// Robotiq 3-finger gripper: the register codec, and the Modbus TCP driver against an emulated
// gripper served by pymodbus on loopback (peers/modbus_peer.py).
#include "trackpick/drivers/robotiq_gripper.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <memory>
#include <random>
#include <thread>

#include "peer_process.hpp"
#include "support/alloc_guard.hpp"
#include "support/seed.hpp"
#include "trackpick/common/clock.hpp"

namespace trackpick::drivers {
namespace {

using hal::Result;
using hal::State;

// ---------------------------------------------------------------- register codec (pure)

TEST(RobotiqRegisters, EncodesActionRequestBitsAndFingerBytes) {
  hal::GripperCommand c;
  c.activate = true;
  c.mode = hal::GripperMode::kPinch;
  c.go = true;
  c.position = 200;
  c.speed = 100;
  c.force = 50;
  std::array<std::uint8_t, robotiq::kRequestBytes> b{};
  b.fill(0xEE);
  robotiq::encode_request(c, b);
  EXPECT_EQ(b[0], 0x01 | (1 << 1) | 0x08);  // rACT, rMOD = pinch, rGTO
  EXPECT_EQ(b[1], 0);                       // no individual finger control
  EXPECT_EQ(b[3], 200);
  EXPECT_EQ(b[4], 100);
  EXPECT_EQ(b[5], 50);
  for (int i : {2, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15})
    EXPECT_EQ(b[static_cast<std::size_t>(i)], 0);

  hal::GripperCommand back;
  ASSERT_EQ(robotiq::parse_request(b, back), robotiq::ParseResult::kOk);
  EXPECT_TRUE(back.activate);
  EXPECT_TRUE(back.go);
  EXPECT_EQ(back.mode, hal::GripperMode::kPinch);
  EXPECT_EQ(back.position, 200);
  EXPECT_EQ(back.speed, 100);
  EXPECT_EQ(back.force, 50);
}

TEST(RobotiqRegisters, RegistersCarryTheLowerByteInTheHighHalf) {
  const std::array<std::uint16_t, 2> regs{0x0B00, 0x00C8};
  std::array<std::uint8_t, 4> bytes{};
  registers_to_bytes(regs, bytes);
  EXPECT_EQ(bytes, (std::array<std::uint8_t, 4>{0x0B, 0x00, 0x00, 0xC8}));
  std::array<std::uint16_t, 2> back{};
  bytes_to_registers(bytes, back);
  EXPECT_EQ(back, regs);
}

TEST(RobotiqRegisters, ParsesStatusFieldsAndTheHalView) {
  std::array<std::uint8_t, robotiq::kStatusBytes> b{};
  // gACT = 1, gMOD = wide (2), gGTO = 1, gIMC = 3 (ready), gSTA = 2 (all stopped on contact)
  b[0] = 0x01 | (2 << 1) | 0x08 | (3 << 4) | (2 << 6);
  b[1] = 0x2A;  // gDTA = gDTB = gDTC = 2 (contact while closing), gDTS = 0
  b[2] = 0x00;
  b[3] = 255, b[4] = 120, b[5] = 40;  // finger A: request echo, position, current
  b[6] = 255, b[7] = 121, b[8] = 41;
  b[9] = 255, b[10] = 122, b[11] = 42;
  b[12] = 0, b[13] = 137, b[14] = 0;  // scissor
  robotiq::Status s;
  ASSERT_EQ(robotiq::parse_status(b, s), robotiq::ParseResult::kOk);
  EXPECT_TRUE(s.activated);
  EXPECT_EQ(s.mode, hal::GripperMode::kWide);
  EXPECT_TRUE(s.go);
  EXPECT_EQ(s.init, robotiq::InitStatus::kReady);
  EXPECT_EQ(s.motion, robotiq::MotionStatus::kStoppedAll);
  EXPECT_EQ(s.fingers[1].object, robotiq::FingerStatus::kContactClosing);
  EXPECT_EQ(s.fingers[3].object, robotiq::FingerStatus::kMoving);
  EXPECT_EQ(s.fingers[2].position, 122);
  EXPECT_EQ(s.fingers[0].current, 40);

  const hal::GripperStatus h = robotiq::to_hal(s);
  EXPECT_TRUE(h.activated);
  EXPECT_FALSE(h.moving);
  EXPECT_TRUE(h.object_detected);
  EXPECT_FALSE(h.fault);
  EXPECT_EQ(h.position, 121);  // mean of A, B, C
  EXPECT_DOUBLE_EQ(h.opening_m, hal::gripper_opening_m(121));

  b[0] = static_cast<std::uint8_t>((b[0] & ~(3 << 1)) | (3 << 1));  // scissor mode
  ASSERT_EQ(robotiq::parse_status(b, s), robotiq::ParseResult::kOk);
  EXPECT_EQ(robotiq::to_hal(s).position, 137);  // the scissor axis
}

TEST(RobotiqRegisters, ActivationInProgressIsNotActivated) {
  std::array<std::uint8_t, robotiq::kStatusBytes> b{};
  b[0] = 0x01 | (1 << 4);  // gACT, gIMC = activation in progress
  robotiq::Status s;
  ASSERT_EQ(robotiq::parse_status(b, s), robotiq::ParseResult::kOk);
  EXPECT_FALSE(robotiq::to_hal(s).activated);
  b[0] = 0x01 | (2 << 4);  // mode change in progress (activation done)
  ASSERT_EQ(robotiq::parse_status(b, s), robotiq::ParseResult::kOk);
  EXPECT_TRUE(robotiq::to_hal(s).activated);
  EXPECT_TRUE(robotiq::to_hal(s).mode_changing);
}

TEST(RobotiqRegisters, RejectsMalformedStatus) {
  robotiq::Status s;
  s.fault_code = 0x42;  // sentinel: must stay untouched
  std::array<std::uint8_t, 17> b{};
  EXPECT_EQ(robotiq::parse_status(std::span(b.data(), 15), s), robotiq::ParseResult::kWrongLength);
  EXPECT_EQ(robotiq::parse_status(b, s), robotiq::ParseResult::kWrongLength);
  EXPECT_EQ(robotiq::parse_status({}, s), robotiq::ParseResult::kWrongLength);
  b[2] = 0x30;  // bits above gFLT
  EXPECT_EQ(robotiq::parse_status(std::span(b.data(), 16), s),
            robotiq::ParseResult::kReservedBitsSet);
  EXPECT_EQ(s.fault_code, 0x42);
  EXPECT_NE(std::string(robotiq::describe(robotiq::ParseResult::kWrongLength)).find("16 bytes"),
            std::string::npos);
}

// the gripper's side of the map (the plant server): every field survives encode -> parse
TEST(RobotiqRegisters, EncodedStatusParsesBackFieldForField) {
  std::mt19937 rng(static_cast<std::uint32_t>(trackpick::test::test_seed(24)));
  std::uniform_int_distribution<int> byte(0, 255), two_bits(0, 3), nibble(0, 15);
  for (int k = 0; k < 500; ++k) {
    robotiq::Status s;
    s.activated = byte(rng) % 2 == 1;
    s.mode = static_cast<hal::GripperMode>(two_bits(rng));
    s.go = byte(rng) % 2 == 1;
    s.init = static_cast<robotiq::InitStatus>(two_bits(rng));
    s.motion = static_cast<robotiq::MotionStatus>(two_bits(rng));
    s.fault_code = static_cast<std::uint8_t>(nibble(rng));
    for (auto& f : s.fingers) {
      f.object = static_cast<robotiq::FingerStatus>(two_bits(rng));
      f.position_request_echo = static_cast<std::uint8_t>(byte(rng));
      f.position = static_cast<std::uint8_t>(byte(rng));
      f.current = static_cast<std::uint8_t>(byte(rng));
    }
    std::array<std::uint8_t, robotiq::kStatusBytes> bytes{};
    robotiq::encode_status(s, bytes);
    robotiq::Status back;
    ASSERT_EQ(robotiq::parse_status(bytes, back), robotiq::ParseResult::kOk);
    EXPECT_EQ(back.activated, s.activated);
    EXPECT_EQ(back.mode, s.mode);
    EXPECT_EQ(back.go, s.go);
    EXPECT_EQ(back.init, s.init);
    EXPECT_EQ(back.motion, s.motion);
    EXPECT_EQ(back.fault_code, s.fault_code);
    for (std::size_t f = 0; f < 4; ++f) {
      EXPECT_EQ(back.fingers[f].object, s.fingers[f].object);
      EXPECT_EQ(back.fingers[f].position_request_echo, s.fingers[f].position_request_echo);
      EXPECT_EQ(back.fingers[f].position, s.fingers[f].position);
      EXPECT_EQ(back.fingers[f].current, s.fingers[f].current);
    }
  }
}

TEST(RobotiqRegisters, FaultCodesAreNamedAndBlockingFromTen) {
  EXPECT_FALSE(robotiq::fault_is_blocking(0x00));
  EXPECT_FALSE(robotiq::fault_is_blocking(0x05));
  EXPECT_FALSE(robotiq::fault_is_blocking(0x09));
  EXPECT_TRUE(robotiq::fault_is_blocking(0x0A));
  EXPECT_TRUE(robotiq::fault_is_blocking(0x0D));
  EXPECT_NE(std::string(robotiq::describe_fault(0x0D)).find("activation fault"), std::string::npos);
  EXPECT_NE(std::string(robotiq::describe_fault(0x03)).find("undocumented"), std::string::npos);
}

// ---------------------------------------------------------------- driver against the peer

class RobotiqPeer : public ::testing::Test {
 protected:
  void SetUp() override {
    peer_ = std::make_unique<test::PeerProcess>(std::vector<std::string>{
        test::peer_python(), test::peer_script("modbus_peer.py"), "gripper"});
    gripper_ = make(peer_->port());
  }
  static std::unique_ptr<RobotiqGripper> make(int port) {
    RobotiqGripperConfig c;
    c.link.port = port;
    // generous bounds: a loaded test machine may hold the peer for a while; faults still
    // arrive well inside the tests' waits
    c.link.response_timeout_s = 1.0;
    c.link.period_s = 0.005;
    c.stale_after_s = 3.0;
    return std::make_unique<RobotiqGripper>("gripper", c);
  }
  // One control cycle: read, then write the current command.
  Result cycle() {
    const Result r = gripper_->read(monotonic_ns(), 0.001);
    if (r != Result::kOk) return r;
    return gripper_->write(monotonic_ns(), 0.001);
  }
  // Cycle at ~1 kHz until `done` holds or the device faults; false on the bound (10 s).
  template <typename Pred>
  bool cycle_until(Pred done) {
    for (int i = 0; i < 10000; ++i) {
      if (cycle() != Result::kOk) return false;
      if (done(gripper_->status())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  // Cycle until the device latches a fault; false on the bound.
  bool cycle_until_fault() {
    for (int i = 0; i < 10000; ++i) {
      if (cycle() == Result::kFault) return gripper_->state() == State::kFault;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  void activate() {
    ASSERT_EQ(gripper_->configure(), Result::kOk) << gripper_->fault_message();
    gripper_->command().activate = true;
    ASSERT_EQ(gripper_->activate(), Result::kOk);
    ASSERT_TRUE(cycle_until([](const hal::GripperStatus& s) { return s.activated; }))
        << gripper_->fault_message();
  }
  std::unique_ptr<test::PeerProcess> peer_;
  std::unique_ptr<RobotiqGripper> gripper_;
};

TEST_F(RobotiqPeer, ActivatesClosesOnAnObjectAndOpens) {
  activate();
  EXPECT_EQ(gripper_->device_status().init, robotiq::InitStatus::kReady);
  peer_->send("object 120");
  auto& c = gripper_->command();
  c.position = 255;
  c.speed = 255;
  c.go = true;
  ASSERT_TRUE(cycle_until([](const hal::GripperStatus& s) { return s.object_detected; }))
      << gripper_->fault_message();
  EXPECT_NEAR(gripper_->status().position, 120, 2);
  EXPECT_EQ(gripper_->device_status().fingers[0].object, robotiq::FingerStatus::kContactClosing);
  EXPECT_EQ(gripper_->device_status().fingers[0].position_request_echo, 255);

  c.position = 0;
  ASSERT_TRUE(cycle_until([](const hal::GripperStatus& s) {
    return !s.moving && !s.object_detected && s.position == 0;
  }));
  EXPECT_EQ(gripper_->device_status().motion, robotiq::MotionStatus::kReachedRequest);
  EXPECT_DOUBLE_EQ(gripper_->status().opening_m, hal::kGripperMaxWidthM);
  EXPECT_EQ(gripper_->deactivate(), Result::kOk);
  EXPECT_EQ(gripper_->state(), State::kInactive);
}

TEST_F(RobotiqPeer, ModeChangeIsReportedThenCompletes) {
  activate();
  gripper_->command().mode = hal::GripperMode::kScissor;
  ASSERT_TRUE(cycle_until([](const hal::GripperStatus& s) {
    return s.mode == hal::GripperMode::kScissor && !s.mode_changing;
  }));
  EXPECT_TRUE(gripper_->status().activated);
}

TEST_F(RobotiqPeer, CyclicReadWriteAllocateNothing) {
  if (!test::alloc_guard_available()) GTEST_SKIP() << "allocation guard unavailable";
  activate();
  gripper_->command().go = true;
  gripper_->command().position = 200;
  std::size_t allocations = 0;
  for (int i = 0; i < 200; ++i) {
    {
      test::AllocGuard guard;
      const Result r = cycle();
      allocations += guard.count();
      ASSERT_EQ(r, Result::kOk);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(RobotiqPeer, TimeoutIsANamedFault) {
  activate();
  peer_->send("stall");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(gripper_->link_fault(), LinkFault::kTimeout);
  EXPECT_NE(gripper_->fault_message().find("time-out"), std::string::npos)
      << gripper_->fault_message();
  EXPECT_TRUE(gripper_->status().fault);
  peer_->kill();
}

TEST_F(RobotiqPeer, DisconnectDuringAMotionIsANamedFault) {
  activate();
  auto& c = gripper_->command();
  c.position = 255;
  c.speed = 0;  // slowest: the fingers are still moving when the link goes
  c.go = true;
  ASSERT_TRUE(cycle_until([](const hal::GripperStatus& s) { return s.moving && s.position > 5; }));
  peer_->send("exit");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(gripper_->link_fault(), LinkFault::kDisconnected);
  EXPECT_NE(gripper_->fault_message().find("disconnected"), std::string::npos)
      << gripper_->fault_message();
  // latched: further cycles keep reporting the fault, nothing blocks
  EXPECT_EQ(gripper_->read(monotonic_ns(), 0.001), Result::kFault);
  EXPECT_EQ(gripper_->write(monotonic_ns(), 0.001), Result::kFault);
  // the gripper is gone (its process ended, its listening socket closed with it): a reset cannot
  // reconnect and says so
  ASSERT_TRUE(peer_->wait_exit(5.0));
  EXPECT_EQ(gripper_->reset_fault(), Result::kFault);
  EXPECT_NE(gripper_->fault_message().find("cannot connect"), std::string::npos)
      << gripper_->fault_message();
}

TEST_F(RobotiqPeer, MalformedReplyIsANamedFault) {
  activate();
  peer_->send("malformed");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(gripper_->link_fault(), LinkFault::kMalformedReply);
  EXPECT_NE(gripper_->fault_message().find("malformed"), std::string::npos)
      << gripper_->fault_message();
}

TEST_F(RobotiqPeer, GripperFaultCodeIsNamed) {
  activate();
  peer_->send("fault 0x0D");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(gripper_->link_fault(), LinkFault::kNone);
  EXPECT_EQ(gripper_->device_status().fault_code, 0x0D);
  EXPECT_NE(gripper_->fault_message().find("activation fault"), std::string::npos)
      << gripper_->fault_message();
}

TEST_F(RobotiqPeer, ResetFaultReconnectsOnceTheGripperFaultIsGone) {
  activate();
  peer_->send("fault 0x0F");
  ASSERT_TRUE(cycle_until_fault());
  // the gripper still reports the code: the reset reconnects, sees it, and stays in fault
  EXPECT_EQ(gripper_->reset_fault(), Result::kFault);
  EXPECT_NE(gripper_->fault_message().find("0x0F"), std::string::npos);
  // cleared on the gripper: the reset succeeds and the gripper activates again
  peer_->send("fault 0");
  Result r = Result::kFault;
  for (int i = 0; i < 100 && r != Result::kOk; ++i) {  // the peer takes the command on its tick
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    r = gripper_->reset_fault();
  }
  ASSERT_EQ(r, Result::kOk) << gripper_->fault_message();
  EXPECT_EQ(gripper_->state(), State::kInactive);
  EXPECT_TRUE(gripper_->fault_message().empty());
  ASSERT_EQ(gripper_->activate(), Result::kOk);
  EXPECT_TRUE(cycle_until([](const hal::GripperStatus& s) { return s.activated; }));
}

TEST_F(RobotiqPeer, ConfigureWithoutAGripperFailsNamed) {
  const int port = peer_->port();
  peer_->kill();  // nothing listens there any more
  auto g = make(port);
  EXPECT_EQ(g->configure(), Result::kFault);
  EXPECT_EQ(g->state(), State::kFault);
  EXPECT_NE(g->fault_message().find("cannot connect"), std::string::npos) << g->fault_message();
}

}  // namespace
}  // namespace trackpick::drivers
