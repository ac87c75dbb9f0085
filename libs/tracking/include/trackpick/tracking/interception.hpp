#pragma once
/// @file Interception target generators for grasping a part on the moving belt. Both produce a
/// MotionTarget (tool pose + tool velocity + gripper command) that the control core's
/// TrackTarget skill feeds to the OTG (arbitrary target state); both are real-time safe
/// (fixed-size Eigen, no allocation, no exceptions) and cheap enough to call every cycle.
///
/// - ThesisInterceptor: the thesis strategy (§7.2): follow above the part; once its belt
///   coordinate passes a threshold, move fast to the predicted position with a compensation
///   that depends on v_arm, v_conveyor and their ratio, and grasp as the part arrives (Fig. 7.7).
/// - RendezvousPlanner: ours: the target state is the predicted grasp pose with the belt
///   velocity as target velocity, refreshed per frame (the state of the point to meet, not an
///   aim point: the follower leads it); approach above → descend matching the
///   velocity → close when aligned → lift with the belt velocity blended out; a feasibility
///   bound aborts and retreats when the rendezvous cannot complete inside the window.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>

#include "trackpick/common/pose.hpp"
#include "trackpick/tracking/belt_kalman.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::tracking {

/// A part's estimated state at time t (from the part queue's Kalman filter, predicted to the
/// command time) and its orientation from recognition.
struct PartEstimate {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< part frame origin in base [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< velocity in base [m/s]
  Eigen::Quaterniond q_base_part = Eigen::Quaterniond::Identity();
  double t = 0;        ///< [s]
  bool valid = false;  ///< false: no estimate (lost)
};

/// Part estimate from a filter state and the recognized orientation.
PartEstimate make_estimate(const BeltState& s, const Eigen::Quaterniond& q_base_part) noexcept;

/// The tool's measured state.
struct ToolState {
  Pose T_base_tool = Pose::Identity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< linear tool velocity in base [m/s]
  double t = 0;                                 ///< [s]
};

/// Phase of an interception.
enum class InterceptPhase : std::uint8_t {
  kFollow,    ///< thesis: following above the part
  kStrike,    ///< thesis: fast move from above the part down to the predicted position
  kApproach,  ///< ours: to the point above the rendezvous, matching belt velocity
  kDescend,   ///< ours: down to the grasp pose, matching belt velocity
  kClose,     ///< gripper closing while velocity stays matched
  kLift,      ///< up, belt velocity blended out
  kDone,      ///< lifted clear; hand over to place
  kRetreat,   ///< aborted: straight up to a safe height, zero velocity
};
/// "follow", "strike", "approach", "descend", "close", "lift", "done", "retreat" (static strings).
const char* to_string(InterceptPhase p) noexcept;

/// Target for the OTG (arbitrary target state) and the gripper.
struct MotionTarget {
  Pose pose = Pose::Identity();          ///< T_base_tool target
  Vector6d velocity = Vector6d::Zero();  ///< target twist [m/s; rad/s] at that pose (base)
  bool close_gripper = false;
  InterceptPhase phase = InterceptPhase::kFollow;
  double time_to_go_s = 0;  ///< estimate of the time to the rendezvous [s]
};

/// Cartesian tool limits for the feasibility bound.
struct ToolLimits {
  double v_max_mps = 0.5;   ///< §4.1 spec table: maximum tool speed ~50 cm/s
  double a_max_mps2 = 1.0;  ///< assumed (OTG default tool acceleration)
};

/// Feasibility of a rendezvous (conservative bound).
struct Feasibility {
  bool feasible = false;
  double t_bound_s = 0;  ///< upper bound on the time to reach the target with matched velocity
  double s_end_m = 0;    ///< part belt coordinate when the rendezvous (plus extra) completes
};

/// Relative speed a tool limited to |v| <= v_max has along the unit direction d in the frame
/// moving with v_part: the largest s with |v_part + s d| <= v_max (v_max − |v| downstream,
/// √(v_max² − |v|²) across, v_max + |v| upstream; 0 when |v_part| >= v_max). Real-time safe.
double relative_speed(const Eigen::Vector3d& v_part, const Eigen::Vector3d& d,
                      double v_max) noexcept;

/// Conservative rendezvous bound: in the frame moving with the part (constant velocity, so the
/// tool's acceleration limit is unchanged) the tool first cancels its relative velocity
/// w = v_tool − v_part (time |w|/a, drift w|w|/2a), then covers the remaining distance rest to
/// rest along its direction d with speed relative_speed(v_part, d, v_max) (every relative
/// velocity on the way keeps the tool's absolute speed ≤ v_max: the allowed set is a ball about
/// −v_part, which holds 0) and accel a.
/// That strategy is feasible, so its duration bounds the optimal (OTG) time from above.
/// Feasible when v_max > |v_part| and the part is still ≤ s_exit − exit_margin after
/// t_bound + t_extra. Real-time safe.
Feasibility rendezvous_feasibility(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                                   const Eigen::Vector3d& p_target, const Eigen::Vector3d& v_part,
                                   const BeltFrame& belt, double s_part, const ToolLimits& limits,
                                   double t_extra_s, double exit_margin_m) noexcept;

/// Rest-to-rest time over a distance with speed and acceleration limits (trapezoid or
/// triangle profile) [s]. Real-time safe.
double rest_to_rest_time(double distance_m, double v_max, double a_max) noexcept;

/// Time-optimal transfer time of a per-axis double integrator (|v| ≤ v_max, |a| ≤ a_max per
/// axis) from (p0, v0) to (p1, v1): the slowest axis (a proxy of the OTG's synchronized
/// duration, optimistic by ≤ √3 for norm limits). Real-time safe.
double transfer_time(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0,
                     const Eigen::Vector3d& p1, const Eigen::Vector3d& v1,
                     const ToolLimits& limits) noexcept;

/// Time-to-go to a target moving at constant velocity: the fixed point
/// T = transfer_time(tool → (p_target + v T, v)). Used to aim at the predicted rendezvous
/// point when the OTG's own duration is not given. Real-time safe.
double intercept_time(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                      const Eigen::Vector3d& p_target, const Eigen::Vector3d& v_target,
                      const ToolLimits& limits) noexcept;

/// Result of a target-generator call.
enum class [[nodiscard]] InterceptStatus{
    kTracking,  ///< moving towards the part
    kGrasping,  ///< gripper commanded closed
    kLifting,   ///< lifting with the part
    kDone,      ///< finished; the part is lifted clear
    kAborted,   ///< infeasible / lost / past the exit: retreating
    kBadInput,  ///< NaN inputs or invalid estimate; `out` holds a retreat target
};

/// Thesis strategy parameters (§7.2).
struct ThesisParams {
  double strike_s_m = 0.3;       ///< "threshold value in the y-axis" (§7.2) as a belt coordinate
                                 ///< [m]; assumed (middle of the 1 m belt's tracking half)
  double v_arm_mps = 0.5;        ///< arm speed of the fast move (§4.1 table: ~50 cm/s)
  double a_arm_mps2 = 1.0;       ///< arm acceleration of the fast move [m/s²]; assumed (the
                                 ///< OTG's tool acceleration)
  double j_arm_mps3 = 10.0;      ///< arm jerk [m/s³] for the speed-up under the part; assumed
                                 ///< (the OTG's tool jerk)
  double hover_height_m = 0.10;  ///< follow height above the grasp pose [m]; assumed
  /// Past the threshold the strike waits, following, until the tool is this close horizontally
  /// to the point above the grasp [m]; infinite: at once. The straight strike from a follow pose
  /// beside the grasp (eye in hand: the webcam's view pose, 2-3 cm across the belt) sweeps the
  /// fingers sideways as they come down: one landed on a bracket's leg (seed 1, part 27).
  double align_tol_m = std::numeric_limits<double>::infinity();
  double arrive_tol_m = 0.01;    ///< the tool is at the strike point within this [m]; assumed
  double capture_tol_m = 0.012;  ///< the part's grasp point this close to the tool can be
                                 ///< closed on [m] (farther past it: missed); assumed
  double close_tol_m = 0.003;    ///< the fingers close once the tool is over the grasp within
                                 ///< this [m] (or the speed-up time has passed); assumed
  /// ... and moves with the part: its velocity within this of the part's [m/s]; infinite (the
  /// default): once over the grasp, moving or not. A tool that reached the strike point late,
  /// the part's grasp passing under it at rest, catches up at the velocity-ratio cap: fingers
  /// closing then meet the part at the cap (the eye-in-hand cell sets it:
  /// cell::EyeInHandConfig::close_speed_tol_mps).
  double close_speed_tol_mps = std::numeric_limits<double>::infinity();
  /// The fingers close at the latest this long after the join, matched or not [s]; infinite (the
  /// default): no limit (set with a finite close_speed_tol_mps).
  double close_wait_s = std::numeric_limits<double>::infinity();
  double exit_margin_m = 0.05;     ///< never strike past s_exit − margin [m]; assumed
  double retreat_height_m = 0.15;  ///< retreat height above the belt [m]; assumed
  double close_time_s = 0.7;       ///< the fingers close this long while the arm moves with the
                                   ///< part, then the lift [s]; assumed (the cells set theirs)
  double lift_height_m = 0.06;     ///< straight up this far from where the close ended [m];
                                   ///< assumed (the cells set theirs)
};

/// The tool stands at `p`: within `pos_tol_m` of it and slower than `speed_tol_mps` (the end of
/// a lift or a retreat to a target at rest). Real-time safe.
bool at_rest_at(const ToolState& tool, const Eigen::Vector3d& p, double pos_tol_m = 0.01,
                double speed_tol_mps = 0.02) noexcept;

/// The distance a part at speed v gains on a tool that takes up v from rest with acceleration
/// a and jerk j (v·t/2, t = v/a + a/j, or 2√(v/j) when a is not reached) [m]: the tool at rest
/// starts moving with the part when the part is this far short of it, and is over it, at its
/// speed, without a catch-up. 0 for v ≤ 0. Real-time safe.
double speed_up_distance(double v, double a, double j) noexcept;

/// Position s and speed ṡ at time tau along a straight 1-D move of length D that starts at
/// speed w0 ≥ 0 without acceleration and ends at rest, within v_max, a_max and about j_max
/// (speed-up, cruise, braking; the acceleration-limited profile averaged over a/j, which ramps
/// the acceleration; a/j longer): the profile whose duration thesis_strike() predicts and the
/// thesis strategy commands. j_max ≤ 0 or infinite: no jerk limit. Real-time safe.
void line_profile(double tau, double D, double w0, double v_max, double a_max, double j_max,
                  double& s, double& sd) noexcept;

/// The thesis's predicted compensation (§7.2) for a fast move that starts at the tool state
/// (p_tool, v_tool) and goes on a straight line, at most v_arm, a_arm, j_arm (line_profile), to
/// rest at the predicted grasp: P = g + v_cnvr·T + join·v̂, where g is the part's grasp point now, T
/// the move's duration (its fixed point) and join the distance the part is still short of P when
/// the arm stands there (speed_up_distance(): the arm then takes up the belt speed under it).
/// For a tool following above the part at height h (v_tool = v_cnvr), join = 0 and
/// a_arm → ∞ it is h / √(r² − 1) with the ratio r = v_arm / v_cnvr (the straight line
/// |h·(−z) + v_cnvr T| = v_arm T), finite acceleration adds the speed-up and braking; none
/// exists for r ≤ 1. Real-time safe.
struct ThesisStrike {
  bool feasible = false;                            ///< false: r ≤ 1 or bad input
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< P [m], base
  double move_time_s = 0;                           ///< T [s]
  double compensation_m = 0;                        ///< |v_cnvr|·T + join [m]: P ahead of g
  double start_speed_mps = 0;  ///< the tool's speed along the line at the start
};
ThesisStrike thesis_strike(const Eigen::Vector3d& p_tool, const Eigen::Vector3d& v_tool,
                           const Eigen::Vector3d& g, const Eigen::Vector3d& v_cnvr, double v_arm,
                           double a_arm, double j_arm = 0, double join_m = 0) noexcept;

/// The ideal compensation h / √(r² − 1), r = v_arm / v_cnvr (infinite for r ≤ 1) [m].
double thesis_compensation_ideal(double hover_height_m, double v_arm, double v_cnvr) noexcept;

/// The thesis strategy (§7.2, Fig. 7.7): kFollow directly above the part's grasp (hover height,
/// the part's velocity as target velocity) while the part's belt coordinate is below the
/// threshold (or the tool is not yet over the grasp within align_tol); at the first update past
/// it, one prediction: the strike point
/// thesis_strike(tool, grasp now, v, v_arm, a_arm, j_arm, speed_up_distance(v)), kept from then on
/// (the arm gets one command, no further re-tracking); kStrike: the arm moves fast on the straight
/// line to it (the target is the line_profile point the prediction assumed, so the move takes the
/// predicted time; from the braking on the strike point itself, at rest). kClose once the tool is
/// at the strike point and the part's grasp is the speed-up distance short of it: the target is the
/// part's grasp with its velocity (the arm takes up the belt speed as the part comes under it: no
/// catch-up above the belt speed), and the gripper closes (`close_gripper`, status kGrasping) once
/// the tool is over the grasp within close_tol (or the speed-up time has passed) and moves with the
/// part within close_speed_tol (at the latest close_wait_s after the join); it goes on moving with
/// the part for close_time_s (a part estimate lost meanwhile: on from where the tool is with the
/// part's last velocity), then kLift: straight up lift_height_m from where the close ended, at rest
/// there (status kLifting, then kDone once at_rest_at() it). Aborts (retreat) when the strike point
/// lies past the exit margin, the ratio is ≤ 1, or the part passed the strike point without the
/// close (missed). RT-safe.
class ThesisInterceptor {
 public:
  ThesisInterceptor() = default;
  ThesisInterceptor(const ThesisParams& params, const BeltFrame& belt) noexcept;
  /// Begin with the grasp T_part_tool (from the operation DB).
  void start(const Pose& T_part_tool) noexcept;
  InterceptStatus update(const PartEstimate& part, const ToolState& tool, double t,
                         MotionTarget& out) noexcept;
  InterceptPhase phase() const noexcept { return phase_; }
  /// The prediction made at the threshold (feasible = false before it).
  const ThesisStrike& strike() const noexcept { return strike_; }
  /// Part belt coordinate and time when the prediction was made.
  double strike_made_s() const noexcept { return s_strike_; }
  double strike_made_t() const noexcept { return t_strike_; }
  const ThesisParams& params() const noexcept { return params_; }
  /// Why it aborted ("" while it has not): a static string.
  const char* abort_reason() const noexcept { return why_; }
  /// The gripper has been commanded closed (the close, the lift or done).
  bool closing() const noexcept { return closing_; }

 private:
  InterceptStatus retreat(const ToolState& tool, MotionTarget& out, InterceptStatus st,
                          const char* why) noexcept;
  ThesisParams params_{};
  BeltFrame belt_{};
  Pose T_part_tool_ = Pose::Identity();
  InterceptPhase phase_ = InterceptPhase::kFollow;
  ThesisStrike strike_{};
  Eigen::Quaterniond q_strike_ = Eigen::Quaterniond::Identity();
  double s_strike_ = 0, t_strike_ = 0;
  Eigen::Vector3d line_p0_ = Eigen::Vector3d::Zero(), line_dir_ = Eigen::Vector3d::Zero();
  double line_length_ = 0, t_join_ = 0, join_time_ = 0, t_brake_ = 0;
  bool closing_ = false;
  double t_closing_ = 0;                               // when the fingers began to close [s]
  Eigen::Vector3d v_close_ = Eigen::Vector3d::Zero();  // the part's last velocity in the close
  Pose T_lift_ = Pose::Identity();                     // the lift's target
  Eigen::Vector3d p_retreat_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_hold_ = Eigen::Quaterniond::Identity();
  bool retreat_set_ = false;
  const char* why_ = "";
};

/// Rendezvous parameters (assumed values).
struct RendezvousParams {
  ToolLimits limits;
  double hover_height_m = 0.08;      ///< approach height above the grasp pose [m]
  double lift_height_m = 0.12;       ///< lift above the grasp pose [m]
  double retreat_height_m = 0.15;    ///< retreat height above the belt surface [m]
  double min_tool_height_m = 0.005;  ///< no target below belt surface + this (no belt contact)
  double hover_pos_tol_m = 0.015;    ///< descend once this close to the hover point [m]
  double hover_vel_tol_mps = 0.03;   ///< ... and velocity matched within this [m/s]
  double pos_tol_m = 0.004;          ///< close when aligned within this [m]
  double vel_tol_mps = 0.01;         ///< ... and velocity matched within this [m/s]
  double close_time_s = 0.5;         ///< gripper closing time [s] (3-finger gripper, assumed)
  double lift_blend_s = 0.6;         ///< belt velocity blended out over this [s]
  double exit_margin_m = 0.05;       ///< rendezvous must complete before s_exit − margin [m]
  double bound_slack = 1.2;          ///< multiplier on the feasibility bound (jerk limits)
};

/// Our interception (see file comment). Owns only the phase and a few times: RT-safe.
class RendezvousPlanner {
 public:
  RendezvousPlanner() = default;
  RendezvousPlanner(const RendezvousParams& params, const BeltFrame& belt) noexcept;

  /// Begin an interception with the grasp T_part_tool (from the operation DB) at time t.
  void start(const Pose& T_part_tool, double t) noexcept;
  /// The approach height above the grasp from the next start() on (params' hover_height_m; a
  /// negative or non-finite height is ignored): a cell that knows the open fingers clear the part
  /// lower down approaches that point straight from where it follows, the descent starting
  /// during the move over the grasp.
  void set_hover_height(double hover_height_m) noexcept {
    if (std::isfinite(hover_height_m) && hover_height_m >= 0)
      params_.hover_height_m = hover_height_m;
  }
  /// One step at time t: part estimate (predicted to t), tool state. Writes the target to
  /// `out`: the state of the point to meet *now* (above the part's grasp, then the grasp itself,
  /// with the part's velocity) — no lead: the follower (control::TrackTarget) aims each axis at
  /// where that point will be when the axis joins it. `out.time_to_go_s` is the intercept-time
  /// estimate (for the record; intercept_time()).
  InterceptStatus update(const PartEstimate& part, const ToolState& tool, double t,
                         MotionTarget& out) noexcept;
  /// Abort now (external reason); the next update() retreats.
  void abort() noexcept {
    phase_ = InterceptPhase::kRetreat;
    retreat_set_ = false;
  }
  InterceptPhase phase() const noexcept { return phase_; }
  /// Last feasibility bound computed (slack included) [s].
  double last_bound_s() const noexcept { return last_bound_s_; }
  const RendezvousParams& params() const noexcept { return params_; }

 private:
  InterceptStatus retreat(const ToolState& tool, MotionTarget& out) noexcept;
  RendezvousParams params_{};
  BeltFrame belt_{};
  Pose T_part_tool_ = Pose::Identity();
  InterceptPhase phase_ = InterceptPhase::kApproach;
  double t_close_ = 0, t_lift_ = 0;
  Eigen::Vector3d p_lift0_ = Eigen::Vector3d::Zero(), v_lift0_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_retreat_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_hold_ = Eigen::Quaterniond::Identity();
  Pose close_pose_ = Pose::Identity();
  Eigen::Vector3d close_v_ = Eigen::Vector3d::Zero();
  double t_close_pose_ = 0;
  double last_bound_s_ = 0;
  bool retreat_set_ = false;
};

}  // namespace trackpick::tracking
