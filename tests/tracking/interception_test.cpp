// Interception: the thesis strategy (§7.2) and our rendezvous, driven against a simple
// limited double-integrator tool (a stand-in for the OTG: PD on the target state, speed and
// acceleration clamped), plus the feasibility bound and allocation-freedom.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "support/alloc_guard.hpp"
#include "trackpick/tracking/interception.hpp"

namespace tt = trackpick::tracking;
using trackpick::Pose;

namespace {

tt::BeltFrame belt() {
  tt::BeltFrame b;
  b.origin = {0.0, 0.6, 0.05};
  b.surface_z = 0.05;
  b.s_start = 0.1;
  b.s_exit = 0.9;
  return b;
}

// tool pointing down (z of tool = −z of base), grasp 2 cm above the part origin
Pose grasp() {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, 0.02);
  return T;
}

struct ToolSim {
  Eigen::Vector3d p, v = Eigen::Vector3d::Zero();
  double v_max = 0.5, a_max = 1.0;
  double per_axis_scale = 1.0 / std::sqrt(3.0);  // per-axis limits = norm limits × this
  // per axis: the braking-curve velocity towards the target state, reached with bounded
  // acceleration (a second-order time-optimal tracker; per-axis limits / √3 keep the norms)
  void step(const tt::MotionTarget& tg, double dt) {
    const double a_ax = a_max * per_axis_scale, v_ax = v_max * per_axis_scale;
    for (int i = 0; i < 3; ++i) {
      const double e = tg.pose.translation()[i] - p[i];
      const double vt = tg.velocity[i];
      double v_des = vt + std::copysign(std::sqrt(2.0 * a_ax * std::abs(e)), e);
      if (std::abs(e) < 1e-4) v_des = vt + e / 0.01;  // linear near the target (no chatter)
      v_des = std::clamp(v_des, -v_ax, v_ax);
      v[i] += std::clamp(v_des - v[i], -a_ax * dt, a_ax * dt);
      p[i] += v[i] * dt;
    }
  }
  tt::ToolState state(double t) const {
    tt::ToolState s;
    s.T_base_tool = Pose::Identity();
    s.T_base_tool.linear() = grasp().linear();
    s.T_base_tool.translation() = p;
    s.v = v;
    s.t = t;
    return s;
  }
};

tt::PartEstimate part_at(const tt::BeltFrame& b, double s0, double v, double t) {
  tt::PartEstimate e;
  e.p = b.point_at(s0 + v * t, 0.02) + Eigen::Vector3d(0, 0, 0.03);
  e.v = v * b.direction;
  e.t = t;
  e.valid = true;
  return e;
}

// the thesis strategy at velocity ratio r on a belt at v, without a jerk limit (the stand-in tool
// has none)
tt::ThesisParams thesis_at_ratio(double r, double v) {
  tt::ThesisParams tp;
  tp.v_arm_mps = r * v;
  tp.j_arm_mps3 = 1e6;
  return tp;
}

// the stand-in tool at rest above a part from s = 0.15 (part_at) at tp's follow height, with the
// arm's limits
ToolSim tool_above_the_part(const tt::BeltFrame& b, const tt::ThesisParams& tp) {
  ToolSim tool{b.point_at(0.15, 0.02) + Eigen::Vector3d(0, 0, 0.05 + tp.hover_height_m)};
  tool.v_max = tp.v_arm_mps;
  tool.per_axis_scale = 1.0;
  return tool;
}

}  // namespace

TEST(Rendezvous, DescendsMatchingVelocityClosesAlignedAndLiftsInsideTheWindow) {
  const tt::BeltFrame b = belt();
  tt::RendezvousParams rp;
  tt::RendezvousPlanner planner(rp, b);
  ToolSim tool{b.point_at(0.35, -0.15) + Eigen::Vector3d(0, 0, 0.35)};
  const double v = 0.2, dt = 0.001;
  planner.start(grasp(), 0.0);
  bool closed = false, done = false;
  double close_pos_err = 1, close_vel_err = 1, worst_hold = 0, min_z = 1e9, s_done = 0;
  tt::MotionTarget tg;
  for (int k = 0; k < 8000 && !done; ++k) {
    const double t = k * dt;
    const tt::PartEstimate part = part_at(b, 0.1, v, t);
    const auto st = planner.update(part, tool.state(t), t, tg);
    ASSERT_NE(st, tt::InterceptStatus::kAborted) << "aborted at t = " << t;
    ASSERT_NE(st, tt::InterceptStatus::kBadInput);
    const Eigen::Vector3d g = part.p + Eigen::Vector3d(0, 0, 0.02);
    if (tg.close_gripper && !closed) {
      closed = true;
      close_pos_err = (tool.p - g).norm();
      close_vel_err = (tool.v - part.v).norm();
    }
    if (planner.phase() == tt::InterceptPhase::kClose)
      worst_hold = std::max(worst_hold, (tool.p - g).norm());
    min_z = std::min(min_z, tg.pose.translation().z());
    if (st == tt::InterceptStatus::kDone) {
      done = true;
      s_done = b.s_of(part.p);
      EXPECT_LT(tool.v.head<2>().norm(), 0.02);  // belt velocity blended out
      EXPECT_GT(tool.p.z(), g.z() + 0.8 * rp.lift_height_m);
    }
    tool.step(tg, dt);
  }
  std::printf(
      "[figure] rendezvous: close error %.2f mm / %.2f mm/s, hold error max %.2f mm, "
      "done at s = %.3f m\n",
      1e3 * close_pos_err, 1e3 * close_vel_err, 1e3 * worst_hold, s_done);
  ASSERT_TRUE(closed);
  ASSERT_TRUE(done);
  EXPECT_LT(close_pos_err, rp.pos_tol_m);
  EXPECT_LT(close_vel_err, rp.vel_tol_mps);
  EXPECT_LT(worst_hold, 0.005);
  EXPECT_GE(min_z, b.surface_z + rp.min_tool_height_m);
  EXPECT_LT(s_done, b.s_exit);
}

TEST(Rendezvous, ASetHoverHeightIsTheApproachPointAndABadOneIsIgnored) {
  const tt::BeltFrame b = belt();
  tt::RendezvousParams rp;
  rp.hover_height_m = 0.08;
  tt::RendezvousPlanner planner(rp, b);
  const tt::PartEstimate part = part_at(b, 0.3, 0.1, 0.0);
  const Eigen::Vector3d g = part.p + Eigen::Vector3d(0, 0, 0.02);
  ToolSim tool{g + Eigen::Vector3d(0.02, 0.0, 0.08)};
  tt::MotionTarget tg;
  auto approach_height = [&] {
    planner.start(grasp(), 0.0);
    EXPECT_EQ(planner.update(part, tool.state(0.0), 0.0, tg), tt::InterceptStatus::kTracking);
    EXPECT_EQ(planner.phase(), tt::InterceptPhase::kApproach);
    return tg.pose.translation().z() - g.z();
  };
  EXPECT_NEAR(approach_height(), 0.08, 1e-9);
  planner.set_hover_height(0.015);
  EXPECT_NEAR(approach_height(), 0.015, 1e-9);
  EXPECT_DOUBLE_EQ(planner.params().hover_height_m, 0.015);
  planner.set_hover_height(std::numeric_limits<double>::quiet_NaN());
  planner.set_hover_height(-0.01);
  EXPECT_NEAR(approach_height(), 0.015, 1e-9);
  // straight at the grasp: the descent phase starts at the grasp height
  planner.set_hover_height(0.0);
  EXPECT_NEAR(approach_height(), 0.0, 1e-9);
}

TEST(Rendezvous, AbortsAndRetreatsWhenInfeasible) {
  const tt::BeltFrame b = belt();
  tt::RendezvousPlanner planner(tt::RendezvousParams{}, b);
  ToolSim tool{b.point_at(0.1, -0.2) + Eigen::Vector3d(0, 0, 0.2)};
  tt::MotionTarget tg;
  // part close to the exit, tool far away
  planner.start(grasp(), 0.0);
  EXPECT_EQ(planner.update(part_at(b, 0.8, 0.2, 0.0), tool.state(0.0), 0.0, tg),
            tt::InterceptStatus::kAborted);
  EXPECT_EQ(tg.phase, tt::InterceptPhase::kRetreat);
  EXPECT_FALSE(tg.close_gripper);
  EXPECT_EQ(tg.velocity.norm(), 0.0);
  EXPECT_GE(tg.pose.translation().z(),
            b.surface_z + tt::RendezvousParams{}.retreat_height_m - 1e-12);
  // stays retreating even if the part looks fine later
  EXPECT_EQ(planner.update(part_at(b, 0.2, 0.2, 0.1), tool.state(0.1), 0.1, tg),
            tt::InterceptStatus::kAborted);
  // belt faster than the tool can move: never feasible
  planner.start(grasp(), 0.0);
  EXPECT_EQ(planner.update(part_at(b, 0.1, 0.6, 0.0), tool.state(0.0), 0.0, tg),
            tt::InterceptStatus::kAborted);
  // lost estimate during the approach
  planner.start(grasp(), 0.0);
  tt::PartEstimate lost;
  EXPECT_EQ(planner.update(lost, tool.state(0.0), 0.0, tg), tt::InterceptStatus::kAborted);
}

TEST(Rendezvous, FeasibilityBoundIsTheBangBangTimeAtRestAndGrowsWithBeltSpeed) {
  const tt::BeltFrame b = belt();
  tt::ToolLimits lim;  // 0.5 m/s, 1 m/s²
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  // at rest, 0.1 m: triangular profile 2√(D/a); 1 m: trapezoid D/v + v/a
  auto f = tt::rendezvous_feasibility(z, z, {0.1, 0, 0}, z, b, 0.3, lim, 0, 0);
  EXPECT_NEAR(f.t_bound_s, 2.0 * std::sqrt(0.1), 1e-12);
  f = tt::rendezvous_feasibility(z, z, {1.0, 0, 0}, z, b, 0.3, lim, 0, 0);
  EXPECT_NEAR(f.t_bound_s, 1.0 / 0.5 + 0.5, 1e-12);
  double last = 0;
  for (double v : {0.0, 0.1, 0.2, 0.3, 0.4}) {
    f = tt::rendezvous_feasibility(z, z, {0.3, 0.1, 0}, {v, 0, 0}, b, 0.3, lim, 0, 0);
    EXPECT_GT(f.t_bound_s, last);
    last = f.t_bound_s;
  }
  f = tt::rendezvous_feasibility(z, z, {0.3, 0.1, 0}, {0.5, 0, 0}, b, 0.3, lim, 0, 0);
  EXPECT_FALSE(f.feasible);
}

TEST(Rendezvous, RelativeSpeedKeepsTheAbsoluteSpeedAtTheLimit) {
  // a tool limited to |v| <= 0.12 m/s beside a part at 0.1 m/s (velocity ratio 1.2): 0.02
  // downstream, 0.22 upstream, sqrt(0.12² - 0.1²) across; none at or above the limit
  const Eigen::Vector3d v(0.1, 0, 0);
  EXPECT_NEAR(tt::relative_speed(v, {1, 0, 0}, 0.12), 0.02, 1e-12);
  EXPECT_NEAR(tt::relative_speed(v, {-1, 0, 0}, 0.12), 0.22, 1e-12);
  EXPECT_NEAR(tt::relative_speed(v, {0, 0, -1}, 0.12), std::sqrt(0.12 * 0.12 - 0.01), 1e-12);
  EXPECT_EQ(tt::relative_speed(v, {0, 1, 0}, 0.1), 0.0);
  EXPECT_EQ(tt::relative_speed(v, {0, 1, 0}, 0.05), 0.0);
  // any direction: |v + s d| is the limit
  for (int k = 0; k < 12; ++k) {
    const double a = 0.5 * k;
    const Eigen::Vector3d d =
        Eigen::Vector3d(std::cos(a), std::sin(a) * 0.6, std::sin(a) * 0.8).normalized();
    EXPECT_NEAR((v + tt::relative_speed(v, d, 0.14) * d).norm(), 0.14, 1e-12);
  }
}

TEST(Rendezvous, FeasibilityBoundUsesTheSpeedLeftAlongTheWay) {
  // a tool waiting at rest 5 cm ahead of a part at 0.1 m/s, ratio cap 1.2: the part comes to it
  // (the bound is the braking of the relative 0.1 m/s, then what is left upstream at 0.22 m/s),
  // far quicker than behind the part, where only 0.02 m/s is left to catch up
  const tt::BeltFrame b = belt();
  tt::ToolLimits lim;
  lim.v_max_mps = 0.12;
  const Eigen::Vector3d z = Eigen::Vector3d::Zero(), v(0.1, 0, 0);
  const auto ahead = tt::rendezvous_feasibility({0.05, 0, 0}, z, z, v, b, 0.3, lim, 0, 0);
  const auto behind = tt::rendezvous_feasibility({-0.05, 0, 0}, v, z, v, b, 0.3, lim, 0, 0);
  EXPECT_TRUE(ahead.feasible);
  EXPECT_NEAR(ahead.t_bound_s, 0.1 + tt::rest_to_rest_time(0.05 - 0.005, 0.22, 1.0), 1e-12);
  EXPECT_NEAR(behind.t_bound_s, tt::rest_to_rest_time(0.05, 0.02, 1.0), 1e-12);
  EXPECT_GT(behind.t_bound_s, 4 * ahead.t_bound_s);
}

TEST(ThesisStrategy, CompensationDependsOnArmAndBeltSpeedAndTheirRatio) {
  // the tool following directly above the grasp at the belt speed, hover height h
  const double h = 0.06, vc = 0.1;
  const Eigen::Vector3d g(0.3, 0.6, 0.1), v(vc, 0, 0), above = g + Eigen::Vector3d(0, 0, h);
  std::vector<double> comps;
  for (double r : {1.2, 1.4, 2.0, 3.0}) {
    // very large acceleration: the straight line h·(−z) + v T covered at v_arm: h / √(r² − 1)
    const tt::ThesisStrike ideal = tt::thesis_strike(above, v, g, v, r * vc, 1e6);
    ASSERT_TRUE(ideal.feasible);
    EXPECT_NEAR(ideal.compensation_m, h / std::sqrt(r * r - 1), 1e-4) << "r = " << r;
    EXPECT_NEAR(ideal.compensation_m, tt::thesis_compensation_ideal(h, r * vc, vc), 1e-4);
    // the strike point: ahead of the grasp along the belt by the compensation, at grasp height
    EXPECT_NEAR((ideal.point - (g + ideal.compensation_m * Eigen::Vector3d::UnitX())).norm(), 0,
                1e-9);
    EXPECT_NEAR(ideal.compensation_m, vc * ideal.move_time_s, 1e-12);
    // 1 m/s²: speed-up and braking on top (the move ends at rest)
    const tt::ThesisStrike real = tt::thesis_strike(above, v, g, v, r * vc, 1.0);
    ASSERT_TRUE(real.feasible);
    EXPECT_GT(real.compensation_m, ideal.compensation_m);
    // at most the speed-up and braking time v_arm / a, lengthened by the fixed point's 1/(1 − 1/r)
    EXPECT_LT(real.compensation_m, ideal.compensation_m + vc * (r * vc / 1.0) / (1 - 1 / r));
    comps.push_back(real.compensation_m);
  }
  // a larger ratio needs less compensation
  for (std::size_t i = 1; i < comps.size(); ++i) EXPECT_LT(comps[i], comps[i - 1]);
  // the same ratio at twice the belt speed: the constant-speed part is the ratio's alone
  EXPECT_NEAR(tt::thesis_compensation_ideal(h, 0.28, 0.2),
              tt::thesis_compensation_ideal(h, 0.14, 0.1), 1e-12);
  // ratio ≤ 1: no strike (the arm cannot outrun the belt)
  EXPECT_FALSE(tt::thesis_strike(above, v, g, v, vc, 1.0).feasible);
  EXPECT_FALSE(std::isfinite(tt::thesis_compensation_ideal(h, 0.9 * vc, vc)));
  EXPECT_FALSE(tt::thesis_strike(above, v, g, Eigen::Vector3d(NAN, 0, 0), 0.5, 1.0).feasible);
}

TEST(ThesisStrategy, StrikeLineProfileStartsAtTheToolSpeedAndEndsAtRestWithinTheLimits) {
  const double V = 0.14, A = 1.0, J = 10.0, dt = 1e-4;
  for (const double w0 : {0.0, 0.06, 0.1}) {
    for (const double D : {0.01, 0.03, 0.12}) {  // longer than the braking distance w0²/2a
      SCOPED_TRACE("w0 " + std::to_string(w0) + ", D " + std::to_string(D));
      // its duration is what the strike predicts (tool at rest at the line's start, no belt)
      const Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), end(D, 0, 0);
      const tt::ThesisStrike st = tt::thesis_strike(p0, Eigen::Vector3d(w0, 0, 0), end,
                                                    Eigen::Vector3d(1e-12, 0, 0), V, A, J);
      ASSERT_TRUE(st.feasible);
      double s = 0, sd = 0, s_prev = 0, v_prev = w0, a_prev = 0, peak_a = 0, peak_j = 0;
      tt::line_profile(0.0, D, w0, V, A, J, s, sd);
      EXPECT_NEAR(s, 0, 1e-12);
      EXPECT_NEAR(sd, w0, 1e-9);
      for (double t = dt; t < st.move_time_s + 0.05; t += dt) {
        tt::line_profile(t, D, w0, V, A, J, s, sd);
        EXPECT_GE(s, s_prev - 1e-12);
        EXPECT_LE(sd, V + 1e-9);
        const double a = (sd - v_prev) / dt;
        peak_a = std::max(peak_a, std::abs(a));
        if (t > 2 * dt) peak_j = std::max(peak_j, std::abs(a - a_prev) / dt);
        s_prev = s, v_prev = sd, a_prev = a;
      }
      EXPECT_NEAR(s, D, 1e-9);
      EXPECT_NEAR(sd, 0, 1e-12);
      EXPECT_LE(peak_a, A * 1.01);
      EXPECT_LE(peak_j, 2 * J * 1.05);  // a/j window: 2 j where speed-up meets braking
      tt::line_profile(st.move_time_s - 1e-3, D, w0, V, A, J, s, sd);
      EXPECT_LT(D - s, 1e-4);  // at the end when the prediction says
    }
  }
}

TEST(ThesisStrategy, FollowsAboveUntilTheThresholdThenOnePredictionKept) {
  const tt::BeltFrame b = belt();
  tt::ThesisParams tp;
  tp.v_arm_mps = 0.28;  // ratio 1.4 at 0.2 m/s
  tt::ThesisInterceptor th(tp, b);
  th.start(grasp());
  ToolSim tool{b.point_at(0.2, 0.02) + Eigen::Vector3d(0, 0, 0.3)};
  tt::MotionTarget tg;
  // below the threshold: directly above the grasp, the part's velocity as target velocity
  const tt::PartEstimate early = part_at(b, 0.25, 0.2, 0.0);
  EXPECT_EQ(th.update(early, tool.state(0), 0.0, tg), tt::InterceptStatus::kTracking);
  EXPECT_EQ(tg.phase, tt::InterceptPhase::kFollow);
  EXPECT_NEAR(tg.pose.translation().z(), early.p.z() + 0.02 + tp.hover_height_m, 1e-12);
  EXPECT_NEAR(tg.pose.translation().x(), early.p.x(), 1e-12);
  EXPECT_NEAR(tg.velocity.x(), 0.2, 1e-12);
  EXPECT_FALSE(th.strike().feasible);
  // past it: the strike point from the tool state then, at rest, ahead by the compensation
  tool.p = b.point_at(0.31, 0.02) + Eigen::Vector3d(0, 0, 0.02 + 0.03 + tp.hover_height_m);
  tool.v = Eigen::Vector3d(0.2, 0, 0);
  const tt::PartEstimate cross = part_at(b, 0.31, 0.2, 0.0);
  EXPECT_EQ(th.update(cross, tool.state(0), 0.0, tg), tt::InterceptStatus::kTracking);
  EXPECT_EQ(tg.phase, tt::InterceptPhase::kStrike);
  ASSERT_TRUE(th.strike().feasible);
  // the arm stands there when the part is the speed-up distance short of it
  const double join = tt::speed_up_distance(0.2, tp.a_arm_mps2, tp.j_arm_mps3);
  EXPECT_NEAR(join, 0.5 * 0.2 * (0.2 / tp.a_arm_mps2 + tp.a_arm_mps2 / tp.j_arm_mps3), 1e-12);
  const Eigen::Vector3d p0 = tool.p;
  const tt::ThesisStrike expect =
      tt::thesis_strike(p0, tool.v, cross.p + Eigen::Vector3d(0, 0, 0.02), cross.v, tp.v_arm_mps,
                        tp.a_arm_mps2, tp.j_arm_mps3, join);
  ASSERT_TRUE(expect.feasible);
  EXPECT_NEAR((th.strike().point - expect.point).norm(), 0, 1e-9);
  EXPECT_NEAR(b.s_of(expect.point) - 0.31, expect.compensation_m, 1e-9);
  EXPECT_NEAR(expect.compensation_m, 0.2 * expect.move_time_s + join, 1e-9);
  // the command is the straight line to it as the prediction timed it: from the tool, with the
  // tool's speed along the line, ...
  const Eigen::Vector3d dir = (expect.point - p0).normalized();
  EXPECT_NEAR((tg.pose.translation() - p0).norm(), 0, 1e-9);
  EXPECT_NEAR((tg.velocity.head<3>() - expect.start_speed_mps * dir).norm(), 0, 1e-9);
  EXPECT_NEAR(expect.start_speed_mps, 0.2 * dir.x(), 1e-9);
  // ... kept: a later, different estimate (belt 10 % faster) moves nothing but the line point
  tt::PartEstimate later = part_at(b, 0.33, 0.22, 0.1);
  EXPECT_EQ(th.update(later, tool.state(0.1), 0.1, tg), tt::InterceptStatus::kTracking);
  EXPECT_NEAR((th.strike().point - expect.point).norm(), 0, 1e-12);
  double sl = 0, sdl = 0;
  tt::line_profile(0.1, (expect.point - p0).norm(), expect.start_speed_mps, tp.v_arm_mps,
                   tp.a_arm_mps2, tp.j_arm_mps3, sl, sdl);
  EXPECT_NEAR((tg.pose.translation() - (p0 + sl * dir)).norm(), 0, 1e-9);
  EXPECT_NEAR((tg.velocity.head<3>() - sdl * dir).norm(), 0, 1e-9);
  EXPECT_GT(sdl, expect.start_speed_mps);  // speeding up
  // ... at rest at the strike point once the move's time is up
  const double t_end = expect.move_time_s + 0.01;
  later = part_at(b, 0.31, 0.2, t_end);
  EXPECT_EQ(th.update(later, tool.state(t_end), t_end, tg), tt::InterceptStatus::kTracking);
  EXPECT_NEAR((tg.pose.translation() - expect.point).norm(), 0, 1e-12);
  EXPECT_NEAR(tg.velocity.norm(), 0, 1e-12);
  // the part past the strike point with the tool elsewhere: missed, retreat up
  later = part_at(b, 0.31 + expect.compensation_m + 0.02, 0.2, 0.2);
  EXPECT_EQ(th.update(later, tool.state(0.2), 0.2, tg), tt::InterceptStatus::kAborted);
  EXPECT_EQ(tg.phase, tt::InterceptPhase::kRetreat);
  EXPECT_STREQ(th.abort_reason(), "the part passed the strike point");
  // a strike point past the exit margin: no strike
  tt::ThesisInterceptor late(tp, b);
  late.start(grasp());
  EXPECT_EQ(late.update(part_at(b, 0.82, 0.2, 0.0), tool.state(0), 0.0, tg),
            tt::InterceptStatus::kAborted);
  EXPECT_STREQ(late.abort_reason(), "the strike point lies past the exit margin");
  // a strike point inside the margin whose close would end past the reach: no strike either
  const double s_late = b.s_exit - tp.exit_margin_m - expect.compensation_m - 0.005;
  ASSERT_GT(join + 0.2 * tp.close_time_s, tp.exit_margin_m + 0.005);
  tt::ThesisInterceptor closing_late(tp, b);
  closing_late.start(grasp());
  tool.p = b.point_at(s_late, 0.02) + Eigen::Vector3d(0, 0, 0.02 + 0.03 + tp.hover_height_m);
  tool.v = Eigen::Vector3d(0.2, 0, 0);
  EXPECT_EQ(closing_late.update(part_at(b, s_late, 0.2, 0.0), tool.state(0), 0.0, tg),
            tt::InterceptStatus::kAborted);
  EXPECT_STREQ(closing_late.abort_reason(), "the close would end past the reach");
}

TEST(ThesisStrategy, ClosedLoopClosesAsThePartArrivesBeforeTheExitWithoutACatchUp) {
  const tt::BeltFrame b = belt();
  for (double r : {1.2, 1.4, 2.0}) {
    const double v = 0.1, dt = 0.001;
    const tt::ThesisParams tp = thesis_at_ratio(r, v);
    tt::ThesisInterceptor th(tp, b);
    th.start(grasp());
    ToolSim tool = tool_above_the_part(b, tp);
    bool closed = false;
    double miss = 1, s_close = 0, t_closed = 0, peak_with_part = 0, peak_lag = 0;
    for (int k = 0; k < 10000 && !(closed && k * dt > t_closed + 0.5); ++k) {
      const double t = k * dt;
      const tt::PartEstimate part = part_at(b, 0.15, v, t);
      tt::MotionTarget tg;
      const auto st = th.update(part, tool.state(t), t, tg);
      ASSERT_NE(st, tt::InterceptStatus::kAborted)
          << "r = " << r << ", t = " << t << ": " << th.abort_reason();
      const Eigen::Vector3d g = part.p + Eigen::Vector3d(0, 0, 0.02);
      if (st == tt::InterceptStatus::kGrasping && !closed) {
        closed = true;
        t_closed = t;
        miss = (tool.p - g).norm();
        s_close = b.s_of(part.p);
      }
      if (tg.phase == tt::InterceptPhase::kClose) {
        // moving with the part: the tool takes up the belt speed as the part comes under it
        peak_with_part = std::max(peak_with_part, tool.v.norm());
        if (closed) peak_lag = std::max(peak_lag, (tool.p - g).norm());
      }
      tool.step(tg, dt);
    }
    std::printf(
        "[figure] thesis strategy r = %.1f: compensation %.3f m, close at s = %.3f m, %.1f mm "
        "off, then at most %.1f mm; tool speed with the part %.3f m/s (belt %.3f)\n",
        r, th.strike().compensation_m, s_close, 1000 * miss, 1000 * peak_lag, peak_with_part, v);
    EXPECT_TRUE(closed) << "r = " << r;
    EXPECT_LT(miss, tp.close_tol_m + 0.001);
    EXPECT_LT(peak_lag, tp.close_tol_m + 0.001);  // the fingers close on a part under the hand
    // no catch-up: with the part the tool is hardly faster than the belt, well below the cap
    // (the stand-in's tracker overshoots by a few %); the cap is then the strike's alone
    EXPECT_LT(peak_with_part, 1.1 * v);
    EXPECT_LT(s_close, b.s_exit - tp.exit_margin_m);
  }
}

TEST(ThesisStrategy, FingersCloseOnlyOnceTheToolMovesWithThePart) {
  // a tool slower to take up speed than the prediction assumed (eye in hand seed 1 part 46: still
  // braking at the strike point as the part came) has the grasp pass under it at rest, within
  // close_tol, and then catches the part up at the cap: the fingers closed at once and met the
  // part at the cap
  const tt::BeltFrame b = belt();
  const double v = 0.05, dt = 0.001;
  tt::ThesisParams tp = thesis_at_ratio(1.4, v);
  tp.close_speed_tol_mps = 0.005;  // the check on (off by default; the eye-in-hand cell's values)
  tp.close_wait_s = 0.6;
  tt::ThesisInterceptor th(tp, b);
  th.start(grasp());
  ToolSim tool = tool_above_the_part(b, tp);
  tool.a_max = 0.25 * tp.a_arm_mps2;
  bool closed = false, caught_up = false;
  double t_join = -1, peak_with_part = 0;
  for (int k = 0; k < 20000 && !closed; ++k) {
    const double t = k * dt;
    const tt::PartEstimate part = part_at(b, 0.15, v, t);
    tt::MotionTarget tg;
    const tt::ToolState ts = tool.state(t);
    const auto st = th.update(part, ts, t, tg);
    ASSERT_NE(st, tt::InterceptStatus::kAborted) << th.abort_reason();
    if (th.phase() == tt::InterceptPhase::kClose && t_join < 0) t_join = t;
    if (t_join >= 0) {
      peak_with_part = std::max(peak_with_part, ts.v.norm());
      caught_up = caught_up || ts.v.norm() > 1.1 * v;
    }
    if (st == tt::InterceptStatus::kGrasping) {
      closed = true;
      const Eigen::Vector3d g = part.p + Eigen::Vector3d(0, 0, 0.02);
      EXPECT_LT((ts.v - part.v).norm(), tp.close_speed_tol_mps) << "t = " << t;
      EXPECT_LT((ts.T_base_tool.translation() - g).norm(), tp.close_tol_m + 0.001);
    }
    tool.step(tg, dt);
  }
  std::printf(
      "[figure] thesis close after a late arrival: catch-up peak %.4f m/s (belt %.3f, cap %.3f), "
      "fingers "
      "closing %s\n",
      peak_with_part, v, tp.v_arm_mps, closed ? "once with the part" : "never");
  ASSERT_GE(t_join, 0);
  EXPECT_TRUE(caught_up);  // the case: a catch-up above the belt speed after the join
  EXPECT_TRUE(closed);
}

TEST(ThesisStrategy, ClosesForTheCloseTimeWithThePartThenLiftsStraightUpToRest) {
  const tt::BeltFrame b = belt();
  const double v = 0.1, dt = 0.001;
  for (bool lose_part : {false, true}) {
    tt::ThesisParams tp = thesis_at_ratio(1.4, v);
    tp.close_time_s = 0.4;
    tp.lift_height_m = 0.05;
    tt::ThesisInterceptor th(tp, b);
    th.start(grasp());
    ToolSim tool = tool_above_the_part(b, tp);
    double t_closing = -1, t_lift = -1, t_done = -1;
    Eigen::Vector3d p_close_end = Eigen::Vector3d::Zero(), lift_target = Eigen::Vector3d::Zero();
    for (int k = 0; k < 20000 && t_done < 0; ++k) {
      const double t = k * dt;
      tt::PartEstimate part = part_at(b, 0.15, v, t);
      // the estimate lost once the fingers close: they go on closing, the arm on with the part
      if (lose_part && t_closing >= 0) part.valid = false;
      const tt::ToolState ts = tool.state(t);
      tt::MotionTarget tg;
      const auto st = th.update(part, ts, t, tg);
      ASSERT_NE(st, tt::InterceptStatus::kAborted) << th.abort_reason();
      ASSERT_NE(st, tt::InterceptStatus::kBadInput);
      if (st == tt::InterceptStatus::kGrasping && t_closing < 0) t_closing = t;
      if (t_closing >= 0) {
        EXPECT_TRUE(th.closing());
        EXPECT_TRUE(tg.close_gripper);  // never opened again
      }
      if (tg.phase == tt::InterceptPhase::kClose && t_closing >= 0) {
        EXPECT_EQ(st, tt::InterceptStatus::kGrasping);
        EXPECT_NEAR(tg.velocity.head<3>().dot(b.direction), v, 1e-9);  // with the part
        p_close_end = ts.T_base_tool.translation();
      }
      if (tg.phase == tt::InterceptPhase::kLift) {
        if (t_lift < 0) {
          t_lift = t;
          lift_target = tg.pose.translation();
        }
        EXPECT_TRUE(tg.velocity.isZero());
        EXPECT_TRUE(tg.pose.translation().isApprox(lift_target));  // one target, at rest
      }
      if (st == tt::InterceptStatus::kDone) t_done = t;
      tool.step(tg, dt);
    }
    ASSERT_GE(t_closing, 0) << "lose_part " << lose_part;
    ASSERT_GE(t_lift, 0);
    ASSERT_GE(t_done, 0);
    // the close lasts close_time_s (the first lift cycle the one after it; a cycle more where
    // the rounding of t puts the end just short of it)
    EXPECT_GE(t_lift - t_closing, tp.close_time_s);
    EXPECT_LE(t_lift - t_closing, tp.close_time_s + 2.5 * dt);
    // straight up lift_height_m from where the close ended
    EXPECT_NEAR((lift_target - p_close_end).head<2>().norm(), 0.0, 1e-9);
    EXPECT_NEAR(lift_target.z() - p_close_end.z(), tp.lift_height_m, 1e-9);
    // done only at rest at the lift target
    EXPECT_TRUE(tt::at_rest_at(tool.state(t_done), lift_target));
    tt::MotionTarget tg;
    EXPECT_EQ(th.update(part_at(b, 0.15, v, t_done + dt), tool.state(t_done + dt), t_done + dt, tg),
              tt::InterceptStatus::kDone);
  }
}

TEST(ThesisStrategy, StrikesFromDirectlyOverTheGraspWhenTheFollowPoseIsBesideIt) {
  // eye in hand: the follow pose is the webcam's view pose, beside the grasp (2.6 cm across the
  // belt on seed 1 part 27); a straight strike from there swept a finger sideways onto the
  // bracket's leg as it came down. With align_tol the strike waits over the grasp.
  const tt::BeltFrame b = belt();
  const double v = 0.05, dt = 0.001, across0 = 0.026, align = 0.005;
  tt::ThesisParams tp;
  tp.v_arm_mps = 1.4 * v;
  tp.j_arm_mps3 = 1e6;
  tp.hover_height_m = 0.05;
  tp.strike_s_m = -std::numeric_limits<double>::infinity();  // the strike at once (eye in hand)
  tp.align_tol_m = align;  // infinite (the strike at once, as before): 26 mm across on the way down
  tt::ThesisInterceptor th(tp, b);
  th.start(grasp());
  const Eigen::Vector3d g0 = part_at(b, 0.15, v, 0).p + Eigen::Vector3d(0, 0, 0.02);
  ToolSim tool{g0 + Eigen::Vector3d(0, 0, tp.hover_height_m) +
               across0 * Eigen::Vector3d(-b.direction.y(), b.direction.x(), 0)};
  tool.v = v * b.direction;
  tool.v_max = tp.v_arm_mps;
  tool.per_axis_scale = 1.0;
  bool struck = false, closed = false;
  double worst_across = 0;
  for (int k = 0; k < 10000 && !closed; ++k) {
    const double t = k * dt;
    const tt::PartEstimate part = part_at(b, 0.15, v, t);
    const Eigen::Vector3d g = part.p + Eigen::Vector3d(0, 0, 0.02);
    tt::MotionTarget tg;
    const auto st = th.update(part, tool.state(t), t, tg);
    ASSERT_NE(st, tt::InterceptStatus::kAborted) << th.abort_reason();
    const double across = std::abs(b.lateral_of(tool.p) - b.lateral_of(g));
    if (!struck && th.phase() == tt::InterceptPhase::kStrike) {
      struck = true;
      // the one prediction made over the grasp, not beside it
      EXPECT_LT((tool.p - (g + Eigen::Vector3d(0, 0, tp.hover_height_m))).head<2>().norm(),
                align + 1e-9);
    }
    if (struck) worst_across = std::max(worst_across, across);  // the fingers coming down
    closed = st == tt::InterceptStatus::kGrasping;
    tool.step(tg, dt);
  }
  std::printf(
      "[figure] thesis strike from a follow pose %.0f mm beside the grasp: at most %.1f mm across "
      "the belt from it "
      "on the way down\n",
      1000 * across0, 1000 * worst_across);
  EXPECT_TRUE(struck);
  EXPECT_TRUE(closed);
  EXPECT_LT(worst_across, align + 0.002);
}

TEST(Interception, AtRestAtNeedsBothThePositionAndTheSpeed) {
  tt::ToolState s;
  s.T_base_tool = Pose::Identity();
  s.T_base_tool.translation() = Eigen::Vector3d(0.005, 0, 0);
  EXPECT_TRUE(tt::at_rest_at(s, Eigen::Vector3d::Zero()));
  s.v = Eigen::Vector3d(0.03, 0, 0);
  EXPECT_FALSE(tt::at_rest_at(s, Eigen::Vector3d::Zero()));  // still moving
  s.v.setZero();
  s.T_base_tool.translation() = Eigen::Vector3d(0.011, 0, 0);
  EXPECT_FALSE(tt::at_rest_at(s, Eigen::Vector3d::Zero()));  // not there
}

TEST(Interception, TargetGeneratorsDoNotAllocate) {
  if (!trackpick::test::alloc_guard_available()) GTEST_SKIP() << "sanitizer build";
  const tt::BeltFrame b = belt();
  tt::RendezvousPlanner planner(tt::RendezvousParams{}, b);
  ToolSim tool{b.point_at(0.3, -0.1) + Eigen::Vector3d(0, 0, 0.3)};
  planner.start(grasp(), 0.0);
  tt::ThesisInterceptor thesis(tt::ThesisParams{}, b);
  thesis.start(grasp());
  tt::MotionTarget tg;
  double acc = 0;
  trackpick::test::AllocGuard g;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 0.001;
    const auto part = part_at(b, 0.1, 0.2, t);
    (void)planner.update(part, tool.state(t), t, tg);
    acc += tg.pose.translation().x();
    (void)thesis.update(part, tool.state(t), t, tg);
    tool.step(tg, 0.001);
  }
  EXPECT_EQ(g.count(), 0u);
  EXPECT_GT(acc, 0);
}
