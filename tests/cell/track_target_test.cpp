// TrackTarget on the simulated arm through the whole control core (issue #5): a target moving at
// 0.3 m/s along the belt is followed with a bounded, shrinking lag, with targets every cycle and
// with targets at 30 Hz of which 30 % are dropped; no joint limit is broken, and the commanded tool
// motion (FK of the core's joint reference, every cycle) stays within the tool jerk limit; the
// gripper closes through the core's gripper channel while TrackTarget keeps running.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "sim_test_cell.hpp"
#include "support/seed.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

using control::JointVector;
constexpr double kDeg = M_PI / 180.0;
constexpr double kSpeed = 0.3;  // target speed [m/s]

Pose tool_down(const simcell::SimBackend& b, const Eigen::Vector3d& p_world) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = b.T_base_world() * p_world;
  return T;
}

// JointMove to the tool-down pose at p_world (through the sequence's via-point IK)
bool move_tool_down(simcell::SimBackend& b, const Eigen::Vector3d& p_world) {
  const SequenceConfig seq = load_sequence_config(test::cell_file(), b.cell_config());
  control::ArmKinematics kin(b.model());
  JointVector q0;
  if (!solve_via_point(kin, b.model(), tool_down(b, p_world), seq.initial_q, q0)) return false;
  control::JointMove mv(control::JointMotionLimits::from_model(b.model()));
  return mv.set_target(q0) && b.run_skill(mv, 10.0) == control::SkillStatus::done;
}

struct Figures {
  double peak_lag = 0;        // |target - measured tool| over the whole run [m]
  double end_lag = 0;         // the same when the target stops (end of its travel) [m]
  double final_lag = 0;       // after the target stopped and 1.4 s passed [m]
  double peak_rot = 0;        // orientation error to the target's [rad]
  double peak_ref_speed = 0;  // commanded tool speed [m/s]
  double peak_ref_jerk = 0;   // per-axis jerk of the commanded tool position [m/s^3]
  double peak_qd_ref_ratio = 0, peak_qd_ratio = 0, peak_tau_ratio = 0;
  double otg_jerk = 0;  // the tracker's own per-cycle jerk figure [m/s^3]
  int position_violations = 0;
  std::uint64_t received = 0, posted = 0;
};

// Starts TrackTarget at the first target pose, moves the target along +x (world) at kSpeed for
// `travel_s`, then holds it still for 1.5 s. `period_ms`: update period; `drop`: drop fraction.
Figures track(int period_ms, double drop, std::uint64_t seed) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  const auto limits = control::JointMotionLimits::from_model(b.model());
  control::ArmKinematics kin(b.model());
  // over the near half of the belt, 7 cm above it
  const Eigen::Vector3d p0(-0.15, 0.30, 0.37), v(kSpeed, 0, 0);
  const double travel_s = 1.5;
  EXPECT_TRUE(move_tool_down(b, p0));
  control::TrackTarget tracker(limits);
  EXPECT_TRUE(b.core().start(tracker));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  Figures f;
  const Eigen::Vector3d rv = rotation_vector(tool_down(b, p0).linear());
  const double t_start = b.time_s();
  // FK of the joint reference per cycle; the jerk is taken over 10 ms steps (a third divided
  // difference equals the jerk somewhere inside its span, so it never exceeds the true peak;
  // over 1 ms steps the IK's 1e-7 m convergence noise alone would read as ~100 m/s^3)
  constexpr int kH = 10;
  std::vector<Eigen::Vector3d> hist;
  const int total_ms = static_cast<int>((travel_s + 1.5) * 1000);
  for (int k = 0; k < total_ms; ++k) {
    const double t = 1e-3 * k;
    const bool moving = t < travel_s;
    const Eigen::Vector3d p_world = p0 + v * std::min(t, travel_s);
    const Pose T_target = tool_down(b, p_world);
    if (k % period_ms == 0) {
      ++f.posted;
      if (uni(rng) >= drop) {
        control::TrackTargetMsg m;
        m.stamp_ns = std::llround((t_start + t) * 1e9);
        const Eigen::Vector3d vb =
            b.T_base_world().linear() * (moving ? v : Eigen::Vector3d::Zero());
        for (int i = 0; i < 3; ++i) {
          m.position[i] = T_target.translation()[i];
          m.rotvec[i] = rv[i];
          m.velocity[i] = vb[i];
        }
        tracker.post_target(m);
      }
    }
    b.advance(0.001);
    const control::RobotState s = b.core().state();
    EXPECT_EQ(s.faults, 0u) << control::describe_safety_flags(s.faults) << " at " << k << " ms";
    if (s.faults != 0) break;
    JointVector q_ref;
    for (int j = 0; j < control::kDof; ++j) {
      const auto& jm = b.model().joints[static_cast<std::size_t>(j)];
      q_ref[j] = s.q_ref[j];
      f.peak_qd_ref_ratio = std::max(f.peak_qd_ref_ratio, std::abs(s.qd_ref[j]) / jm.max_velocity);
      f.peak_qd_ratio = std::max(f.peak_qd_ratio, std::abs(s.qd[j]) / jm.max_velocity);
      f.peak_tau_ratio = std::max(f.peak_tau_ratio, std::abs(s.tau_cmd[j]) / jm.max_torque);
      if (s.q[j] < jm.lower || s.q[j] > jm.upper) ++f.position_violations;
    }
    // commanded tool motion by finite differences of FK(q_ref)
    const Eigen::Vector3d p = kin.tool_at(q_ref).translation();
    hist.push_back(p);
    const std::size_t n = hist.size();
    if (n >= 2) f.peak_ref_speed = std::max(f.peak_ref_speed, (p - hist[n - 2]).norm() / 1e-3);
    if (n > 3 * kH) {
      const double h = kH * 1e-3;
      const Eigen::Vector3d jerk =
          (p - 3 * hist[n - 1 - kH] + 3 * hist[n - 1 - 2 * kH] - hist[n - 1 - 3 * kH]) /
          (h * h * h);
      f.peak_ref_jerk = std::max(f.peak_ref_jerk, jerk.cwiseAbs().maxCoeff());
    }
    // lag of the measured tool behind the true target (where the target is at this time)
    const Pose T = b.T_base_world() * b.world().T_world_tool();
    const Pose T_true = tool_down(b, p0 + v * std::min(t + 1e-3, travel_s));
    const double lag = (T.translation() - T_true.translation()).norm();
    f.peak_lag = std::max(f.peak_lag, lag);
    if (t < travel_s) f.end_lag = lag;  // the last moving cycle's
    if (t >= travel_s + 1.4) f.final_lag = std::max(f.final_lag, lag);
    f.peak_rot =
        std::max(f.peak_rot, Eigen::AngleAxisd(T.linear() * T_true.linear().transpose()).angle());
  }
  f.received = tracker.targets_received();
  f.otg_jerk = tracker.peak_jerk();
  std::printf(
      "track %.1f m/s, update every %d ms, %.0f %% dropped (%llu of %llu received): lag peak %.1f "
      "mm, at the end of the travel %.2f mm, "
      "1.4 s after the stop %.3f mm; orientation %.3f deg; commanded tool speed %.3f m/s, jerk (10 "
      "ms) %.2f m/s^3 (OTG's own per cycle %.2f); "
      "peak |qd_ref|/vmax %.2f, |qd|/vmax %.2f, |tau|/limit %.2f\n",
      kSpeed, period_ms, drop * 100, static_cast<unsigned long long>(f.received),
      static_cast<unsigned long long>(f.posted), f.peak_lag * 1e3, f.end_lag * 1e3,
      f.final_lag * 1e3, f.peak_rot / kDeg, f.peak_ref_speed, f.peak_ref_jerk, tracker.peak_jerk(),
      f.peak_qd_ref_ratio, f.peak_qd_ratio, f.peak_tau_ratio);
  b.core().request_stop();
  b.advance(0.3);
  EXPECT_EQ(b.collisions(), 0);
  return f;
}

void expect_within_limits(const Figures& f) {
  const control::ToolMotionLimits tool;  // the tracker's default tool limits
  EXPECT_EQ(f.position_violations, 0);
  EXPECT_LE(f.peak_qd_ref_ratio, 1.0);
  EXPECT_LE(f.peak_qd_ratio, 1.05);  // safety.yaml velocity tolerance
  EXPECT_LE(f.peak_tau_ratio, 1.0);
  EXPECT_LE(f.peak_ref_speed, tool.v_max * 1.001);
  // per-axis jerk: every axis has j_max
  EXPECT_LE(f.peak_ref_jerk, tool.j_max * 1.05);
  EXPECT_LE(f.otg_jerk, tool.j_max * (1 + 1e-6));
  EXPECT_LT(f.peak_rot, 0.5 * kDeg);
}

TEST(CellTrackTarget, FollowsATargetMovingAtPointThreeMetresPerSecond) {
  const Figures f = track(1, 0.0, 1);
  expect_within_limits(f);
  // the lag is bounded (starting from rest behind a target already at speed) and closed within the
  // 1.5 s travel: the speed the joints allow along the belt here (~0.47 m/s) leaves room to catch
  // up (the any-direction joint bound of before, 0.33 m/s, closed it at only ~0.03 m/s)
  EXPECT_LT(f.peak_lag, 0.1);
  EXPECT_LT(f.end_lag, 0.002);
  EXPECT_LT(f.final_lag, 0.5e-3);  // settled on the stopped target
}

TEST(CellTrackTarget, FollowsThirtyHertzTargetsWithThirtyPercentDropped) {
  const Figures f = track(33, 0.3, trackpick::test::test_seed(5));
  expect_within_limits(f);
  EXPECT_LT(f.received, f.posted);
  // between updates the target is extrapolated with its velocity: bounded and closed as above
  EXPECT_LT(f.peak_lag, 0.1);
  EXPECT_LT(f.end_lag, 0.002);
  EXPECT_LT(f.final_lag, 0.5e-3);
}

// The rendezvous' descent: matched with a target moving along the belt at 0.3 m/s, the target
// steps 60 mm down, and 150 ms later (the tool moving down fast) its estimate is corrected 40 mm
// along the belt. The tool must not pass below the new height. Regression: with the limits
// re-shared along the motion every cycle, the correction took the vertical axis' share of the
// acceleration (to ~15 %) while it was braking, and the tool went far below the target.
TEST(CellTrackTarget, DescentCorrectedAlongTheBeltDoesNotPassBelowTheTarget) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  const auto limits = control::JointMotionLimits::from_model(b.model());
  control::ArmKinematics kin(b.model());
  const Eigen::Vector3d p0(-0.25, 0.32, 0.42);
  ASSERT_TRUE(move_tool_down(b, p0));
  control::TrackTarget tracker(limits);
  ASSERT_TRUE(b.core().start(tracker));
  const Eigen::Vector3d rv = rotation_vector(tool_down(b, p0).linear());
  const double t0 = b.time_s();
  const double z_low = tool_down(b, p0 - Eigen::Vector3d(0, 0, 0.06)).translation().z();
  double lowest = 1e9, lowest_ref = 1e9;
  std::uint32_t faults = 0;
  for (int k = 0; k < 1600; ++k) {
    const double t = 1e-3 * k;
    Eigen::Vector3d p = p0 + Eigen::Vector3d(0.3 * t, 0, 0);
    if (t >= 0.6) p.z() -= 0.06;   // down to the grasp
    if (t >= 0.75) p.x() += 0.04;  // the estimate corrected along the belt
    const Pose T = tool_down(b, p);
    control::TrackTargetMsg m;
    m.stamp_ns = std::llround((t0 + t) * 1e9);
    const Eigen::Vector3d v = b.T_base_world().linear() * Eigen::Vector3d(0.3, 0, 0);
    for (int i = 0; i < 3; ++i) {
      m.position[i] = T.translation()[i];
      m.rotvec[i] = rv[i];
      m.velocity[i] = v[i];
    }
    tracker.post_target(m);
    b.advance(0.001);
    faults |= b.core().state().faults;
    if (faults != 0) break;
    const Pose Tm = b.T_base_world() * b.world().T_world_tool();
    lowest = std::min(lowest, Tm.translation().z());
    const control::RobotState s = b.core().state();
    JointVector q_ref;
    for (int j = 0; j < control::kDof; ++j) q_ref[j] = s.q_ref[j];
    lowest_ref = std::min(lowest_ref, kin.tool_at(q_ref).translation().z());
  }
  std::printf(
      "descent corrected along the belt: lowest tool height %.2f mm relative to the target "
      "(commanded %.3f mm)\n",
      (lowest - z_low) * 1e3, (lowest_ref - z_low) * 1e3);
  EXPECT_EQ(faults, 0u) << control::describe_safety_flags(faults);
  EXPECT_GT(lowest_ref, z_low - 0.5e-3);  // the commanded motion does not overshoot
  EXPECT_GT(lowest, z_low - 0.003);       // the measured one by the following error only
  b.core().request_stop();
  b.advance(0.3);
}

TEST(CellTrackTarget, GripperClosesBesideTheRunningTrackingSkill) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  // the backend activates the gripper at start-up; the fingers answer once it reports activated
  for (int k = 0; k < 40 && !b.gripper().status().activated; ++k) b.advance(0.05);
  ASSERT_TRUE(b.gripper().status().activated);
  control::TrackTarget tracker(control::JointMotionLimits::from_model(b.model()));
  ASSERT_TRUE(b.core().start(tracker));
  b.advance(0.01);
  ASSERT_EQ(b.core().state().skill, control::SkillId::track_target);
  const double opening0 = b.gripper().status().opening_m;
  hal::GripperCommand close;
  close.activate = true;
  close.position = 255;
  close.speed = 255;
  close.force = 0;
  close.go = true;
  ASSERT_TRUE(b.core().command_gripper(close));
  b.advance(0.05);
  control::RobotState s = b.core().state();
  EXPECT_EQ(s.gripper_commands, 1u);
  EXPECT_TRUE(s.gripper_moving);
  // the fingers close while the tracking skill stays the active one
  for (int k = 0; k < 40 && s.gripper_moving; ++k) {
    b.advance(0.05);
    s = b.core().state();
    ASSERT_EQ(s.state, control::CoreState::active);
    ASSERT_EQ(s.skill, control::SkillId::track_target);
  }
  EXPECT_FALSE(s.gripper_moving);
  EXPECT_FALSE(s.gripper_fault);
  EXPECT_FALSE(s.gripper_object_detected);  // nothing between the fingers
  EXPECT_LT(b.gripper().status().opening_m, opening0 - 0.05);
  EXPECT_EQ(s.faults, 0u);
  b.core().request_stop();
  b.advance(0.3);
}

}  // namespace
}  // namespace trackpick::cell
