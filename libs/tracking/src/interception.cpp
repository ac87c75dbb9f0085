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

double relative_speed(const Eigen::Vector3d& v_part, const Eigen::Vector3d& d,
                      double v_max) noexcept {
  // largest s with |v_part + s d| <= v_max (d a unit vector): the positive root of
  // s² + 2 (v·d) s + |v|² − v_max² = 0
  const double vd = v_part.dot(d);
  const double disc = vd * vd + v_max * v_max - v_part.squaredNorm();
  if (!(disc > 0)) return 0.0;
  return std::max(0.0, -vd + std::sqrt(disc));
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
  // drift w²/2a along w), then rest-to-rest over the remaining distance along its direction at
  // the relative speed the tool speed limit leaves along it
  const Eigen::Vector3d w_vec = v_tool - v_part;
  const double w = w_vec.norm();
  const double t1 = w / a;
  const Eigen::Vector3d drift =
      w > 0 ? Eigen::Vector3d(w_vec * (w / (2.0 * a))) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d rest = p_target - p_tool - drift;
  const double D = rest.norm();
  const double T2 =
      D > 0 ? rest_to_rest_time(D, relative_speed(v_part, rest / D, limits.v_max_mps), a) : 0.0;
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

double speed_up_distance(double v, double a, double j) noexcept {
  if (!(v > 0) || !(a > 0) || !(j > 0)) return 0.0;
  const double t = v >= a * a / j ? v / a + a / j : 2.0 * std::sqrt(v / j);
  return 0.5 * v * t;
}

namespace {
// the straight-line profile of line_profile(): an acceleration-limited base profile (speed-up
// from w0, cruise, braking to rest) averaged over a window tau_j = a/j, which limits the jerk
// (the average of a speed is within its bounds, so are speed and acceleration); the base
// starts w0·tau_j/2 ahead (so the average is 0 at the start with speed w0 and no acceleration)
// and covers D − w0·tau_j/2; the average ends at D, tau_j after the base
struct LineProfile {
  double w0 = 0, vp = 0, a_up = 0, a_brake = 0, t1 = 0, t2 = 0, t3 = 0, d1 = 0, d2 = 0;
  double offset = 0, length = 0, tau_j = 0;
  bool valid = false;
  double base_end() const noexcept { return t1 + t2 + t3; }
  double duration() const noexcept { return base_end() + tau_j; }
  // the base profile's position at u (u < 0: at the start speed)
  double base(double u) const noexcept {
    if (u <= 0) return offset + w0 * u;
    if (u < t1) return offset + w0 * u + 0.5 * a_up * u * u;
    if (u < t1 + t2) return offset + d1 + vp * (u - t1);
    if (u < base_end()) {
      const double r = u - t1 - t2;
      return offset + d1 + d2 + vp * r - 0.5 * a_brake * r * r;
    }
    return offset + length;
  }
};
LineProfile plan_line(double D, double w0, double v_max, double a_max, double j_max) noexcept {
  LineProfile p;
  if (!(D > 0) || !(v_max > 0) || !(a_max > 0)) return p;
  p.w0 = std::clamp(w0, 0.0, v_max);
  p.tau_j = j_max > 0 && std::isfinite(j_max) ? a_max / j_max : 0.0;
  p.offset = std::min(0.5 * p.w0 * p.tau_j, 0.5 * D);
  p.length = D - p.offset;
  p.a_up = p.a_brake = a_max;
  double vp = std::sqrt(a_max * p.length + 0.5 * p.w0 * p.w0);
  if (vp < p.w0) {  // too short to speed up: braking from the start, to rest at the end
    vp = p.w0;
    p.a_brake = p.w0 * p.w0 / (2.0 * p.length);
  }
  p.vp = std::min(vp, v_max);
  p.t1 = (p.vp - p.w0) / p.a_up;
  p.d1 = (p.vp * p.vp - p.w0 * p.w0) / (2.0 * p.a_up);
  const double d3 = p.vp * p.vp / (2.0 * p.a_brake);
  p.d2 = std::max(0.0, p.length - p.d1 - d3);
  p.t2 = p.vp > 0 ? p.d2 / p.vp : 0.0;
  p.t3 = p.vp > 0 ? p.vp / p.a_brake : 0.0;
  p.valid = p.vp > 0;
  return p;
}
double line_duration(double D, double w0, double v_max, double a_max, double j_max) noexcept {
  if (!(D > 0)) return 0.0;
  const LineProfile p = plan_line(D, w0, v_max, a_max, j_max);
  return p.valid ? p.duration() : kInf;
}
}  // namespace

void line_profile(double tau, double D, double w0, double v_max, double a_max, double j_max,
                  double& s, double& sd) noexcept {
  s = 0;
  sd = 0;
  if (!(D > 0)) return;
  const LineProfile p = plan_line(D, w0, v_max, a_max, j_max);
  if (!p.valid || !(tau < p.duration())) {
    s = D;
    return;
  }
  if (!(p.tau_j > 0)) {  // no jerk limit: the base itself
    const double h = 1e-6;
    s = p.base(tau);
    sd = tau <= 0 ? p.w0 : (p.base(tau + h) - p.base(tau - h)) / (2 * h);
    return;
  }
  tau = std::max(tau, 0.0);
  // the average of the base over [tau − tau_j, tau]: Simpson's rule between its breakpoints is
  // exact (the base is piecewise quadratic)
  const double lo = tau - p.tau_j;
  const double cuts[4] = {0.0, p.t1, p.t1 + p.t2, p.base_end()};
  double a = lo, sum = 0;
  for (int i = 0; i <= 4; ++i) {
    const double b = i < 4 ? std::clamp(cuts[i], lo, tau) : tau;
    if (b > a) {
      sum += (b - a) / 6.0 * (p.base(a) + 4.0 * p.base(0.5 * (a + b)) + p.base(b));
      a = b;
    }
  }
  s = std::clamp(sum / p.tau_j, 0.0, D);
  sd = std::max(0.0, (p.base(tau) - p.base(lo)) / p.tau_j);
}

ThesisStrike thesis_strike(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                           const Eigen::Vector3d& g, const Eigen::Vector3d& v_cnvr, double v_arm,
                           double a_arm, double j_arm, double join_m) noexcept {
  ThesisStrike st;
  const double vc = v_cnvr.norm();
  if (!p_tool.allFinite() || !v_tool.allFinite() || !g.allFinite() || !v_cnvr.allFinite() ||
      !(a_arm > 0) || !(v_arm > vc) || !std::isfinite(join_m) || join_m < 0)
    return st;
  const Eigen::Vector3d ahead =
      vc > 0 ? Eigen::Vector3d(v_cnvr / vc * join_m) : Eigen::Vector3d::Zero();
  // the straight line from the tool to P(T) = g + v T + join: its speed component along the
  // line at the start, speed-up to v_arm, cruise, braking to rest (line_profile); the part
  // covers v T meanwhile. g(T) = line_time(T) − T ≥ 0 at T = 0 and < 0 for large T (its slope
  // is ≤ |v|/v_arm − 1 < 0 once cruising): the smallest root by bisection
  const auto line_time = [&](double T) noexcept {
    const Eigen::Vector3d d = g + ahead + v_cnvr * T - p_tool;
    const double D = d.norm();
    if (D < 1e-12) return 0.0;
    return line_duration(D, std::max(0.0, v_tool.dot(d) / D), v_arm, a_arm, j_arm);
  };
  double lo = 0, hi = 10.0;  // [s]: far longer than any move over a 1 m belt
  if (!(line_time(hi) - hi < 0)) return st;
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (line_time(mid) - mid > 0 ? lo : hi) = mid;
  }
  st.feasible = true;
  st.move_time_s = hi;
  st.point = g + ahead + v_cnvr * hi;
  st.compensation_m = vc * hi + (vc > 0 ? join_m : 0.0);
  const Eigen::Vector3d d = st.point - p_tool;
  st.start_speed_mps = d.norm() > 1e-12 ? std::clamp(v_tool.dot(d) / d.norm(), 0.0, v_arm) : 0.0;
  return st;
}

const char* to_string(InterceptPhase p) noexcept {
  switch (p) {
    case InterceptPhase::kFollow:
      return "follow";
    case InterceptPhase::kStrike:
      return "strike";
    case InterceptPhase::kApproach:
      return "approach";
    case InterceptPhase::kDescend:
      return "descend";
    case InterceptPhase::kClose:
      return "close";
    case InterceptPhase::kLift:
      return "lift";
    case InterceptPhase::kDone:
      return "done";
    case InterceptPhase::kRetreat:
      return "retreat";
  }
  return "?";
}

bool at_rest_at(const ToolState& tool, const Eigen::Vector3d& p, double pos_tol_m,
                double speed_tol_mps) noexcept {
  return (tool.T_base_tool.translation() - p).norm() < pos_tol_m && tool.v.norm() < speed_tol_mps;
}

ThesisInterceptor::ThesisInterceptor(const ThesisParams& params, const BeltFrame& belt) noexcept
    : params_(params), belt_(belt) {}

void ThesisInterceptor::start(const Pose& T_part_tool) noexcept {
  T_part_tool_ = T_part_tool;
  phase_ = InterceptPhase::kFollow;
  strike_ = ThesisStrike{};
  s_strike_ = t_strike_ = t_join_ = join_time_ = line_length_ = t_brake_ = 0;
  closing_ = false;
  t_closing_ = 0;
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
  if (!finite_tool(tool) || !std::isfinite(t))
    return retreat(tool, out, InterceptStatus::kBadInput, "no valid part estimate or tool state");
  if (phase_ == InterceptPhase::kLift || phase_ == InterceptPhase::kDone) {
    // straight up from where the close ended, at rest there (the part no longer matters)
    out.pose = T_lift_;
    out.velocity.setZero();
    out.close_gripper = true;
    out.phase = InterceptPhase::kLift;
    out.time_to_go_s = 0;
    if (phase_ == InterceptPhase::kDone || at_rest_at(tool, T_lift_.translation())) {
      phase_ = InterceptPhase::kDone;
      return InterceptStatus::kDone;
    }
    return InterceptStatus::kLifting;
  }
  if (!finite_part(part)) {
    if (!closing_)
      return retreat(tool, out, InterceptStatus::kBadInput, "no valid part estimate or tool state");
    // lost while the fingers close on it: they go on closing, the arm on with the part's last
    // velocity from where it is
    out.pose = tool.T_base_tool;
    set_linear_velocity(out, v_close_);
    out.close_gripper = true;
    out.phase = phase_;
    out.time_to_go_s = 0;
    if (t - t_closing_ >= params_.close_time_s) {
      phase_ = InterceptPhase::kLift;
      T_lift_ = tool.T_base_tool;
      T_lift_.translation().z() += params_.lift_height_m;
    }
    return InterceptStatus::kGrasping;
  }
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
    const Eigen::Vector3d above = g + params_.hover_height_m * up;
    if (s < params_.strike_s_m || (p_tool - above).head<2>().norm() > params_.align_tol_m) {
      // directly above the part with its velocity
      out.pose = with_position(G, above);
      set_linear_velocity(out, now.v);
      out.phase = phase_;
      out.time_to_go_s = 0;
      return InterceptStatus::kTracking;
    }
    // past the threshold: the one prediction; the arm will stand at the strike point when the
    // part's grasp is the speed-up distance short of it
    const double v_along = belt_.direction.dot(now.v);
    const double join = speed_up_distance(v_along, params_.a_arm_mps2, params_.j_arm_mps3);
    strike_ = thesis_strike(p_tool, tool.v, g, now.v, params_.v_arm_mps, params_.a_arm_mps2,
                            params_.j_arm_mps3, join);
    s_strike_ = s;
    t_strike_ = t;
    q_strike_ = Eigen::Quaterniond(G.linear());
    if (!strike_.feasible || v_along <= 0)
      return retreat(tool, out, InterceptStatus::kAborted, "no strike: velocity ratio <= 1");
    if (s + strike_.compensation_m > belt_.s_exit - params_.exit_margin_m)
      return retreat(tool, out, InterceptStatus::kAborted,
                     "the strike point lies past the exit margin");
    // the close (from the join, the speed-up distance past the strike point, for close_time_s
    // with the part) and the lift straight up from where it ends: inside the reach (seed 1 eye
    // to hand part 48, recognized downstream: the close ended past it, and the lift ran joint 6
    // into its limit — a safety stop)
    if (s + strike_.compensation_m + join + v_along * params_.close_time_s > belt_.s_exit)
      return retreat(tool, out, InterceptStatus::kAborted, "the close would end past the reach");
    line_p0_ = p_tool;
    line_length_ = (strike_.point - p_tool).norm();
    line_dir_ = line_length_ > 1e-12 ? Eigen::Vector3d((strike_.point - p_tool) / line_length_)
                                     : Eigen::Vector3d::Zero();
    {
      const LineProfile lp = plan_line(line_length_, strike_.start_speed_mps, params_.v_arm_mps,
                                       params_.a_arm_mps2, params_.j_arm_mps3);
      t_brake_ = lp.valid ? lp.t1 + lp.t2 : 0.0;  // the base profile's braking begins
    }
    phase_ = InterceptPhase::kStrike;
  }

  if (phase_ == InterceptPhase::kStrike) {
    // along the straight line to the predicted point as the prediction timed it, then at rest
    // there
    // (the braking itself with the point at rest: the follower plans a stop there, where a
    // point that slows down is joined late, past it, and then from behind)
    double sl = line_length_, sdl = 0;
    if (t - t_strike_ < t_brake_)
      line_profile(t - t_strike_, line_length_, strike_.start_speed_mps, params_.v_arm_mps,
                   params_.a_arm_mps2, params_.j_arm_mps3, sl, sdl);
    out.pose = Pose::Identity();
    out.pose.linear() = q_strike_.normalized().toRotationMatrix();
    out.pose.translation() = line_p0_ + line_dir_ * sl;
    set_linear_velocity(out, line_dir_ * sdl);
    out.phase = phase_;
    const double ahead = belt_.direction.dot(strike_.point - g);  // part's grasp still to come
    out.time_to_go_s = std::max(0.0, ahead / std::max(1e-9, belt_.direction.dot(now.v)));
    // at the strike point with the part the speed-up distance short of the tool: move with it
    const double short_of_tool = belt_.direction.dot(p_tool - g);
    const Eigen::Vector3d across = (p_tool - g) - short_of_tool * belt_.direction;
    const double v_rel = std::max(0.0, belt_.direction.dot(now.v - tool.v));
    const double join = speed_up_distance(v_rel, params_.a_arm_mps2, params_.j_arm_mps3);
    const bool arrived = (p_tool - strike_.point).norm() < params_.arrive_tol_m;
    if (!(arrived && short_of_tool <= join && short_of_tool > -params_.capture_tol_m &&
          across.norm() < params_.capture_tol_m)) {
      // the part passed the strike point: missed (the thesis arm has no second prediction)
      if (-ahead > params_.capture_tol_m)
        return retreat(tool, out, InterceptStatus::kAborted, "the part passed the strike point");
      return InterceptStatus::kTracking;
    }
    phase_ = InterceptPhase::kClose;
    t_join_ = t;
    join_time_ = v_rel > 0 ? 2.0 * join / v_rel : 0.0;  // the speed-up's duration
  }

  // kClose: with the part (its grasp pose and velocity); the fingers close once over it
  out.pose = G;
  set_linear_velocity(out, now.v);
  out.phase = phase_;
  out.time_to_go_s = 0;
  v_close_ = now.v;
  if (closing_ && t - t_closing_ >= params_.close_time_s) {
    // closed: this cycle still with the part, the next ones the lift
    phase_ = InterceptPhase::kLift;
    T_lift_ = tool.T_base_tool;
    T_lift_.translation().z() += params_.lift_height_m;
  } else if (!closing_) {
    // over the grasp and moving with it: the fingers meet the part without a relative motion (a
    // tool at rest that the grasp passes under is within close_tol too, and catches up at the
    // cap); at the latest close_wait_s after the join
    const bool over = (g - p_tool).norm() < params_.close_tol_m || t - t_join_ >= join_time_;
    const bool with_part = (tool.v - now.v).norm() < params_.close_speed_tol_mps;
    if ((over && with_part) || t - t_join_ >= params_.close_wait_s) {
      closing_ = true;
      t_closing_ = t;
    }
  }
  out.close_gripper = closing_;
  return closing_ ? InterceptStatus::kGrasping : InterceptStatus::kTracking;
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
  if (phase_ == InterceptPhase::kApproach)  // then down the hover height, rest to rest
    f.t_bound_s +=
        rest_to_rest_time(params_.hover_height_m, relative_speed(v, -up, params_.limits.v_max_mps),
                          params_.limits.a_max_mps2);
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
