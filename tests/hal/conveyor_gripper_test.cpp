#include <gtest/gtest.h>

#include <cmath>

#include "trackpick/hal/conveyor.hpp"
#include "trackpick/hal/gripper.hpp"

namespace trackpick::hal {
namespace {

class QueueConveyor final : public Conveyor {
 public:
  QueueConveyor() : Conveyor("q") {}
  double max_speed_mps() const noexcept override { return 0.5; }
  Result read(TimeNs, double) noexcept override { return Result::kOk; }
  Result write(TimeNs, double) noexcept override { return Result::kOk; }
  void edge(TimeNs t, bool b) { push_edge({t, b}); }
  double request() const { return speed_request_mps_; }
};

TEST(Conveyor, SpeedOutsideTheRangeIsRefused) {
  QueueConveyor c;
  EXPECT_EQ(c.set_speed(0.3), Result::kOk);
  EXPECT_EQ(c.set_speed(0.6), Result::kInvalidValue);
  EXPECT_EQ(c.set_speed(-0.1), Result::kInvalidValue);
  EXPECT_EQ(c.set_speed(std::nan("")), Result::kInvalidValue);
  EXPECT_DOUBLE_EQ(c.request(), 0.3);
}

TEST(Conveyor, EdgeQueueIsFifoAndCountsOverflow) {
  QueueConveyor c;
  for (int i = 0; i < Conveyor::kEdgeCapacity + 5; ++i) c.edge(i, i % 2 == 0);
  EXPECT_EQ(c.dropped_edges(), 5u);
  LightEdge e;
  ASSERT_TRUE(c.pop_edge(e));
  EXPECT_EQ(e.stamp_ns, 5);  // the five oldest were dropped
  int n = 1;
  while (c.pop_edge(e)) ++n;
  EXPECT_EQ(n, Conveyor::kEdgeCapacity);
  EXPECT_EQ(e.stamp_ns, Conveyor::kEdgeCapacity + 4);
}

TEST(Gripper, RegisterConversionsFollowTable44) {
  EXPECT_DOUBLE_EQ(gripper_force_newton(0), 15.0);
  EXPECT_DOUBLE_EQ(gripper_force_newton(255), 60.0);
  EXPECT_DOUBLE_EQ(gripper_opening_m(0), 0.155);
  EXPECT_DOUBLE_EQ(gripper_opening_m(255), 0.0);
  for (int p = 0; p < 256; ++p)
    EXPECT_EQ(gripper_position_for_opening(gripper_opening_m(static_cast<std::uint8_t>(p))), p);
  EXPECT_EQ(gripper_position_for_opening(1.0), 0);
  EXPECT_EQ(gripper_position_for_opening(-1.0), 255);
  EXPECT_LT(gripper_speed_mps(0), gripper_speed_mps(255));
}

}  // namespace
}  // namespace trackpick::hal
