// The operator's run control (run_control.hpp, pause_hold.hpp): the speed command's cap on the
// arm's transfers, measured on the fake backend's arm, and the pause's bookkeeping.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "fake_backend.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pause_hold.hpp"
#include "trackpick/cell/run_control.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/robot/model.hpp"

namespace tc = trackpick::cell;

namespace {

// the peak tool speed of a joint move from the arm's start to `q_target` (FK of the measured
// joints and their speeds, every control cycle)
double peak_tool_speed(tc::test::FakeBackend& b, const trackpick::control::JointVector& q_target) {
  trackpick::control::ArmKinematics kin(b.model());
  double peak = 0;
  b.on_cycle = [&](tc::test::FakeBackend& fb) {
    const auto& st = fb.core().state();
    trackpick::control::JointVector q = tc::measured_q(st), qd;
    for (int i = 0; i < trackpick::control::kDof; ++i) qd[i] = st.qd[static_cast<std::size_t>(i)];
    trackpick::Pose X;
    trackpick::control::Jacobian J;
    kin.tool_and_jacobian_at(q, X, J);
    peak = std::max(peak, (J.topRows<3>() * qd).norm());
  };
  const tc::MoveReport r = tc::move_joints(b, q_target, 1.0, 20.0);
  EXPECT_EQ(r.status, trackpick::control::SkillStatus::done) << r.error;
  b.on_cycle = nullptr;
  return peak;
}

}  // namespace

TEST(RunControl, TheSpeedCommandCapsTheTransfersFromTheNextMotion) {
  tc::test::FakeBackend b;
  const double arm = b.model().max_tool_speed;
  ASSERT_GT(arm, 0.3);
  const trackpick::control::JointVector q0 = tc::measured_q(b.core().state());
  trackpick::control::JointVector q1 = q0;
  q1[0] += 1.5;  // a long swing of the base joint: the tool reaches the arm's cap
  const double free_peak = peak_tool_speed(b, q1);
  EXPECT_GT(free_peak, 0.9 * arm);
  EXPECT_LT(free_peak, 1.05 * arm);
  tc::RunControl control;
  b.set_run_control(&control);
  ASSERT_TRUE(control.set_tool_speed(0.15));
  EXPECT_DOUBLE_EQ(b.tool_speed_limit(), 0.15);
  const double capped_peak = peak_tool_speed(b, q0);  // and back
  EXPECT_LT(capped_peak, 0.15 * 1.05);
  EXPECT_GT(capped_peak, 0.15 * 0.8);
  // above the arm's own: held to it; 0: the arm's own again; bad values change nothing
  ASSERT_TRUE(control.set_tool_speed(4.0));
  EXPECT_DOUBLE_EQ(b.tool_speed_limit(), arm);
  ASSERT_TRUE(control.set_tool_speed(0.0));
  EXPECT_DOUBLE_EQ(b.tool_speed_limit(), arm);
  ASSERT_TRUE(control.set_tool_speed(0.2));
  EXPECT_FALSE(control.set_tool_speed(-0.1));
  EXPECT_FALSE(control.set_tool_speed(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(control.set_tool_speed(std::numeric_limits<double>::infinity()));
  EXPECT_DOUBLE_EQ(b.tool_speed_limit(), 0.2);
}

// the one rule of the cell's and the line's speed commands: 0 (the arm's own) up to the arm's own
TEST(RunControl, ASpeedCommandIsTakenFromZeroUpToTheArmsOwnSpeed) {
  for (double v : {0.0, 0.05, 0.5}) EXPECT_EQ(tc::speed_refusal(v, 0.5), "") << v;
  EXPECT_NE(tc::speed_refusal(0.51, 0.5).find("out of 0..0.5 m/s"), std::string::npos);
  for (double v : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    SCOPED_TRACE(v);
    EXPECT_NE(tc::speed_refusal(v, 0.5).find("is not a tool speed"), std::string::npos);
    EXPECT_NE(tc::speed_refusal(v, 0.0), "");
  }
  EXPECT_EQ(tc::speed_refusal(3.0, 0.0), "");  // the arm's own not known: the cell holds the cap
}

TEST(PauseHold, CountsEachHoldOnceAndItsCellTime) {
  tc::RunControl control;
  tc::RunSummary s;
  tc::PauseHold hold;
  EXPECT_FALSE(hold.hold(nullptr, 0.0, s));
  EXPECT_FALSE(hold.hold(&control, 1.0, s));
  control.pause();
  EXPECT_FALSE(control.holding());  // not until the flow comes to its hold
  EXPECT_TRUE(hold.hold(&control, 2.0, s));
  EXPECT_TRUE(control.holding());
  EXPECT_TRUE(hold.hold(&control, 3.0, s));
  EXPECT_EQ(s.pauses, 1);
  EXPECT_DOUBLE_EQ(s.paused_s, 0.0);  // counted when it ends
  control.resume();
  EXPECT_FALSE(hold.hold(&control, 4.5, s));
  EXPECT_FALSE(control.holding());
  EXPECT_EQ(s.pauses, 1);
  EXPECT_DOUBLE_EQ(s.paused_s, 2.5);
  tc::RunControl held(true);  // begun paused; the run ends while it holds
  EXPECT_TRUE(hold.hold(&held, 10.0, s));
  EXPECT_TRUE(held.holding());
  hold.end(11.0, s);
  EXPECT_FALSE(held.holding());
  EXPECT_EQ(s.pauses, 2);
  EXPECT_DOUBLE_EQ(s.paused_s, 3.5);
  EXPECT_FALSE(hold.holding());
}
