#include "trackpick/cell/motion_tools.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/tracking/interception.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

Pose measured_tool(control::ControlCore& core) {
  const control::RobotState s = core.state();
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
  T.linear() = Eigen::Quaterniond(s.tool_quaternion[0], s.tool_quaternion[1], s.tool_quaternion[2],
                                  s.tool_quaternion[3])
                   .toRotationMatrix();
  return T;
}

void check_speed(double speed) {
  if (!(speed > 0 && speed <= 1)) throw Error(fmt::format("speed factor {} outside (0, 1]", speed));
}

// run `skill`, settle 50 ms, fill the figures
MoveReport run(CellBackend& b, control::ActiveSkill& skill, double timeout_s) {
  MoveReport r;
  const double t0 = b.time_s();
  r.status = b.run_skill(skill, timeout_s);
  r.duration_s = b.time_s() - t0;
  const control::RobotState s = b.core().state();
  for (int i = 0; i < control::kDof; ++i)
    r.peak_following_rad = std::max(r.peak_following_rad, s.peak_following_error[i]);
  // a backend that measures over the skill (the simulated cell) gives the skill's own peaks
  const SkillPeaks peaks = b.last_skill_peaks();
  if (peaks.following_error_rad > 0 || peaks.tool_speed_mps > 0) {
    r.peak_following_rad = peaks.following_error_rad;
    r.peak_tool_speed_mps = peaks.tool_speed_mps;
  }
  r.faults = control::describe_safety_flags(b.core().faults());
  if (r.status == control::SkillStatus::running)
    r.error = fmt::format("timed out after {:.1f} s (stopped)", timeout_s);
  else if (r.status == control::SkillStatus::failed) {
    r.error = skill.error()[0] != '\0' ? skill.error() : "the skill failed";
    if (b.core().faults() != 0) r.error += " (safety fault: " + r.faults + ")";
  }
  b.advance(0.05);
  return r;
}

}  // namespace

control::JointVector measured_q(const control::RobotState& s) noexcept {
  control::JointVector q;
  for (int i = 0; i < control::kDof; ++i) q[i] = s.q[i];
  return q;
}

control::JointVector model_seed(control::ArmKinematics& kin, const robot::RobotModel& model,
                                double azimuth, int k) noexcept {
  // the radical inverse of k in a prime base: a low-discrepancy sample in [0, 1)
  auto halton = [](int index, int base) {
    double f = 1, r = 0;
    for (int i = index; i > 0; i /= base) {
      f /= base;
      r += f * (i % base);
    }
    return r;
  };
  static constexpr int kPrimes[control::kMaxDof] = {2, 3, 5, 7, 11, 13, 17};
  control::JointVector q = control::JointVector::Zero();
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    const double lo = std::max(j.lower, -M_PI), hi = std::min(j.upper, M_PI);
    q[i] = k <= 0 ? std::clamp(model.home[i], lo, hi) : lo + (hi - lo) * halton(k, kPrimes[i]);
  }
  // joint 1 turned toward the target: the home posture's tool azimuth onto the target's
  if (model.joints[0].type != robot::JointType::prismatic) {
    const Eigen::Vector3d p_home = kin.tool_at(q).translation();
    const double turn = azimuth - std::atan2(p_home.y(), p_home.x());
    const auto& j1 = model.joints[0];
    q[0] = std::remainder(q[0] + turn, 2 * M_PI);
    if (q[0] < j1.lower) q[0] += 2 * M_PI;
    if (q[0] > j1.upper) q[0] -= 2 * M_PI;
    q[0] = std::clamp(q[0], j1.lower, j1.upper);
  }
  return q;
}

ToolDownSolutions tool_down_solutions(control::ArmKinematics& kin, const robot::RobotModel& model,
                                      const Pose& T_base_tool, const control::JointVector& q_from) {
  ToolDownSolutions out;
  const Eigen::Vector3d p = T_base_tool.translation(), x_tool = T_base_tool.linear().col(0);
  const double azimuth = std::atan2(p.y(), p.x()), tool_yaw = std::atan2(x_tool.y(), x_tool.x());
  const int last = model.dof() - 1;
  const auto& jl = model.joints[static_cast<std::size_t>(last)];
  for (int k = -1; k < ToolDownSolutions::kMaxSeeds - 1; ++k) {
    control::JointVector seed = q_from;
    if (k >= 0 && model.dof() == control::kMaxDof) {
      // the iCeiRA arm's tool-down postures
      const double q2 = 5.0 + 15.0 * (k / 3), q4 = 60.0 + 27.5 * (k % 3);
      seed << azimuth, q2 * kDeg, 0.0, q4 * kDeg, 0.0,
          std::clamp(180.0 - q2 - q4, 20.0, 95.0) * kDeg, azimuth - tool_yaw;
    } else if (k >= 0) {
      seed = model_seed(kin, model, azimuth, k);  // any other arm: postures from its model
    }
    SeededIk& s = out.solutions[static_cast<std::size_t>(out.count)];
    if (kin.solve(T_base_tool, seed, s.q) != control::IkOutcome::ok) continue;
    // the last joint wound into the turn closest to where it is
    while (s.q[last] - q_from[last] > M_PI && s.q[last] - 2 * M_PI >= jl.lower)
      s.q[last] -= 2 * M_PI;
    while (q_from[last] - s.q[last] > M_PI && s.q[last] + 2 * M_PI <= jl.upper)
      s.q[last] += 2 * M_PI;
    s.seed = k;
    ++out.count;
  }
  return out;
}

double joint_move_time(const control::JointMotionLimits& limits, const control::JointVector& from,
                       const control::JointVector& to) noexcept {
  double t = 0;
  for (int i = 0; i < control::kDof; ++i)
    t = std::max(t, tracking::rest_to_rest_time(std::abs(to[i] - from[i]), limits.v_max[i],
                                                limits.a_max[i]));
  return t;
}

MoveReport move_joints(CellBackend& b, const control::JointVector& q_target, double speed,
                       double timeout_s) {
  check_speed(speed);
  const robot::RobotModel& model = b.model();
  for (int i = 0; i < model.dof(); ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    if (!std::isfinite(q_target[i]))
      throw Error(fmt::format("joint {} target is not a number", i + 1));
    if (q_target[i] < j.lower || q_target[i] > j.upper)
      throw Error(fmt::format("joint {} target {:.2f} deg outside its limits [{:.1f}, {:.1f}] deg",
                              i + 1, q_target[i] / kDeg, j.lower / kDeg, j.upper / kDeg));
  }
  control::JointMove mv(control::JointMotionLimits::from_model(model));
  mv.set_tool_speed_limit(speed * b.tool_speed_limit());  // table 4-1, as every transfer
  if (!mv.set_target(q_target, speed)) throw Error(std::string("joint move: ") + mv.error());
  MoveReport r = run(b, mv, timeout_s);
  const control::JointVector q = measured_q(b.core().state());
  r.joint_error_rad = (q - q_target).cwiseAbs().maxCoeff();
  control::ArmKinematics kin(model);
  const Pose T_target = kin.tool_at(q_target), T = measured_tool(b.core());
  r.position_error_m = (T.translation() - T_target.translation()).norm();
  r.rotation_error_rad = Eigen::AngleAxisd(T.linear() * T_target.linear().transpose()).angle();
  return r;
}

IkStep ik_chain_step(control::ArmKinematics& kin, const robot::RobotModel& model,
                     const Pose& T_base_tool, const control::JointVector& q,
                     control::JointVector& next, double margin_rad, double max_jump_rad) {
  IkStep st;
  if (kin.solve(T_base_tool, q, next) != control::IkOutcome::ok) {
    st.stop = IkStepStop::no_ik;
    return st;
  }
  for (int i = 0; i < model.dof(); ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    const double dq = std::abs(next[i] - q[i]);
    if (next[i] < j.lower + margin_rad || next[i] > j.upper - margin_rad)
      st.stop = IkStepStop::limit;
    else if (dq > max_jump_rad)
      st.stop = IkStepStop::jump;
    if (st.stop != IkStepStop::none) {
      st.joint = i;
      st.dq_rad = dq;
      return st;
    }
  }
  return st;
}

LineCheck check_line(control::ArmKinematics& kin, const robot::RobotModel& model,
                     const control::JointVector& q_from, const Pose& T_to,
                     const control::ToolMotionLimits& limits, double margin_rad) {
  LineCheck r;
  if (!T_to.matrix().allFinite() || !q_from.allFinite()) {
    r.fraction = 0.0;
    r.why = "the line's end or start is not a number";
    return r;
  }
  const Pose T0 = kin.tool_at(q_from);
  const Eigen::Vector3d p0 = T0.translation(), dp = T_to.translation() - p0;
  const Eigen::AngleAxisd turn(T_to.linear() * T0.linear().transpose());
  const double length = dp.norm(), angle = turn.angle();
  const int n = std::max(2, static_cast<int>(std::ceil(std::max(length / 0.005, angle / kDeg))));
  control::JointVector q = q_from;
  double du_dt_max =
      std::numeric_limits<double>::infinity();  // path parameter rate the joints allow
  for (int k = 1; k <= n; ++k) {
    const double u = static_cast<double>(k) / n;
    Pose T = Pose::Identity();
    T.translation() = p0 + u * dp;
    T.linear() = Eigen::AngleAxisd(u * angle, turn.axis()).toRotationMatrix() * T0.linear();
    control::JointVector next;
    const auto fail = [&](std::string why) {
      r.fraction = static_cast<double>(k - 1) / n;
      r.why = fmt::format("{} {:.0f} % of the way", why, 100.0 * u);
      return r;
    };
    // a 5 mm / 1 deg step: a joint moving more than 10 deg is on another IK branch
    const IkStep st = ik_chain_step(kin, model, T, q, next, margin_rad, 10 * kDeg);
    if (st.stop == IkStepStop::no_ik) return fail("has no IK solution");
    if (st.stop == IkStepStop::limit) {
      const auto& j = model.joints[static_cast<std::size_t>(st.joint)];
      return fail(fmt::format(
          "brings joint {} to {:.1f} deg, beyond its limit [{:.0f}, {:.0f}] deg less {:.1f} deg,",
          st.joint + 1, next[st.joint] / kDeg, j.lower / kDeg, j.upper / kDeg, margin_rad / kDeg));
    }
    if (st.stop == IkStepStop::jump)
      return fail(
          fmt::format("makes the IK jump {:.0f} deg on joint {}", st.dq_rad / kDeg, st.joint + 1));
    for (int i = 0; i < model.dof(); ++i) {
      const double dq = std::abs(next[i] - q[i]);
      if (dq > 1e-12)
        du_dt_max = std::min(
            du_dt_max, 0.9 * model.joints[static_cast<std::size_t>(i)].max_velocity / (dq * n));
    }
    q = next;
  }
  r.reachable = true;
  r.q_end = q;
  // the peak rate of the path parameter u of the phase-synchronized line at speed factor s (s
  // scales the speed, acceleration and jerk limits): min(s v / L, sqrt(s a / L)) for the
  // translation (the jerk only lowers it) and likewise for the rotation; the slower of the two
  // sets the pace. The largest s whose peak rate stays within du_dt_max:
  double speed_factor = 1.0;
  if (std::isfinite(du_dt_max)) {
    const double D = du_dt_max;
    auto factor = [D](double extent, double v, double a) {
      return extent > 0 ? std::max(D * extent / v, D * D * extent / a) : 0.0;
    };
    speed_factor = std::min(1.0, std::max(factor(length, limits.v_max, limits.a_max),
                                          factor(angle, limits.w_max, limits.dw_max)));
  }
  if (speed_factor < 0.02) {  // through a singularity: the line would crawl
    r.reachable = false;
    r.why = fmt::format(
        "passes so close to a singularity that the joints allow {:.1f} % of the line speed",
        100.0 * speed_factor);
  }
  return r;
}

MoveReport move_pose(CellBackend& b, const Pose& T_target, PoseMotion how, double speed,
                     double timeout_s) {
  check_speed(speed);
  if (!T_target.matrix().allFinite()) throw Error("target pose is not a number");
  const robot::RobotModel& model = b.model();
  control::ArmKinematics kin(model);
  const control::JointVector q_now = measured_q(b.core().state());
  control::JointVector q_goal;
  const Eigen::Vector3d p = T_target.translation();
  if (!solve_via_point(kin, model, T_target, q_now, q_goal, 0.0))
    throw Error(fmt::format(
        "unreachable pose ({:.3f}, {:.3f}, {:.3f}) m: no IK solution inside the joint limits",
        p.x(), p.y(), p.z()));
  MoveReport r;
  if (how == PoseMotion::joint_space) {
    control::JointMove mv(control::JointMotionLimits::from_model(model));
    mv.set_tool_speed_limit(speed * b.tool_speed_limit());
    if (!mv.set_target(q_goal, speed)) throw Error(std::string("joint move: ") + mv.error());
    r = run(b, mv, timeout_s);
  } else {
    const LineCheck lc = check_line(kin, model, q_now, T_target);
    if (!lc.reachable)
      throw Error(
          fmt::format("unreachable along a straight line to ({:.3f}, {:.3f}, {:.3f}) m: {}; try "
                      "the joint-space motion",
                      p.x(), p.y(), p.z(), lc.why));
    control::CartesianMove mv(control::JointMotionLimits::from_model(model));
    if (!mv.set_target(T_target, speed)) throw Error(std::string("cartesian move: ") + mv.error());
    r = run(b, mv, timeout_s);
  }
  const Pose T = measured_tool(b.core());
  r.position_error_m = (T.translation() - p).norm();
  r.rotation_error_rad = Eigen::AngleAxisd(T.linear() * T_target.linear().transpose()).angle();
  if (how == PoseMotion::joint_space)
    r.joint_error_rad = (measured_q(b.core().state()) - q_goal).cwiseAbs().maxCoeff();
  return r;
}

}  // namespace trackpick::cell
