#include "trackpick/tracking/interception.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace trackpick::tracking {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite_tool(const ToolState& tool) noexcept {
  return tool.T_base_tool.matrix().allFinite() && tool.v.allFinite() && std::isfinite(tool.t);
}
bool finite_part(const PartEstimate& part) noexcept {
  return part.valid && part.p.allFinite() && part.v.allFinite() &&
         part.q_base_part.coeffs().allFinite();
}
Pose grasp_pose(const PartEstimate& part, const Pose& T_part_tool) noexcept {
  Pose T_base_part = Pose::Identity();
  T_base_part.linear() = part.q_base_part.normalized().toRotationMatrix();
  T_base_part.translation() = part.p;
  return T_base_part * T_part_tool;
}
Pose with_position(const Pose& T, const Eigen::Vector3d& p) noexcept {
  Pose out = T;
  out.translation() = p;
  return out;
}
void set_linear_velocity(MotionTarget& out, const Eigen::Vector3d& v) noexcept {
  out.velocity.head<3>() = v;
  out.velocity.tail<3>().setZero();
}
// smoothstep blend 0 → 1 over tau in [0, 1] and its integral
double smoothstep(double tau) noexcept {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * (3.0 - 2.0 * tau);
}
double smoothstep_integral(double tau) noexcept {  // ∫0^tau smoothstep
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau - 0.5 * tau * tau * tau * tau;
}
// the retreat: straight up to at least `height` above the belt from where the tool was at the
// abort (kept in p, q once `set`), orientation held, at rest
void retreat_target(const ToolState& tool, const BeltFrame& belt, double height, bool& set,
                    Eigen::Vector3d& p, Eigen::Quaterniond& q, MotionTarget& out) noexcept {
  if (!set) {
    p = tool.T_base_tool.translation();
    if (!p.allFinite()) p = belt.point_at(0.0);
    p.z() = std::max(p.z(), belt.surface_z + height);
    q = tool.T_base_tool.matrix().allFinite() ? Eigen::Quaterniond(tool.T_base_tool.linear())
                                              : Eigen::Quaterniond::Identity();
    set = true;
  }
  out.pose = Pose::Identity();
  out.pose.linear() = q.normalized().toRotationMatrix();
  out.pose.translation() = p;
  out.velocity.setZero();
  out.close_gripper = false;
  out.phase = InterceptPhase::kRetreat;
  out.time_to_go_s = 0;
}
}  // namespace

double rest_to_rest_time(double distance_m, double v_max, double a_max) noexcept {
  if (!(v_max > 0) || !(a_max > 0)) return kInf;
  const double D = std::abs(distance_m);
  return D >= v_max * v_max / a_max ? D / v_max + v_max / a_max : 2.0 * std::sqrt(D / a_max);
}

namespace {
// 1-D time-optimal transfer (x0, v0) → (x1, v1), |a| ≤ A, |v| ≤ V (bang-bang with cruise)
double axis_time(double x0, double v0, double x1, double v1, double V, double A) noexcept {
  v0 = std::clamp(v0, -V, V);
  v1 = std::clamp(v1, -V, V);
  const double d = x1 - x0;
  double best = kInf;
  for (const double sg : {1.0, -1.0}) {
    // peak velocity sg·vp; accelerate towards it, decelerate to v1
    const double arg = (2.0 * A * sg * d + v0 * v0 + v1 * v1) / 2.0;
    if (arg < 0) continue;
    double vp = std::sqrt(arg);
    if (vp < sg * v0 - 1e-12 || vp < sg * v1 - 1e-12) continue;
    double T;
    if (vp <= V) {
      T = (vp - sg * v0) / A + (vp - sg * v1) / A;
    } else {
      vp = V;
      const double dist = sg * d - (V * V - v0 * v0) / (2.0 * A) - (V * V - v1 * v1) / (2.0 * A);
      T = (V - sg * v0) / A + (V - sg * v1) / A + dist / V;
    }
    best = std::min(best, T);
  }
  return best;
}
}  // namespace

double transfer_time(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0,
                     const Eigen::Vector3d& p1, const Eigen::Vector3d& v1,
                     const ToolLimits& limits) noexcept {
  double T = 0;
  for (int i = 0; i < 3; ++i)
    T = std::max(T, axis_time(p0[i], v0[i], p1[i], v1[i], limits.v_max_mps, limits.a_max_mps2));
  return T;
}

double intercept_time(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                      const Eigen::Vector3d& p_target, const Eigen::Vector3d& v_target,
                      const ToolLimits& limits) noexcept {
  // smallest root of g(T) = transfer_time(tool → (p_target + v T, v)) − T by bisection
  // (g(0) ≥ 0; a plain iteration oscillates when the tool runs ahead of the target)
  const auto g = [&](double T) noexcept {
    return transfer_time(p_tool, v_tool, p_target + v_target * T, v_target, limits) - T;
  };
  double lo = 0, hi = 10.0;  // [s], longer than any rendezvous on a 1 m belt
  if (!(g(hi) < 0)) return hi;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) > 0 ? lo : hi) = mid;
  }
  return hi;
}

PartEstimate make_estimate(const BeltState& s, const Eigen::Quaterniond& q_base_part) noexcept {
  PartEstimate e;
  e.p = s.p;
  e.v = s.v;
  e.q_base_part = q_base_part;
  e.t = s.t;
  e.valid = s.p.allFinite() && s.v.allFinite();
  return e;
}

Feasibility rendezvous_feasibility(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                                   const Eigen::Vector3d& p_target, const Eigen::Vector3d& v_part,
                                   const BeltFrame& belt, double s_part, const ToolLimits& limits,
                                   double t_extra_s, double exit_margin_m) noexcept {
  Feasibility f;
  const double vp = v_part.norm();
  const double a = limits.a_max_mps2;
  const double vr = limits.v_max_mps - vp;  // speed left over relative to the part
  if (!(vr > 0) || !(a > 0) || !p_tool.allFinite() || !p_target.allFinite() ||
      !v_tool.allFinite() || !v_part.allFinite()) {
    f.t_bound_s = kInf;
    f.s_end_m = kInf;
    return f;
  }
  // strategy whose duration bounds the optimum: brake the relative velocity w (time w/a,
  // drift w²/2a along w), then rest-to-rest over the remaining distance
  const Eigen::Vector3d w_vec = v_tool - v_part;
  const double w = w_vec.norm();
  const double t1 = w / a;
  const Eigen::Vector3d drift =
      w > 0 ? Eigen::Vector3d(w_vec * (w / (2.0 * a))) : Eigen::Vector3d::Zero();
  const double T2 = rest_to_rest_time((p_target - p_tool - drift).norm(), vr, a);
  f.t_bound_s = t1 + T2;
  f.s_end_m = s_part + belt.direction.dot(v_part) * (f.t_bound_s + t_extra_s);
  f.feasible = f.s_end_m <= belt.s_exit - exit_margin_m;
  return f;
}

double thesis_compensation_ideal(double hover_height_m, double v_arm, double v_cnvr) noexcept {
  const double r = v_cnvr > 0 ? v_arm / v_cnvr : kInf;
  if (!(r > 1)) return kInf;
  return std::isfinite(r) ? hover_height_m / std::sqrt(r * r - 1.0) : 0.0;
}

ThesisStrike thesis_strike(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                           const Eigen::Vector3d& g, const Eigen::Vector3d& v_cnvr, double v_arm,
                           double a_arm) noexcept {
  ThesisStrike st;
  const double vc = v_cnvr.norm();
  if (!p_tool.allFinite() || !v_tool.allFinite() || !g.allFinite() || !v_cnvr.allFinite() ||
      !(a_arm > 0) || !(v_arm > vc))
    return st;
  // the straight line from the tool to P(T) = g + v T: its speed component along the line at
  // the start, speed-up to v_arm, cruise, braking to rest (1-D time-optimal); the part covers
  // v T meanwhile. g(T) = line_time(T) − T ≥ 0 at T = 0 and < 0 for large T (its slope is
  // ≤ |v|/v_arm − 1 < 0 once cruising): the smallest root by bisection
  const auto line_time = [&](double T) noexcept {
    const Eigen::Vector3d d = g + v_cnvr * T - p_tool;
    const double D = d.norm();
    if (D < 1e-12) return 0.0;
    const double w0 = std::max(0.0, v_tool.dot(d) / D);
    return axis_time(0.0, w0, D, 0.0, v_arm, a_arm);
  };
  double lo = 0, hi = 10.0;  // [s]: far longer than any move over a 1 m belt
  if (!(line_time(hi) - hi < 0)) return st;
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (line_time(mid) - mid > 0 ? lo : hi) = mid;
  }
  st.feasible = true;
  st.move_time_s = hi;
  st.point = g + v_cnvr * hi;
  st.compensation_m = vc * hi;
  return st;
}

ThesisInterceptor::ThesisInterceptor(const ThesisParams& params, const BeltFrame& belt) noexcept
    : params_(params), belt_(belt) {}

void ThesisInterceptor::start(const Pose& T_part_tool) noexcept {
  T_part_tool_ = T_part_tool;
  phase_ = InterceptPhase::kFollow;
  strike_ = ThesisStrike{};
  s_strike_ = t_strike_ = 0;
  retreat_set_ = false;
  why_ = "";
}

InterceptStatus ThesisInterceptor::retreat(const ToolState& tool, MotionTarget& out,
                                           InterceptStatus st, const char* why) noexcept {
  if (!retreat_set_) why_ = why;
  phase_ = InterceptPhase::kRetreat;
  retreat_target(tool, belt_, params_.retreat_height_m, retreat_set_, p_retreat_, q_hold_, out);
  return st;
}

InterceptStatus ThesisInterceptor::update(const PartEstimate& part, const ToolState& tool, double t,
                                          MotionTarget& out) noexcept {
  if (phase_ == InterceptPhase::kRetreat) return retreat(tool, out, InterceptStatus::kAborted, "");
  if (!finite_tool(tool) || !finite_part(part) || !std::isfinite(t))
    return retreat(tool, out, InterceptStatus::kBadInput, "no valid part estimate or tool state");
  out.velocity.setZero();
  out.close_gripper = false;

  // the estimate is extrapolated to t (the command time)
  PartEstimate now = part;
  now.p = part.p + (t - part.t) * part.v;
  const Pose G = grasp_pose(now, T_part_tool_);
  const Eigen::Vector3d g = G.translation();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d p_tool = tool.T_base_tool.translation();
  const double s = belt_.s_of(now.p);

  if (phase_ == InterceptPhase::kFollow) {
    if (s > belt_.s_exit - params_.exit_margin_m)
      return retreat(tool, out, InterceptStatus::kAborted,
                     "the part reached the exit margin before the threshold");
    if (s < params_.strike_s_m) {
      // directly above the part with its velocity
      out.pose = with_position(G, g + params_.hover_height_m * up);
      set_linear_velocity(out, now.v);
      out.phase = phase_;
      out.time_to_go_s = 0;
      return InterceptStatus::kTracking;
    }
    // past the threshold: the one prediction
    strike_ = thesis_strike(p_tool, tool.v, g, now.v, params_.v_arm_mps, params_.a_arm_mps2);
    s_strike_ = s;
    t_strike_ = t;
    q_strike_ = Eigen::Quaterniond(G.linear());
    if (!strike_.feasible || belt_.direction.dot(now.v) <= 0)
      return retreat(tool, out, InterceptStatus::kAborted, "no strike: velocity ratio <= 1");
    if (s + strike_.compensation_m > belt_.s_exit - params_.exit_margin_m)
      return retreat(tool, out, InterceptStatus::kAborted,
                     "the strike point lies past the exit margin");
    phase_ = InterceptPhase::kStrike;
  }

  // kStrike / kClose: to the predicted point, at rest
  out.pose = Pose::Identity();
  out.pose.linear() = q_strike_.normalized().toRotationMatrix();
  out.pose.translation() = strike_.point;
  out.phase = phase_;
  const double ahead = belt_.direction.dot(strike_.point - g);  // part's grasp still to come [m]
  out.time_to_go_s = std::max(0.0, ahead / std::max(1e-9, belt_.direction.dot(now.v)));
  if (phase_ == InterceptPhase::kClose) {
    out.close_gripper = true;
    return InterceptStatus::kGrasping;
  }
  const bool arrived = (p_tool - strike_.point).norm() < params_.arrive_tol_m;
  if (arrived && (g - p_tool).norm() < params_.capture_tol_m &&
      belt_.direction.dot(p_tool - g) < params_.close_lead_m) {
    phase_ = InterceptPhase::kClose;
    out.phase = phase_;
    out.close_gripper = true;
    return InterceptStatus::kGrasping;
  }
  // the part passed the strike point: missed (the thesis arm has no second prediction)
  if (-ahead > params_.capture_tol_m)
    return retreat(tool, out, InterceptStatus::kAborted, "the part passed the strike point");
  return InterceptStatus::kTracking;
}

RendezvousPlanner::RendezvousPlanner(const RendezvousParams& params, const BeltFrame& belt) noexcept
    : params_(params), belt_(belt) {}

void RendezvousPlanner::start(const Pose& T_part_tool, double t) noexcept {
  T_part_tool_ = T_part_tool;
  phase_ = InterceptPhase::kApproach;
  t_close_ = t_lift_ = t;
  retreat_set_ = false;
}

InterceptStatus RendezvousPlanner::retreat(const ToolState& tool, MotionTarget& out) noexcept {
  phase_ = InterceptPhase::kRetreat;
  retreat_target(tool, belt_, params_.retreat_height_m, retreat_set_, p_retreat_, q_hold_, out);
  return InterceptStatus::kAborted;
}

InterceptStatus RendezvousPlanner::update(const PartEstimate& part, const ToolState& tool, double t,
                                          MotionTarget& out) noexcept {
  if (phase_ == InterceptPhase::kRetreat) return retreat(tool, out);
  if (!finite_tool(tool) || !std::isfinite(t)) {
    (void)retreat(tool, out);
    return InterceptStatus::kBadInput;
  }
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d p_tool = tool.T_base_tool.translation();
  const double z_floor = belt_.surface_z + params_.min_tool_height_m;

  if (phase_ == InterceptPhase::kLift || phase_ == InterceptPhase::kDone) {
    // the part is in the hand: the estimate no longer matters
    const double T = params_.lift_blend_s;
    const double tau = T > 0 ? (t - t_lift_) / T : 1.0;
    const Eigen::Vector3d p =
        p_lift0_ + v_lift0_ * (T * (std::clamp(tau, 0.0, 1.0) - smoothstep_integral(tau))) +
        params_.lift_height_m * up;
    out.pose = Pose::Identity();
    out.pose.linear() = q_hold_.normalized().toRotationMatrix();
    out.pose.translation() = p;
    set_linear_velocity(out, v_lift0_ * (1.0 - smoothstep(tau)));
    out.close_gripper = true;
    out.time_to_go_s = 0;
    if (tau >= 1.0 && (p_tool - p).norm() < params_.hover_pos_tol_m) phase_ = InterceptPhase::kDone;
    out.phase = phase_;
    return phase_ == InterceptPhase::kDone ? InterceptStatus::kDone : InterceptStatus::kLifting;
  }

  if (!finite_part(part)) {
    if (phase_ == InterceptPhase::kClose) {  // keep the last matched motion while closing
      out.pose = close_pose_;
      out.pose.translation() += close_v_ * (t - t_close_pose_);
      set_linear_velocity(out, close_v_);
      out.close_gripper = true;
      if (t - t_close_ >= params_.close_time_s) {
        phase_ = InterceptPhase::kLift;
        t_lift_ = t;
        p_lift0_ = p_tool;
        v_lift0_ = close_v_;
        q_hold_ = Eigen::Quaterniond(close_pose_.linear());
      }
      out.phase = phase_;
      return InterceptStatus::kGrasping;
    }
    return retreat(tool, out);
  }

  PartEstimate now = part;
  now.p = part.p + (t - part.t) * part.v;
  const Pose G = grasp_pose(now, T_part_tool_);
  const Eigen::Vector3d g = G.translation();
  const Eigen::Vector3d v = now.v;
  const double s = belt_.s_of(now.p);
  const Eigen::Vector3d hover = g + params_.hover_height_m * up;

  // feasibility of what is left (to the grasp, plus closing); conservative bound
  const double extra = phase_ == InterceptPhase::kClose
                           ? std::max(0.0, params_.close_time_s - (t - t_close_))
                           : params_.close_time_s;
  const Eigen::Vector3d via = phase_ == InterceptPhase::kApproach ? hover : g;
  Feasibility f = rendezvous_feasibility(p_tool, tool.v, via, v, belt_, s, params_.limits, 0.0,
                                         params_.exit_margin_m);
  const double vr = params_.limits.v_max_mps - v.norm();
  if (phase_ == InterceptPhase::kApproach)  // then down the hover height, rest to rest
    f.t_bound_s += rest_to_rest_time(params_.hover_height_m, vr, params_.limits.a_max_mps2);
  f.t_bound_s *= params_.bound_slack;
  f.s_end_m = s + belt_.direction.dot(v) * (f.t_bound_s + extra);
  f.feasible = std::isfinite(f.t_bound_s) && f.s_end_m <= belt_.s_exit - params_.exit_margin_m;
  if (phase_ != InterceptPhase::kClose && !f.feasible) return retreat(tool, out);
  last_bound_s_ = f.t_bound_s;

  // the point to meet as it is now; the follower leads it (see update()'s contract)
  out.time_to_go_s = intercept_time(p_tool, tool.v, via, v, params_.limits);
  out.close_gripper = false;
  set_linear_velocity(out, v);

  if (phase_ == InterceptPhase::kApproach) {
    Eigen::Vector3d target = hover;
    target.z() = std::max(target.z(), z_floor);
    out.pose = with_position(G, target);
    if ((p_tool - hover).norm() < params_.hover_pos_tol_m &&
        (tool.v - v).norm() < params_.hover_vel_tol_mps)
      phase_ = InterceptPhase::kDescend;
    out.phase = phase_;
    return InterceptStatus::kTracking;
  }
  if (phase_ == InterceptPhase::kDescend) {
    Eigen::Vector3d target = g;
    target.z() = std::max(g.z(), z_floor);  // the grasp height itself; never into the belt
    out.pose = with_position(G, target);
    if ((p_tool - g).norm() < params_.pos_tol_m && (tool.v - v).norm() < params_.vel_tol_mps) {
      phase_ = InterceptPhase::kClose;
      t_close_ = t;
      close_pose_ = with_position(G, target);
      close_v_ = v;
      t_close_pose_ = t;
      out.close_gripper = true;
      out.phase = phase_;
      return InterceptStatus::kGrasping;
    }
    out.phase = phase_;
    return InterceptStatus::kTracking;
  }
  // kClose: keep matching the part while the fingers close, then lift
  Eigen::Vector3d target = g;
  target.z() = std::max(g.z(), z_floor);
  out.pose = with_position(G, target);
  out.close_gripper = true;
  out.time_to_go_s = 0;
  close_pose_ = out.pose;
  close_v_ = v;
  t_close_pose_ = t;
  if (t - t_close_ >= params_.close_time_s) {
    phase_ = InterceptPhase::kLift;
    t_lift_ = t;
    p_lift0_ = p_tool;
    v_lift0_ = v;
    q_hold_ = Eigen::Quaterniond(G.linear());
  }
  out.phase = phase_;
  return InterceptStatus::kGrasping;
}

}  // namespace trackpick::tracking
