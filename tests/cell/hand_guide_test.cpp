// Teaching by touching on the simulated arm (issue #5): a MuJoCo force at the tool moves the
// arm along the push in translation mode with the orientation held within 1 deg and the arm
// stops when released; a torque at the tool turns it in rotation mode with the position held.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim_test_cell.hpp"
#include "trackpick/cell/teach.hpp"
#include "trackpick/control/hand_guide.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

Pose measured_tool(const simcell::SimBackend& b) {
  return b.T_base_world() * b.world().T_world_tool();
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

struct Excursion {
  double max_rot = 0;  // largest orientation change from the start [rad]
  double max_pos = 0;  // largest position change from the start [m]
  double max_speed = 0;
};

// `ms` cycles, recording how far the measured tool strays from `T0`; fails on any fault
void run(simcell::SimBackend& b, int ms, const Pose& T0, Excursion& e) {
  Eigen::Vector3d last = measured_tool(b).translation();
  for (int i = 0; i < ms; ++i) {
    b.advance(0.001);
    const Pose T = measured_tool(b);
    e.max_rot = std::max(e.max_rot, angle_between(T.linear(), T0.linear()));
    e.max_pos = std::max(e.max_pos, (T.translation() - T0.translation()).norm());
    e.max_speed = std::max(e.max_speed, (T.translation() - last).norm() / 0.001);
    last = T.translation();
    ASSERT_EQ(b.core().faults(), 0u) << control::describe_safety_flags(b.core().faults());
  }
}

control::HandGuideConfig guide_config(simcell::SimBackend& b, control::GuideMode mode) {
  control::HandGuideConfig c = default_guide_config(b);
  c.mode = mode;
  return c;
}

TEST(CellHandGuide, TranslationFollowsThePushHoldsTheOrientationAndStopsOnRelease) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  control::HandGuide guide(guide_config(b, control::GuideMode::translation));
  ASSERT_TRUE(b.core().start(guide));
  b.advance(0.2);
  const Pose T0 = measured_tool(b);

  // untouched: the arm stays where it is
  Excursion idle;
  run(b, 300, T0, idle);
  EXPECT_LT(idle.max_pos, 0.5e-3);
  EXPECT_FALSE(guide.pushed());

  // a 30 N push, sideways and slightly up, for 0.6 s
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -1.0, 0.5).normalized();
  b.set_tool_wrench(30.0 * dir, Eigen::Vector3d::Zero());
  Excursion push;
  bool detected = false;
  for (int k = 0; k < 6; ++k) {
    run(b, 100, T0, push);
    detected = detected || guide.pushed();
  }
  EXPECT_TRUE(detected);
  const Pose T_release = measured_tool(b);
  b.disturbance()->release();

  // released: comes to rest and stays there
  Excursion after;
  run(b, 1000, T0, after);
  const Pose T_rest = measured_tool(b);
  Excursion rest;
  run(b, 500, T_rest, rest);

  const Eigen::Vector3d moved = T_rest.translation() - T0.translation();
  const double along = moved.dot(dir), across = (moved - along * dir).norm();
  std::printf(
      "translation push 30 N x 0.6 s: moved %.1f mm along the push, %.1f mm across (%.1f mm at "
      "release), "
      "peak tool speed %.3f m/s, orientation held within %.3f deg; after rest: %.3f mm drift in "
      "0.5 s\n",
      along * 1e3, across * 1e3, (T_release.translation() - T0.translation()).norm() * 1e3,
      std::max(push.max_speed, after.max_speed), std::max(push.max_rot, after.max_rot) / kDeg,
      rest.max_pos * 1e3);
  EXPECT_GT(along, 0.01);          // it moved along the push
  EXPECT_LT(across, 0.2 * along);  // and not much elsewhere
  EXPECT_LT(std::max(push.max_rot, after.max_rot), 1.0 * kDeg);
  EXPECT_LT(rest.max_pos, 0.2e-3);  // at rest after the release
  EXPECT_LT(rest.max_rot, 0.05 * kDeg);
  EXPECT_FALSE(guide.pushed());
  b.core().request_stop();
  b.advance(0.5);
  EXPECT_EQ(b.core().core_state(), control::CoreState::idle);
  EXPECT_EQ(b.collisions(), 0);
}

TEST(CellHandGuide, RotationFollowsTheTwistAndHoldsThePosition) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  control::HandGuide guide(guide_config(b, control::GuideMode::rotation));
  ASSERT_TRUE(b.core().start(guide));
  b.advance(0.2);
  const Pose T0 = measured_tool(b);

  // a 2.5 N m twist about the base z axis for 0.6 s
  b.set_tool_wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 2.5));
  Excursion push;
  bool detected = false;
  for (int k = 0; k < 6; ++k) {
    run(b, 100, T0, push);
    detected = detected || guide.pushed();
  }
  EXPECT_TRUE(detected);
  b.disturbance()->release();
  Excursion after;
  run(b, 1000, T0, after);
  const Pose T_rest = measured_tool(b);
  Excursion rest;
  run(b, 500, T_rest, rest);

  const Eigen::AngleAxisd turn(T_rest.linear() * T0.linear().transpose());
  const double pos_err = (T_rest.translation() - T0.translation()).norm();
  std::printf(
      "rotation twist 2.5 N m x 0.6 s: turned %.2f deg about (%.2f %.2f %.2f); position held "
      "within %.2f mm while "
      "pushed, %.3f mm at rest; after rest: %.4f deg drift in 0.5 s\n",
      turn.angle() / kDeg, turn.axis().x(), turn.axis().y(), turn.axis().z(),
      std::max(push.max_pos, after.max_pos) * 1e3, pos_err * 1e3, rest.max_rot / kDeg);
  EXPECT_GT(turn.angle(), 2.0 * kDeg);
  EXPECT_GT(turn.axis().z() * (turn.angle() > 0 ? 1 : -1), 0.9);  // about the twist's axis
  EXPECT_LT(pos_err, 1e-3);                                       // the position is held
  EXPECT_LT(rest.max_rot, 0.05 * kDeg);
  EXPECT_LT(rest.max_pos, 0.2e-3);
  EXPECT_EQ(b.collisions(), 0);
}

}  // namespace
}  // namespace trackpick::cell
