// The cell runtime, the skill run, the strategy registry and the tracking planners, without
// MuJoCo (fake_backend.hpp).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fake_backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/interceptor.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/cell/track_support.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
using trackpick::Pose;

namespace {

// waits `period` between ticks `n` times, recording when it was ticked
class Ticker final : public tc::CellTask {
 public:
  Ticker(tc::test::FakeBackend& b, double period, int n) : b_(b), period_(period), n_(n) {}
  std::vector<double> ticks;

 private:
  tc::Step step() override {
    ticks.push_back(b_.time_s());
    if (static_cast<int>(ticks.size()) > n_) return tc::Step::done();
    return tc::Step::wait(period_);
  }
  tc::test::FakeBackend& b_;
  double period_;
  int n_;
};

// never waits
class Spinner final : public tc::CellTask {
  tc::Step step() override { return tc::Step::next(); }
};

trackpick::control::JointVector initial_q() {
  const auto cell = trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"));
  return tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell).initial_q;
}

}  // namespace

TEST(CellRuntime, TimePassesOnlyInTheRuntimeAtTheTaskPeriods) {
  tc::test::FakeBackend b;
  const double t0 = b.time_s();
  Ticker t(b, 0.005, 10);
  tc::CellRuntime(b).run(t);
  ASSERT_EQ(t.ticks.size(), 11u);
  for (std::size_t i = 0; i < t.ticks.size(); ++i)
    EXPECT_NEAR(t.ticks[i], t0 + 0.005 * static_cast<double>(i), 1e-9);
  EXPECT_TRUE(t.finished());
}

TEST(CellRuntime, TicksSeveralTasksEachAtItsOwnPeriod) {
  tc::test::FakeBackend b;
  const double t0 = b.time_s();
  Ticker fast(b, 0.002, 10), slow(b, 0.005, 4);
  tc::CellRuntime(b).run({&fast, &slow});
  ASSERT_EQ(fast.ticks.size(), 11u);
  ASSERT_EQ(slow.ticks.size(), 5u);
  EXPECT_NEAR(fast.ticks.back() - t0, 0.020, 1e-9);
  EXPECT_NEAR(slow.ticks.back() - t0, 0.020, 1e-9);
  for (std::size_t i = 0; i < slow.ticks.size(); ++i)
    EXPECT_NEAR(slow.ticks[i] - t0, 0.005 * static_cast<double>(i), 1e-9);
}

TEST(CellRuntime, RefusesATaskThatNeverWaits) {
  tc::test::FakeBackend b;
  Spinner s;
  EXPECT_THROW(tc::CellRuntime(b).run(s), trackpick::Error);
}

TEST(SkillRun, RunsAJointMoveToItsEndAsTheBlockingRunDoes) {
  tc::test::FakeBackend a, b;
  const auto lim = trackpick::control::JointMotionLimits::from_model(a.model());
  trackpick::control::JointVector q = trackpick::control::JointVector(a.model().home.data());
  q[0] += 0.3;
  q[3] -= 0.2;
  trackpick::control::JointMove ma(lim), mb(lim);
  ASSERT_TRUE(ma.set_target(q));
  ASSERT_TRUE(mb.set_target(q));
  const auto status_blocking = a.run_skill(ma, 10.0);
  tc::SkillRun run;
  ASSERT_TRUE(run.start(b, mb, 10.0));
  int polls = 0;
  do {
    b.advance(tc::SkillRun::poll_period_s());
    ++polls;
  } while (!run.poll(b));
  EXPECT_EQ(status_blocking, trackpick::control::SkillStatus::done);
  EXPECT_EQ(run.status(), trackpick::control::SkillStatus::done);
  // polled every control cycle: it ends within a cycle of the move's planned duration
  EXPECT_NEAR(polls * 1e-3, mb.duration(), 0.05);
  EXPECT_LT((tc::measured_q(b.core().state()) - q).cwiseAbs().maxCoeff(), 2e-3);
}

TEST(SkillRun, ASkillThatOverrunsItsTimeOutIsStoppedAndTheArmLeftAtRest) {
  tc::test::FakeBackend b;
  const auto lim = trackpick::control::JointMotionLimits::from_model(b.model());
  trackpick::control::JointVector q = trackpick::control::JointVector(b.model().home.data());
  q[0] += 1.0;
  trackpick::control::JointMove mv(lim);
  ASSERT_TRUE(mv.set_target(q));
  tc::SkillRun run;
  ASSERT_TRUE(run.start(b, mv, 0.2));  // far shorter than the move
  do b.advance(tc::SkillRun::poll_period_s());
  while (!run.poll(b));
  EXPECT_EQ(run.status(), trackpick::control::SkillStatus::running);  // the time-out's status
  EXPECT_NE(b.core().core_state(), trackpick::control::CoreState::stopping);
  trackpick::control::ArmKinematics kin(b.model());
  EXPECT_LT(tc::measured_tool_state(b, kin).v.norm(), 0.01);
}

TEST(InterceptorRegistry, NamesTheStrategiesAndRefusesAnUnknownOne) {
  const auto names = tc::interceptor_names();
  ASSERT_EQ(names.size(), 2u);
  EXPECT_TRUE(tc::is_interceptor("thesis"));
  EXPECT_TRUE(tc::is_interceptor("rendezvous"));
  EXPECT_FALSE(tc::is_interceptor("teleport"));
  try {
    (void)tc::make_interceptor("teleport", {});
    FAIL() << "no error";
  } catch (const trackpick::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("teleport"), std::string::npos) << m;
    EXPECT_NE(m.find("thesis, rendezvous"), std::string::npos) << m;
  }
  for (const auto& n : names) {
    EXPECT_EQ(tc::make_interceptor(n, {})->name(), n);
    EXPECT_EQ(tc::interceptor_traits(n).name, n);
  }
  EXPECT_THROW((void)tc::interceptor_traits("teleport"), trackpick::Error);
  // only the rendezvous waits ahead of the part: v·lead + v²/2a (asked without building one)
  EXPECT_NEAR(tc::interceptor_traits("rendezvous").wait_lead_m(0.1, 0.2, 1.0), 0.025, 1e-12);
  EXPECT_EQ(tc::interceptor_traits("thesis").wait_lead_m(0.1, 0.2, 1.0), 0.0);
}

TEST(TrackPlanning, TheReachableWindowIsTheStretchWhereTheGraspStaysInTheArmsReach) {
  tc::test::FakeBackend b;
  trackpick::control::ArmKinematics kin(b.model());
  const auto q0 = initial_q();
  Pose G = kin.tool_at(q0);
  G.translation() = Eigen::Vector3d(0.0, 0.42, 0.33);
  // along +y the grasp goes away from the base: the exit comes before the 2 m allowed
  const Eigen::Vector3d dir = Eigen::Vector3d::UnitY();
  const tc::ReachWindow w =
      tc::reachable_window(kin, b.model(), G, dir, 0.0, 2.0, 0.01, 0.06, 0.06, q0);
  EXPECT_EQ(w.s_enter, 0.0);
  EXPECT_GT(w.s_exit, 0.0);
  EXPECT_LT(w.s_exit, 1.0);
  // the hover, grasp and lift poses at s, each IK seeded from the one before (from q0)
  auto reachable = [&](double s) {
    trackpick::control::JointVector seed = q0, q;
    for (double h : {0.06, 0.0, 0.06}) {
      if (!tc::solve_via_point(kin, b.model(),
                               tc::translated(G, s * dir + Eigen::Vector3d(0, 0, h)), seed, q))
        return false;
      seed = q;
    }
    return true;
  };
  EXPECT_TRUE(reachable(w.s_exit));
  // a start beyond the reach, moving away: no window
  const tc::ReachWindow none = tc::reachable_window(kin, b.model(), tc::translated(G, 1.5 * dir),
                                                    dir, 0.0, 2.0, 0.01, 0.06, 0.06, q0);
  EXPECT_LT(none.length_m(), 0.0);
  // the same stretch seen from beyond the reach, moving toward the base: the window begins
  // where the grasp comes into reach, not where the part is seen
  const Pose far = tc::translated(G, (w.s_exit + 0.2) * dir);
  const tc::ReachWindow back =
      tc::reachable_window(kin, b.model(), far, -dir, 0.0, 2.0, 0.01, 0.06, 0.06, q0);
  // (the first points are solved from q0, as the lambda does: the same answers)
  EXPECT_NEAR(back.s_enter, 0.2, 0.0150);
  EXPECT_GT(back.length_m(), 0.1);
  EXPECT_FALSE(reachable(w.s_exit + 0.2 - (back.s_enter - 0.01)));
  EXPECT_TRUE(reachable(w.s_exit + 0.2 - back.s_enter));
}

TEST(TrackPlanning, TheHoverChoiceKeepsTheTrackInsideTheJointLimits) {
  tc::test::FakeBackend b;
  trackpick::control::ArmKinematics kin(b.model());
  const auto q0 = initial_q();
  tc::HoverRequest r;
  r.G_meet = kin.tool_at(q0);
  r.G_meet.translation() = Eigen::Vector3d(-0.15, 0.42, 0.33);  // over the belt
  r.belt_dir = Eigen::Vector3d::UnitX();
  r.travel_m = 0.2;
  r.tool_speed_mps = 0.14;
  const tc::HoverChoice c = tc::choose_hover(kin, b.model(), r, q0);
  ASSERT_TRUE(c.found);
  EXPECT_GE(c.chain.reach_m, 0.2 - 1e-9);
  // the chosen configuration puts the tool at the hover pose
  const Pose T = kin.tool_at(c.chain.q);
  EXPECT_LT((T.translation() - (r.G_meet.translation() + Eigen::Vector3d(0, 0, 0.06))).norm(),
            1e-4);
  for (int i = 0; i < trackpick::control::kDof; ++i) {
    const auto& j = b.model().joints[static_cast<std::size_t>(i)];
    EXPECT_GT(c.chain.q[i], j.lower);
    EXPECT_LT(c.chain.q[i], j.upper);
  }
  // 1.5 m away nothing holds
  r.G_meet.translation() += Eigen::Vector3d(0, 1.5, 0);
  EXPECT_FALSE(tc::choose_hover(kin, b.model(), r, q0).found);
}
