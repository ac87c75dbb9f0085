// Closed-loop tests of the control core on an in-test rigid-body arm (tests/control/rigid_arm.hpp):
// skills, limits, the controlled stop on every safety violation, logging, allocation freedom.
#include "trackpick/control/control_core.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <random>
#include <thread>
#include <vector>

#include "rigid_arm.hpp"
#include "support/alloc_guard.hpp"
#include "support/scratch.hpp"
#include "support/seed.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/hand_guide.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/hal/fake_joint_group.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::control;
using tc::JointVector;
using trackpick::Pose;

namespace {

constexpr double kDeg = M_PI / 180;

tc::ExecutiveConfig lockstep_config() {
  tc::ExecutiveConfig c;
  c.request_realtime = false;
  c.lock_memory = false;
  return c;
}

std::string safety_yaml() { return trackpick::robot::data_path("control/safety.yaml"); }

// one arm, core, passive skills and executive in lockstep
struct Rig {
  explicit Rig(std::function<void(tc::ControlCoreConfig&)> tweak = {}, tc::Logger* logger = nullptr,
               const std::string& robot_file = trackpick::robot::default_robot_path())
      : model(trackpick::robot::load_robot(robot_file)),
        cfg(make_config(model, tweak)),
        arm(model),
        limits(tc::JointMotionLimits::from_model(model)),
        stop(limits),
        core(model, cfg, arm, stop, logger),
        passive(model, core),
        exec(core, &passive, logger, lockstep_config()) {}

  static tc::ControlCoreConfig make_config(
      const trackpick::robot::RobotModel& m,
      const std::function<void(tc::ControlCoreConfig&)>& tweak) {
    auto c = tc::load_core_config(m, safety_yaml());
    if (tweak) tweak(c);
    return c;
  }

  // run cycle by cycle, calling `probe` after each; stops early when `until` returns true
  int run(double seconds, const std::function<void(const tc::RobotState&)>& probe = {},
          const std::function<bool()>& until = {}) {
    const int n = static_cast<int>(seconds * 1000);
    for (int k = 0; k < n; ++k) {
      exec.run_lockstep(1, &arm);
      if (probe) probe(core.state());
      if (until && until()) return k + 1;
    }
    return n;
  }
  // run until the skill count passes `finished` (or timeout): true if it did
  bool run_until_finished(std::uint64_t finished, double timeout_s,
                          const std::function<void(const tc::RobotState&)>& probe = {}) {
    const int k = run(timeout_s, probe, [&] { return core.skills_finished() > finished; });
    return k < static_cast<int>(timeout_s * 1000) || core.skills_finished() > finished;
  }
  Pose tool_at(const JointVector& q) { return core.rt_kinematics().tool_at(q); }

  trackpick::robot::RobotModel model;
  tc::ControlCoreConfig cfg;
  tc::test::RigidArm arm;
  tc::JointMotionLimits limits;
  tc::StopSkill stop;
  tc::ControlCore core;
  tc::PassiveSkills passive;
  tc::Executive exec;
};

JointVector home_of(const Rig& r) {
  JointVector q = JointVector::Zero();
  for (int i = 0; i < r.model.dof(); ++i) q[i] = r.model.home[i];
  return q;
}

JointVector vec(const double* a) {
  JointVector v;
  for (int i = 0; i < tc::kDof; ++i) v[i] = a[i];
  return v;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

}  // namespace

TEST(ControlCore, HoldsHomeAgainstGravity) {
  Rig rig;
  const JointVector home = home_of(rig);
  rig.run(2.0);
  EXPECT_LT((rig.arm.q() - home).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::idle);
  EXPECT_GT(rig.passive.checks(), 1000u);
  EXPECT_GT(rig.passive.min_clearance(), 0.01);
}

TEST(ControlCore, JointMoveReachesTargetWithinLimits) {
  Rig rig;
  const JointVector home = home_of(rig);
  JointVector target = home;
  target << 0.6, 0.5, -0.4, 1.2, 0.5, -0.3, 0.8;
  tc::JointMove move(rig.limits);
  ASSERT_TRUE(move.set_target(target));
  rig.run(0.05);
  ASSERT_TRUE(rig.core.start(move));
  double peak_ratio_v = 0, peak_ratio_a = 0, peak_ratio_j = 0, peak_fe = 0;
  JointVector prev_qdd = JointVector::Zero();
  ASSERT_TRUE(rig.run_until_finished(0, 20.0, [&](const tc::RobotState& s) {
    for (int i = 0; i < tc::kDof; ++i) {
      peak_ratio_v = std::max(peak_ratio_v, std::abs(s.qd_ref[i]) / rig.limits.v_max[i]);
      peak_ratio_a = std::max(peak_ratio_a, std::abs(s.qdd_ref[i]) / rig.limits.a_max[i]);
      peak_ratio_j =
          std::max(peak_ratio_j, std::abs(s.qdd_ref[i] - prev_qdd[i]) / 1e-3 / rig.limits.j_max[i]);
      peak_fe = std::max(peak_fe, s.following_error[i]);
      prev_qdd[i] = s.qdd_ref[i];
    }
  }));
  rig.run(0.3);  // settle
  const Pose T_goal = rig.tool_at(target), T = rig.tool_at(rig.arm.q());
  EXPECT_LT((T.translation() - T_goal.translation()).norm(), 1e-3);
  EXPECT_LT(angle_between(T.linear(), T_goal.linear()), 0.1 * kDeg);
  EXPECT_LE(peak_ratio_v, 1.0 + 1e-9);
  EXPECT_LE(peak_ratio_a, 1.0 + 1e-9);
  EXPECT_LE(peak_ratio_j, 1.0 + 1e-6);  // finite difference of the sampled acceleration
  EXPECT_LT(peak_fe, 0.5 * kDeg) << "peak following error " << peak_fe / kDeg << " deg";
  for (int i = 0; i < tc::kDof; ++i)
    EXPECT_LE(rig.arm.max_abs_tau_[i], rig.cfg.controller.torque_limit[i] + 1e-9);
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
  EXPECT_GT(move.duration(), 0.5);
}

TEST(ControlCore, CartesianMoveIsAStraightLineWithinTheSpeedLimit) {
  Rig rig;
  rig.run(0.05);
  const Pose T0 = rig.tool_at(rig.arm.q());
  Pose goal = T0;
  goal.translation() += Eigen::Vector3d(-0.15, -0.20, 0.15);
  goal.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * T0.linear());
  tc::CartesianMove move(rig.limits);
  ASSERT_TRUE(move.set_target(goal));
  ASSERT_TRUE(rig.core.start(move));
  const Eigen::Vector3d a = T0.translation(), d = (goal.translation() - a).normalized();
  double max_dev = 0, max_speed = 0;
  Eigen::Vector3d prev = a;
  ASSERT_TRUE(rig.run_until_finished(0, 10.0, [&](const tc::RobotState& s) {
    const Eigen::Vector3d p(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
    const Eigen::Vector3d off = (p - a) - (p - a).dot(d) * d;
    max_dev = std::max(max_dev, off.norm());
    max_speed = std::max(max_speed, (p - prev).norm() / 1e-3);
    prev = p;
  }));
  rig.run(0.3);
  const Pose T = rig.tool_at(rig.arm.q());
  EXPECT_LT((T.translation() - goal.translation()).norm(), 1e-3);
  EXPECT_LT(angle_between(T.linear(), goal.linear()), 0.1 * kDeg);
  EXPECT_LT(max_dev, 1e-3) << "deviation from the line " << max_dev * 1e3 << " mm";
  EXPECT_LT(max_speed, 0.5 * 1.02) << "measured tool speed " << max_speed;
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
}

// A target reversing at 0.3 m/s in front of the arm (0.1 m above home, 0.3 m towards the base and
// back every second): where the joints cannot take the tool's speed any more, TrackTarget brakes
// at the tool's a_max. With a limit just under the speed the OTG stayed in its brake-to-the-limit
// prefix, the tool slowed only as fast as the joints' budget shrank and overshot the reversal by
// 0.1-0.3 m, into the elbow singularity (a joint-4 velocity fault within 3 s); braking at a_max
// from ~0.37 m/s takes ~70 mm plus the jerk ramp.
TEST(ControlCore, TrackTargetBrakesForAReversingTargetWhereTheJointsRunOutOfSpeed) {
  Rig rig;
  rig.run(0.05);
  const Pose S0 = rig.tool_at(rig.arm.q());
  tc::TrackTarget track(rig.limits);
  ASSERT_TRUE(rig.core.start(track));
  double past = 0;  // furthest the tool went beyond the target's span along x [m]
  int k = 0;
  rig.run(6.0, [&](const tc::RobotState& s) {
    if (k % 33 == 0)
      track.post_target(tc::test::reversing_target(
          S0, k, static_cast<std::int64_t>(rig.exec.cycles()) * tc::kPeriodNs));
    const double x = s.tool_position[0] - S0.translation().x();
    past = std::max({past, x, -0.3 - x});
    ++k;
  });
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
  EXPECT_LT(past, 0.08) << "overshoot past the target's span " << past * 1e3 << " mm";
}

namespace {

struct CapRun {
  double peak = 0;        // commanded tool speed, FK of the joint reference per cycle [m/s]
  double skill_peak = 0;  // TrackTarget's own figure [m/s]
  double lag_end = 0;     // |target - commanded tool| at the end [m]
  std::uint64_t faults = 0;
};

// TrackTarget capped at `cap` from rest at the start pose S0: a target at S0 + offset moving at v,
// posted at 30 Hz, which steps by `step` at t_step (a descent starting while the tool still
// takes up the target's speed), run for `seconds`
CapRun capped_track(double cap, const Eigen::Vector3d& offset, const Eigen::Vector3d& v,
                    const Eigen::Vector3d& step, double t_step, double seconds) {
  Rig rig;
  rig.run(0.05);
  const Pose S0 = rig.tool_at(rig.arm.q());
  tc::ToolMotionLimits lim;
  lim.v_max = cap;
  tc::TrackTarget track(rig.limits, lim);
  CapRun out;
  if (!rig.core.start(track)) return out;
  const Eigen::Vector3d p0 = S0.translation() + offset,
                        rv = trackpick::rotation_vector(S0.linear());
  auto target_at = [&](double t) {
    return Eigen::Vector3d(p0 + v * t + (t >= t_step ? step : Eigen::Vector3d::Zero()));
  };
  Eigen::Vector3d x_prev = S0.translation();
  int k = 0;
  rig.run(seconds, [&](const tc::RobotState& s) {
    const double t = 1e-3 * k;
    if (k % 33 == 0) {
      tc::TrackTargetMsg m;
      m.stamp_ns = static_cast<std::int64_t>(rig.exec.cycles()) * tc::kPeriodNs;
      const Eigen::Vector3d p = target_at(t);
      for (int i = 0; i < 3; ++i) {
        m.position[i] = p[i];
        m.rotvec[i] = rv[i];
        m.velocity[i] = v[i];
      }
      track.post_target(m);
    }
    const Eigen::Vector3d x = rig.tool_at(vec(s.q_ref)).translation();
    if (k > 0)
      out.peak =
          std::max(out.peak, (x - x_prev).norm() / (1e-9 * static_cast<double>(tc::kPeriodNs)));
    x_prev = x;
    out.lag_end = (target_at(t) - x).norm();
    ++k;
  });
  out.skill_peak = track.peak_speed();
  out.faults = rig.core.faults();
  return out;
}

}  // namespace

// The velocity-ratio cap of the tracking cells (TrackingCellConfig::velocity_ratio) is
// TrackTarget's tool speed limit, and it holds in norm. Two targets the tool joins from rest: one
// moving diagonally (-x and +y at 0.05 m/s each, 0.14 m away) under a 0.1 m/s cap, one moving at
// 0.05 m/s along -x under 0.07 m/s (ratio 1.4, the eye-in-hand acceptance setting); each steps
// down (the descent) while the tool still takes up its speed, so the per-axis shares of the speed
// change while an axis accelerates. Before the reserve for the accelerating axes (v + a|a|/2j)
// the commanded speed went 3 % over the cap in both (5 % in the cell). The tool ends on the target.
TEST(ControlCore, TrackTargetKeepsTheToolSpeedNormWithinItsCap) {
  struct Case {
    const char* name;
    double cap;
    Eigen::Vector3d offset, v, step;
    double t_step;
  };
  const Case cases[] = {
      {"diagonal", 0.10, {0.0, -0.1, 0.1}, {-0.05, 0.05, 0.0}, {-0.03, 0.0, -0.08}, 0.10},
      {"belt, ratio 1.4", 0.07, {0.0, 0.0, 0.0}, {-0.05, 0.0, 0.0}, {0.0, 0.0, -0.06}, 0.09},
  };
  for (const Case& c : cases) {
    const CapRun r = capped_track(c.cap, c.offset, c.v, c.step, c.t_step, 3.5);
    std::printf(
        "[figure] %s, cap %.3f m/s: peak commanded tool speed %.5f m/s (the skill's figure %.5f), "
        "lag at the end %.3f mm\n",
        c.name, c.cap, r.peak, r.skill_peak, 1e3 * r.lag_end);
    EXPECT_EQ(r.faults, 0u) << c.name << ": " << tc::describe_safety_flags(r.faults);
    EXPECT_LE(r.peak, c.cap * 1.01) << c.name << ": commanded tool speed over the cap";
    EXPECT_LE(r.skill_peak, c.cap * 1.01) << c.name;
    EXPECT_LT(r.lag_end, 1e-3) << c.name << ": not on the target at the end";
  }
}

namespace {

// every reference of a JointMove run to the end from `from` (update() on its own, no core)
std::vector<tc::JointReference> run_out(tc::JointMove& m, const tc::SkillContext& ctx) {
  std::vector<tc::JointReference> refs;
  tc::SkillOutput out;
  for (int k = 0; k < 60'000; ++k) {
    const tc::SkillStatus st = m.update(ctx, out);
    refs.push_back(out.joint);
    if (st != tc::SkillStatus::running) break;
  }
  return refs;
}

}  // namespace

// Capping the joint velocities alone (acceleration and jerk kept) keeps the tool within the cap
// along the whole motion, ends on the target, and is quicker than slowing the motion in time;
// planned_path() is the motion the skill then runs.
TEST(JointMoveCap, VelocityOnlyCapKeepsTheToolWithinTheCapAndIsQuicker) {
  Rig rig;
  tc::ArmKinematics kin(rig.model), app_kin(rig.model);
  tc::JointReference from;
  from.q = home_of(rig);
  JointVector target;
  target << 0.6, 0.5, -0.4, 1.2, 0.5, -0.3, 0.8;
  constexpr double kCap = 0.5;
  tc::JointMove scaled(rig.limits), v_only(rig.limits);
  v_only.set_cap_mode(tc::JointMove::CapMode::velocity);
  tc::SkillContext ctx;
  ctx.last_ref = &from;
  ctx.kinematics = &kin;
  double duration[2] = {};
  int m = 0;
  for (tc::JointMove* mv : {&scaled, &v_only}) {
    ASSERT_TRUE(mv->set_target(target));
    mv->set_tool_speed_limit(kCap);
    EXPECT_EQ(mv->planned_path(), nullptr);
    mv->prepare(&from, app_kin);
    ASSERT_NE(mv->planned_path(), nullptr);
    ASSERT_TRUE(mv->start(ctx));
    EXPECT_TRUE(mv->cap_planned_ahead());
    const auto refs = run_out(*mv, ctx);
    double peak = 0;
    for (const tc::JointReference& r : refs) {
      Pose T;
      tc::Jacobian J;
      kin.tool_and_jacobian_at(r.q, T, J);
      peak = std::max(peak, (J.topRows<3>() * r.qd).norm());
    }
    EXPECT_LE(peak, kCap * 1.02) << "cap mode " << m;
    EXPECT_GT(peak, kCap * 0.8) << "the cap binds, cap mode " << m;
    EXPECT_LT((refs.back().q - target).cwiseAbs().maxCoeff(), 1e-9);
    // the skill runs the planned path: its duration and its end
    duration[m] = static_cast<double>(refs.size()) * 1e-3;
    EXPECT_NEAR(mv->planned_path()->duration(), duration[m], 2e-3) << "cap mode " << m;
    ++m;
  }
  EXPECT_LT(duration[1], 0.9 * duration[0]) << "capping the velocities alone is quicker";
}

// The tool-speed cap is planned by prepare() (application thread) and start() on the RT thread
// only takes it when it starts from the very reference it was planned from; otherwise start()
// plans it itself. Both give the same motion, within the cap.
TEST(JointMoveCap, PlannedAheadOnlyForItsOwnStartReferenceAndTheSameMotionEitherWay) {
  Rig rig;
  tc::ArmKinematics kin(rig.model), app_kin(rig.model);
  tc::JointReference from;
  from.q = home_of(rig);
  JointVector target;
  target << 0.6, 0.5, -0.4, 1.2, 0.5, -0.3, 0.8;
  constexpr double kCap = 0.5;
  tc::JointMove ahead(rig.limits), on_rt(rig.limits);
  for (tc::JointMove* m : {&ahead, &on_rt}) {
    ASSERT_TRUE(m->set_target(target));
    m->set_tool_speed_limit(kCap);
  }
  tc::SkillContext ctx;
  ctx.last_ref = &from;
  ctx.kinematics = &kin;
  ahead.prepare(&from, app_kin);
  ASSERT_TRUE(ahead.start(ctx));
  EXPECT_TRUE(ahead.cap_planned_ahead());
  ASSERT_TRUE(on_rt.start(ctx));
  EXPECT_FALSE(on_rt.cap_planned_ahead());
  EXPECT_LT(ahead.applied_speed_factor(), 0.9) << "the cap must bind for this motion";
  EXPECT_EQ(ahead.applied_speed_factor(), on_rt.applied_speed_factor());
  EXPECT_EQ(ahead.planned_peak_tool_speed(), on_rt.planned_peak_tool_speed());
  const auto a = run_out(ahead, ctx), b = run_out(on_rt, ctx);
  ASSERT_EQ(a.size(), b.size());
  double peak = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(a[k].q == b[k].q && a[k].qd == b[k].qd) << "cycle " << k;
    Pose T;
    tc::Jacobian J;
    kin.tool_and_jacobian_at(a[k].q, T, J);
    peak = std::max(peak, (J.topRows<3>() * a[k].qd).norm());
  }
  EXPECT_LE(peak, kCap * 1.02) << "tool speed along the capped motion";
  EXPECT_LT((a.back().q - target).cwiseAbs().maxCoeff(), 1e-9);

  // another start reference (the arm moved since prepare()): planned on the RT thread
  tc::JointReference moved = from;
  moved.q[0] += 1e-6;
  ahead.prepare(&from, app_kin);
  ctx.last_ref = &moved;
  ASSERT_TRUE(ahead.start(ctx));
  EXPECT_FALSE(ahead.cap_planned_ahead());
  // unknown start reference, or a new target or cap after prepare(): planned on the RT thread
  ctx.last_ref = &from;
  ahead.prepare(nullptr, app_kin);
  ASSERT_TRUE(ahead.start(ctx));
  EXPECT_FALSE(ahead.cap_planned_ahead());
  ahead.prepare(&from, app_kin);
  ASSERT_TRUE(ahead.set_target(home_of(rig)));
  ASSERT_TRUE(ahead.start(ctx));
  EXPECT_FALSE(ahead.cap_planned_ahead());
  ahead.prepare(&from, app_kin);
  ahead.set_tool_speed_limit(0.3);
  ASSERT_TRUE(ahead.start(ctx));
  EXPECT_FALSE(ahead.cap_planned_ahead());
}

// A capped JointMove that takes over a fast motion (the arm moving at the joint's full speed)
// brakes it within about the controlled stop's distance and gets back: the cap's time scaling
// (a x c^2, j x c^3) applies to motions from rest only; with it, the OTG could not plan the
// braking (the skill failed on its first cycle).
TEST(JointMoveCap, APreemptingCappedMoveBrakesWithinTheStoppingDistance) {
  Rig rig;
  tc::ArmKinematics kin(rig.model);
  tc::JointReference rest;
  rest.q = home_of(rig);
  tc::SkillContext ctx;
  ctx.last_ref = &rest;
  ctx.kinematics = &kin;
  // joint 6 swinging up at full speed
  tc::JointMove swing(rig.limits);
  JointVector far = rest.q;
  far[5] = rig.limits.q_upper[5] - 0.2;
  ASSERT_TRUE(swing.set_target(far));
  ASSERT_TRUE(swing.start(ctx));
  tc::SkillOutput out;
  for (int k = 0; k < 400; ++k) (void)swing.update(ctx, out);
  const tc::JointReference moving = out.joint;
  ASSERT_GT(moving.qd[5], 0.5 * rig.limits.v_max[5]);
  // the controlled stop's overshoot from that state
  tc::StopSkill stop(rig.limits);
  ctx.last_ref = &moving;
  ASSERT_TRUE(stop.start(ctx));
  double stop_q = moving.q[5];
  for (int k = 0; k < 5000; ++k) {
    const tc::SkillStatus st = stop.update(ctx, out);
    stop_q = std::max(stop_q, out.joint.q[5]);
    if (st != tc::SkillStatus::running) break;
  }
  const double stop_dist = stop_q - moving.q[5];
  // a capped move back down, started from the moving reference
  tc::JointMove back(rig.limits);
  ASSERT_TRUE(back.set_target(rest.q));
  back.set_tool_speed_limit(0.2);
  ASSERT_TRUE(back.start(ctx));
  EXPECT_LT(back.applied_speed_factor(), 0.9) << "the cap must bind";
  double peak_q = moving.q[5];
  const auto refs = run_out(back, ctx);
  for (const auto& r : refs) peak_q = std::max(peak_q, r.q[5]);
  EXPECT_STREQ(back.error(), "");
  EXPECT_LT((refs.back().q - rest.q).cwiseAbs().maxCoeff(), 1e-9) << "did not get back";
  EXPECT_LE(peak_q - moving.q[5], 1.5 * stop_dist + 1e-3)
      << "overshoot " << (peak_q - moving.q[5]) / kDeg << " deg, controlled stop "
      << stop_dist / kDeg << " deg";
  EXPECT_LT(peak_q, rig.limits.q_upper[5]);
}

// Through the core: a capped JointMove started while the core holds (also in the cycle right
// after another skill finished, as simcell::SimBackend::run_skill does) takes the cap planned in
// ControlCore::start(); one that preempts a moving skill plans it on the RT thread. Both reach
// their targets within the cap.
TEST(JointMoveCap, TheCoreHandsTheHeldReferenceToPrepare) {
  Rig rig;
  rig.run(0.05);
  const JointVector home = home_of(rig);
  JointVector target = home;
  target << 0.6, 0.5, -0.4, 1.2, 0.5, -0.3, 0.8;
  constexpr double kCap = 0.5;
  auto capped = [&](tc::JointMove& m, const JointVector& q) {
    ASSERT_TRUE(m.set_target(q));
    m.set_tool_speed_limit(kCap);
  };
  double peak = 0;
  Eigen::Vector3d prev = rig.tool_at(rig.arm.q()).translation();
  auto probe = [&](const tc::RobotState& s) {
    const Eigen::Vector3d p(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
    peak = std::max(peak, (p - prev).norm() / 1e-3);
    prev = p;
  };
  tc::JointMove out(rig.limits), back(rig.limits), again(rig.limits);
  capped(out, target);
  capped(back, home);
  capped(again, target);
  ASSERT_TRUE(rig.core.start(out));
  ASSERT_TRUE(rig.run_until_finished(0, 20.0, probe));
  EXPECT_TRUE(out.cap_planned_ahead());
  EXPECT_LT(out.applied_speed_factor(), 0.9);
  // started in the very next cycle after `out` finished
  ASSERT_TRUE(rig.core.start(back));
  rig.run(0.5, probe);
  EXPECT_TRUE(back.cap_planned_ahead());
  // preempts `back` while the arm moves
  ASSERT_TRUE(rig.core.start(again));
  ASSERT_TRUE(rig.run_until_finished(2, 20.0, probe));
  EXPECT_FALSE(again.cap_planned_ahead());
  rig.run(0.3, probe);
  EXPECT_LT((rig.tool_at(rig.arm.q()).translation() - rig.tool_at(target).translation()).norm(),
            1e-3);
  EXPECT_LT(peak, kCap * 1.05) << "measured tool speed";
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
}

namespace {

// start a joint move, then check the controlled stop that `trigger` causes
struct StopObservation {
  bool stopped = false;  // went through stopping into fault
  std::uint32_t faults = 0;
  double peak_decel_ratio = 0;  // max |d qd_ref / dt| / a_max during the stop
  double final_speed = 0;
};

StopObservation observe_stop(Rig& rig, double seconds) {
  StopObservation o;
  JointVector prev = JointVector::Zero();
  bool have_prev = false;
  int stopping_cycles = 0;
  rig.run(seconds, [&](const tc::RobotState& s) {
    const JointVector qd = vec(s.qd_ref);
    // the stop starts within the acceleration limit (an acceleration beyond it is cut), so from
    // its second cycle on (the first differences against the motion's last velocity)
    stopping_cycles = s.state == tc::CoreState::stopping ? stopping_cycles + 1 : 0;
    if (s.state == tc::CoreState::stopping && have_prev && stopping_cycles > 1) {
      for (int i = 0; i < tc::kDof; ++i) {
        o.peak_decel_ratio =
            std::max(o.peak_decel_ratio, std::abs(qd[i] - prev[i]) / 1e-3 / rig.limits.a_max[i]);
      }
    }
    // (a stop from rest finishes in its first cycle and goes straight to fault)
    if (s.state == tc::CoreState::stopping || s.state == tc::CoreState::fault) o.stopped = true;
    prev = qd;
    have_prev = true;
  });
  o.faults = rig.core.faults();
  o.final_speed = rig.arm.qd().cwiseAbs().maxCoeff();
  return o;
}

// start a JointMove of `joint` by `delta` [rad] from home
void start_joint_offset(Rig& rig, tc::JointMove& move, int joint, double delta) {
  JointVector target = home_of(rig);
  target[joint] += delta;
  ASSERT_TRUE(move.set_target(target));
  ASSERT_TRUE(rig.core.start(move));
}

void expect_controlled_stop(Rig& rig, const StopObservation& o, std::uint32_t flag,
                            bool at_rest = true) {
  EXPECT_TRUE(o.stopped);
  EXPECT_NE(o.faults & flag, 0u) << "got " << tc::describe_safety_flags(o.faults);
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::fault);
  EXPECT_LE(o.peak_decel_ratio, 1.0 + 1e-6) << "stop deceleration over the limit";
  if (at_rest) {
    EXPECT_LT(o.final_speed, 0.02);
  }
}

}  // namespace

TEST(ControlCoreSafety, OverrunStopsAndResetNeedsExplicitCall) {
  Rig rig;
  tc::JointMove move(rig.limits);
  JointVector target = home_of(rig);
  target[6] += 2.0;  // wrist roll: no collision course
  ASSERT_TRUE(move.set_target(target));
  ASSERT_TRUE(rig.core.start(move));
  rig.run(0.6);  // moving at speed
  ASSERT_GT(rig.arm.qd().cwiseAbs().maxCoeff(), 0.3);
  rig.core.on_overrun_fault(5);
  const auto o = observe_stop(rig, 2.0);
  expect_controlled_stop(rig, o, tc::kOverrun);
  // no skill starts in fault; the fault stays without reset
  tc::JointMove again(rig.limits);
  ASSERT_TRUE(again.set_target(home_of(rig)));
  EXPECT_FALSE(rig.core.start(again));
  rig.run(0.2);
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::fault);
  rig.core.reset();
  rig.run(0.05);
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::idle);
  EXPECT_EQ(rig.core.faults(), 0u);
  EXPECT_TRUE(rig.core.start(again));
}

TEST(ControlCoreSafety, PositionLimitStops) {
  Rig rig;
  tc::JointMove move(rig.limits);
  JointVector target = home_of(rig);
  target[5] = rig.limits.q_upper[5] - 0.5 * kDeg;  // inside the 1 deg safety margin
  ASSERT_TRUE(move.set_target(target));
  ASSERT_TRUE(rig.core.start(move));
  const auto o = observe_stop(rig, 4.0);
  expect_controlled_stop(rig, o, tc::kPositionLimit);
  EXPECT_LT(rig.arm.q()[5], rig.limits.q_upper[5]);
}

TEST(ControlCoreSafety, VelocityLimitStops) {
  Rig rig(
      [](tc::ControlCoreConfig& c) { c.safety.v_max *= 0.5; });  // safety stricter than the motion
  tc::JointMove move(rig.limits);
  start_joint_offset(rig, move, 2, 1.5);
  const auto o = observe_stop(rig, 3.0);
  expect_controlled_stop(rig, o, tc::kVelocityLimit);
}

TEST(ControlCoreSafety, TorqueLimitStops) {
  // safety's torque limit of the wrist roll far below what accelerating it takes (holding
  // needs next to none: no fault at rest)
  Rig rig([](tc::ControlCoreConfig& c) { c.safety.tau_max[6] *= 0.02; });
  rig.run(0.2);
  ASSERT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
  tc::JointMove move(rig.limits);
  start_joint_offset(rig, move, 6, 2.0);
  const auto o = observe_stop(rig, 2.0);
  expect_controlled_stop(rig, o, tc::kTorqueLimit);
  EXPECT_EQ(rig.core.last_fault_report().flags & tc::kTorqueLimit, tc::kTorqueLimit);
}

TEST(ControlCoreSafety, FollowingErrorStops) {
  Rig rig;
  rig.run(0.1);
  rig.arm.external_[4] = 20;  // an unexpected load on joint 5 (it keeps pushing: not at rest)
  const auto o = observe_stop(rig, 1.0);
  expect_controlled_stop(rig, o, tc::kFollowingError, false);
}

TEST(ControlCoreSafety, WorkspaceStops) {
  Rig rig;
  rig.run(0.05);
  const Pose T0 = rig.tool_at(rig.arm.q());
  Rig strict(
      [&](tc::ControlCoreConfig& c) { c.safety.workspace_min.x() = T0.translation().x() - 0.02; });
  strict.run(0.05);
  tc::CartesianMove move(strict.limits);
  Pose goal = T0;
  goal.translation().x() -= 0.2;
  ASSERT_TRUE(move.set_target(goal));
  ASSERT_TRUE(strict.core.start(move));
  const auto o = observe_stop(strict, 3.0);
  expect_controlled_stop(strict, o, tc::kWorkspace);
  // stopped well short of the goal 0.2 m away
  EXPECT_GT(strict.tool_at(strict.arm.q()).translation().x(), goal.translation().x() + 0.02);
}

TEST(ControlCoreSafety, CollisionCourseStopsBeforeContact) {
  Rig rig([](tc::ControlCoreConfig& c) {
    c.safety.obstacles[3].box.T_base_box = Pose::Identity();
    c.safety.obstacles[3].box.T_base_box.translation() = Eigen::Vector3d(0.35, -0.30, 0.30);
    c.safety.obstacles[3].box.half = Eigen::Vector3d(0.125, 0.125, 0.30);
  });
  rig.run(0.05);
  // a straight move of the tool into a platform of this test's own (top 0.60 m, x 0.225..0.475,
  // y -0.425..-0.175: within the rigid arm's reach from home, unlike the cell's low platforms)
  const Pose T0 = rig.tool_at(rig.arm.q());
  tc::CartesianMove into(rig.limits);
  Pose inside = T0;
  inside.translation() = Eigen::Vector3d(0.40, -0.30, 0.45);
  ASSERT_TRUE(into.set_target(inside, 0.5));
  ASSERT_TRUE(rig.core.start(into));
  const auto o = observe_stop(rig, 4.0);
  expect_controlled_stop(rig, o, tc::kCollision);
  const auto report = rig.core.last_fault_report();
  EXPECT_EQ(report.other, 3);  // obstacle 3 = platform_b
  // stopped before the gripper palm reached the platform
  tc::ArmPoints pts;
  rig.core.rt_kinematics().arm_points_at(rig.arm.q(), pts);
  const Eigen::Vector3d palm_end = pts[7] + 0.5 * (pts[8] - pts[7]);
  const auto& platform = rig.cfg.safety.obstacles[3].box;
  EXPECT_GT(tc::segment_box_distance(pts[7], palm_end, platform), 0.06)
      << "palm reached the platform";
}

TEST(ControlCoreSafety, DeviceFaultStops) {
  Rig rig;
  rig.run(0.1);
  rig.arm.fail_reads = true;
  rig.run(0.01);
  rig.arm.fail_reads = false;
  const auto o = observe_stop(rig, 0.5);
  EXPECT_NE(o.faults & tc::kDeviceFault, 0u);
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::fault);
}

// The controlled stop is what the braking check assumes: from any reference state (an
// acceleration beyond the limit too) every joint stops on its own, exactly as far as
// stopping_extent() says (sampled at 1 ms).
TEST(ControlCoreSafety, TheStopEndsWhereTheBrakingCheckPredicts) {
  const auto model = trackpick::robot::load_robot(trackpick::robot::default_robot_path());
  const auto limits = tc::JointMotionLimits::from_model(model);
  tc::StopSkill stop(limits);
  std::mt19937_64 rng(trackpick::test::test_seed(5));
  std::uniform_real_distribution<double> u(-1, 1);
  const int n = static_cast<int>(trackpick::test::test_scale(20));
  for (int trial = 0; trial < n; ++trial) {
    tc::JointReference ref;
    for (int i = 0; i < tc::kDof; ++i) {
      ref.q[i] = u(rng);
      ref.qd[i] = u(rng) * limits.v_max[i];
      ref.qdd[i] = (trial % 4 == 3 ? 4 : 1) * u(rng) * limits.a_max[i];  // some beyond the limit
    }
    tc::SkillContext ctx;
    ctx.last_ref = &ref;
    ASSERT_TRUE(stop.start(ctx));
    JointVector hi = ref.q, lo = ref.q;
    tc::SkillOutput out;
    tc::SkillStatus st = tc::SkillStatus::running;
    for (int k = 0; k < 5000 && st == tc::SkillStatus::running; ++k) {
      st = stop.update(ctx, out);
      hi = hi.cwiseMax(out.joint.q);
      lo = lo.cwiseMin(out.joint.q);
    }
    ASSERT_EQ(st, tc::SkillStatus::done) << stop.error();
    for (int i = 0; i < tc::kDof; ++i) {
      const auto e = tc::stopping_extent(ref.qd[i], ref.qdd[i], limits.a_max[i], limits.j_max[i]);
      EXPECT_NEAR(out.joint.q[i] - ref.q[i], e.end, 1e-5) << "trial " << trial << " joint " << i;
      EXPECT_NEAR(hi[i] - ref.q[i], e.max, 1e-5) << "trial " << trial << " joint " << i;
      EXPECT_NEAR(lo[i] - ref.q[i], e.min, 1e-5) << "trial " << trial << " joint " << i;
    }
  }
}

// A fast move toward a joint limit (the safety's, tighter than the motion's) is stopped by the
// braking check in time to end inside the limit, at every speed; a reset then clears at once and
// a normal motion runs.
TEST(ControlCoreSafety, AFastMoveTowardAJointLimitStopsInsideIt) {
  constexpr int kJ = 6;  // wrist roll: no collision course
  for (const double speed : {0.3, 0.6, 1.0}) {
    SCOPED_TRACE("speed factor " + std::to_string(speed));
    double limit = 0;
    Rig rig([&](tc::ControlCoreConfig& c) {
      c.safety.q_upper[kJ] =
          c.safety.q_lower[kJ] + 0.5 * (c.safety.q_upper[kJ] - c.safety.q_lower[kJ]) + 1.2;
      limit = c.safety.q_upper[kJ];
    });
    ASSERT_LT(home_of(rig)[kJ], limit - 1.0);
    tc::JointMove move(rig.limits);
    JointVector target = home_of(rig);
    target[kJ] = limit + 1.0;  // inside the motion's limits, past the safety's
    ASSERT_TRUE(move.set_target(target, speed));
    ASSERT_TRUE(rig.core.start(move));
    double q_at_stop = 0, v_at_stop = 0;
    rig.run(
        6.0,
        [&](const tc::RobotState& s) {
          if (v_at_stop == 0 && s.state == tc::CoreState::stopping) {
            q_at_stop = s.q[kJ];
            v_at_stop = s.qd[kJ];
          }
        },
        [&] { return rig.core.core_state() == tc::CoreState::fault; });
    rig.run(0.2);
    ASSERT_EQ(rig.core.core_state(), tc::CoreState::fault);
    EXPECT_NE(rig.core.faults() & tc::kPositionLimit, 0u)
        << tc::describe_safety_flags(rig.core.faults());
    const auto rep = rig.core.last_fault_report();
    EXPECT_EQ(rep.joint, kJ);
    EXPECT_TRUE(rep.predicted);
    EXPECT_GT(v_at_stop, 0.2 * speed);
    // braked from well before the margin (1 deg), and ended inside it
    EXPECT_LT(q_at_stop, limit - rig.cfg.safety.position_margin -
                             0.5 * v_at_stop * v_at_stop / rig.limits.a_max[kJ]);
    EXPECT_LT(rig.arm.q()[kJ], limit - rig.cfg.safety.position_margin + 0.05 * kDeg);
    EXPECT_LT(rig.arm.qd().cwiseAbs().maxCoeff(), 0.02);
    rig.core.reset();
    rig.run(0.05);
    ASSERT_EQ(rig.core.core_state(), tc::CoreState::idle)
        << tc::describe_safety_flags(rig.core.faults());
    EXPECT_EQ(rig.core.recovery_joints(), 0u);
    tc::JointMove back(rig.limits);
    ASSERT_TRUE(back.set_target(home_of(rig)));
    const auto finished = rig.core.skills_finished();
    ASSERT_TRUE(rig.core.start(back));
    ASSERT_TRUE(rig.run_until_finished(finished, 10.0));
    EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
    EXPECT_LT((rig.arm.q() - home_of(rig)).cwiseAbs().maxCoeff(), 0.2 * kDeg);
  }
}

// A joint past its hard limit (started there; a stop may leave one there too): the position
// fault; one reset clears it into the recovery allowance, the recovery motion back into range
// runs and ends it, and a normal motion follows.
TEST(ControlCoreSafety, AResetPastTheHardLimitAllowsTheRecoveryThenNormalMotion) {
  constexpr int kJ = 5;
  Rig rig;
  JointVector q0 = home_of(rig);
  q0[kJ] = rig.cfg.safety.q_upper[kJ] + 0.5 * kDeg;
  rig.arm.set_state(q0);
  rig.run(0.1);
  ASSERT_EQ(rig.core.core_state(), tc::CoreState::fault);
  EXPECT_NE(rig.core.faults() & tc::kPositionLimit, 0u);
  rig.run(0.5);
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::fault) << "the fault stays without a reset";
  rig.core.reset();
  rig.run(0.01);
  ASSERT_EQ(rig.core.core_state(), tc::CoreState::idle)
      << tc::describe_safety_flags(rig.core.faults());
  EXPECT_EQ(rig.core.recovery_joints(), 1u << kJ);
  JointVector target;
  ASSERT_TRUE(tc::recovery_target(rig.cfg.safety, rig.arm.q(), 1 * kDeg, target));
  EXPECT_NEAR(target[kJ], rig.cfg.safety.q_upper[kJ] - rig.cfg.safety.position_margin - 1 * kDeg,
              1e-12);
  tc::JointMove recover(rig.limits);
  ASSERT_TRUE(recover.set_target(target, 0.3));
  auto finished = rig.core.skills_finished();
  ASSERT_TRUE(rig.core.start(recover));
  ASSERT_TRUE(rig.run_until_finished(finished, 5.0));
  rig.run(0.05);
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
  EXPECT_EQ(rig.core.recovery_joints(), 0u);
  tc::JointMove home(rig.limits);
  ASSERT_TRUE(home.set_target(home_of(rig)));
  finished = rig.core.skills_finished();
  ASSERT_TRUE(rig.core.start(home));
  ASSERT_TRUE(rig.run_until_finished(finished, 10.0));
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::idle);
}

TEST(ControlCore, SixtySecondsLoggedWithoutMissingSequence) {
  const std::string path = trackpick::test::scratch_path("core60.bin").string();
  {
    tc::Logger log(path);
    Rig rig({}, &log);
    tc::JointMove move(rig.limits);
    JointVector target = home_of(rig);
    target[0] += 0.5;
    ASSERT_TRUE(move.set_target(target));
    ASSERT_TRUE(rig.core.start(move));
    rig.exec.run_lockstep(60'000, &rig.arm);
    log.stop();
    EXPECT_EQ(log.dropped(), 0u);
  }
  std::uint64_t expect = 0, bad = 0;
  bool saw_move = false;
  const auto info = tc::read_log(path, [&](const unsigned char* p) {
    const auto r = tc::decode_record(p);
    bad += r.seq != expect ? 1 : 0;
    saw_move = saw_move || r.skill_id == static_cast<std::uint32_t>(tc::SkillId::joint_move);
    ++expect;
  });
  EXPECT_EQ(info.records, 60'000u);
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(info.dropped, 0u);
  EXPECT_EQ(info.sequence_gaps, 0u);
  EXPECT_TRUE(saw_move);
  std::filesystem::remove(path);
}

// the plant stepped inside the cycle's write, for wall-clock runs of the executive
class SteppedArm final : public tc::JointIo {
 public:
  explicit SteppedArm(tc::test::RigidArm& arm) : arm_(arm) {}
  bool read(std::int64_t t, double p, tc::JointSample& out) noexcept override {
    return arm_.read(t, p, out);
  }
  bool write(std::int64_t t, double p, const JointVector& tau) noexcept override {
    const bool ok = arm_.write(t, p, tau);
    arm_.advance(tc::kPeriodNs);
    return ok;
  }

 private:
  tc::test::RigidArm& arm_;
};

// The wall-clock executive (RT, passive and logger threads) running the whole core for 2 s: every
// cycle it ran is in the log, in order, none dropped (bench_control --wall runs the 60 s
// version and prints jitter and overruns; timing itself is not asserted here).
TEST(ControlCore, WallClockRunOfTheThreeThreadsLogsEveryCycle) {
  const std::string path = trackpick::test::scratch_path("core_wall.tplog").string();
  std::uint64_t cycles = 0;
  {
    const auto model = trackpick::robot::load_robot(trackpick::robot::default_robot_path());
    const auto cfg = tc::load_core_config(model, safety_yaml());
    tc::test::RigidArm arm(model);
    SteppedArm io(arm);
    const auto limits = tc::JointMotionLimits::from_model(model);
    tc::StopSkill stop(limits);
    tc::Logger log(path);
    tc::ControlCore core(model, cfg, io, stop, &log);
    tc::PassiveSkills passive(model, core);
    tc::Executive exec(core, &passive, &log, lockstep_config());
    JointVector target;
    for (int i = 0; i < tc::kDof; ++i) target[i] = model.home[i];
    target[6] += 0.5;
    tc::JointMove move(limits);
    ASSERT_TRUE(move.set_target(target));
    exec.start();
    (void)core.start(move);
    std::this_thread::sleep_for(std::chrono::seconds(2));
    exec.stop();
    cycles = exec.cycles();
    EXPECT_EQ(log.dropped(), 0u);
    EXPECT_EQ(log.sequence_gaps(), 0u);
    std::printf("wall-clock 2 s: %llu cycles, %llu overruns, %llu skipped periods\n",
                static_cast<unsigned long long>(cycles),
                static_cast<unsigned long long>(exec.stats().overruns()),
                static_cast<unsigned long long>(exec.stats().skipped_periods()));
  }
  std::uint64_t expect = 0, missing = 0;
  const auto info = tc::read_log(path, [&](const unsigned char* p) {
    const auto r = tc::decode_record(p);
    if (r.seq != expect) missing += r.seq > expect ? r.seq - expect : 1;
    expect = r.seq + 1;
  });
  // it ran (how many of the 2000 periods depends on the load and the build: not asserted; an
  // ASan build on a loaded 2-core machine ran 34)
  EXPECT_GT(cycles, 10u);
  EXPECT_EQ(info.records, cycles);
  EXPECT_EQ(missing, 0u);
  EXPECT_TRUE(info.has_trailer);
  EXPECT_EQ(info.dropped, 0u);
  EXPECT_EQ(info.sequence_gaps, 0u);
  std::filesystem::remove(path);
}

TEST(ControlCore, EverySkillRunsWithoutAllocation) {
  if (!trackpick::test::alloc_guard_available()) GTEST_SKIP() << "sanitizer build";
  Rig rig;
  rig.run(0.05);
  const Pose T0 = rig.tool_at(rig.arm.q());
  tc::JointMove jmove(rig.limits);
  JointVector target = home_of(rig);
  target[1] += 0.3;
  target[3] -= 0.3;
  ASSERT_TRUE(jmove.set_target(target));
  tc::CartesianMove cmove(rig.limits);
  Pose goal = T0;
  goal.translation() += Eigen::Vector3d(0.05, 0.05, -0.05);
  ASSERT_TRUE(cmove.set_target(goal));
  tc::TrackTarget track(rig.limits);
  tc::HandGuide guide(tc::HandGuideConfig{});
  auto cycles = [&](int n, const std::function<void(int)>& each = {}) {
    trackpick::test::AllocGuard guard;
    for (int k = 0; k < n; ++k) {
      if (each) each(k);
      rig.exec.run_lockstep(1, &rig.arm);
    }
    return guard.count();
  };
  // hold
  EXPECT_EQ(cycles(2000), 0u);
  // joint move (start happens inside the RT cycle)
  EXPECT_EQ(cycles(3000,
                   [&](int k) {
                     if (k == 0) (void)rig.core.start(jmove);
                   }),
            0u);
  // joint moves with the tool-speed cap: planned ahead (started while holding; prepare() runs
  // inside the guard too) and planned on the RT thread (preempting a moving skill)
  tc::JointMove capped_out(rig.limits), capped_back(rig.limits);
  ASSERT_TRUE(capped_out.set_target(home_of(rig)));
  ASSERT_TRUE(capped_back.set_target(target));
  capped_out.set_tool_speed_limit(0.5);
  capped_back.set_tool_speed_limit(0.5);
  EXPECT_EQ(cycles(3000,
                   [&](int k) {
                     if (k == 0) (void)rig.core.start(capped_out);
                     if (k == 300) (void)rig.core.start(capped_back);
                   }),
            0u);
  EXPECT_TRUE(capped_out.cap_planned_ahead());
  EXPECT_FALSE(capped_back.cap_planned_ahead());
  // cartesian move with IK every cycle
  EXPECT_EQ(cycles(3000,
                   [&](int k) {
                     if (k == 0) (void)rig.core.start(cmove);
                   }),
            0u);
  // track target with 30 Hz posts from "another thread" (same thread here)
  EXPECT_EQ(cycles(3000,
                   [&](int k) {
                     if (k == 0) (void)rig.core.start(track);
                     if (k % 33 == 0) {
                       tc::TrackTargetMsg m;
                       m.stamp_ns = static_cast<std::int64_t>(rig.exec.cycles()) * tc::kPeriodNs;
                       const Eigen::Vector3d p =
                           goal.translation() + Eigen::Vector3d(0.1e-3 * k, 0, 0);
                       const Eigen::Vector3d r = trackpick::rotation_vector(goal.linear());
                       for (int i = 0; i < 3; ++i) {
                         m.position[i] = p[i];
                         m.rotvec[i] = r[i];
                       }
                       m.velocity[0] = 0.1;
                       track.post_target(m);
                     }
                   }),
            0u);
  // controlled stop
  EXPECT_EQ(cycles(2000,
                   [&](int k) {
                     if (k == 0) rig.core.request_stop();
                   }),
            0u);
  // hand guiding with a push
  EXPECT_EQ(cycles(3000,
                   [&](int k) {
                     if (k == 0) (void)rig.core.start(guide);
                     rig.arm.tool_wrench_[0] = (k > 500 && k < 2000) ? 20 : 0;
                   }),
            0u);
  // a fault and its stop
  EXPECT_EQ(cycles(2000,
                   [&](int k) {
                     if (k == 0) rig.core.on_overrun_fault(5);
                   }),
            0u);
  EXPECT_EQ(rig.core.core_state(), tc::CoreState::fault);
}

// ---------------------------------------------------------------- a 6-joint arm (UR5e URDF)

namespace {
std::string ur5e_urdf() { return trackpick::robot::data_path("robot/ur5e.urdf"); }
}  // namespace

TEST(ArmKinematics6Dof, TheInertSlotIsZeroAndTheChainMatchesTheRunTimeModel) {
  const trackpick::robot::RobotModel model = trackpick::robot::load_robot(ur5e_urdf());
  ASSERT_EQ(model.dof(), 6);
  tc::ArmKinematics kin(model);
  EXPECT_EQ(kin.dof(), 6);
  JointVector q;
  q << 0.3, -1.2, 1.1, -1.4, -1.5, 0.4, 2.0;  // slot 7 is ignored
  kin.update(q);
  EXPECT_EQ(kin.jacobian().col(6).norm(), 0.0);
  EXPECT_EQ(kin.gravity()[6], 0.0);
  EXPECT_GT(kin.gravity().head(6).norm(), 1.0);  // the arm does weigh
  const tc::JointMatrix M = kin.mass_matrix(q);
  EXPECT_EQ(M(6, 6), 1.0);
  EXPECT_EQ(M.row(6).head(6).norm() + M.col(6).head(6).norm(), 0.0);
  // the FK of the 6 joints does not see slot 7
  JointVector q0 = q;
  q0[6] = 0;
  EXPECT_LT((kin.tool_at(q).translation() - kin.tool_at(q0).translation()).norm(), 1e-15);
  // IK: back to a pose of a known configuration, slot 7 returned as 0
  const Pose target = kin.tool_at(q0);
  JointVector seed = q0;
  seed.head(6) += JointVector::Constant(0.1).head(6);
  JointVector sol;
  ASSERT_EQ(kin.solve(target, seed, sol), tc::IkOutcome::ok);
  EXPECT_EQ(sol[6], 0.0);
  EXPECT_LT((kin.tool_at(sol).translation() - target.translation()).norm(), 1e-4);
  // limits: the model's, the inert slot 0
  EXPECT_NEAR(kin.upper()[2], M_PI, 1e-5);
  EXPECT_EQ(kin.upper()[6], 0.0);
}

TEST(ArmKinematics6Dof, ArmsOfOtherJointCountsAreRefusedNamingTheCount) {
  trackpick::robot::RobotModel model = trackpick::robot::load_robot(ur5e_urdf());
  model.joints.pop_back();
  model.links.pop_back();
  try {
    tc::ArmKinematics kin(model);
    FAIL() << "a 5-joint arm was accepted";
  } catch (const trackpick::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("the model has 5"), std::string::npos) << e.what();
  }
}

TEST(ControlCore6Dof, JointAndCartesianMovesReachTheirTargetsAllocationFree) {
  if (!trackpick::test::alloc_guard_available()) GTEST_SKIP() << "sanitizer build";
  Rig rig({}, nullptr, ur5e_urdf());
  rig.run(0.05);
  EXPECT_LT((rig.arm.q() - home_of(rig)).cwiseAbs().maxCoeff(), 0.2 * kDeg);  // holds home
  JointVector target = home_of(rig);
  target[0] += 0.4;
  target[1] += 0.2;
  target[2] -= 0.3;
  target[4] += 0.3;
  tc::JointMove jmove(rig.limits);
  ASSERT_TRUE(jmove.set_target(target));
  std::size_t allocations = 0;
  {
    trackpick::test::AllocGuard guard;
    (void)rig.core.start(jmove);
    for (int k = 0; k < 6000 && rig.core.skills_finished() == 0; ++k)
      rig.exec.run_lockstep(1, &rig.arm);
    allocations += guard.count();
  }
  rig.run(0.3);
  EXPECT_EQ(rig.core.skills_finished(), 1u);
  EXPECT_LT((rig.arm.q() - target).cwiseAbs().maxCoeff(), 0.1 * kDeg);
  EXPECT_EQ(rig.arm.q()[6], 0.0);
  const Pose T0 = rig.tool_at(rig.arm.q());
  Pose goal = T0;
  goal.translation() += Eigen::Vector3d(0.05, -0.05, 0.05);
  tc::CartesianMove cmove(rig.limits);
  ASSERT_TRUE(cmove.set_target(goal));
  {
    trackpick::test::AllocGuard guard;
    (void)rig.core.start(cmove);
    for (int k = 0; k < 6000 && rig.core.skills_finished() == 1; ++k)
      rig.exec.run_lockstep(1, &rig.arm);
    allocations += guard.count();
  }
  rig.run(0.3);
  EXPECT_EQ(rig.core.skills_finished(), 2u);
  const Pose T = rig.tool_at(rig.arm.q());
  EXPECT_LT((T.translation() - goal.translation()).norm(), 1e-3);
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(rig.core.faults(), 0u) << tc::describe_safety_flags(rig.core.faults());
}

// ---------------------------------------------------------------- command modes over the HAL

namespace {

class NoPlant final : public tc::LockstepPlant {
 public:
  void advance(std::int64_t) noexcept override {}
};

// the core over HalJointIo on a FakeJointGroup that follows position/velocity commands exactly
struct HalRig {
  HalRig(const std::string& robot_file, trackpick::hal::CommandMode mode)
      : model(trackpick::robot::load_robot(robot_file)),
        group("fake_arm", model.dof()),
        limits(tc::JointMotionLimits::from_model(model)),
        stop(limits) {
    EXPECT_EQ(group.configure(), trackpick::hal::Result::kOk);
    EXPECT_EQ(group.activate(), trackpick::hal::Result::kOk);
    tc::HalJointIoConfig io_config;
    io_config.mode = mode;
    io = std::make_unique<tc::HalJointIo>(group, io_config);
    // no cell obstacles: the fake arm starts at q = 0, wherever that is
    core = std::make_unique<tc::ControlCore>(model, tc::default_core_config(model), *io, stop);
    passive = std::make_unique<tc::PassiveSkills>(model, *core);
    exec = std::make_unique<tc::Executive>(*core, passive.get(), nullptr, lockstep_config());
  }
  trackpick::robot::RobotModel model;
  trackpick::hal::FakeJointGroup group;
  tc::JointMotionLimits limits;
  tc::StopSkill stop;
  std::unique_ptr<tc::HalJointIo> io;
  std::unique_ptr<tc::ControlCore> core;
  std::unique_ptr<tc::PassiveSkills> passive;
  std::unique_ptr<tc::Executive> exec;
  NoPlant plant;
};

}  // namespace

TEST(CommandMode, PositionAndVelocityArmsOfSixAndSevenJointsFollowAJointMoveAllocationFree) {
  using trackpick::hal::CommandMode;
  const bool guard = trackpick::test::alloc_guard_available();
  for (const std::string& robot : {trackpick::robot::default_robot_path(), ur5e_urdf()}) {
    for (const CommandMode mode : {CommandMode::kPosition, CommandMode::kVelocity}) {
      SCOPED_TRACE(robot + " " + tc::to_string(mode));
      HalRig rig(robot, mode);
      const int n = rig.model.dof();
      rig.exec->run_lockstep(50, &rig.plant);
      JointVector target = JointVector::Zero();
      for (int i = 0; i < n; ++i) target[i] = (i % 2 == 0 ? 0.3 : -0.2);
      tc::JointMove move(rig.limits);
      ASSERT_TRUE(move.set_target(target));
      ASSERT_TRUE(rig.core->start(move));
      std::size_t allocations = 0;
      double peak_command_gap = 0;
      for (int k = 0; k < 8000 && rig.core->skills_finished() == 0; ++k) {
        {
          trackpick::test::AllocGuard g;
          rig.exec->run_lockstep(1, &rig.plant);
          allocations += g.count();
        }
        // what went out is the reference (position mode: exactly)
        const tc::RobotState s = rig.core->state();
        if (mode == CommandMode::kPosition) {
          for (int i = 0; i < n; ++i)
            peak_command_gap =
                std::max(peak_command_gap, std::abs(rig.group.command().position[i] - s.q_ref[i]));
        }
      }
      rig.exec->run_lockstep(300, &rig.plant);
      EXPECT_EQ(rig.core->skills_finished(), 1u);
      const tc::RobotState s = rig.core->state();
      for (int i = 0; i < n; ++i) EXPECT_NEAR(s.q[i], target[i], 1e-4) << "joint " << i + 1;
      for (int i = n; i < tc::kMaxDof; ++i) EXPECT_EQ(s.q[i], 0.0);
      EXPECT_EQ(peak_command_gap, 0.0);
      EXPECT_EQ(rig.core->faults(), 0u) << tc::describe_safety_flags(rig.core->faults());
      if (guard) {
        EXPECT_EQ(allocations, 0u);
      }
    }
  }
}

TEST(CommandMode, TheModeNamesParseAndABadOneIsNamed) {
  using trackpick::hal::CommandMode;
  for (const CommandMode m : {CommandMode::kTorque, CommandMode::kPosition, CommandMode::kVelocity})
    EXPECT_EQ(tc::parse_command_mode(tc::to_string(m)), m);
  try {
    (void)tc::parse_command_mode("current");
    FAIL() << "'current' was accepted";
  } catch (const trackpick::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'current'"), std::string::npos) << e.what();
  }
}
