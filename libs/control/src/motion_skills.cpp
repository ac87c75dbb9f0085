#include "trackpick/control/motion_skills.hpp"

#include <algorithm>
#include <cmath>

#include "trackpick/common/error.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::control {
namespace {

constexpr double kDt = 1e-9 * static_cast<double>(kPeriodNs);

// per-axis limits whose vector norm is `total`, shared out along `dir` (straight-line motion:
// the axis velocities of a phase-synchronized motion are proportional to dir); axes without
// motion keep a small share so the OTG input stays valid
Eigen::Vector3d share_along(const Eigen::Vector3d& dir, double total) noexcept {
  constexpr double floor_share = 0.02;
  const double n = dir.norm();
  Eigen::Vector3d w = n > 1e-12 ? Eigen::Vector3d(dir.cwiseAbs() / n) : Eigen::Vector3d::Ones();
  w = w.cwiseMax(floor_share);
  return total * w / w.norm();
}

template <std::size_t N>
void set_state(motion::OtgInput<N>& in, const Eigen::Matrix<double, static_cast<int>(N), 1>& p,
               const Eigen::Matrix<double, static_cast<int>(N), 1>& v,
               const Eigen::Matrix<double, static_cast<int>(N), 1>& a) noexcept {
  for (std::size_t i = 0; i < N; ++i) {
    in.current_position[i] = p[static_cast<int>(i)];
    in.current_velocity[i] = v[static_cast<int>(i)];
    in.current_acceleration[i] = a[static_cast<int>(i)];
  }
}

template <std::size_t N>
Eigen::Matrix<double, static_cast<int>(N), 1> to_eigen(const motion::DofVector<N>& v) noexcept {
  Eigen::Matrix<double, static_cast<int>(N), 1> out;
  for (std::size_t i = 0; i < N; ++i) out[static_cast<int>(i)] = v[i];
  return out;
}

// tool state (coordinates relative to R_ref, their rates) of a joint reference
void tool_state(ArmKinematics& kin, const JointReference& ref, const Eigen::Matrix3d& R_ref,
                Vector6d& x, Vector6d& xd, Vector6d& xdd) noexcept {
  Pose T;
  Jacobian J;
  kin.tool_and_jacobian_at(ref.q, T, J);
  x = tool_coordinates(T, R_ref);
  xd = J * ref.qd;
  xdd = J * ref.qdd;  // the J-dot term is dropped: small at the start of a motion
}

}  // namespace

double joint_speed_factor(ArmKinematics& kin, const JointVector& q, const Vector6d& twist,
                          const JointVector& v_max, double fraction) noexcept {
  Pose T;
  Jacobian J;
  kin.tool_and_jacobian_at(q, T, J);
  // damped least squares: qd = J^T (J J^T + l I)^-1 twist
  const Matrix6d A = J * J.transpose() + 1e-6 * Matrix6d::Identity();
  const JointVector qd = J.transpose() * A.ldlt().solve(twist);
  double f = 1.0;
  for (int i = 0; i < kDof; ++i) {
    if (std::abs(qd[i]) > 1e-12) f = std::min(f, fraction * v_max[i] / std::abs(qd[i]));
  }
  return f;
}

Vector6d tool_coordinates(const Pose& T, const Eigen::Matrix3d& R_ref) noexcept {
  Vector6d x;
  x.head<3>() = T.translation();
  x.tail<3>() = rotation_vector(T.linear() * R_ref.transpose());
  return x;
}

Pose tool_pose_from_coordinates(const Vector6d& x, const Eigen::Matrix3d& R_ref) noexcept {
  Pose T = Pose::Identity();
  T.translation() = x.head<3>();
  T.linear() = rotation_from_vector(x.tail<3>()) * R_ref;
  return T;
}

JointMotionLimits JointMotionLimits::from_model(const robot::RobotModel& model) {
  const int n = model.dof();
  if (n < kMinDof || n > kMaxDof)
    throw ConfigError(model.source, "joints",
                      "expected " + std::to_string(kMinDof) + " or " + std::to_string(kMaxDof) +
                          " joints, the model has " + std::to_string(n));
  JointMotionLimits l;
  for (int i = 0; i < kDof; ++i) {
    if (i >= n) {  // an inert slot: stays at 0, any positive limits do
      l.v_max[i] = l.a_max[i] = l.j_max[i] = 1.0;
      l.q_lower[i] = -kInertLimit;
      l.q_upper[i] = kInertLimit;
      continue;
    }
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    l.v_max[i] = j.max_velocity;
    l.a_max[i] = j.max_acceleration;
    l.j_max[i] = j.max_jerk;
    l.q_lower[i] = j.lower;
    l.q_upper[i] = j.upper;
    if (!(l.v_max[i] > 0 && l.a_max[i] > 0 && l.j_max[i] > 0)) {
      throw ConfigError(model.source, "joints[" + std::to_string(i) + "]",
                        "max_velocity, max_acceleration and max_jerk must be > 0 for motion");
    }
  }
  return l;
}

// ---------------------------------------------------------------- JointMove

JointMove::JointMove(const JointMotionLimits& limits)
    : limits_(limits), otg_(kDt), ahead_otg_(kDt) {}

bool JointMove::set_target(const JointVector& q_target, double speed_factor) noexcept {
  ahead_.valid = false;
  if (!q_target.allFinite()) {
    error_ = "target not finite";
    return false;
  }
  if ((q_target.array() < limits_.q_lower.array()).any() ||
      (q_target.array() > limits_.q_upper.array()).any()) {
    error_ = "target outside the joint limits";
    return false;
  }
  if (!(speed_factor > 0 && speed_factor <= 1)) {
    error_ = "speed factor outside (0, 1]";
    return false;
  }
  target_ = q_target;
  speed_ = speed_factor;
  error_ = "";
  return true;
}

void JointMove::init_input(motion::OtgInput<kDof>& in, const JointReference& from) const noexcept {
  set_state<kDof>(in, from.q, from.qd, from.qdd);
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    in.target_position[k] = target_[i];
    in.target_velocity[k] = 0;
    in.target_acceleration[k] = 0;
  }
  in.control_interface = motion::Interface::Position;
  in.synchronization = motion::Synchronization::Time;
}

void JointMove::set_limits(motion::OtgInput<kDof>& in, double c) const noexcept {
  // the speed factor scales v, a and j alike (as CartesianMove does); the tool-speed cap c is a
  // time scaling on top: v x c, a x c^2, j x c^3 keeps the path and slows it uniformly. That holds
  // for a motion from rest only: from a moving reference (a JointMove preempting a running skill)
  // a and j cut by c^2, c^3 would brake the arm far past where it goes (tens of degrees), so
  // there the cap scales v alone
  bool moving = false;
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    moving = moving || std::abs(in.current_velocity[k]) > 1e-3 * limits_.v_max[i] ||
             std::abs(in.current_acceleration[k]) > 1e-2 * limits_.a_max[i];
  }
  const bool v_only = moving || cap_mode_ == CapMode::velocity;
  const double ca = v_only ? 1.0 : c * c, cj = v_only ? 1.0 : c * c * c;
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    in.max_velocity[k] = limits_.v_max[i] * speed_ * c;
    in.max_acceleration[k] = limits_.a_max[i] * speed_ * ca;
    in.max_jerk[k] = limits_.j_max[i] * speed_ * cj;
  }
}

double JointMove::plan_cap(motion::Otg<kDof>& otg, motion::OtgInput<kDof>& in,
                           motion::Trajectory<kDof>& plan, ArmKinematics& kin,
                           double& peak) const noexcept {
  // peak tool speed of the planned motion, sampled at 31 inner points
  auto sample_peak = [&]() noexcept {
    motion::OtgError err;
    if (motion::is_error(otg.calculate(in, plan, err))) return 0.0;
    const double T = plan.duration();
    constexpr int kSamples = 32;
    double p_max = 0;
    motion::DofVector<kDof> p, v, a, j;
    for (int k = 1; k < kSamples; ++k) {
      plan.at_time(T * k / kSamples, p, v, a, j);
      Pose X;
      Jacobian J;
      kin.tool_and_jacobian_at(to_eigen<kDof>(p), X, J);
      p_max = std::max(p_max, (J.topRows<3>() * to_eigen<kDof>(v)).norm());
    }
    return p_max;
  };
  double c = 1.0;
  set_limits(in, c);
  peak = 0;
  // the peak tool speed scales with c (time scaling; about so with the velocities alone capped);
  // further rounds absorb the sampling and, capping the velocities alone, the changed profiles
  const int rounds = cap_mode_ == CapMode::velocity ? 6 : 3;
  bool planned = false;  // `plan` is the one at c
  for (int round = 0; round < rounds; ++round) {
    peak = sample_peak();
    planned = true;
    if (peak <= tool_speed_limit_) break;
    c = std::max(0.05, c * 0.98 * tool_speed_limit_ / peak);
    set_limits(in, c);
    planned = false;
  }
  if (!planned) {
    motion::OtgError err;
    (void)otg.calculate(in, plan, err);
  }
  return c;
}

void JointMove::prepare(const JointReference* from, ArmKinematics& kin) noexcept {
  ahead_.valid = false;
  if (from == nullptr || !(tool_speed_limit_ > 0)) return;
  init_input(ahead_in_, *from);
  ahead_.from = *from;
  ahead_.c = plan_cap(ahead_otg_, ahead_in_, ahead_plan_, kin, ahead_.peak);
  ahead_.valid = true;
}

bool JointMove::start(const SkillContext& ctx) noexcept {
  const JointReference& r = *ctx.last_ref;
  init_input(in_, r);
  double c = 1.0;
  planned_tool_speed_ = 0;
  cap_ahead_ = false;
  if (tool_speed_limit_ > 0) {
    // the cap planned off the RT thread holds for exactly the reference it was planned from
    if (ahead_.valid && ahead_.from.q == r.q && ahead_.from.qd == r.qd &&
        ahead_.from.qdd == r.qdd) {
      c = ahead_.c;
      planned_tool_speed_ = ahead_.peak;
      cap_ahead_ = true;
    } else if (ctx.kinematics != nullptr) {
      c = plan_cap(otg_, in_, plan_, *ctx.kinematics, planned_tool_speed_);
    }
  }
  set_limits(in_, c);
  applied_speed_ = speed_ * c;
  duration_ = 0;
  return true;
}

SkillStatus JointMove::update(const SkillContext&, SkillOutput& out) noexcept {
  const motion::Result r = otg_.update(in_, out_);
  if (motion::is_error(r)) {
    error_ = "trajectory generation failed";
    return SkillStatus::failed;
  }
  if (out_.new_calculation) duration_ = out_.trajectory.duration();
  out.cartesian = false;
  out.joint.q = to_eigen<kDof>(out_.new_position);
  out.joint.qd = to_eigen<kDof>(out_.new_velocity);
  out.joint.qdd = to_eigen<kDof>(out_.new_acceleration);
  out_.pass_to_input(in_);
  return r == motion::Result::Finished ? SkillStatus::done : SkillStatus::running;
}

// ---------------------------------------------------------------- CartesianMove

CartesianMove::CartesianMove(const JointMotionLimits& joints, const ToolMotionLimits& limits)
    : joints_(joints), limits_(limits), otg_(kDt) {}

bool CartesianMove::set_target(const Pose& T, double speed_factor) noexcept {
  if (!T.matrix().allFinite()) {
    error_ = "target not finite";
    return false;
  }
  const Eigen::Matrix3d R = T.linear();
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6) ||
      R.determinant() < 0) {
    error_ = "target rotation not orthonormal";
    return false;
  }
  if (!(speed_factor > 0 && speed_factor <= 1)) {
    error_ = "speed factor outside (0, 1]";
    return false;
  }
  target_ = T;
  speed_ = speed_factor;
  error_ = "";
  return true;
}

bool CartesianMove::start(const SkillContext& ctx) noexcept {
  Pose T0;
  Jacobian J;
  ctx.kinematics->tool_and_jacobian_at(ctx.last_ref->q, T0, J);
  start_pose_ = T0;
  R_ref_ = T0.linear();
  Vector6d x, xd, xdd;
  tool_state(*ctx.kinematics, *ctx.last_ref, R_ref_, x, xd, xdd);
  set_state<6>(in_, x, xd, xdd);
  const Vector6d goal = tool_coordinates(target_, R_ref_);
  const Eigen::Vector3d dp = goal.head<3>() - x.head<3>();
  const Eigen::Vector3d dr = goal.tail<3>() - x.tail<3>();
  // joint velocity check along the line: IK at five points (warm-started), J^+ of the motion
  // direction; the slowest point sets the speed
  double s = speed_;
  {
    const double len = dp.norm(), ang = dr.norm();
    Vector6d unit = Vector6d::Zero();  // tool twist per unit speed factor at full speed
    if (len > 1e-9) {
      unit.head<3>() = dp / len * limits_.v_max;
      unit.tail<3>() = dr / len * limits_.v_max;  // rotation keeps pace with the position
    } else if (ang > 1e-9) {
      unit.tail<3>() = dr / ang * limits_.w_max;
    }
    JointVector q = ctx.last_ref->q, q_next;
    for (int k = 0; k <= 4; ++k) {
      const double u = 0.25 * k;
      Vector6d xk = x;
      xk.head<3>() += u * dp;
      xk.tail<3>() += u * dr;
      if (k > 0 && ctx.kinematics->solve(tool_pose_from_coordinates(xk, R_ref_), q, q_next) ==
                       IkOutcome::ok) {
        q = q_next;
      } else if (k > 0) {
        continue;  // the core's IK reports an unreachable point when the motion gets there
      }
      s = std::min(s, speed_ * joint_speed_factor(*ctx.kinematics, q, unit, joints_.v_max, 0.9));
    }
  }
  line_speed_ = limits_.v_max * s;
  const Eigen::Vector3d v = share_along(dp, limits_.v_max * s),
                        a = share_along(dp, limits_.a_max * s),
                        j = share_along(dp, limits_.j_max * s);
  const Eigen::Vector3d w = share_along(dr, limits_.w_max * s),
                        dw = share_along(dr, limits_.dw_max * s),
                        jw = share_along(dr, limits_.jw_max * s);
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    in_.max_velocity[k] = v[i];
    in_.max_acceleration[k] = a[i];
    in_.max_jerk[k] = j[i];
    in_.max_velocity[k + 3] = w[i];
    in_.max_acceleration[k + 3] = dw[i];
    in_.max_jerk[k + 3] = jw[i];
  }
  for (std::size_t k = 0; k < 6; ++k) {
    in_.target_position[k] = goal[static_cast<int>(k)];
    in_.target_velocity[k] = 0;
    in_.target_acceleration[k] = 0;
  }
  in_.control_interface = motion::Interface::Position;
  in_.synchronization = motion::Synchronization::Phase;
  duration_ = 0;
  return true;
}

SkillStatus CartesianMove::update(const SkillContext&, SkillOutput& out) noexcept {
  const motion::Result r = otg_.update(in_, out_);
  if (motion::is_error(r)) {
    error_ = "trajectory generation failed";
    return SkillStatus::failed;
  }
  if (out_.new_calculation) duration_ = out_.trajectory.duration();
  const Vector6d x = to_eigen<6>(out_.new_position);
  out.cartesian = true;
  out.cart.T_base_tool = tool_pose_from_coordinates(x, R_ref_);
  out.cart.twist = to_eigen<6>(out_.new_velocity);
  out.cart.accel = to_eigen<6>(out_.new_acceleration);
  out_.pass_to_input(in_);
  return r == motion::Result::Finished ? SkillStatus::done : SkillStatus::running;
}

// ---------------------------------------------------------------- TrackTarget

TrackTarget::TrackTarget(const JointMotionLimits& joints, const ToolMotionLimits& limits,
                         double timeout_s)
    : joints_(joints), nominal_(limits), limits_(limits), timeout_s_(timeout_s), otg_(kDt) {
  if (!(timeout_s > 0)) throw Error("track target: timeout must be > 0");
}

namespace {
// |J^+| of the linear motion (damped least squares, as the IK's minimum-norm step): joint k moves
// at most sum_i |P_ki| V_i for any tool velocity inside the per-axis box |v_i| <= V_i
Eigen::Matrix<double, kDof, 3> abs_linear_pinv(const Jacobian& J) noexcept {
  const Matrix6d A = J * J.transpose() + 1e-6 * Matrix6d::Identity();
  const auto ldlt = A.ldlt();
  Eigen::Matrix<double, kDof, 3> P;
  for (int axis = 0; axis < 3; ++axis)
    P.col(axis) = (J.transpose() * ldlt.solve(Vector6d::Unit(axis))).cwiseAbs();
  return P;
}
}  // namespace

void TrackTarget::update_joint_budget(ArmKinematics& kin, const JointReference& ref) noexcept {
  Pose T;
  Jacobian J;
  kin.tool_and_jacobian_at(ref.q, T, J);
  p_abs_ = abs_linear_pinv(J);
  // and where the reference gets within the tool's braking time (at most 0.2 s ahead): a budget of
  // the configuration now alone comes late when the joints' share of the tool speed grows along
  // the motion (towards a stretched arm), as the tool brakes only at a_max
  p_ahead_ = p_abs_;
  const double tau = std::min(xd_.head<3>().norm() / limits_.a_max, 0.2);
  if (tau > 1e-3) {
    const JointVector q_ahead =
        (ref.q + ref.qd * tau).cwiseMax(joints_.q_lower).cwiseMin(joints_.q_upper);
    kin.tool_and_jacobian_at(q_ahead, T, J);
    p_ahead_ = p_abs_.cwiseMax(abs_linear_pinv(J));
  }
}

void TrackTarget::set_axis_limits(const Eigen::Vector3d& error,
                                  const Eigen::Vector3d& v_target) noexcept {
  // per-axis speed limits V = |v_target| + r u: the target's own velocity on every axis plus a
  // catch-up share r u along the position error (u: unit weights, floored so that no axis is
  // left without a limit); r as large as the tool speed limit |V| <= v_max and the joints
  // (sum_i |P_ki| V_i <= 90 % of joint k's limit, at this configuration) allow: the speed the
  // joints actually give along where the tool has to go, not the any-direction worst case.
  // Acceleration and jerk are fixed per-axis limits (each axis within the tool's): an axis limit
  // that shrank while the axis brakes would make it overshoot (e.g. dip into the belt at the end
  // of a descent, or rise off a constant-height target)
  constexpr double floor_share = 0.02;
  // of each joint's velocity limit for the box: 80 %, as the budget is that of the configuration
  // now and the tool brakes only at a_max when the arm moves to where joints need more per m/s
  constexpr double kJointFraction = 0.8;
  const double n = error.norm();
  Eigen::Vector3d u =
      n > 1e-9 ? Eigen::Vector3d(error.cwiseAbs() / n) : Eigen::Vector3d::Constant(1.0);
  u = u.cwiseMax(floor_share);
  u /= u.norm();
  const Eigen::Vector3d va = v_target.cwiseAbs();
  const double vmax = nominal_.v_max;
  // braking reserve: no axis limit below the axis' commanded speed now, so a re-share never
  // forces an axis to brake harder than its own plan does (a limit dropping under the speed of
  // an axis about to stop made it overshoot the target by millimetres); nor below the speed it
  // reaches anyway while its acceleration ramps to zero at the jerk limit (v + a|a|/2j): an
  // axis accelerating towards its last share, whose share then shrank (a descent starting while
  // the tool still takes up the target's speed), ran past its new limit by up to a²/2j, and the
  // tool's speed norm past the cap (5 % at a velocity ratio of 1.4). The other axes' shares make
  // room for it, so the box, and with it the tool's speed, stays within v_max in norm
  const Eigen::Vector3d now = xd_.head<3>().cwiseAbs();
  Eigen::Vector3d keep;
  for (int i = 0; i < 3; ++i)
    keep[i] =
        std::max(now[i], std::abs(xd_[i] + xdd_[i] * std::abs(xdd_[i]) / (2.0 * limits_.j_max)));
  const double v_floor = 1e-3 * vmax;  // keeps the OTG input valid (target at rest, no speed left)
  // in this order, as much as the tool speed limit and the joints' budget allow (each constraint
  // is monotone in mu, lambda and r): the reserve (scale mu <= 1: the joints come first), the
  // target's velocity (scale lambda <= 1), the catch-up r >= 0
  auto box = [&](double mu, double lambda, double r) noexcept {
    return Eigen::Vector3d((lambda * va + r * u).cwiseMax(mu * keep).cwiseMax(v_floor));
  };
  // the reserve is checked at the configuration now, what comes on top of it also ahead
  const Eigen::Matrix<double, kDof, 3>* P = &p_abs_;
  auto fits = [&](const Eigen::Vector3d& V) noexcept {
    if (V.squaredNorm() > vmax * vmax * (1 + 1e-9)) return false;
    for (int k = 0; k < kDof; ++k)
      if (P->row(k).dot(V) > kJointFraction * joints_.v_max[k]) return false;
    return true;
  };
  auto largest = [&](double hi, auto&& at) noexcept {  // largest x in [0, hi] with fits(at(x))
    if (fits(at(hi))) return hi;
    double lo = 0;
    for (int it = 0; it < 16; ++it) {
      const double mid = 0.5 * (lo + hi);
      (fits(at(mid)) ? lo : hi) = mid;
    }
    return lo;
  };
  double mu = 1.0, lambda = 1.0, r = 0.0;
  mu = largest(1.0, [&](double x) noexcept { return box(x, 0.0, 0.0); });
  P = &p_ahead_;
  if (mu < 1.0) {
    lambda = 0.0;
  } else {
    lambda = largest(1.0, [&](double x) noexcept { return box(1.0, x, 0.0); });
    if (lambda >= 1.0) {
      // upper bound on r: the tool speed limit alone (|va + r u| = vmax)
      const double bq = va.dot(u), cq = va.squaredNorm() - vmax * vmax;
      const double r_hi = cq < 0 ? -bq + std::sqrt(bq * bq - cq) : 0.0;
      r = largest(r_hi, [&](double x) noexcept { return box(1.0, 1.0, x); });
    }
  }
  axis_v_max_ = box(mu, lambda, r);
  if (mu < 1.0) {
    // the joints cannot take the current speed: a limit just under it would keep the OTG in its
    // brake-to-the-limit prefix, which ends at zero acceleration, every cycle (the tool then slows
    // only as fast as the joints' budget shrinks, and overshoots a reversing target by 0.1-0.3 m
    // into the elbow singularity); a limit below the speed by what a full brake sheds while its
    // deceleration builds up makes that prefix brake at a_max
    const double dv = limits_.a_max * limits_.a_max / (2.0 * limits_.j_max);
    axis_v_max_ =
        axis_v_max_.cwiseMin((now.array() - dv).cwiseMax(v_floor).matrix()).cwiseMax(v_floor);
  }
  speed_limit_.store(axis_v_max_.norm(), std::memory_order_relaxed);
  const double cw = 1.0 / std::sqrt(3.0);
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    in_.max_acceleration[k] = limits_.a_max;
    in_.max_jerk[k] = limits_.j_max;
    // orientation: per-axis share of the angular limits (small corrections while tracking)
    in_.max_velocity[k + 3] = limits_.w_max * cw;
    (*in_.min_velocity)[k + 3] = -limits_.w_max * cw;
    in_.max_acceleration[k + 3] = limits_.dw_max * cw;
    in_.max_jerk[k + 3] = limits_.jw_max * cw;
  }
}

bool TrackTarget::start(const SkillContext& ctx) noexcept {
  Pose T0;
  Jacobian J;
  ctx.kinematics->tool_and_jacobian_at(ctx.last_ref->q, T0, J);
  R_ref_ = T0.linear();
  limits_ = nominal_;
  tool_state(*ctx.kinematics, *ctx.last_ref, R_ref_, x_, xd_, xdd_);
  update_joint_budget(*ctx.kinematics, *ctx.last_ref);
  hold_ = x_;  // until a target arrives: come to rest where we are
  in_.min_velocity.emplace();
  in_.control_interface = motion::Interface::Position;
  // tracking needs no common arrival time: each coordinate joins the target time-optimally
  // (the per-axis limits still bound the tool speed by their norm)
  in_.synchronization = motion::Synchronization::None;
  set_axis_limits(xd_.head<3>(), Eigen::Vector3d::Zero());
  have_target_ = false;
  (void)mailbox_.read(target_);  // discard targets older than this start
  peak_speed_.store(0, std::memory_order_relaxed);
  peak_jerk_.store(0, std::memory_order_relaxed);
  for (std::size_t k = 0; k < 3; ++k) prev_accel_[k] = xdd_[static_cast<int>(k)];
  error_ = "";
  return true;
}

SkillStatus TrackTarget::update(const SkillContext& ctx, SkillOutput& out) noexcept {
  TrackTargetMsg msg;
  if (mailbox_.read(msg)) {
    const bool finite = std::isfinite(msg.position[0]) && std::isfinite(msg.position[1]) &&
                        std::isfinite(msg.position[2]) && std::isfinite(msg.velocity[0]) &&
                        std::isfinite(msg.velocity[1]) && std::isfinite(msg.velocity[2]) &&
                        std::isfinite(msg.rotvec[0]) && std::isfinite(msg.rotvec[1]) &&
                        std::isfinite(msg.rotvec[2]);
    if (finite) {
      target_ = msg;
      have_target_ = true;
      received_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // the target now: position (extrapolated with its velocity), velocity, orientation
  Eigen::Vector3d p_target = hold_.head<3>(), v = Eigen::Vector3d::Zero();
  Eigen::Vector3d r_target = hold_.tail<3>();
  if (have_target_) {
    const Eigen::Vector3d p(target_.position[0], target_.position[1], target_.position[2]);
    v = Eigen::Vector3d(target_.velocity[0], target_.velocity[1], target_.velocity[2]);
    double age = std::max(1e-9 * static_cast<double>(ctx.t_ns - target_.stamp_ns), 0.0);
    if (age > timeout_s_) {
      // stale: freeze where the target should be by now, at rest
      p_target = p + v * timeout_s_;
      v.setZero();
    } else {
      p_target = p + v * age;
    }
    r_target = rotation_vector(rotation_from_vector(Eigen::Vector3d(
                                   target_.rotvec[0], target_.rotvec[1], target_.rotvec[2])) *
                               R_ref_.transpose());
  }
  const Eigen::Vector3d p_now = x_.head<3>();
  // the speed limits along where the tool has to go, at the arm's configuration now
  update_joint_budget(*ctx.kinematics, *ctx.last_ref);
  set_axis_limits(p_target - p_now, v);
  // position: the OTG plans in the frame moving with the target (constant velocity vf), where
  // the target is a point at rest: the time-optimal intercept, exactly and without iteration
  // (acceleration and jerk are the same in both frames; the speed limits shift by vf). A target
  // faster than an axis can go is followed at 95 % of that axis' limit.
  Eigen::Vector3d vf;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double V = axis_v_max_[i];
    vf[i] = std::clamp(v[i], -0.95 * V, 0.95 * V);
    in_.current_position[k] = x_[i] - p_target[i];
    in_.current_velocity[k] = xd_[i] - vf[i];
    in_.current_acceleration[k] = xdd_[i];
    in_.target_position[k] = 0;
    in_.target_velocity[k] = 0;
    in_.target_acceleration[k] = 0;
    in_.max_velocity[k] = V - vf[i];
    (*in_.min_velocity)[k] = -(V + vf[i]);
    // orientation: absolute coordinates (the target orientation is at rest)
    in_.current_position[k + 3] = x_[i + 3];
    in_.current_velocity[k + 3] = xd_[i + 3];
    in_.current_acceleration[k + 3] = xdd_[i + 3];
    in_.target_position[k + 3] = r_target[i];
    in_.target_velocity[k + 3] = 0;
    in_.target_acceleration[k + 3] = 0;
  }
  lag_.store((p_target - p_now).norm(), std::memory_order_relaxed);
  const motion::Result r = otg_.update(in_, out_);
  if (motion::is_error(r)) {
    error_ = "trajectory generation failed";
    return SkillStatus::failed;
  }
  // back to the base frame: the frame has moved on by vf dt during the cycle
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    x_[i] = out_.new_position[k] + p_target[i] + vf[i] * ctx.dt;
    xd_[i] = out_.new_velocity[k] + vf[i];
    xdd_[i] = out_.new_acceleration[k];
    x_[i + 3] = out_.new_position[k + 3];
    xd_[i + 3] = out_.new_velocity[k + 3];
    xdd_[i + 3] = out_.new_acceleration[k + 3];
  }
  out.cartesian = true;
  out.cart.T_base_tool = tool_pose_from_coordinates(x_, R_ref_);
  out.cart.twist = xd_;
  out.cart.accel = xdd_;
  const double speed = xd_.head<3>().norm();
  // jerk of the commanded motion by finite differences: a re-plan that did not start from the
  // current state would show here as a jump in acceleration
  double jerk = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    jerk = std::max(jerk, std::abs(xdd_[static_cast<int>(k)] - prev_accel_[k]) / ctx.dt);
    prev_accel_[k] = xdd_[static_cast<int>(k)];
  }
  if (speed > peak_speed_.load(std::memory_order_relaxed))
    peak_speed_.store(speed, std::memory_order_relaxed);
  if (jerk > peak_jerk_.load(std::memory_order_relaxed))
    peak_jerk_.store(jerk, std::memory_order_relaxed);
  return SkillStatus::running;
}

// ---------------------------------------------------------------- StopSkill

StopSkill::StopSkill(const JointMotionLimits& limits) : limits_(limits), otg_(kDt) {}

bool StopSkill::start(const SkillContext& ctx) noexcept {
  const JointReference& r = *ctx.last_ref;
  set_state<kDof>(in_, r.q, r.qd, r.qdd);
  for (int i = 0; i < kDof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    // a reference acceleration beyond the limit (the per-cycle IK of a Cartesian skill near a
    // singularity: 5x the limit seen) is cut to the limit: brought down at the jerk limit it kept
    // accelerating the joint for a_ref / j_max seconds - 2.9 rad/s more in one eye-to-hand stop,
    // which then ran away (the safety monitor's braking check assumes the cut, stopping_extent)
    in_.current_acceleration[k] = std::clamp(r.qdd[i], -limits_.a_max[i], limits_.a_max[i]);
    in_.target_position[k] = r.q[i];
    in_.target_velocity[k] = 0;
    in_.target_acceleration[k] = 0;
    // a reference faster than the limit (it is what may have tripped the stop) stays valid input
    in_.max_velocity[k] = std::max(limits_.v_max[i], std::abs(r.qd[i]) * 1.01);
    in_.max_acceleration[k] = limits_.a_max[i];
    in_.max_jerk[k] = limits_.j_max[i];
  }
  in_.control_interface = motion::Interface::Velocity;
  // every joint stops as quickly as it can on its own (time synchronization would stretch the
  // slower joints' stops to the longest one, farther than the braking distance the safety
  // monitor allows for: safety.hpp, stopping_extent)
  in_.synchronization = motion::Synchronization::None;
  failed_ = false;
  error_ = "";
  return true;
}

SkillStatus StopSkill::update(const SkillContext& ctx, SkillOutput& out) noexcept {
  if (!failed_) {
    const motion::Result r = otg_.update(in_, out_);
    if (!motion::is_error(r)) {
      out.cartesian = false;
      out.joint.q = to_eigen<kDof>(out_.new_position);
      out.joint.qd = to_eigen<kDof>(out_.new_velocity);
      out.joint.qdd = to_eigen<kDof>(out_.new_acceleration);
      out_.pass_to_input(in_);
      return r == motion::Result::Finished ? SkillStatus::done : SkillStatus::running;
    }
    failed_ = true;
    error_ = "stop trajectory failed: holding the reference";
  }
  // last resort: hold the last reference at rest
  out.cartesian = false;
  out.joint.q = ctx.last_ref->q;
  out.joint.qd.setZero();
  out.joint.qdd.setZero();
  return SkillStatus::done;
}

}  // namespace trackpick::control
