#include "trackpick/cell/eye_to_hand_intercept.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/cell/transfer_time.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

namespace {
constexpr double kOpenTolM = 0.005;  // the pads' opening at the grasp's, within [m]

// diagnostics (-v, simulation only): a part origin estimate against the nearest true part
void log_truth(const GroundTruth* gt, const char* what, const Eigen::Vector3d& p_est) {
  if (!gt) return;
  double best = 1e9;
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (const auto& tp : gt->parts()) {
    if (tp.phase != TruePart::Phase::on_belt && tp.phase != TruePart::Phase::held) continue;
    const Eigen::Vector3d e = p_est - tp.T_base_part.translation();
    if (e.norm() < best) best = e.norm(), d = e;
  }
  spdlog::info("  {}: estimate - truth ({:+.1f}, {:+.1f}, {:+.1f}) mm", what, 1e3 * d.x(),
               1e3 * d.y(), 1e3 * d.z());
}
}  // namespace

EyeToHandIntercept::EyeToHandIntercept(TrackEnv env, BeltPartSensor& sensor, InterceptJob job)
    : env_(std::move(env)), sensor_(sensor), job_(std::move(job)) {
  if (!job_.choice.grasp) throw Error("eye-to-hand interception: no grasp chosen");
  (void)interceptor_traits(env_.config.strategy);  // throws, naming the valid ones
  labels_ = env_.backend.ground_truth();           // the phase labels of the part contacts (sim)
  belt_ = env_.config.belt;
  belt_.s_exit = job_.s_exit;
  // the grasp raised where it would bring the fingertips too close to the belt: the moving belt
  // drags fingers that touch it (a stopped belt does not)
  T_grasp_ = job_.choice.T_tool;
  T_grasp_.translation().z() =
      std::max(T_grasp_.translation().z(), belt_.surface_z + env_.config.min_tool_height_m);
  T_part_tool_ = job_.T_base_part.inverse() * T_grasp_;
  q_part_ = Eigen::Quaterniond(job_.T_base_part.linear());
  s_sensor_ = belt_.s_of(env_.config.base.pick_point_base);
  tail_.belt_stop.keep_running = job_.belt_running;
}

double EyeToHandIntercept::travel(double t0, double t1) const {
  if (!job_.belt_running || env_.trail == nullptr) return 0.0;
  return env_.trail->travel_m(t0, t1, env_.backend.conveyor().status().counts_per_metre);
}

void EyeToHandIntercept::carry_to(double t) {
  if (!job_.belt_running) return;
  const Eigen::Vector3d d = travel(job_.t_pose_s, t) * belt_.direction;
  job_.T_base_part.pretranslate(d);
  T_grasp_.pretranslate(d);
  job_.t_pose_s = t;
  if (p_seen_.allFinite()) p_seen_ += travel(t_seen_, t) * belt_.direction;
  t_seen_ = t;
}

Step EyeToHandIntercept::step() {
  switch (state_) {
    case State::locate:
      return entered_ ? locate() : start_locate();
    case State::open_hand:
      return open_hand();
    case State::to_hover:
      return to_hover();
    case State::track:
    case State::retreat:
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

Step EyeToHandIntercept::fail(FailureCause cause, std::string detail) {
  io_.fail(cause, std::move(detail));
  state_ = State::done;
  return Step::done();
}

// 1. the part where it stands, as the Kinect tracker sees it (arm away, belt stopped): the offset
// from that point to the recognized part origin is kept (the orientation does not change)
Step EyeToHandIntercept::start_locate() {
  entered_ = true;
  if (!sensor_.activate_sensor())
    return fail(FailureCause::device_unavailable, "Kinect cannot be activated");
  t_asked_ = env_.backend.time_s();
  best_ = env_.config.locate_radius_m;  // the footprint centre nearest the origin, within this
  return Step::wait(env_.config.locate_period_s);
}

Step EyeToHandIntercept::locate() {
  double t_frame = 0;
  if (sensor_.next_frame(t_asked_, t_frame, dets_)) {
    // where the recognized origin is at the frame's capture (the belt may run)
    const Eigen::Vector3d p_job =
        job_.T_base_part.translation() + travel(job_.t_pose_s, t_frame) * belt_.direction;
    for (const auto& d : dets_) {
      if (d.kind != tracking::DetectionKind::kTarget) continue;
      const double dist = (d.p_base - p_job).head<2>().norm();
      if (dist < best_) {
        best_ = dist;
        p_seen_ = d.p_base;
        t_seen_ = t_frame;
        offset_ = p_job - d.p_base;
      }
    }
  }
  if (!p_seen_.allFinite() && env_.backend.time_s() - t_asked_ < env_.config.base.frame_timeout_s)
    return Step::wait(env_.config.locate_period_s);
  if (!p_seen_.allFinite()) {
    io_.fail(FailureCause::part_lost, "the Kinect tracker does not see the recognized part");
    sensor_.deactivate_sensor();
    state_ = State::done;
    return Step::done();
  }
  if (env_.config.base.verbose)
    spdlog::info("  located {:.1f} mm from the recognized origin (footprint offset {:.1f} mm)",
                 1000 * best_, 1000 * offset_.head<2>().norm());
  sensor_.deactivate_sensor();  // no rendering while the arm gets ready
  // on a running belt the hand opens on the way to the hover (the part does not wait)
  return job_.belt_running ? start_to_hover() : start_open_hand();
}

// 2. open to the grasp's opening before the track (its first move kicks the wrist)
Step EyeToHandIntercept::start_open_hand() {
  if (!open_.start(env_.backend, *job_.choice.grasp, env_.config.gripper_timeout_s))
    return fail(FailureCause::gripper_failed, "gripper open: " + open_.failure());
  state_ = State::open_hand;
  return Step::wait(SkillRun::poll_period_s());
}

Step EyeToHandIntercept::open_hand() {
  if (!open_.poll(env_.backend)) return Step::wait(SkillRun::poll_period_s());
  if (!open_.opened())
    return fail(FailureCause::gripper_failed, "gripper open: " + open_.failure());
  return start_to_hover();
}

// ... then above the part: a transfer in joint space to an IK solution of the hover pose (as the
// static cell's transfers): a straight line from the initial point (0.6 m and 60 deg of tool turn
// away) leaves the redundancy to the per-cycle IK, which drove the arm through the shoulder
// singularity (joint 2 through 0; joint 7 past its speed limit, then joint 6 past its position
// limit in the lift of the recovery). The rendezvous waits ahead of the part, over its path (a
// conveyor-tracking robot's wait position): the part arrives under the hand while the tool takes
// up the belt speed, so the intercept needs no catch-up from behind.
HoverChoice EyeToHandIntercept::choose_meet(const HoverRequest& base, double& extra_m) {
  const robot::RobotModel& model = env_.backend.model();
  const control::JointVector q_now = measured_q(env_.backend.core().state());
  const double s_part = belt_.s_of(job_.T_base_part.translation());
  // a part seen upstream of where it can be taken is met where its window begins: the hand waits
  // there
  const double extra_min =
      job_.belt_running ? std::max(0.0, job_.s_enter - (s_part + lead_m_)) : 0.0;
  extra_m = extra_min;
  HoverChoice hc;
  // on a running belt: the meeting point as far on as the part gets during the transfer there
  // (the transfer planned to the first choice, then to the choice for that point)
  for (int round = 0; round < (job_.belt_running ? 3 : 1); ++round) {
    HoverRequest r = base;
    r.G_meet = translated(T_grasp_, (lead_m_ + extra_m) * belt_.direction);
    r.travel_m = std::max(0.0, belt_.s_exit - (s_part + lead_m_ + extra_m));
    hc = choose_hover(env_.kin, model, r, q_now);
    if (!hc.found || !job_.belt_running || round == 2) break;
    const double T = joint_transfer_time_s(model, env_.kin, q_now, hc.chain.q, env_.speed_factor,
                                           env_.backend.tool_speed_limit());
    if (!std::isfinite(T)) break;
    extra_m = std::max(extra_min, env_.config.base.belt_speed_mps * T);
  }
  s_track_from_ = s_part + extra_m;
  return hc;
}

Step EyeToHandIntercept::start_to_hover() {
  const TrackingCellConfig& cfg = env_.config;
  const robot::RobotModel& model = env_.backend.model();
  const double v_belt = cfg.base.belt_speed_mps;
  carry_to(env_.backend.time_s());
  lead_m_ = interceptor_traits(cfg.strategy)
                .wait_lead_m(v_belt, cfg.rendezvous_lead_s, cfg.rendezvous.limits.a_max_mps2);
  HoverRequest r;
  r.belt_dir = belt_.direction;
  r.heights[0] = job_.hover_m;
  r.heights[1] = 0.0;
  r.heights[2] = cfg.lift_height_m;
  const double s_part = belt_.s_of(job_.T_base_part.translation());
  r.step_m = cfg.reach_step_m;
  r.span_m = cfg.track_span_m;
  r.tool_speed_mps = cfg.tracking_speed(v_belt);
  r.joint_speed_share = cfg.track_joint_speed_share;
  r.verbose = cfg.base.verbose;
  double extra_m = 0;
  const HoverChoice hc = choose_meet(r, extra_m);
  if (!hc.found)
    return fail(FailureCause::unreachable,
                "to the hover point: no IK solution whose track along the belt stays inside the "
                "joint limits");
  const TrackChain& chosen = hc.chain;
  if (cfg.base.verbose)
    spdlog::info(
        "  hover {:.3f} m ahead: q2 {:+.3f}, q3 {:+.3f}, q6 {:+.3f} rad ({}), track reachable "
        "{:.2f} m",
        lead_m_, chosen.q[1], chosen.q[2], chosen.q[5], hc.clear ? "clear" : "best available",
        chosen.reach_m);
  belt_.s_exit = std::min(belt_.s_exit, s_part + lead_m_ + extra_m + chosen.reach_m);
  if (job_.belt_running && !command_gripper(env_.backend.core(), false, *job_.choice.grasp))
    return fail(FailureCause::gripper_failed, "gripper open: the control core has no gripper");
  move_.emplace(control::JointMotionLimits::from_model(model));
  move_->set_tool_speed_limit(env_.backend.tool_speed_limit());
  if (!move_->set_target(chosen.q, env_.speed_factor) ||
      !run_.start(env_.backend, *move_, env_.config.motion_timeout_s))
    return fail(FailureCause::motion_failed, std::string("to the hover point: ") +
                                                 (*move_->error() ? move_->error() : "failed"));
  state_ = State::to_hover;
  return Step::wait(SkillRun::poll_period_s());
}

Step EyeToHandIntercept::to_hover() {
  if (t_at_hover_ < 0) {
    if (!run_.poll(env_.backend)) return Step::wait(SkillRun::poll_period_s());
    if (run_.status() != control::SkillStatus::done)
      return fail(FailureCause::motion_failed, std::string("to the hover point: ") +
                                                   (*move_->error() ? move_->error() : "failed"));
    t_at_hover_ = env_.backend.time_s();
  }
  // the part seen upstream of the reach: the hand waits at the hover until it comes within the
  // lead (the rendezvous then meets it as after a transfer that took that long)
  if (job_.belt_running) {
    carry_to(env_.backend.time_s());
    if (belt_.s_of(job_.T_base_part.translation()) < s_track_from_ - 1e-4)
      return Step::wait(SkillRun::poll_period_s());
  }
  // on a running belt the hand opened on the way: the track begins once it stands open
  if (job_.belt_running) {
    const hal::GripperStatus& gs = env_.backend.gripper().status();
    const bool open =
        !gs.moving && !gs.mode_changing && gs.opening_m >= job_.choice.grasp->opening_m - kOpenTolM;
    if (!open) {
      if (env_.backend.time_s() - t_at_hover_ > env_.config.gripper_timeout_s)
        return fail(FailureCause::gripper_failed,
                    fmt::format("gripper open: {:.0f} mm of {:.0f} mm at the hover",
                                1000 * gs.opening_m, 1000 * job_.choice.grasp->opening_m));
      return Step::wait(SkillRun::poll_period_s());
    }
  }
  return start_track();
}

void EyeToHandIntercept::setup_strategy(double t_start) {
  const TrackingCellConfig& cfg = env_.config;
  const double s_part = belt_.s_of(job_.T_base_part.translation());
  control::ToolMotionLimits tool_limits;
  tool_limits.v_max = v_track_;
  tool_limits.a_max = cfg.rendezvous.limits.a_max_mps2;
  InterceptorSetup s;
  s.belt = belt_;
  s.rendezvous = rendezvous_params(cfg);
  s.rendezvous.hover_height_m = job_.hover_m;
  s.rendezvous.limits.v_max_mps = v_track_;
  s.thesis = cfg.thesis;
  s.thesis.hover_height_m = job_.hover_m;
  s.thesis.v_arm_mps = std::min(s.thesis.v_arm_mps, v_track_);
  s.thesis.a_arm_mps2 = tool_limits.a_max;  // the fast move and the speed-up: TrackTarget's
  s.thesis.j_arm_mps3 = tool_limits.j_max;
  s.thesis.close_time_s = cfg.close_time_s;
  s.thesis.lift_height_m = cfg.lift_height_m;
  // eye to hand closes once the tool is over the grasp (as the strike's speed-up ends there), not
  // waiting for it to move with the part (ThesisParams' default; the eye-in-hand cell's check,
  // close_speed_tol_mps, is off here): with it, seed 1 at cap 1.4 and 0.10 m/s placed 48/50
  // against 50/50 (measured ratio 1.41 against 1.45: part 45's close during the catch-up).
  // The strike threshold inside this part's window (halfway when the window is short).
  s.thesis.strike_s_m = std::min(s.thesis.strike_s_m, 0.5 * (s_part + belt_.s_exit));
  strategy_ = make_interceptor(cfg.strategy, s);
  strategy_->start(T_part_tool_, t_start, job_.hover_m);
}

// 3. the belt moves on; track and intercept
Step EyeToHandIntercept::start_track() {
  const TrackingCellConfig& cfg = env_.config;
  CellBackend& b = env_.backend;
  const double v_belt = cfg.base.belt_speed_mps;
  tracking::QueueParams qp = cfg.queue;
  qp.nominal_belt_speed_mps = v_belt;
  qp.auto_register = false;  // one part at a time: only the recognized one is tracked
  queue_.emplace(qp, belt_, cfg.kalman);
  tracking::PartInfo info;
  info.q_base_part = q_part_;
  if (!sensor_.activate_sensor())
    return fail(FailureCause::device_unavailable, "Kinect cannot be activated");
  (void)b.conveyor().set_speed(v_belt);
  b.conveyor().start();
  t_start_ = b.time_s();
  carry_to(t_start_);
  if (cfg.base.verbose) log_truth(labels_, "track start", p_seen_ + offset_);
  if (queue_->register_part(1, t_start_, p_seen_, info, false, &id_) !=
      tracking::RegisterStatus::kRegistered)
    return fail(FailureCause::outside_window, "the part is outside its tracking window");
  // the tool speed while tracking: the table 4-1 limit, or the velocity ratio × the belt speed
  v_track_ = cfg.tracking_speed(v_belt);
  control::ToolMotionLimits tool_limits;
  tool_limits.v_max = v_track_;
  tool_limits.a_max = cfg.rendezvous.limits.a_max_mps2;
  track_.emplace(control::JointMotionLimits::from_model(b.model()), tool_limits, 0.5);
  if (!b.core().start(*track_))
    return fail(FailureCause::motion_failed, "the core refused the tracking skill");
  setup_strategy(t_start_);
  enc_.emplace(cfg.encoder_window_s);
  target_.pose = translated(T_grasp_, Eigen::Vector3d(0, 0, job_.hover_m));
  state_ = State::track;
  tracked_ = true;
  return Step::wait(cfg.step_s);
}

void EyeToHandIntercept::sense(double t, const tracking::ToolState& tool,
                               tracking::PartEstimate& est, bool& gone) {
  // Kinect: part measurements, except while the hand is over the part (their blobs merge, or
  // the hand hides the part's top: those points would pull the estimate)
  double t_frame = 0;
  while (sensor_.next_frame(t_start_, t_frame, dets_)) {
    ++io_.frames;
    std::vector<tracking::Detection> keep;
    for (const auto& d : dets_)
      if (d.kind == tracking::DetectionKind::kTarget &&
          (d.p_base - tool.T_base_tool.translation()).head<2>().norm() >
              env_.config.occlusion_radius_m)
        keep.push_back(d);
    const tracking::AssociationStats st = queue_->update(t_frame, keep);
    io_.fused += st.fused;
  }
  if (env_.poll_arrivals) env_.poll_arrivals();  // the next part may pass the sensor meanwhile
  // encoder: belt speed over the window
  {
    const auto& cs = env_.backend.conveyor().status();
    double t_mid = 0, v = 0;
    if (enc_->add(t, cs.encoder_counts, cs.counts_per_metre, t_mid, v))
      queue_->update_encoder(t_mid, v);
  }
  queue_->advance(t);
  tracking::QueueEvent ev;
  gone = false;
  while (queue_->pop_event(ev))
    if (ev.id == id_ && (ev.kind == tracking::QueueEventKind::kMissed ||
                         ev.kind == tracking::QueueEventKind::kLost))
      gone = true;
  if (const tracking::Track* tr = queue_->find(id_)) {
    est = tracking::make_estimate(tr->kf.predicted(t), q_part_);
    est.p += offset_;
  }
}

Step EyeToHandIntercept::track() {
  CellBackend& b = env_.backend;
  control::ControlCore& core = b.core();
  const double t = b.time_s();
  if (core.core_state() != control::CoreState::active) {
    // a safety stop (the core brakes, then latches the fault) or the skill failed: the cell's
    // stop takes the belt with it (a touching hand is not dragged on), and waits for the arm to
    // stand
    tail_.begin_brake(b, true, env_.config.brake_wait_s);
    state_ = State::brake;
    return brake();
  }
  const tracking::ToolState tool = measured_tool_state(b, env_.kin);
  tracking::PartEstimate est;
  bool gone = false;
  sense(t, tool, est, gone);
  const tracking::ThesisInterceptor* th = strategy_->thesis();
  tail_.peak.offer(tool.v.norm(), t - t_start_, target_.phase, th);
  tracking::InterceptStatus status = tracking::InterceptStatus::kAborted;
  if (state_ == State::track) {
    // the point to meet as it is now (TrackTarget leads it); the part gone past its window before
    // the fingers close on it: missed
    const bool striking = th && th->phase() == tracking::InterceptPhase::kStrike;
    status = strategy_->update(est, tool, t, target_, gone);
    if (env_.config.base.verbose && th && !striking &&
        th->phase() == tracking::InterceptPhase::kStrike)
      spdlog::info(
          "  {:.2f} s strike at part s {:.3f}: compensation {:.3f} m, move {:.2f} s, v_arm "
          "{:.3f} m/s",
          t - t_start_, th->strike_made_s(), th->strike().compensation_m, th->strike().move_time_s,
          th->params().v_arm_mps);
  }
  if (target_.close_gripper && !tail_.closed) {
    tail_.closed = true;
    if (!command_gripper(core, true, *job_.choice.grasp)) {
      io_.fail(FailureCause::gripper_failed, "the control core has no gripper attached");
      return start_end();
    }
    if (est.valid) io_.grasp_travel_m = belt_.s_of(est.p) - s_sensor_;
    if (env_.config.base.verbose && est.valid) log_truth(labels_, "close", est.p);
  }
  return after_target(t, tool, status, gone, est);
}

Step EyeToHandIntercept::after_target(double t, const tracking::ToolState& tool,
                                      tracking::InterceptStatus status, bool gone,
                                      const tracking::PartEstimate& est) {
  const TrackingCellConfig& cfg = env_.config;
  tail_.trace.record(env_.backend, t, job_.part, est, target_);
  if (status == tracking::InterceptStatus::kAborted ||
      status == tracking::InterceptStatus::kBadInput) {
    if (state_ != State::retreat) {
      state_ = State::retreat;
      io_.fail(gone ? FailureCause::passed_exit : FailureCause::window_too_short,
               gone ? "missed: the part passed its exit boundary"
                    : "missed: " + strategy_->abort_detail());
      // straight up to the hover height from where the tool is, at rest (never towards the belt;
      // the hover height was found reachable along the window)
      target_.pose = tool.T_base_tool;
      target_.pose.translation().z() =
          std::max(tool.T_base_tool.translation().z(), T_grasp_.translation().z() + job_.hover_m);
      target_.velocity.setZero();
      target_.close_gripper = false;
    }
    if (tail_.retreat(labels_, *track_, target_, tool, t, env_.config.retreat_timeout_s))
      return start_end();
    return Step::wait(cfg.step_s);
  }
  InterceptTail::post(labels_, *track_, target_, strategy_->thesis(), t);
  if (cfg.base.verbose && t - t_trace_ >= 0.1) {
    t_trace_ = t;
    const Eigen::Vector3d pt = tool.T_base_tool.translation(), pg = target_.pose.translation();
    spdlog::info(
        "  {:.2f} s phase {} st {}: tool ({:.3f}, {:.3f}, {:.3f}) v {:.3f}, target ({:.3f}, "
        "{:.3f}, {:.3f}) v {:.3f}, part s {:.3f}",
        t - t_start_, static_cast<int>(target_.phase), static_cast<int>(status), pt.x(), pt.y(),
        pt.z(), tool.v.norm(), pg.x(), pg.y(), pg.z(), target_.velocity.head<3>().norm(),
        est.valid ? belt_.s_of(est.p) : -9.0);
  }
  if (tail_.ends_after(env_.backend.conveyor(), status,
                       tool.T_base_tool.translation().z() - T_grasp_.translation().z(),
                       t - t_start_, cfg.track_timeout_s, io_))
    return start_end();
  return Step::wait(cfg.step_s);
}

Step EyeToHandIntercept::brake() {
  if (tail_.braking(env_.backend, *track_, io_)) return Step::wait(CoreStopWait::period_s);
  return start_end();
}

// the end of the interception: the tracking skill stopped (unless faulted), the gripper's object
// flag, the hand opened again when it closed without a lift
Step EyeToHandIntercept::start_end() {
  tail_.begin_end(env_.backend, io_, t_start_, *track_, v_track_, env_.config.base.verbose,
                  env_.config.stop_wait_s);
  sensor_.deactivate_sensor();
  state_ = State::end;
  return end();
}

Step EyeToHandIntercept::end() {
  if (tail_.ending(env_.backend, io_, *job_.choice.grasp))
    return Step::wait(CoreStopWait::period_s);
  state_ = State::done;
  return Step::done();
}

}  // namespace trackpick::cell
