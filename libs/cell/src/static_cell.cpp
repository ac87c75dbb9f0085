#include "trackpick/cell/static_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/perception/hal_frame.hpp"
#include "trackpick/perception/snapshot.hpp"
#include "trackpick/perception/stable_poses.hpp"

namespace trackpick::cell {

StaticCell::StaticCell(CellBackend& backend, perception::Recognizer& recognizer,
                       PickPlace& pick_place, StaticCellConfig config)
    : backend_(backend),
      recognizer_(recognizer),
      pick_place_(pick_place),
      config_(std::move(config)) {}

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

StaticCell::Look StaticCell::look(PartRecord& rec, perception::Detection& det) {
  begin_look(rec);
  if (!wait_for_fresh_frame(backend_, backend_.kinect(), hal_frame_, config_.frame_timeout_s))
    return Look::no_frame;
  return recognize_frame(rec, det);
}

StaticCell::Look StaticCell::recognize_frame(PartRecord& rec, perception::Detection& det) {
  perception::from_hal(hal_frame_, backend_.T_base_kinect(), last_frame_);
  last_result_ = recognizer_.recognize(last_frame_, true);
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

void StaticCell::recover_from_safety_stop(RunSummary& summary, std::uint32_t faults) {
  ++summary.safety_stops;
  spdlog::warn("safety stop (faults 0x{:x}: {}); resetting", faults,
               control::describe_safety_flags(faults));
  std::string why;
  if (!pick_place_.recover_from_stop(config_.recovery_lift_m, &why))
    spdlog::warn("recovery after the safety stop failed: {}", why);
}

void StaticCell::restart_belt_and_clear_beam(RunSummary& summary) {
  auto& conv = backend_.conveyor();
  (void)conv.set_speed(config_.belt_speed_mps);
  conv.start();
  const double t0 = backend_.time_s();
  // wait until the beam is clear (the picked part left it, or a passed part rode through); the
  // edges queued until then belong to the part just handled (lifted, put back for a re-grasp,
  // lifted again), never to a new arrival
  while (backend_.time_s() - t0 < config_.beam_clear_timeout_s) {
    if (!conv.status().beam_blocked) {
      hal::LightEdge edge;
      while (conv.pop_edge(edge)) {
      }
      return;
    }
    backend_.advance(0.01);
  }
  ++summary.failures[FailureCause::beam_blocked];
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
  if (det.model_index < 0) return;
  const auto& model = recognizer_.db().models[static_cast<std::size_t>(det.model_index)];
  rec.translation_error_mm =
      1000.0 * symmetric_translation_error(model.symmetry, model.mass.com, det.T_base_part,
                                           T_base_part_true);
  rec.rotation_error_deg =
      perception::symmetric_rotation_error(model.symmetry, det.T_base_part.linear(),
                                           T_base_part_true.linear()) *
      180.0 / M_PI;
}

void StaticCell::resolve_placement(PartRecord& rec, int true_id, double since_s) {
  // the part comes to rest on the platform shortly after the release
  for (int tries = 0; tries < 30; ++tries) {
    if (placement_decided(rec, true_id, since_s)) return;
    backend_.advance(0.1);
  }
  not_on_platform(rec);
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

// 1. wait for a part at the light sensor (progress reported meanwhile); false: the run ends
bool StaticCell::wait_for_arrival(hal::LightEdge& edge, double& last_progress, RunSummary& summary,
                                  const std::atomic<bool>* stop, const RunProgress& progress) {
  GroundTruth* gt = backend_.ground_truth();
  auto& conv = backend_.conveyor();
  const double wait0 = backend_.time_s();
  bool arrived = false;
  while (backend_.time_s() - wait0 < config_.arrival_timeout_s) {
    if (stop && stop->load()) break;
    backend_.advance(0.01);
    while (conv.pop_edge(edge)) {
      if (edge.blocked) {
        arrived = true;
        break;
      }
    }
    if (arrived) break;
    log_falls();
    if (progress && backend_.time_s() - last_progress > 1.0) {
      last_progress = backend_.time_s();
      if (gt) summary.parts_fed = gt->parts_fed();
      summary.sim_time_s = backend_.time_s();
      progress(summary);
    }
  }
  if (!arrived) {
    summary.interrupted = true;
    summary.stop_reason = (stop && stop->load())
                              ? std::string("interrupted")
                              : fmt::format("no part reached the light sensor for {:.0f} s",
                                            config_.arrival_timeout_s);
    return false;
  }
  return true;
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

// recognize, pick and place; after a failed grasp a fresh look and another grasp
void StaticCell::fetch(PartRecord& rec, int true_id, const TruePart& truth, RunSummary& summary) {
  bool done = false;
  while (!done) {
    perception::Detection det;
    Look seen = look(rec, det);
    while (seen != Look::found && rec.recognition_attempts < config_.recognition_attempts) {
      ++summary.recognition_retries;
      seen = look(rec, det);
    }
    if (seen != Look::found) {
      rec.outcome = PartOutcome::passed;
      if (seen == Look::no_frame)
        record_failure(summary, rec, FailureCause::no_kinect_frame, "no Kinect frame");
      else
        record_failure(summary, rec, FailureCause::not_recognized,
                       "recognition: unknown or low confidence");
      break;
    }
    if (true_id >= 0) record_pose_error(rec, det, truth.T_base_part);
    // 4. pick and place
    ++rec.grasp_attempts;
    const double t_pick = backend_.time_s();
    const PickOutcome out =
        pick_place_.run(det.type, det.T_base_part, -1);  // stable pose from the part's up axis
    log_falls();
    record_grasp_check(out, rec, summary);
    if (config_.verbose)
      spdlog::info("part {} grasp {}: {} reached {} ({}), object {}, {:.1f} s", rec.index,
                   rec.grasp_attempts, out.success ? "success" : to_string(out.failure),
                   to_string(out.reached), out.reason, out.object_detected, out.total_duration_s);
    if (out.object_detected) ++summary.parts_picked;
    if (out.success) {
      resolve_placement(rec, true_id, t_pick);
      if (rec.outcome != PartOutcome::placed_correct) ++summary.failures[rec.cause];
      done = true;
      break;
    }
    const std::string reason =
        std::string(to_string(out.failure)) + (out.reason.empty() ? "" : ": " + out.reason);
    if (out.failure == PickFailure::safety_stop) {
      ++summary.failures[FailureCause::safety_stop];
      recover_from_safety_stop(summary, out.safety_flags);
    }
    if (out.failure == PickFailure::object_lost) {
      rec.outcome = PartOutcome::dropped;
      record_failure(summary, rec, FailureCause::object_lost, reason);
      std::string why;
      (void)pick_place_.go_initial(&why);
      break;
    }
    const bool retry =
        rec.grasp_attempts < config_.grasp_attempts &&
        (out.failure == PickFailure::no_object || out.failure == PickFailure::safety_stop ||
         out.failure == PickFailure::motion_failed || out.failure == PickFailure::gripper_failed ||
         out.failure == PickFailure::regrasp);  // put back skewed: grasp it anew
    if (!retry) {
      rec.outcome = PartOutcome::passed;
      record_failure(summary, rec, to_cause(out.failure), reason);
      std::string why;
      (void)pick_place_.go_initial(&why);
      break;
    }
    ++summary.grasp_retries;
    std::string why;
    (void)pick_place_.go_initial(&why);
    rec.recognition_attempts = 0;  // a fresh look (with its own retry) for the new grasp
  }
}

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
  double last_progress = backend_.time_s();
  int handled = 0;
  while (handled < parts) {
    if (stop && stop->load()) {
      summary.interrupted = true;
      summary.stop_reason = "interrupted";
      break;
    }
    // 1. wait for a part at the light sensor
    if (!wait_for_arrival(edge, last_progress, summary, stop, progress)) break;
    // 2. stop the belt, let the part settle
    conv.stop();
    PartRecord rec;
    rec.index = static_cast<int>(summary.parts.size()) + 1;
    rec.arrival_s = static_cast<double>(edge.stamp_ns) * 1e-9;
    backend_.advance(config_.settle_s);
    TruePart truth;
    const int true_id = nearest_true_part(gt, config_.pick_point_base, &truth);
    if (true_id >= 0) rec.true_type = truth.type;
    log_arrival(rec, true_id, truth);

    // 3.-4. recognize, pick and place (and re-recognize after a failed grasp)
    fetch(rec, true_id, truth, summary);
    if (backend_.core().core_state() == control::CoreState::fault)
      recover_from_safety_stop(summary, backend_.core().faults());

    // 5. the cell signals the belt
    restart_belt_and_clear_beam(summary);
    finish_part(summary, rec);
    ++handled;
    if (progress) progress(summary);
  }
  finish_run(summary);
}

void StaticCell::finish_part(RunSummary& summary, PartRecord& rec) {
  rec.cycle_s = backend_.time_s() - rec.arrival_s;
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
