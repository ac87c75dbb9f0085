#include "trackpick/cell/static_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>

#include "trackpick/cell/camera_wait.hpp"
#include "trackpick/cell/cell_recording.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/pause_hold.hpp"
#include "trackpick/cell/stop_recovery.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/perception/hal_frame.hpp"
#include "trackpick/perception/snapshot.hpp"
#include "trackpick/perception/stable_poses.hpp"

namespace trackpick::cell {

StaticCell::StaticCell(CellBackend& backend, perception::Recognizer& recognizer,
                       PickPlace& pick_place, StaticCellConfig config)
    : backend_(backend),
      recognizer_(recognizer),
      pick_place_(pick_place),
      config_(std::move(config)) {
  parts_.set_observer(part_state_recorder(backend_));  // the recording's /parts/state
}

// the true part nearest to `p` among those on the belt (-1 when none within 0.25 m)
int nearest_true_part(const GroundTruth* gt, const Eigen::Vector3d& p, TruePart* out) {
  if (!gt) return -1;
  int best = -1;
  double best_d = 0.25;
  for (const auto& tp : gt->parts()) {
    if (tp.phase != TruePart::Phase::on_belt) continue;
    const double d = (tp.T_base_part.translation() - p).head<2>().norm();
    if (d < best_d) {
      best_d = d;
      best = tp.id;
      if (out) *out = tp;
    }
  }
  return best;
}

StaticCell::Look StaticCell::recognize_frame(PartRecord& rec, perception::Detection& det) {
  perception::from_hal(hal_frame_, backend_.T_base_kinect(), last_frame_);
  last_result_ =
      recognition_ ? recognition_(last_frame_) : recognizer_.recognize(last_frame_, true);
  rec.recognition_ms = last_result_.processing_time_ms;
  const perception::Detection* best = nullptr;
  double best_d = config_.pick_zone_radius_m;
  const perception::Detection* best_any = nullptr;
  double best_any_d = config_.pick_zone_radius_m;
  for (const auto& d : last_result_.detections) {
    const double dist = (d.T_base_part.translation() - config_.pick_point_base).head<2>().norm();
    if (config_.verbose) {
      const Eigen::Vector3d p = d.T_base_part.translation();
      spdlog::info(
          "part {} look {}: {} conf {:.2f} (inliers {:.2f} explained {:.2f}) pose {} at ({:.3f}, "
          "{:.3f}, {:.3f}), {:.0f} mm from the pick point",
          rec.index, rec.recognition_attempts, d.type, d.confidence, d.inlier_ratio,
          d.explained_ratio, d.stable_pose_id, p.x(), p.y(), p.z(), dist * 1000);
    }
    if (dist < best_any_d) {
      best_any_d = dist;
      best_any = &d;
    }
    // the recognizer already reports a detection below its confidence threshold as "unknown"
    if (d.type == "unknown" || d.model_index < 0) continue;
    if (dist < best_d) {
      best_d = dist;
      best = &d;
    }
  }
  record_recognition(backend_, last_frame_, last_result_, recognizer_.db(), rec.index,
                     rec.recognition_attempts, best);
  if (!best) {
    rec.recognized_type = "unknown";
    rec.confidence = best_any ? best_any->confidence : 0.0;
    save_unknown_frame(rec);  // a diagnostic for `trackpick recognize --snapshot`
    return Look::unknown;
  }
  det = *best;
  rec.recognized_type = det.type;
  rec.stable_pose = det.stable_pose_id;
  rec.confidence = det.confidence;
  return Look::found;
}

void StaticCell::save_unknown_frame(const PartRecord& rec) const {
  if (config_.unknown_frames_dir.empty()) return;
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(config_.unknown_frames_dir) /
                       fmt::format("part{}_look{}", rec.index, rec.recognition_attempts);
  try {
    perception::Snapshot snap;
    snap.frame = last_frame_;
    snap.has_working_area = true;
    snap.area_min = recognizer_.config().area_min;
    snap.area_max = recognizer_.config().area_max;
    if (const GroundTruth* gt = backend_.ground_truth())  // the sim knows what lay there
      for (const TruePart& tp : gt->parts())
        if (tp.phase == TruePart::Phase::on_belt) {
          perception::PlacedPart p;
          p.type = tp.type;
          p.stable_pose_id = tp.stable_pose;
          p.T_base_part = tp.T_base_part;
          snap.truth.push_back(std::move(p));
        }
    perception::write_snapshot(dir.string(), snap);
  } catch (const std::exception& e) {
    // a diagnostic: the run goes on without it, and says so
    spdlog::warn("part {}: could not save the unknown frame to {}: {}", rec.index, dir.string(),
                 e.what());
  }
}

void StaticCell::log_falls() {
  const GroundTruth* gt = backend_.ground_truth();
  if (!config_.verbose || !gt || gt->parts_missed() == fell_seen_) return;
  fell_seen_ = gt->parts_missed();
  for (const auto& tp : gt->parts())
    if (tp.phase == TruePart::Phase::missed)
      spdlog::info("   {:.2f} s: {} body {} fell, now at ({:.3f}, {:.3f}, {:.3f})",
                   backend_.time_s(), tp.type, tp.id, tp.T_base_part.translation().x(),
                   tp.T_base_part.translation().y(), tp.T_base_part.translation().z());
}

std::unique_ptr<CellTask> StaticCell::begin_recovery(RunSummary& summary, std::uint32_t faults,
                                                     PickOutcome& out) {
  count_safety_stop(summary, faults);
  return pick_place_.recover_task(config_.recovery_lift_m, out);
}

void StaticCell::end_recovery(const PickOutcome& out) {
  if (!out.success) spdlog::warn("recovery after the safety stop failed: {}", out.reason);
}

FailureCause to_cause(PickFailure f) noexcept {
  switch (f) {
    case PickFailure::none:
      return FailureCause::none;
    case PickFailure::no_grasp:
      return FailureCause::no_grasp;
    case PickFailure::no_place:
      return FailureCause::no_place;
    case PickFailure::unreachable:
      return FailureCause::unreachable;
    case PickFailure::motion_failed:
      return FailureCause::motion_failed;
    case PickFailure::safety_stop:
      return FailureCause::safety_stop;
    case PickFailure::no_object:
      return FailureCause::closed_on_nothing;
    case PickFailure::object_lost:
      return FailureCause::object_lost;
    case PickFailure::gripper_failed:
      return FailureCause::gripper_failed;
    case PickFailure::regrasp:
      return FailureCause::regrasp;
  }
  return FailureCause::none;
}

void StaticCell::record_pose_error(PartRecord& rec, const perception::Detection& det,
                                   const Pose& T_base_part_true) const {
  // a model of the recognizer's database (a scripted recognition may name none of them)
  const auto& models = recognizer_.db().models;
  if (det.model_index < 0 || static_cast<std::size_t>(det.model_index) >= models.size()) return;
  const auto& model = models[static_cast<std::size_t>(det.model_index)];
  rec.translation_error_mm =
      1000.0 * symmetric_translation_error(model.symmetry, model.mass.com, det.T_base_part,
                                           T_base_part_true);
  rec.tracked_point_part = symmetric_equivalent_origin(model.symmetry, model.mass.com,
                                                       det.T_base_part, T_base_part_true);
  rec.rotation_error_deg =
      perception::symmetric_rotation_error(model.symmetry, det.T_base_part.linear(),
                                           T_base_part_true.linear()) *
      180.0 / M_PI;
}

bool StaticCell::placement_decided(PartRecord& rec, int true_id, double since_s) const {
  const GroundTruth* gt = backend_.ground_truth();
  if (!gt) {
    rec.outcome = PartOutcome::placed_correct;  // a real cell trusts the sequence (no truth)
    return true;
  }
  for (const auto& pl : gt->placements()) {
    if (pl.id != true_id || pl.time_s < since_s) continue;
    const PlaceSpot* spot = pick_place_.config().spot(rec.true_type);
    const std::string want = spot ? spot->platform : "";
    const std::string got =
        pl.platform >= 0 && pl.platform < static_cast<int>(config_.platform_names.size())
            ? config_.platform_names[static_cast<std::size_t>(pl.platform)]
            : "";
    rec.outcome =
        (!want.empty() && want == got) ? PartOutcome::placed_correct : PartOutcome::placed_wrong;
    if (rec.outcome == PartOutcome::placed_wrong) {
      rec.cause = FailureCause::placed_wrong;
      rec.failure = "placed on " + got + " instead of " + want;
    }
    return true;
  }
  return false;
}

void StaticCell::not_on_platform(PartRecord& rec) {
  rec.outcome = PartOutcome::dropped;
  rec.cause = FailureCause::not_on_platform;
  rec.failure = "not on a platform after the place";
}

// the part's truth as it arrives (verbose, simulation only)
void StaticCell::log_arrival(const PartRecord& rec, int true_id, const TruePart& truth) const {
  const GroundTruth* gt = backend_.ground_truth();
  if (config_.verbose && true_id >= 0) {
    const Eigen::Vector3d p = truth.T_base_part.translation();
    spdlog::info(
        "part {} arrives at {:.1f} s: truly {} (body {}, stable pose {}) at ({:.3f}, {:.3f}, "
        "{:.3f}); fed {}, fell {}",
        rec.index, backend_.time_s(), truth.type, true_id, truth.stable_pose, p.x(), p.y(), p.z(),
        gt->parts_fed(), gt->parts_missed());
    for (const auto& tp : gt->parts())
      if (tp.phase == TruePart::Phase::on_belt)
        spdlog::info("   on the belt: {} body {} at ({:.3f}, {:.3f}, {:.3f})", tp.type, tp.id,
                     tp.T_base_part.translation().x(), tp.T_base_part.translation().y(),
                     tp.T_base_part.translation().z());
  }
}

// The static fetch, one part at a time, as a task over the part registry: wait for the light
// sensor, stop the belt, let the part settle, look (one more look when not recognized), pick and
// place (after a failed grasp: home, a fresh look, another grasp), the placement looked up,
// restart the belt until the beam is clear.
class StaticCell::FetchFlow final : public CellTask {
 public:
  FetchFlow(StaticCell& c, int parts, RunSummary& summary, const std::atomic<bool>* stop,
            const RunProgress& progress)
      : c_(c), parts_(parts), summary_(summary), stop_(stop), progress_(progress) {
    last_progress_s_ = now();
  }

 private:
  enum class S : std::uint8_t {
    next_part,
    wait_test,
    wait_pop,
    settled,
    look,
    look_frame,
    look_judge,
    pick,
    judge,
    home,
    resolve,
    recovering,
    after_fetch,
    restart,
    beam_test,
    gripper,
    finish_part,
  };
  Step step() override {
    switch (s_) {
      case S::next_part:
        return next_part();
      case S::wait_test:
        return wait_test();
      case S::wait_pop:
        return wait_pop();
      case S::settled:
        return settled();
      case S::look:
        return look();
      case S::look_frame:
        return look_frame();
      case S::look_judge:
        return look_judge();
      case S::pick:
        return pick();
      case S::judge:
        return judge();
      case S::home:
        return home();
      case S::resolve:
        return resolve();
      case S::recovering:
        return recovering();
      case S::after_fetch:
        return after_fetch();
      case S::restart:
        return restart();
      case S::beam_test:
        return beam_test();
      case S::gripper:
        return gripper();
      case S::finish_part:
        return finish_part();
    }
    return Step::done();
  }

  Step go(S s) {
    s_ = s;
    return Step::next();
  }
  double now() const { return c_.backend_.time_s(); }
  bool stopped() const { return stop_ && stop_->load(); }
  void state(PartState st) { c_.parts_.set_state(id_, st, now()); }

  Step next_part() {
    if (handled_ < parts_ && stopped()) {
      summary_.interrupted = true;
      summary_.stop_reason = "interrupted";
    }
    if (handled_ >= parts_ || stopped()) return Step::done();
    wait0_ = now();
    return go(S::wait_test);
  }

  // 1. a part at the light sensor (progress reported meanwhile); none: the run ends. The
  // operator's pause holds here, between parts, with the belt (the wait for the part begins
  // again once resumed)
  Step wait_test() {
    if (stopped()) {
      hold_.end(now(), summary_);
    } else if (hold_.hold_belt(c_.backend_.run_control(), c_.backend_.conveyor(), now(),
                               summary_)) {
      wait0_ = now();
      return Step::wait(0.05);
    }
    if (now() - wait0_ < c_.config_.arrival_timeout_s && !stopped()) {
      s_ = S::wait_pop;
      return Step::wait(0.01);
    }
    summary_.interrupted = true;
    summary_.stop_reason = stopped() ? std::string("interrupted")
                                     : fmt::format("no part reached the light sensor for {:.0f} s",
                                                   c_.config_.arrival_timeout_s);
    return Step::done();
  }
  Step wait_pop() {
    auto& conv = c_.backend_.conveyor();
    if (next_arrival_) {  // came while the arm went back (restart_on_way_back)
      const hal::LightEdge edge = *next_arrival_;
      next_arrival_.reset();
      return arrived(edge);
    }
    hal::LightEdge edge;
    while (conv.pop_edge(edge))
      if (edge.blocked) return arrived(edge);
    c_.log_falls();
    if (progress_ && now() - last_progress_s_ > 1.0) {
      last_progress_s_ = now();
      if (const GroundTruth* gt = c_.backend_.ground_truth()) summary_.parts_fed = gt->parts_fed();
      summary_.sim_time_s = now();
      progress_(summary_);
    }
    return go(S::wait_test);
  }
  // 2. stop the belt, let the part settle
  Step arrived(const hal::LightEdge& edge) {
    auto& conv = c_.backend_.conveyor();
    if (conv.status().running) ++summary_.belt_stops;
    conv.stop();
    rec_ = PartRecord{};
    rec_.index = static_cast<int>(summary_.parts.size()) + 1;
    rec_.arrival_s = static_cast<double>(edge.stamp_ns) * 1e-9;
    id_ = c_.parts_.arrive(rec_.arrival_s, conv.status().encoder_counts);
    s_ = S::settled;
    return Step::wait(c_.config_.settle_s);
  }
  Step settled() {
    true_id_ = nearest_true_part(c_.backend_.ground_truth(), c_.config_.pick_point_base, &truth_);
    if (true_id_ >= 0) rec_.true_type = truth_.type;
    c_.log_arrival(rec_, true_id_, truth_);
    return go(S::look);
  }

  // 3. recognize (the belt stands), with one more look when not recognized
  Step look() {
    det_ = perception::Detection{};
    c_.begin_look(rec_);
    if (!frame_.start(c_.backend_, c_.backend_.kinect(), c_.config_.frame_timeout_s)) {
      seen_ = Look::no_frame;
      return go(S::look_judge);
    }
    return go(S::look_frame);
  }
  Step look_frame() {
    if (!frame_.poll(c_.backend_, c_.backend_.kinect(), c_.hal_frame_))
      return Step::wait(frame_.period_s());
    seen_ = frame_.got() ? c_.recognize_frame(rec_, det_) : Look::no_frame;
    return go(S::look_judge);
  }
  Step look_judge() {
    if (seen_ != Look::found && rec_.recognition_attempts < c_.config_.recognition_attempts) {
      ++summary_.recognition_retries;
      return go(S::look);
    }
    if (seen_ != Look::found) {
      rec_.outcome = PartOutcome::passed;
      if (seen_ == Look::no_frame)
        record_failure(summary_, rec_, FailureCause::no_kinect_frame, "no Kinect frame");
      else
        record_failure(summary_, rec_, FailureCause::not_recognized,
                       "recognition: unknown or low confidence");
      return go(S::after_fetch);
    }
    c_.parts_.recognized(id_, det_.type, det_.T_base_part,
                         c_.backend_.conveyor().status().encoder_counts, now());
    if (true_id_ >= 0) c_.record_pose_error(rec_, det_, truth_.T_base_part);
    // 4. pick and place (the stable pose from the part's up axis)
    ++rec_.grasp_attempts;
    t_pick_ = now();
    {
      // the other parts the look saw (e.g. one let pass downstream): the transfers keep clear
      std::vector<PickPlace::BeltPart> others;
      for (const perception::Detection& d : c_.last_result_.detections)
        if ((d.T_base_part.translation() - det_.T_base_part.translation()).norm() > 0.01)
          others.push_back(PickPlace::BeltPart{d.type, d.T_base_part});
      c_.pick_place_.set_belt_parts(std::move(others));
    }
    sequence_ = c_.pick_place_.pick_task(det_.type, det_.T_base_part, -1, out_);
    state(PartState::planned);
    return go(S::pick);
  }
  // the registry's state of a pick that reached `s`
  static PartState pick_state(PickStep s) noexcept {
    switch (s) {
      case PickStep::none:
        return PartState::planned;
      case PickStep::pre_pick:
        return PartState::approach;
      case PickStep::pick:
        return PartState::close;
      case PickStep::post_pick:
        return PartState::lift;
      case PickStep::initial:
      case PickStep::pre_place:
      case PickStep::place:
      case PickStep::post_place:
      case PickStep::back_to_initial:
      case PickStep::done:
        break;
    }
    return PartState::place;
  }
  Step pick() {
    const double wait = sequence_->tick();
    state(pick_state(out_.reached));
    // the part released and the arm on its way back: the belt brings the next part meanwhile
    if (c_.config_.restart_on_way_back && out_.reached == PickStep::back_to_initial &&
        restart_s_ < 0) {
      auto& conv = c_.backend_.conveyor();
      (void)conv.set_speed(c_.config_.belt_speed_mps);
      conv.start();
      restart_s_ = now();
      rec_.cycle_s = restart_s_ - rec_.arrival_s;
    }
    if (!sequence_->finished()) return Step::wait(wait);
    sequence_.reset();
    const PickOutcome& out = out_;
    c_.log_falls();
    record_grasp_check(out, rec_, summary_);
    if (c_.config_.verbose)
      spdlog::info("part {} grasp {}: {} reached {} ({}), object {}, {:.1f} s", rec_.index,
                   rec_.grasp_attempts, out.success ? "success" : to_string(out.failure),
                   to_string(out.reached), out.reason, out.object_detected, out.total_duration_s);
    if (out.object_detected) ++summary_.parts_picked;
    if (out.success) {
      resolve_tries_ = 0;
      return go(S::resolve);
    }
    if (out.failure == PickFailure::safety_stop) {
      ++summary_.failures[FailureCause::safety_stop];
      return recover(out.safety_flags, S::judge);
    }
    return go(S::judge);
  }
  // a failed pick: the part dropped, let pass, or grasped anew (after the way home)
  Step judge() {
    const PickOutcome& out = out_;
    const std::string reason =
        std::string(to_string(out.failure)) + (out.reason.empty() ? "" : ": " + out.reason);
    retry_ = false;
    if (out.failure == PickFailure::object_lost) {
      rec_.outcome = PartOutcome::dropped;
      record_failure(summary_, rec_, FailureCause::object_lost, reason);
      return go_home();
    }
    retry_ =
        rec_.grasp_attempts < c_.config_.grasp_attempts &&
        (out.failure == PickFailure::no_object || out.failure == PickFailure::safety_stop ||
         out.failure == PickFailure::motion_failed || out.failure == PickFailure::gripper_failed ||
         out.failure == PickFailure::regrasp);  // put back skewed: grasp it anew
    if (!retry_) {
      rec_.outcome = PartOutcome::passed;
      record_failure(summary_, rec_, to_cause(out.failure), reason);
    } else {
      ++summary_.grasp_retries;
    }
    return go_home();
  }
  // back to the initial point after a failed pick (its own failure is not the part's)
  Step go_home() {
    home_out_ = PickOutcome{};
    sequence_ = c_.pick_place_.go_initial_task(home_out_);
    return go(S::home);
  }
  Step home() {
    const double wait = sequence_->tick();
    if (!sequence_->finished()) return Step::wait(wait);
    sequence_.reset();
    if (!retry_) return go(S::after_fetch);
    rec_.recognition_attempts = 0;  // a fresh look (with its own retry) for the new grasp
    return go(S::look);
  }
  // after a safety stop (`faults` read before anything reset the core): the recovery task,
  // then `then`
  Step recover(std::uint32_t faults, S then) {
    state(PartState::recover);
    recovery_ = c_.begin_recovery(summary_, faults, recovered_);
    after_recovery_ = then;
    return go(S::recovering);
  }
  Step recovering() {
    const double wait = recovery_->tick();
    if (!recovery_->finished()) return Step::wait(wait);
    recovery_.reset();
    end_recovery(recovered_);
    return go(after_recovery_);
  }
  // the part comes to rest on the platform shortly after the release (30 looks 0.1 s apart)
  Step resolve() {
    if (resolve_tries_ == 30) {
      not_on_platform(rec_);
    } else if (!c_.placement_decided(rec_, true_id_, t_pick_)) {
      ++resolve_tries_;
      return Step::wait(0.1);
    }
    if (rec_.outcome != PartOutcome::placed_correct) ++summary_.failures[rec_.cause];
    return go(S::after_fetch);
  }

  // 5. the cell signals the belt: it runs until the beam is clear (the picked part left it, or a
  // passed part rode through); the edges queued until then belong to the part just handled
  // (lifted, put back for a re-grasp, lifted again), never to a new arrival
  Step after_fetch() {
    if (c_.backend_.core().core_state() == control::CoreState::fault)
      return recover(c_.backend_.core().faults(), S::restart);
    return go(S::restart);
  }
  Step restart() {
    auto& conv = c_.backend_.conveyor();
    (void)conv.set_speed(c_.config_.belt_speed_mps);
    conv.start();
    beam0_ = now();
    return go(S::beam_test);
  }
  Step beam_test() {
    auto& conv = c_.backend_.conveyor();
    if (now() - beam0_ < c_.config_.beam_clear_timeout_s) {
      // (a belt restarted on the way back: a rising edge since then is the next part's)
      if (conv.status().beam_blocked && restart_s_ < 0) return Step::wait(0.01);
      hal::LightEdge edge;
      while (conv.pop_edge(edge))
        if (restart_s_ >= 0 && edge.blocked &&
            static_cast<double>(edge.stamp_ns) * 1e-9 >= restart_s_ && !next_arrival_)
          next_arrival_ = edge;
    } else {
      ++summary_.failures[FailureCause::beam_blocked];
    }
    return end_part();
  }
  Step end_part() {
    if (!c_.parts_.at(id_).finished())
      c_.parts_.finish(id_, final_state(rec_.outcome), rec_.outcome, rec_.cause, rec_.failure,
                       now());
    rec_.states = c_.parts_.at(id_).timeline;
    gripper_ = c_.gripper_recovery();
    return go(gripper_ ? S::gripper : S::finish_part);
  }
  // a gripper in fault re-activated before the next part
  Step gripper() {
    const double wait = gripper_->tick();
    if (!gripper_->finished()) return Step::wait(wait);
    gripper_.reset();
    return go(S::finish_part);
  }
  Step finish_part() {
    c_.finish_part(summary_, rec_);
    restart_s_ = -1;
    ++handled_;
    if (progress_) progress_(summary_);
    return go(S::next_part);
  }

  StaticCell& c_;
  int parts_;
  RunSummary& summary_;
  const std::atomic<bool>* stop_;
  const RunProgress& progress_;
  S s_ = S::next_part;
  int handled_ = 0;
  double wait0_ = 0, last_progress_s_ = 0, t_pick_ = 0, beam0_ = 0;
  int id_ = 0;  // the part's registry id
  PartRecord rec_;
  int true_id_ = -1;
  TruePart truth_;
  perception::Detection det_;
  Look seen_ = Look::no_frame;
  FreshFrameWait frame_;
  std::unique_ptr<CellTask> sequence_;  // the pick, or the way home after a failed one
  PickOutcome out_, home_out_;
  std::unique_ptr<CellTask> recovery_;  // after a safety stop
  std::unique_ptr<CellTask> gripper_;   // a gripper in fault re-activated
  PickOutcome recovered_;
  S after_recovery_ = S::restart;
  double restart_s_ = -1;                       // the belt restarted on the way back [s] (or -1)
  std::optional<hal::LightEdge> next_arrival_;  // the next part's edge seen meanwhile
  bool retry_ = false;
  int resolve_tries_ = 0;
  PauseHold hold_;
};

void StaticCell::run(int parts, RunSummary& summary, const std::atomic<bool>* stop,
                     const RunProgress& progress) {
  GroundTruth* gt = backend_.ground_truth();
  if (gt) gt->set_feed_limit(parts);
  auto& conv = backend_.conveyor();
  {
    std::string why;
    if (!pick_place_.go_initial(&why)) {
      summary.stop_reason = "cannot reach the initial point: " + why;
      summary.interrupted = true;
      return;
    }
  }
  (void)conv.set_speed(config_.belt_speed_mps);
  conv.start();
  hal::LightEdge edge;
  while (conv.pop_edge(edge)) {
  }
  FetchFlow flow(*this, parts, summary, stop, progress);
  CellRuntime(backend_).run(flow);
  finish_run(summary);
}

namespace {

// a latched gripper fault (a fault code, a lost device) would fail every later part: reset it,
// activate it again and open the hand (the Robotiq re-activation), when the core holds
class GripperRecovery final : public CellTask {
 public:
  explicit GripperRecovery(CellBackend& b) : b_(b), open_(b.gripper(), 3.0) {}

 private:
  Step step() override {
    if (running_) {
      if (!run_.poll(b_)) return Step::wait(SkillRun::poll_period_s());
      if (run_.status() != control::SkillStatus::done) not_opened();
      return Step::done();
    }
    hal::Gripper& g = b_.gripper();
    spdlog::warn("gripper fault ({}): resetting and re-activating the gripper", g.fault_message());
    if (g.reset_fault() != hal::Result::kOk || g.activate() != hal::Result::kOk) {
      spdlog::warn("the gripper does not reset (state {})", hal::to_string(g.state()));
      return Step::done();
    }
    if (b_.core().core_state() != control::CoreState::idle) return Step::done();
    if (!open_.set_request(false, hal::GripperMode::kBasic, hal::kGripperMinForceN) ||
        !run_.start(b_, open_, 5.0)) {
      not_opened();
      return Step::done();
    }
    running_ = true;
    return Step::wait(SkillRun::poll_period_s());
  }
  void not_opened() const {
    spdlog::warn("the gripper did not open after its reset: {}", open_.error());
  }
  CellBackend& b_;
  control::GripperAction open_;  // lives until the core let go of it
  SkillRun run_;
  bool running_ = false;
};

}  // namespace

std::unique_ptr<CellTask> StaticCell::gripper_recovery() {
  if (backend_.gripper().state() != hal::State::kFault) return nullptr;
  return std::make_unique<GripperRecovery>(backend_);
}

void StaticCell::finish_part(RunSummary& summary, PartRecord& rec) {
  // (a cycle that ended with the belt restarted earlier keeps that time)
  if (rec.cycle_s <= 0) rec.cycle_s = backend_.time_s() - rec.arrival_s;
  if (rec.outcome == PartOutcome::placed_correct && example_t0_ < 0) {
    example_t0_ = rec.arrival_s;
    example_t1_ = backend_.time_s();
  }
  if (GroundTruth* gt = backend_.ground_truth()) {
    rec.part_contacts = gt->part_contacts() - part_contacts_seen_;
    part_contacts_seen_ = gt->part_contacts();
    log_part_contacts(rec.index);
    summary.parts_fed = gt->parts_fed();
    summary.collisions = gt->collisions();
    summary.part_contacts = gt->part_contacts();
    gt->label_phase("wait");
  }
  summary.parts.push_back(rec);
  summary.sim_time_s = backend_.time_s();
  finalize_counts(summary);
}

void StaticCell::log_part_contacts(int index) {
  const GroundTruth* gt = backend_.ground_truth();
  if (!gt) return;
  const std::vector<TruePartContact> ev = gt->part_contact_events(part_contacts_logged_);
  part_contacts_logged_ += ev.size();
  if (!config_.verbose) return;
  for (const TruePartContact& c : ev)
    spdlog::info(
        "part contact (record {}) at {:.3f} s: {} with part body {} ({}, {}){}, gripper {}, phase "
        "{}",
        index, c.t_s, c.arm_geom, c.part, c.part_type, c.part_geom, c.target ? " the target" : "",
        c.gripper, c.phase.empty() ? "-" : c.phase);
}

void StaticCell::finish_run(RunSummary& summary) {
  backend_.conveyor().stop();
  backend_.advance(0.05);
  if (const GroundTruth* gt = backend_.ground_truth()) {
    summary.parts_fed = gt->parts_fed();
    summary.collisions = gt->collisions();
    summary.part_contacts = gt->part_contacts();
    log_part_contacts(-1);
    // parts fed that never reached the light sensor (fell off the belt, or still on it)
    const int seen = static_cast<int>(summary.parts.size());
    for (int k = seen; k < summary.parts_fed; ++k) {
      PartRecord r;
      r.index = k + 1;
      r.outcome = PartOutcome::pending;
      r.cause = FailureCause::not_arrived;
      r.failure = "did not reach the light sensor before the run ended";
      summary.parts.push_back(r);
    }
  }
  summary.sim_time_s = backend_.time_s();
  finalize_counts(summary);
}

}  // namespace trackpick::cell
