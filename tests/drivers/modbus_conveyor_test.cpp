// Conveyor PLC over Modbus TCP: the register codec, and the driver against an emulated belt
// drive with encoder and light barrier served by pymodbus on loopback (peers/modbus_peer.py).
#include "trackpick/drivers/modbus_conveyor.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>
#include <vector>

#include "peer_process.hpp"
#include "support/alloc_guard.hpp"
#include "trackpick/common/clock.hpp"

namespace trackpick::drivers {
namespace {

using hal::Result;
using hal::State;

// ---------------------------------------------------------------- register codec (pure)

TEST(ConveyorRegisters, RequestWordsAreHighByteFirst) {
  std::array<std::uint8_t, conveyor::kRequestBytes> b{};
  conveyor::encode_request({true, false, 0x01F4}, b);  // run, 500 mm/s
  EXPECT_EQ(b, (std::array<std::uint8_t, 4>{0x00, 0x01, 0x01, 0xF4}));
  conveyor::encode_request({false, true, 0}, b);
  EXPECT_EQ(b, (std::array<std::uint8_t, 4>{0x00, 0x02, 0x00, 0x00}));
  conveyor::Request back;
  ASSERT_EQ(conveyor::parse_request(b, back), conveyor::ParseResult::kOk);
  EXPECT_FALSE(back.run);
  EXPECT_TRUE(back.fault_reset);
}

TEST(ConveyorRegisters, ReplyRoundTripsEveryField) {
  conveyor::Reply r;
  r.running = true;
  r.beam_blocked = true;
  r.speed_mmps = 123;
  r.encoder_counts = 0xDEADBEEF;
  r.edge_count = 65535;
  std::array<std::uint8_t, conveyor::kReplyBytes> b{};
  conveyor::encode_reply(r, b);
  EXPECT_EQ(b[0], 0x00);
  EXPECT_EQ(b[1], 0x05);  // running | beam blocked
  EXPECT_EQ(b[4], 0xDE);  // encoder high word first
  EXPECT_EQ(b[7], 0xEF);
  conveyor::Reply back;
  ASSERT_EQ(conveyor::parse_reply(b, back), conveyor::ParseResult::kOk);
  EXPECT_TRUE(back.running);
  EXPECT_FALSE(back.drive_fault);
  EXPECT_TRUE(back.beam_blocked);
  EXPECT_EQ(back.speed_mmps, 123);
  EXPECT_EQ(back.encoder_counts, 0xDEADBEEFu);
  EXPECT_EQ(back.edge_count, 65535);
}

TEST(ConveyorRegisters, RejectsMalformedReplies) {
  conveyor::Reply r;
  r.speed_mmps = 77;  // sentinel
  std::array<std::uint8_t, 12> b{};
  EXPECT_EQ(conveyor::parse_reply(std::span(b.data(), 8), r), conveyor::ParseResult::kWrongLength);
  EXPECT_EQ(conveyor::parse_reply(b, r), conveyor::ParseResult::kWrongLength);
  b[0] = 0x80;  // undefined status bit
  EXPECT_EQ(conveyor::parse_reply(std::span(b.data(), 10), r),
            conveyor::ParseResult::kReservedBitsSet);
  EXPECT_EQ(r.speed_mmps, 77);
  std::array<std::uint8_t, 4> q{0x00, 0x04, 0, 0};  // undefined control bit
  conveyor::Request req;
  EXPECT_EQ(conveyor::parse_request(q, req), conveyor::ParseResult::kReservedBitsSet);
}

TEST(ConveyorRegisters, CounterDeltaUnwrapsAndSpeedRegisterClamps) {
  EXPECT_EQ(conveyor::counter_delta(10, 25), 15);
  EXPECT_EQ(conveyor::counter_delta(0xFFFFFFF0u, 0x10u), 0x20);   // forward across the wrap
  EXPECT_EQ(conveyor::counter_delta(0x10u, 0xFFFFFFF0u), -0x20);  // backward across it
  EXPECT_EQ(conveyor::speed_register(0.2), 200);
  EXPECT_EQ(conveyor::speed_register(0.1004), 100);
  EXPECT_EQ(conveyor::speed_register(-1.0), 0);
  EXPECT_EQ(conveyor::speed_register(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(conveyor::speed_register(1e9), 65535);
}

// ---------------------------------------------------------------- driver against the peer

constexpr double kCountsPerMetre = 20000.0;

class ConveyorPeer : public ::testing::Test {
 protected:
  void start_peer(double pitch_m = 0.0, double length_m = 0.0) {
    peer_ = std::make_unique<test::PeerProcess>(std::vector<std::string>{
        test::peer_python(), test::peer_script("modbus_peer.py"), "conveyor", "--counts-per-metre",
        std::to_string(kCountsPerMetre), "--part-pitch-m", std::to_string(pitch_m),
        "--part-length-m", std::to_string(length_m)});
    ModbusConveyorConfig c;
    c.link.port = peer_->port();
    c.link.response_timeout_s = 1.0;  // generous: a loaded machine may hold the peer a while
    c.stale_after_s = 3.0;
    c.counts_per_metre = kCountsPerMetre;
    belt_ = std::make_unique<ModbusConveyor>("conveyor", c);
  }
  Result cycle() {
    const Result r = belt_->read(monotonic_ns(), 0.001);
    if (r != Result::kOk) return r;
    return belt_->write(monotonic_ns(), 0.001);
  }
  template <typename Pred>
  bool cycle_until(Pred done) {
    for (int i = 0; i < 10000; ++i) {
      if (cycle() != Result::kOk) return false;
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  bool cycle_until_fault() {
    for (int i = 0; i < 10000; ++i) {
      if (cycle() == Result::kFault) return belt_->state() == State::kFault;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  void activate_running(double speed_mps) {
    ASSERT_EQ(belt_->configure(), Result::kOk) << belt_->fault_message();
    ASSERT_EQ(belt_->activate(), Result::kOk) << belt_->fault_message();
    ASSERT_EQ(belt_->set_speed(speed_mps), Result::kOk);
    belt_->start();
    ASSERT_TRUE(cycle_until([&] { return belt_->device_reply().speed_mmps > 0; }))
        << belt_->fault_message();
  }
  std::unique_ptr<test::PeerProcess> peer_;
  std::unique_ptr<ModbusConveyor> belt_;
};

TEST_F(ConveyorPeer, RunsAtTheSetPointCountsTravelAndStops) {
  start_peer();
  activate_running(0.2);
  ASSERT_TRUE(cycle_until([&] { return belt_->device_reply().speed_mmps == 200; }));
  EXPECT_TRUE(belt_->status().running);
  EXPECT_DOUBLE_EQ(belt_->status().speed_setpoint_mps, 0.2);
  EXPECT_DOUBLE_EQ(belt_->status().counts_per_metre, kCountsPerMetre);
  // travel grows monotonically while running
  std::int64_t last = belt_->status().encoder_counts;
  ASSERT_TRUE(cycle_until([&] {
    EXPECT_GE(belt_->status().encoder_counts, last);
    last = belt_->status().encoder_counts;
    return last > 0.02 * kCountsPerMetre;
  }));
  belt_->stop();
  ASSERT_TRUE(cycle_until(
      [&] { return belt_->device_reply().speed_mmps == 0 && !belt_->status().running; }));
  const std::int64_t stopped_at = belt_->status().encoder_counts;
  for (int i = 0; i < 50; ++i) {  // a stopped belt does not travel
    ASSERT_EQ(cycle(), Result::kOk);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(belt_->status().encoder_counts, stopped_at);
  EXPECT_EQ(belt_->deactivate(), Result::kOk);
}

TEST_F(ConveyorPeer, LightBarrierEdgesAlternateInOrder) {
  start_peer(0.04, 0.015);  // a part every 40 mm, 15 mm long
  activate_running(0.4);
  std::vector<hal::LightEdge> edges;
  ASSERT_TRUE(cycle_until([&] {
    hal::LightEdge e;
    while (belt_->pop_edge(e)) edges.push_back(e);
    return edges.size() >= 6;
  })) << belt_->fault_message();
  EXPECT_TRUE(edges.front().blocked);  // the belt starts with the beam clear
  for (std::size_t i = 1; i < edges.size(); ++i) {
    EXPECT_NE(edges[i].blocked, edges[i - 1].blocked) << "edge " << i;
    EXPECT_GE(edges[i].stamp_ns, edges[i - 1].stamp_ns);
  }
  EXPECT_EQ(belt_->dropped_edges(), 0u);
}

TEST_F(ConveyorPeer, CyclicReadWriteAllocateNothing) {
  if (!test::alloc_guard_available()) GTEST_SKIP() << "allocation guard unavailable";
  start_peer(0.04, 0.015);
  activate_running(0.3);
  std::size_t allocations = 0;
  for (int i = 0; i < 200; ++i) {
    {
      test::AllocGuard guard;
      const Result r = cycle();
      hal::LightEdge e;
      while (belt_->pop_edge(e)) {
      }
      allocations += guard.count();
      ASSERT_EQ(r, Result::kOk);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(ConveyorPeer, TimeoutIsANamedFault) {
  start_peer();
  activate_running(0.1);
  peer_->send("stall");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(belt_->link_fault(), LinkFault::kTimeout);
  EXPECT_NE(belt_->fault_message().find("time-out"), std::string::npos) << belt_->fault_message();
  peer_->kill();
}

TEST_F(ConveyorPeer, DisconnectWhileRunningIsANamedFault) {
  start_peer();
  activate_running(0.2);
  peer_->send("exit");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(belt_->link_fault(), LinkFault::kDisconnected);
  EXPECT_NE(belt_->fault_message().find("disconnected"), std::string::npos)
      << belt_->fault_message();
  EXPECT_EQ(belt_->write(monotonic_ns(), 0.001), Result::kFault);
}

TEST_F(ConveyorPeer, MalformedReplyIsANamedFault) {
  start_peer();
  activate_running(0.1);
  peer_->send("malformed");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(belt_->link_fault(), LinkFault::kMalformedReply);
  EXPECT_NE(belt_->fault_message().find("malformed"), std::string::npos) << belt_->fault_message();
}

TEST_F(ConveyorPeer, DriveFaultIsNamedAndResetClearsIt) {
  start_peer();
  activate_running(0.1);
  peer_->send("fault");
  ASSERT_TRUE(cycle_until_fault());
  EXPECT_EQ(belt_->link_fault(), LinkFault::kNone);
  EXPECT_NE(belt_->fault_message().find("drive reports a fault"), std::string::npos)
      << belt_->fault_message();
  ASSERT_EQ(belt_->reset_fault(), Result::kOk) << belt_->fault_message();  // fault-reset bit
  EXPECT_FALSE(belt_->device_reply().drive_fault);
  ASSERT_EQ(belt_->activate(), Result::kOk);
  EXPECT_EQ(cycle(), Result::kOk);
}

}  // namespace
}  // namespace trackpick::drivers
