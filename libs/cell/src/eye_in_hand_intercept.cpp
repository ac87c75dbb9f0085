#include "trackpick/cell/eye_in_hand_intercept.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "trackpick/cell/track_planning.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/tracking/pose_modification.hpp"
#include "trackpick/tracking/webcam_tracker.hpp"

namespace trackpick::cell {

namespace {

// joint 6: its ±100° caps the tool-down height over the belt (data/cell.yaml), the joint the
// tracking skill's catch-up drives into its limit when the follow pose is high
constexpr int kTiltJoint = 5;

Pose part_pose(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  Pose T = Pose::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = p;
  return T;
}

// whether `ok(T_base_tool)` holds for the tool along a joint move from q0 to q1, sampled as a
// straight line in joint space at q0 + (k / n)·(q1 − q0), k = k_begin .. k_end − 1 (the
// first sample that fails ends it)
template <class Ok>
bool holds_on_joint_line(control::ArmKinematics& kin, const control::JointVector& q0,
                         const control::JointVector& q1, int n, int k_begin, int k_end, Ok&& ok) {
  for (int k = k_begin; k < k_end; ++k)
    if (!ok(kin.tool_at(q0 + (static_cast<double>(k) / n) * (q1 - q0)))) return false;
  return true;
}

}  // namespace

EyeInHandIntercept::EyeInHandIntercept(EyeInHandEnv env, WristPartSensor& sensor, EyeInHandJob job)
    : env_(std::move(env)),
      sensor_(sensor),
      cfg_(env_.config),
      eih_(env_.eih),
      b_(env_.backend),
      part_(job.part),
      T_base_part_(job.T_base_part),
      belt_running_(job.belt_running),
      t_pose_s_(job.t_pose_s),
      chosen_(job.choice),
      part_points_(std::move(job.part_points)),
      g_(*job.choice.grasp),
      jl_(control::JointMotionLimits::from_model(env_.backend.model())) {
  labels_ = b_.ground_truth();  // the phase labels of the part contacts (sim)
  io_.webcam_updates = 0;
  v_belt_ = cfg_.base.belt_speed_mps;
  belt_ = cfg_.belt;
  belt_.s_exit = job.s_exit;
  tail_.belt_stop.keep_running = belt_running_;
}

Step EyeInHandIntercept::step() {
  switch (state_) {
    case State::begin:
      return begin();
    case State::open_hand:
      return open_hand();
    case State::move_started:
      return move_started();
    case State::to_part:
      return to_part();
    case State::release:
      return release();
    case State::give_up:
      return give_up();
    case State::track:
      return track();
    case State::brake:
      return brake();
    case State::end:
      return end();
    case State::done:
      return Step::done();
  }
  return Step::done();
}

Step EyeInHandIntercept::finish(FailureCause cause, std::string detail) {
  io_.fail(cause, std::move(detail));
  state_ = State::done;
  return Step::done();
}

Step EyeInHandIntercept::begin() {
  // the taught grasp, raised where the fingertips would come too close to the moving belt (as
  // the eye-to-hand cell), then revised by the revision database (past grasps of this type and
  // stable pose, §6.3.2)
  T_taught_ = chosen_.T_tool;
  T_taught_.translation().z() =
      std::max(T_taught_.translation().z(), belt_.surface_z + cfg_.min_tool_height_m);
  T_grasp_ = env_.pick_place.revised_grasp(
      PostPickContext{g_.part, g_.stable_pose, T_base_part_, T_taught_, T_taught_});
  T_grasp_.translation().z() =
      std::max(T_grasp_.translation().z(), belt_.surface_z + cfg_.min_tool_height_m);
  T_part_tool_ = T_base_part_.inverse() * T_grasp_;
  T_part_tool_taught_ = T_base_part_.inverse() * T_taught_;
  q_part_ = Eigen::Quaterniond(T_base_part_.linear());
  R_part_ = T_base_part_.linear();
  s_sensor_ = belt_.s_of(cfg_.base.pick_point_base);
  belt_yaw_ = std::atan2(belt_.direction.y(), belt_.direction.x());
  // the part's top above the belt (the plane of the webcam's blob)
  top_z_ = belt_.surface_z;
  for (const auto& p : part_points_) top_z_ = std::max(top_z_, (T_base_part_ * p).z());
  if (part_points_.empty())
    return finish(FailureCause::no_grasp,
                  "eye in hand: no mesh of " + g_.part + " in the model database");
  part_height_ = top_z_ - belt_.surface_z;
  K_ = sensor_.intrinsics();
  if (!K_.valid()) return finish(FailureCause::device_unavailable, "webcam: no valid intrinsics");
  T_flange_webcam_ = b_.T_flange_webcam();
  T_tool_flange_ = b_.model().T_flange_tool.inverse();
  full_ = cv::Rect(0, 0, K_.width, K_.height);
  follow_h_ = cfg_.hover_height_m;  // lowered below where the wrist nears its limit
  rp_ = rendezvous_params(cfg_);
  rp_.bound_slack = eih_.bound_slack;
  rp_.hover_pos_tol_m = eih_.descend_pos_tol_m;
  // the tool speed while tracking: the table 4-1 limit, capped at the velocity ratio × the belt
  // speed; the planner's bound takes one relative speed for every direction, the one across the
  // belt (the descent), sqrt(v_track² − v²)
  v_track_ = cfg_.tracking_speed(v_belt_);
  v_across_ = std::sqrt(std::max(0.0, v_track_ * v_track_ - v_belt_ * v_belt_));
  if (!(v_across_ > 0))
    return finish(
        FailureCause::window_too_short,
        fmt::format(
            "missed: a tool speed of {:.3f} m/s does not catch up with the belt at {:.3f} m/s",
            v_track_, v_belt_));
  rp_.limits.v_max_mps = v_belt_ + v_across_;
  // 1. open to the grasp's opening (the belt still stands; on a running belt through the gripper
  // channel while the arm moves over the part)
  if (belt_running_) {
    if (!command_gripper(b_.core(), false, g_))
      return finish(FailureCause::gripper_failed, "gripper open: the control core has no gripper");
    return begin_follow();
  }
  if (!open_.start(b_, g_, cfg_.gripper_timeout_s))
    return finish(FailureCause::gripper_failed, "gripper open: " + open_.failure());
  state_ = State::open_hand;
  return Step::wait(SkillRun::poll_period_s());
}

Step EyeInHandIntercept::open_hand() {
  if (!open_.poll(b_)) return Step::wait(SkillRun::poll_period_s());
  if (!open_.opened())
    return finish(FailureCause::gripper_failed, "gripper open: " + open_.failure());
  return begin_follow();
}

Step EyeInHandIntercept::begin_follow() {
  // 2. the belt moves on; the arm goes straight over the part (no pre-pick pose) and follows it
  if (!sensor_.activate_sensor())
    return finish(FailureCause::device_unavailable, "webcam cannot be activated");
  (void)b_.conveyor().set_speed(v_belt_);
  b_.conveyor().start();
  t_start_ = b_.time_s();
  if (belt_running_ && env_.trail != nullptr) {
    // the recognized pose (and the grasps from it) carried along the belt from its frame
    const Eigen::Vector3d d =
        env_.trail->travel_m(t_pose_s_, t_start_, b_.conveyor().status().counts_per_metre) *
        belt_.direction;
    T_base_part_.pretranslate(d);
    T_grasp_.pretranslate(d);
    T_taught_.pretranslate(d);
    t_pose_s_ = t_start_;
  }
  // the light-sensor edges this part makes itself as the rest of it passes the beam (a bracket's
  // legs break it twice) are no arrivals: those until its upstream end is past the sensor
  double s_tail = std::numeric_limits<double>::infinity();
  for (const auto& q : part_points_) s_tail = std::min(s_tail, belt_.s_of(T_base_part_ * q));
  t_tail_clear_ = t_start_ + eih_.belt_startup_s +
                  std::max(0.0, s_sensor_ - s_tail + eih_.tail_margin_m) / v_belt_;
  // the part's state: the recognized position (belt stopped), the encoder's speed, the webcam. A
  // part carried by the belt does not move across it: its velocity is the belt's, along the
  // belt (the encoder's); the webcam's corrections go to the position, never to a lateral drift
  // that the seconds without updates during the descent would integrate (seed 1 under the
  // faults: 10-20 mm across the belt at the close)
  kf_.emplace(eye_in_hand_kalman(cfg_.kalman, eih_), belt_.direction);
  kf_->init(t_start_, T_base_part_.translation(), Eigen::Vector3d::Zero(), eih_.sigma_recognized_m);
  enc_.emplace(cfg_.encoder_window_s);
  return start_move_overhead();
}

void EyeInHandIntercept::poll_new_arrivals() {
  if (env_.poll_arrivals) env_.poll_arrivals(t_tail_clear_);
}

void EyeInHandIntercept::feed_encoder(double t) {
  const auto& cs = b_.conveyor().status();
  double t_mid = 0, v = 0;
  if (enc_->add(t, cs.encoder_counts, cs.counts_per_metre, t_mid, v))
    (void)kf_->update_encoder(t_mid, v);
}

// diagnostics (-v, simulation only): the estimate against the true part nearest to it
void EyeInHandIntercept::log_truth(const char* what, const Eigen::Vector3d& p_est,
                                   double t_rel) const {
  const GroundTruth* gt = b_.ground_truth();
  if (!gt) return;
  double best = 1e9, angle = 0;
  int id = -1;
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (const auto& tp : gt->parts()) {
    if (tp.phase != TruePart::Phase::on_belt && tp.phase != TruePart::Phase::held) continue;
    const Eigen::Vector3d e = p_est - tp.T_base_part.translation();
    if (e.norm() < best) {
      best = e.norm(), d = e, id = tp.id;
      angle =
          Eigen::AngleAxisd(R_part_.transpose() * tp.T_base_part.linear()).angle() * 180.0 / M_PI;
    }
  }
  spdlog::info(
      "  {} {:.2f} s: estimate - truth ({:+.1f}, {:+.1f}, {:+.1f}) mm, {:.1f} deg (body {}), "
      "filter speed {:.4f} m/s",
      what, t_rel, 1e3 * d.x(), 1e3 * d.y(), 1e3 * d.z(), angle, id,
      kf_->predicted(kf_->time()).v.norm());
}

// the follow pose over the part at `p` (origin) with the calibration rotation: the grasp raised
// by the hover height, shifted so that the webcam's optical axis meets the part's centre (the
// webcam sits beside the palm: over the grasp the part would show at the lower image border),
// and led downstream along the belt by the follow lead (the part comes to the hand). The share of
// that shift: the least of 0, 1/4 .. 1 that keeps the whole part inside the image with a border,
// chosen at the arrival (the less the tool is off the grasp, the shorter the way to it under the
// velocity-ratio cap).
Pose EyeInHandIntercept::view_pose(const Pose& T_cmd, const Eigen::Vector3d& p) const {
  Pose T = T_cmd;
  T.translation().z() += follow_h_;
  Eigen::Vector3d hit;
  if (tracking::intersect_plane(K_, T * T_tool_flange_ * T_flange_webcam_, K_.cx, K_.cy, top_z_,
                                hit)) {
    const Pose T_bp = part_pose(q_part_, p);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& q : part_points_) c += T_bp * q;
    c /= static_cast<double>(part_points_.size());
    T.translation().head<2>() += view_share_ * (c - hit).head<2>();
  }
  T.translation() += eih_.follow_lead_m * belt_.direction;
  return T;
}

void EyeInHandIntercept::choose_view_share(const Pose& T_cmd, const Eigen::Vector3d& p) {
  const Pose T_bp = part_pose(q_part_, p);
  const double bd = eih_.view_border_px;
  const int n_shares = static_cast<int>(std::ceil(1.0 / eih_.view_share_step - 1e-9));
  for (int k = 0; k <= n_shares; ++k) {
    view_share_ = std::min(1.0, k * eih_.view_share_step);
    const Pose T_webcam_base = (view_pose(T_cmd, p) * T_tool_flange_ * T_flange_webcam_).inverse();
    bool in_view = true;
    for (const auto& q : part_points_) {
      const Eigen::Vector3d pc = T_webcam_base * (T_bp * q);
      const Eigen::Vector2d uv = pc.z() > 0.02 ? K_.project(pc) : Eigen::Vector2d(-1e9, -1e9);
      if (uv.x() < bd || uv.y() < bd || uv.x() > K_.width - 1 - bd || uv.y() > K_.height - 1 - bd) {
        in_view = false;
        break;
      }
    }
    if (in_view) return;
  }
  view_share_ = 1.0;
}

// from the last update to the end of the close: the descent from the follow height h across the
// belt's motion, the velocity matching, the close
double EyeInHandIntercept::t_grasp(double h) const {
  return tracking::rest_to_rest_time(h, v_across_, cfg_.rendezvous.limits.a_max_mps2) +
         eih_.grasp_slack_s + cfg_.close_time_s;
}

// from the arrival to the end of the close, following at height h
double EyeInHandIntercept::t_after(double h) const {
  return eih_.policy.min_updates * eih_.policy.min_interval_s + t_grasp(h);
}

bool EyeInHandIntercept::inside(const control::JointVector& q, double margin) const {
  const robot::RobotModel& model = b_.model();
  for (int i = 0; i < model.dof(); ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    const double m = i == kTiltJoint ? std::max(margin, eih_.track_joint_margin_rad)
                                     : eih_.track_joint_margin_rad;
    if (q[i] < j.lower + m || q[i] > j.upper - m) return false;
  }
  return true;
}

// the follow poses as the part goes on from the arrival to the end of the grasp, IK warm-started
// like the tracking skill's: no joint near its limit, no jump
bool EyeInHandIntercept::track_ok(const control::JointVector& q_arrive,
                                  const Eigen::Vector3d& p_aim) {
  control::JointVector q = q_arrive, next;
  const double travel = v_belt_ * t_after(follow_h_);
  const int n = std::max(1, static_cast<int>(std::ceil(travel / eih_.follow_track_step_m)));
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector3d p = p_aim + (travel * k / n) * belt_.direction;
    if (env_.kin.solve(view_pose(part_pose(q_part_, p) * T_part_tool_, p), q, next) !=
            control::IkOutcome::ok ||
        !inside(next, 0.0) || (next - q).cwiseAbs().maxCoeff() > eih_.follow_jump_max_rad) {
      if (cfg_.base.verbose) {
        std::string qs;
        for (int i = 0; i < control::kDof; ++i) qs += fmt::format(" {:+.3f}", next[i]);
        spdlog::info("  follow track fails {} cm on (h {:.2f}): q{} jump {:.3f}",
                     100 * travel * k / n, follow_h_, qs, (next - q).cwiseAbs().maxCoeff());
      }
      return false;
    }
    q = next;
  }
  return true;
}

// one follow height: the open fingers clear the part (a hexbar standing on end reaches above them
// at the lowered heights: seed 1 parts 8, 23, 35 at ratio 1.2 were pushed over) at the view pose
// and on the way from it to over the grasp, and on the last third of the joint move there; its IK
// solutions offered to `choice` (false: a finger blocks it)
bool EyeInHandIntercept::follow_height_ok(
    double h, const Pose& T_g, const Eigen::Vector3d& p_arr, const Eigen::Vector3d& p_aim,
    double s_arrive, int& n_finger,
    QuickestChoice<std::pair<ViewPlan, std::array<double, 2>>>& choice) {
  const auto& j6 = b_.model().joints[kTiltJoint];
  follow_h_ = h;
  choose_view_share(T_g, p_aim);
  const Pose T = view_pose(T_g, p_aim);
  const Pose T_bp_arr = part_pose(q_part_, p_arr);
  grasp::GraspChoice c_arr = chosen_;
  c_arr.T_tool = T_bp_arr * T_part_tool_;
  const Eigen::Vector3d d = T.translation() - c_arr.T_tool.translation();
  if (!fingers_clear_aside(env_.pick_place, belt_.direction, g_.part, c_arr, T_bp_arr, d.z(), d,
                           eih_.finger_clearance_m)) {
    if (cfg_.base.verbose)
      spdlog::info(
          "  follow height {:.3f} m: the open fingers would come within {:.3f} m of the part (its "
          "top {:.3f} m above the fingertips)",
          h, eih_.finger_clearance_m, h_top_ - eih_.finger_clearance_m);
    ++n_finger;
    return false;
  }
  auto arrival_clear = [&](const control::JointVector& q) {
    return holds_on_joint_line(env_.kin, q_now_, q, 20, 14, 20, [&](const Pose& T_tool) {
      grasp::GraspChoice c_k = chosen_;
      c_k.T_tool = T_tool;
      return fingers_clear_at(env_.pick_place, g_.part, c_k, T_bp_arr, 0.0, belt_.direction, 0.0,
                              eih_.finger_clearance_m);
    });
  };
  bool joints_ok = false, arrival_blocked = false;
  for (const SeededIk& sol : tool_down_solutions(env_.kin, b_.model(), T, q_now_)) {
    const control::JointVector& q = sol.q;
    if (!inside(q, 0.0) || !track_ok(q, p_aim)) continue;
    joints_ok = true;
    if (!arrival_clear(q)) {
      if (cfg_.base.verbose)
        spdlog::info(
            "  follow height {:.3f} m: an open finger would touch the part on the way there", h);
      arrival_blocked = true;
      continue;
    }
    const double margin = std::min(j6.upper - q[kTiltJoint], q[kTiltJoint] - j6.lower);
    choice.offer({ViewPlan{T, q, s_arrive}, {h, view_share_}}, joint_move_time(jl_, q_now_, q),
                 margin >= eih_.follow_joint_margin_rad, margin);
  }
  if (joints_ok && arrival_blocked && !choice.found()) ++n_finger;
  return true;
}

// the follow pose over the part at its arrival after `lead` [s]; of its IK solutions (the wrist
// configurations the seeds of solve_via_point lead to) the quickest to reach from here that keeps
// joint 6 the follow margin inside its limits, at the highest follow height that has one, else
// the one with the most joint-6 margin; and the follow track along the belt from it; a height
// whose descent the window cannot hold is skipped (a part recognized downstream after a long
// cycle is followed lower: at ratio 1.2 the 6 cm descent takes 1.9 s)
bool EyeInHandIntercept::plan_view(double lead, ViewPlan& vp) {
  const Eigen::Vector3d p0 = T_base_part_.translation();
  const Eigen::Vector3d p_arr = p0 + lead * v_belt_ * belt_.direction,
                        p_aim = p_arr + x_ahead_ * belt_.direction;
  vp.s_arrive = belt_.s_of(p_arr);
  // the window must hold the updates and the grasp from the lowest follow height at least
  auto fits = [&](double h) {
    return vp.s_arrive + v_belt_ * t_after(h) <= belt_.s_exit - rp_.exit_margin_m;
  };
  if (!fits(eih_.min_follow_height_m)) {
    why_cause_ = FailureCause::window_too_short;
    why_ = fmt::format(
        "missed: the window is too short for the webcam tracking (over the part at s = {:.2f} m "
        "after {:.1f} s, reachable up to {:.2f} m)",
        vp.s_arrive, lead, belt_.s_exit);
    return false;
  }
  const Pose T_g = part_pose(q_part_, p_aim) * T_part_tool_;
  QuickestChoice<std::pair<ViewPlan, std::array<double, 2>>> choice;
  int n_fit = 0, n_finger = 0;  // heights the window holds; of them, those a finger blocks
  double h_fit = -1;            // the highest of them
  for (double h = h_first_; h >= eih_.min_follow_height_m - 1e-9; h -= eih_.follow_height_step_m) {
    if (!fits(h)) continue;
    ++n_fit;
    if (h_fit < 0) h_fit = h;
    if (!follow_height_ok(h, T_g, p_arr, p_aim, vp.s_arrive, n_finger, choice)) continue;
    if (choice.have_best) break;
  }
  if (!choice.found()) {
    why_cause_ = FailureCause::unreachable;
    why_ = n_finger > 0 && n_finger == n_fit
               ? fmt::format(
                     "missed: an open finger would touch the part at every follow height the "
                     "window holds ({:.2f} m down to {:.2f} m over the grasp)",
                     h_fit, eih_.min_follow_height_m)
               : "missed: no follow pose over the part keeps the joints inside their limits along "
                 "the belt";
    return false;
  }
  // the quickest at the first height that has one (the heights go down), else the most joint-6
  // margin
  follow_h_ = choice.chosen().second[0];
  view_share_ = choice.chosen().second[1];
  vp.T = choice.chosen().first.T;
  vp.q = choice.chosen().first.q;
  return true;
}

// the move overhead (no pre-pick pose): as soon as the recognition gives the part, a joint move at
// the full tool speed (table 4-1, the static transfers' cap) to the follow pose over where the
// part will be when the arm arrives, aimed a little downstream of it (the part catches up while
// the tool takes up the belt speed from rest: v²/2a plus the jerk ramp); the lead from the move's
// own planned duration (restarted with the refined lead until it agrees). Before the arm moves:
// the follow pose keeps joint 6 inside its limit by a margin (lowered over the grasp where
// needed), the follow poses stay reachable without a jump along the belt up to the end of the
// grasp, and the joint-space path stays above the belt (else the straight line)
Step EyeInHandIntercept::start_move_overhead() {
  a_tool_ = cfg_.rendezvous.limits.a_max_mps2;
  x_ahead_ = v_belt_ * v_belt_ / (2 * a_tool_) + eih_.takeover_lead_s * v_belt_;
  q_now_ = measured_q(b_.core().state());
  z_now_ = env_.kin.tool_at(q_now_).translation().z();
  // the first follow height tried: the cell's hover height, or where the open fingertips are
  // hover_clearance_m above the part's top if that is higher (a hexbar standing on end)
  grasp::GraspChoice c_part = chosen_;
  c_part.T_tool = T_base_part_ * T_part_tool_;
  h_top_ = env_.pick_place.part_top_above_fingertips(g_.part, c_part, T_base_part_) +
           eih_.finger_clearance_m;
  const double round = eih_.follow_height_round_m;
  h_first_ = std::max(cfg_.hover_height_m, std::ceil(h_top_ / round - 1e-6) * round);
  // first lead: the slowest joint rest to rest, or the tool at its limit, to the pose over the
  // part now
  {
    ViewPlan now;
    if (!plan_view(0.0, now)) return start_give_up(why_, why_cause_);
    lead_ = joint_move_time(jl_, q_now_, now.q);
    lead_ = std::max(lead_, tracking::rest_to_rest_time(
                                (now.T.translation() -
                                 measured_tool_state(b_, env_.kin).T_base_tool.translation())
                                    .norm(),
                                cfg_.rendezvous.limits.v_max_mps, a_tool_));
  }
  if (!plan_view(lead_, vp_)) return start_give_up(why_, why_cause_);
  if (cfg_.base.verbose) {
    std::string dq;
    for (int i = 0; i < control::kDof; ++i)
      dq += fmt::format(
          " {:+.2f}/{:.2f}", vp_.q[i] - q_now_[i],
          tracking::rest_to_rest_time(std::abs(vp_.q[i] - q_now_[i]), jl_.v_max[i], jl_.a_max[i]));
    spdlog::info(
        "  to the part: first lead {:.2f} s, dq/t{}, tool {:.3f} m", lead_, dq,
        (vp_.T.translation() - measured_tool_state(b_, env_.kin).T_base_tool.translation()).norm());
  }
  // the joint-space path above the belt: the tool never below the lower of its two ends
  const double z_low = std::min(z_now_, vp_.T.translation().z()) - 0.01;
  joint_path_ = holds_on_joint_line(env_.kin, q_now_, vp_.q, 20, 1, 20, [&](const Pose& T_tool) {
    return T_tool.translation().z() >= z_low;
  });
  return start_move(0);
}

Step EyeInHandIntercept::start_move(std::size_t k) {
  move_k_ = k;
  ++moves_started_;
  t_move_k_ = b_.time_s();
  bool ok = false;
  if (joint_path_) {
    auto& mv = jmoves_[k].emplace(jl_);
    mv.set_tool_speed_limit(std::min(cfg_.rendezvous.limits.v_max_mps, b_.tool_speed_limit()));
    ok = mv.set_target(vp_.q, env_.pick_place.config().speed_factor) && b_.core().start(mv);
    move_error_ = mv.error();
  } else {
    auto& mv = lmoves_[k].emplace(jl_);
    ok = mv.set_target(vp_.T, env_.pick_place.config().speed_factor) && b_.core().start(mv);
    move_error_ = mv.error();
  }
  if (!ok)
    return start_give_up(std::string("to the part: ") + (*move_error_ ? move_error_ : "refused"),
                         FailureCause::motion_failed);
  state_ = State::move_started;
  return Step::wait(0.002);
}

Step EyeInHandIntercept::move_started() {
  feed_encoder(b_.time_s());
  finished0_ = b_.core().skills_finished();  // a preempted move counts as finished
  const std::size_t k = move_k_;
  const double arrive = t_move_k_ + (joint_path_ ? jmoves_[k]->duration() : lmoves_[k]->duration());
  if (k + 1 < jmoves_.size() &&
      std::abs(arrive - (t_start_ + lead_)) * v_belt_ >= eih_.relead_tol_m) {
    lead_ = arrive - t_start_;
    if (!plan_view(lead_, vp_)) return start_give_up(why_, why_cause_);
    return start_move(k + 1);
  }
  if (b_.time_s() - t_start_ >= cfg_.track_timeout_s) return arrived(control::SkillStatus::running);
  state_ = State::to_part;
  return Step::wait(cfg_.step_s);
}

Step EyeInHandIntercept::to_part() {
  feed_encoder(b_.time_s());
  poll_new_arrivals();
  const control::RobotState rs = b_.core().state();
  if (rs.skills_finished > finished0_ || rs.state == control::CoreState::fault) {
    // the core holds after the move (its status is the hold's by the next cycles): done when the
    // tool is at the target
    return arrived(
        rs.state != control::CoreState::fault &&
                (measured_tool_state(b_, env_.kin).T_base_tool.translation() - vp_.T.translation())
                        .norm() < eih_.arrive_tol_m
            ? control::SkillStatus::done
            : control::SkillStatus::failed);
  }
  if (b_.time_s() - t_start_ < cfg_.track_timeout_s) return Step::wait(cfg_.step_s);
  return arrived(control::SkillStatus::running);
}

Step EyeInHandIntercept::arrived(control::SkillStatus st) {
  if (st != control::SkillStatus::done) {
    io_.fail(FailureCause::motion_failed,
             std::string("to the part: ") + (*move_error_ ? move_error_ : "did not finish") +
                 fmt::format(" (status {}, after {:.2f} s)", static_cast<int>(st),
                             b_.time_s() - t_start_));
    // on the time-out the move still runs: the core must let go of it before the task ends (a
    // skill lives until it finished, ControlCore::start)
    state_ = State::release;
    const bool active = b_.core().core_state() == control::CoreState::active;
    stop_wait_.begin(b_.core(), active, active ? stop_polls(cfg_.stop_wait_s) : 0);
    return release();
  }
  // an abort retreats straight up to the follow height (reachable along the belt), never to the
  // planner's default retreat height (above the arm's tool-down reach over the belt)
  rp_.hover_height_m = follow_h_;
  rp_.retreat_height_m = vp_.T.translation().z() - belt_.surface_z;
  if (cfg_.base.verbose)
    spdlog::info(
        "  over the part after {:.2f} s ({}, lead {:.2f} s), follow height {:.3f} m, view shift "
        "share {:.2f}, joint 6 {:.3f} rad (IK {:.3f})",
        b_.time_s() - t_start_, joint_path_ ? "joint move" : "line", lead_, follow_h_, view_share_,
        b_.core().state().q[5], vp_.q[5]);
  return start_track();
}

Step EyeInHandIntercept::release() {
  if (stop_wait_.wait_more(b_.core(), true, true)) return Step::wait(CoreStopWait::period_s);
  sensor_.deactivate_sensor();
  state_ = State::done;
  return Step::done();
}

Step EyeInHandIntercept::start_give_up(const std::string& reason, FailureCause cause) {
  const bool active = b_.core().core_state() == control::CoreState::active;
  stop_wait_.begin(b_.core(), active, active ? stop_polls(cfg_.stop_wait_s) : 0);
  io_.fail(cause, reason);
  state_ = State::give_up;
  return give_up();
}

Step EyeInHandIntercept::give_up() {
  if (stop_wait_.wait_more(b_.core(), true, false)) return Step::wait(CoreStopWait::period_s);
  io_.duration_s = b_.time_s() - t_start_;
  if (!belt_running_) b_.conveyor().stop();
  sensor_.deactivate_sensor();
  state_ = State::done;
  return Step::done();
}

Step EyeInHandIntercept::start_track() {
  control::ToolMotionLimits tool_limits;
  tool_limits.v_max = v_track_;
  tool_limits.a_max = cfg_.rendezvous.limits.a_max_mps2;
  track_.emplace(control::JointMotionLimits::from_model(b_.model()), tool_limits, 0.5);
  if (!b_.core().start(*track_)) {
    sensor_.deactivate_sensor();
    return finish(FailureCause::motion_failed, "the core refused the tracking skill");
  }
  // the thesis strategy (§7.2, Fig. 7.8): after the webcam updates (the part's y decides when they
  // end) one prediction and the fast move to hold it, as eye to hand, from directly over the grasp
  // at the follow height (the view pose is beside it: the straight strike from there swept a
  // finger onto a bracket's leg, a following-error stop); then the close moving with the part and
  // the lift straight up (the eye-to-hand cell's)
  InterceptorSetup s;
  s.belt = belt_;
  s.rendezvous = rp_;
  tracking::ThesisParams& tp = s.thesis;
  tp = cfg_.thesis;
  tp.strike_s_m = -std::numeric_limits<double>::infinity();  // the strike at the last update
  tp.hover_height_m = follow_h_;
  tp.align_tol_m = eih_.descend_pos_tol_m;
  tp.close_speed_tol_mps = eih_.close_speed_tol_mps;  // the close once the tool moves with it
  tp.close_wait_s = eih_.close_wait_s;
  tp.v_arm_mps = std::min(tp.v_arm_mps, v_track_);
  tp.a_arm_mps2 = tool_limits.a_max;  // the fast move and the speed-up under the part
  tp.j_arm_mps3 = tool_limits.j_max;
  tp.exit_margin_m = rp_.exit_margin_m;
  tp.retreat_height_m = rp_.retreat_height_m;
  tp.close_time_s = cfg_.close_time_s;
  tp.lift_height_m = cfg_.lift_height_m;
  thesis_v_arm_ = tp.v_arm_mps;
  strategy_ = make_interceptor(cfg_.strategy, s);
  late_retreat_.emplace(rp_, belt_);
  policy_.emplace(eih_.policy);
  T_close_part_ = T_base_part_;
  T_close_cmd_ = T_grasp_;
  target_.pose = T_grasp_;
  target_.pose.translation().z() += follow_h_;
  state_ = State::track;
  tracked_ = true;
  return Step::wait(cfg_.step_s);
}

// one webcam frame: the sensor segments the part where its mesh projects from the webcam's pose
// at the capture time and locates it; the update offered to the filter; the belt edge's yaw → R_c
void EyeInHandIntercept::process_frame(double tf) {
  const tracking::BeltState sf = kf_->predicted(tf);
  const tracking::ToolState* tool_f = nullptr;
  for (const auto& h : history_)
    if (!tool_f || std::abs(h.t - tf) < std::abs(tool_f->t - tf)) tool_f = &h;
  if (!tool_f || std::abs(tool_f->t - tf) > eih_.frame_tool_match_s) return;
  // the tool near the follow pose (the view over the part), in the frame moving with the part
  if ((tool_f->T_base_tool.translation() - (sf.p + view_offset_)).head<2>().norm() >
      eih_.view_tol_m)
    return;
  WristView view;
  view.t_frame = tf;
  view.T_base_flange = tool_f->T_base_tool * T_tool_flange_;
  view.T_base_webcam = view.T_base_flange * T_flange_webcam_;
  view.T_base_part = part_pose(q_part_, sf.p);
  view.top_z = top_z_;
  view.part_height = part_height_;
  const WristSighting seen = sensor_.look(view);
  bool used = false;
  if (seen.located) ++io_.frames;
  if (seen.measured) {
    used = fuse(tf, sf, seen);
  } else if (seen.located && cfg_.base.verbose) {
    spdlog::info(
        "  webcam {:.3f} s: blob {:.0f} px against the silhouette's {:.0f} px: no measurement",
        tf - t_start_, seen.blob_area_px, seen.silhouette_area_px);
  }
  if (seen.edge) calibrate_yaw(seen.belt_yaw_rad);
  sensor_.fused(used);
}

// the part's measured position, fused when the policy takes it
bool EyeInHandIntercept::fuse(double tf, const tracking::BeltState& sf, const WristSighting& seen) {
  const Eigen::Vector3d& z = seen.p_base_part;
  if (cfg_.base.verbose)
    spdlog::info(
        "  webcam {:.3f} s: innovation ({:+.1f}, {:+.1f}, {:+.1f}) mm, blob {:.0f} px / {:.0f} "
        "(mesh {:.0f}, {:.0f} / blob {:.0f}, {:.0f})",
        tf - t_start_, 1e3 * (z - sf.p).x(), 1e3 * (z - sf.p).y(), 1e3 * (z - sf.p).z(),
        seen.blob_area_px, seen.silhouette_area_px, seen.silhouette_px.x(), seen.silhouette_px.y(),
        seen.blob_px.x(), seen.blob_px.y());
  // an update counts once the filter fused it (one its gate refused is no tracking update: seed 1
  // part 8 under the faults went down on two)
  const double jump = (z - sf.p).norm();
  if (policy_->update_due(tf) && jump <= eih_.policy.max_jump_m &&
      kf_->update_position(tf, z, eih_.sigma_webcam_m) == tracking::KalmanStatus::kFused &&
      policy_->offer(tf, jump)) {
    ++io_.webcam_updates;
    ++io_.fused;
    return true;
  }
  return false;
}

// moving calibration: the conveyor edge's yaw against the cell file's → R_c (the mean of those
// seen; one further off than max_yaw_correction_deg is clutter)
void EyeInHandIntercept::calibrate_yaw(double yaw) {
  const double corr = tracking::yaw_correction(yaw, belt_yaw_);
  if (std::abs(corr) > eih_.max_yaw_correction_deg * M_PI / 180.0) return;
  yaw_corrections_.push_back(corr);
  double mean = 0;
  for (double y : yaw_corrections_) mean += y;
  mean /= static_cast<double>(yaw_corrections_.size());
  R_c_ = tracking::yaw_rotation(mean);
  io_.belt_yaw_correction_deg = mean * 180.0 / M_PI;
}

// the webcam updates are in (or the window runs out): the strategy takes the arm
void EyeInHandIntercept::begin_grasp(double t, const tracking::ToolState& tool,
                                     const tracking::PartEstimate& est, const Pose& T_cmd,
                                     bool ready) {
  // the grasp as the strategy meets it: T_part_tool re-oriented by R_c about the tool point
  Pose T_pt = T_part_tool_;
  T_pt.linear() = R_part_.transpose() * R_c_ * R_part_ * T_part_tool_.linear();
  double h_clear = follow_h_;
  if (strategy_->descends_from_hover()) {
    // the descent starts with the move over the grasp: straight to the lowest height down to
    // which the open fingers clear the part, at every height on the way, on its way from where it
    // is now to under the hand (the follower's axes join the target each at its own time: the
    // tool may be low while still aside; a bracket's leg in stable pose 4 met a finger 36 mm
    // above the grasp, 9 mm aside, where the grasp height itself was clear)
    const Pose T_bp_now = part_pose(q_part_, est.p);
    grasp::GraspChoice c_now = chosen_;
    c_now.T_tool = T_bp_now * T_pt;
    Eigen::Vector3d d = tool.T_base_tool.translation() - c_now.T_tool.translation();
    d.z() = 0;
    const double dn = d.norm();
    if (dn > 1e-9) d *= (dn + eih_.descend_pos_tol_m) / dn;  // with the follower's error
    const double dh = eih_.descent_height_step_m;
    for (double h = follow_h_ - dh; h > -1e-9; h -= dh) {
      if (!fingers_clear_aside(env_.pick_place, belt_.direction, g_.part, c_now, T_bp_now, h, d,
                               eih_.finger_clearance_m))
        break;
      h_clear = std::max(0.0, h);
    }
    if (cfg_.base.verbose)
      spdlog::info(
          "  descent from the follow height {:.3f} m straight to {:.3f} m over the grasp, {:.3f} m "
          "aside",
          follow_h_, h_clear, dn);
  }
  strategy_->start(T_pt, t, h_clear);
  use_strategy_ = true;
  planner_on_ = true;
  if (cfg_.base.verbose) {
    const Eigen::Vector3d d = tool.T_base_tool.translation() - T_cmd.translation();
    spdlog::info(
        "  {:.2f} s grasp starts: tool - grasp ({:+.3f}, {:+.3f}, {:+.3f}) m, along the belt "
        "{:+.3f} m, tool v {:.3f}",
        t - t_start_, d.x(), d.y(), d.z(), d.dot(belt_.direction), tool.v.norm());
  }
  sensor_.deactivate_sensor();
  if (!ready) {
    late_retreat_->abort();
    use_strategy_ = false;
    io_.fail(FailureCause::window_too_short,
             fmt::format("missed: {} of {} webcam updates when the window ran out",
                         policy_->updates(), eih_.policy.min_updates));
  }
}

tracking::InterceptStatus EyeInHandIntercept::strategy_step(const tracking::PartEstimate& e,
                                                            const tracking::ToolState& tl,
                                                            double tn) {
  const tracking::InterceptStatus st = strategy_->update(e, tl, tn, target_, false);
  if (st == tracking::InterceptStatus::kAborted || st == tracking::InterceptStatus::kBadInput)
    if (io_.failure.empty())
      io_.fail(FailureCause::window_too_short, "missed: " + strategy_->abort_detail());
  const tracking::ThesisInterceptor* th = strategy_->thesis();
  if (cfg_.base.verbose && th && st != tracking::InterceptStatus::kAborted &&
      th->strike_made_t() == tn)
    spdlog::info(
        "  {:.2f} s strike at part s {:.3f}: compensation {:.3f} m, move {:.2f} s, v_arm {:.3f} "
        "m/s",
        tn - t_start_, th->strike_made_s(), th->strike().compensation_m, th->strike().move_time_s,
        thesis_v_arm_);
  return st;
}

Step EyeInHandIntercept::track() {
  const double t = b_.time_s();
  if (b_.core().core_state() != control::CoreState::active) return start_brake();
  const tracking::ToolState tool = measured_tool_state(b_, env_.kin);
  history_.push_back(tool);
  while (history_.size() > 2 && t - history_.front().t > 1.0) history_.pop_front();
  tail_.peak.offer(tool.v.norm(), t - t_start_, target_.phase,
                   use_strategy_ ? strategy_->thesis() : nullptr);
  feed_encoder(t);
  // webcam: every new frame until the descent (then the hand fills the view)
  double tf = 0;
  while (sensor_.next_frame(t_start_, tf))
    if (!planner_on_) process_frame(tf);
  poll_new_arrivals();
  return track_targets(t, tool);
}

Step EyeInHandIntercept::track_targets(double t, const tracking::ToolState& tool) {
  // pose modification (§6.3.2): the part as the filter had it at its last update, the aim-off
  // ΔP = V_c·Δt to the command time, the calibration rotation R_c
  const tracking::BeltState s = kf_->predicted(kf_->time());
  const Eigen::Vector3d dP = tracking::aim_off(s.v, t - kf_->time());
  const Pose T_cmd = tracking::next_command(part_pose(q_part_, s.p) * T_part_tool_, R_c_, dP);
  tracking::PartEstimate est;
  est.p = s.p + dP;
  est.v = s.v;
  est.q_base_part = q_part_;
  est.t = t;
  est.valid = true;
  const double s_part = belt_.s_of(est.p);
  tracking::InterceptStatus status = tracking::InterceptStatus::kTracking;
  if (!planner_on_) {
    const bool ready = policy_->grasp_allowed();
    // too late once the updates still due and the grasp would end past the window (never chase
    // the part towards the end of the reach)
    const int due = std::max(0, eih_.policy.min_updates - policy_->updates());
    const bool late = s_part + v_belt_ * (due * eih_.policy.min_interval_s + t_grasp(follow_h_)) >
                      belt_.s_exit - rp_.exit_margin_m;
    if ((ready || late) && cfg_.base.verbose) log_truth("grasp start", est.p, t - t_start_);
    if (ready || late) {
      begin_grasp(t, tool, est, T_cmd, ready);
    } else {
      // follow over the part, the gripper's yaw on the belt's (R_c)
      target_.pose = view_pose(T_cmd, est.p);
      view_offset_ = target_.pose.translation() - est.p;
      target_.velocity.setZero();
      target_.velocity.head<3>() = s.v;
      target_.close_gripper = false;
      target_.phase = tracking::InterceptPhase::kApproach;
    }
  }
  if (planner_on_)
    status =
        use_strategy_ ? strategy_step(est, tool, t) : late_retreat_->update(est, tool, t, target_);
  if (target_.close_gripper && !tail_.closed) {
    tail_.closed = true;
    if (!command_gripper(b_.core(), true, g_)) {
      io_.fail(FailureCause::gripper_failed, "the control core has no gripper attached");
      return start_end();
    }
    io_.grasp_travel_m = s_part - s_sensor_;
    T_close_part_ = part_pose(q_part_, est.p);
    T_close_cmd_ = target_.pose;
    if (cfg_.base.verbose) log_truth("close", est.p, t - t_start_);
  }
  tail_.trace.record(b_, t, part_, est, target_);
  if (status == tracking::InterceptStatus::kAborted ||
      status == tracking::InterceptStatus::kBadInput) {
    if (!tail_.retreating()) {
      if (cfg_.base.verbose)
        spdlog::info(
            "  {:.2f} s abort (status {}): tool ({:.3f}, {:.3f}, {:.3f}) v {:.3f}, part s {:.3f} "
            "of {:.3f}",
            t - t_start_, static_cast<int>(status), tool.T_base_tool.translation().x(),
            tool.T_base_tool.translation().y(), tool.T_base_tool.translation().z(), tool.v.norm(),
            s_part, belt_.s_exit);
      if (io_.failure.empty())
        io_.fail(FailureCause::window_too_short,
                 "missed: the rendezvous is not feasible inside the window");
    }
    if (tail_.retreat(labels_, *track_, target_, tool, t, cfg_.retreat_timeout_s))
      return start_end();
    return Step::wait(cfg_.step_s);
  }
  InterceptTail::post(labels_, *track_, target_, use_strategy_ ? strategy_->thesis() : nullptr, t);
  if (cfg_.base.verbose && t - t_trace_ >= 0.1) {
    t_trace_ = t;
    const Eigen::Vector3d pt = tool.T_base_tool.translation(), pg = target_.pose.translation();
    spdlog::info(
        "  {:.2f} s phase {} updates {}: tool ({:.3f}, {:.3f}, {:.3f}) v {:.3f}, target ({:.3f}, "
        "{:.3f}, {:.3f}), part s {:.3f}",
        t - t_start_, static_cast<int>(target_.phase), io_.webcam_updates, pt.x(), pt.y(), pt.z(),
        tool.v.norm(), pg.x(), pg.y(), pg.z(), s_part);
  }
  // the belt stops once the part is lifted clear (as in eye to hand)
  if (tail_.ends_after(b_.conveyor(), status,
                       tool.T_base_tool.translation().z() - T_close_cmd_.translation().z(),
                       t - t_start_, cfg_.track_timeout_s, io_))
    return start_end();
  return Step::wait(cfg_.step_s);
}

// a safety stop brakes first (stopping), then latches the fault: the belt stops with it, and the
// reason is read once the arm stands (as eye to hand does)
Step EyeInHandIntercept::start_brake() {
  tail_.begin_brake(b_, b_.core().core_state() != control::CoreState::idle, cfg_.brake_wait_s);
  state_ = State::brake;
  return brake();
}

Step EyeInHandIntercept::brake() {
  if (tail_.braking(b_, *track_, io_)) return Step::wait(CoreStopWait::period_s);
  return start_end();
}

Step EyeInHandIntercept::start_end() {
  // the tracking skill ended with a controlled stop (unless faulted), then the hand-over
  tail_.begin_end(b_, io_, t_start_, *track_, v_track_, cfg_.base.verbose, cfg_.stop_wait_s);
  sensor_.deactivate_sensor();
  poll_new_arrivals();
  state_ = State::end;
  return end();
}

Step EyeInHandIntercept::end() {
  if (tail_.ending(b_, io_, g_)) return Step::wait(CoreStopWait::period_s);
  if (io_.lifted && io_.object_detected) {
    // for the grasp check: the part where it was grasped, the grasp commanded (revision, R_c,
    // aim-off) and the taught one there
    grasp_ctx_ = PostPickContext{g_.part, g_.stable_pose, T_close_part_, T_close_cmd_,
                                 T_close_part_ * T_part_tool_taught_};
    grasp_valid_ = true;
  }
  state_ = State::done;
  return Step::done();
}

}  // namespace trackpick::cell
