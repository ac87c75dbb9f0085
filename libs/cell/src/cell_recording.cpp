// The cell's channels of the run's recording (see cell_recording.hpp).
#include "trackpick/cell/cell_recording.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "trackpick/record/run_recording.hpp"

namespace trackpick::cell {
namespace {

std::uint64_t to_ns(double t_s) {
  return static_cast<std::uint64_t>(std::llround(std::max(0.0, t_s) * 1e9));
}

// a recording that failed (out of memory) loses the message, never the run
template <class F>
void guarded(const char* what, F&& f) noexcept {
  try {
    f();
  } catch (const std::exception& e) {
    spdlog::warn("recording: {} not recorded: {}", what, e.what());
  }
}

// the box around a model's vertices (centre in the part frame, size) [m]
void model_box(const perception::ModelEntry& m, Eigen::Vector3d& centre, Eigen::Vector3d& size) {
  if (m.mesh.vertices.empty()) return;
  Eigen::Vector3f lo = m.mesh.vertices.front(), hi = lo;
  for (const auto& v : m.mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  centre = (0.5f * (lo + hi)).cast<double>();
  size = (hi - lo).cast<double>();
}

}  // namespace

void record_recognition(CellBackend& backend, const perception::RgbdFrame& frame,
                        const perception::RecognitionResult& result, const perception::ModelDb& db,
                        int part, int look, const perception::Detection* chosen) {
  record::RunRecording* rec = backend.recording();
  if (!rec) return;
  guarded("a recognition", [&] {
    const Pose T_camera_base = frame.T_base_camera.inverse();
    const bool clusters = result.clusters_base.size() == result.detections.size();
    std::vector<record::DetectionRecord> out;
    for (std::size_t i = 0; i < result.detections.size(); ++i) {
      const perception::Detection& d = result.detections[i];
      record::DetectionRecord r;
      r.type = d.type;
      r.model_index = d.model_index;
      r.T_base_part = d.T_base_part;
      r.T_camera_part = d.T_camera_part;
      r.stable_pose = d.stable_pose_id;
      r.confidence = d.confidence;
      r.inlier_ratio = d.inlier_ratio;
      r.explained_ratio = d.explained_ratio;
      r.rms_m = d.rms_m;
      r.cluster_points = d.cluster_points;
      r.cluster_centroid_base = d.cluster_centroid_base;
      r.chosen = chosen == &d;
      if (d.model_index >= 0 && static_cast<std::size_t>(d.model_index) < db.models.size()) {
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        model_box(db.models[static_cast<std::size_t>(d.model_index)], centre, r.size);
        r.T_base_part = d.T_base_part * Eigen::Translation3d(centre);  // the box's centre
      }
      if (clusters) {
        double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
        for (const Eigen::Vector3f& p : result.clusters_base[i]) {
          const Eigen::Vector3d pc = T_camera_base * p.cast<double>();
          if (pc.z() <= 0.01) continue;
          const Eigen::Vector2d uv = perception::project(frame.intrinsics, pc);
          u0 = std::min(u0, uv.x()), v0 = std::min(v0, uv.y());
          u1 = std::max(u1, uv.x()), v1 = std::max(v1, uv.y());
        }
        if (u1 >= u0) {
          r.has_box = true;
          r.u0 = u0, r.v0 = v0, r.u1 = u1, r.v1 = v1;
        }
      }
      out.push_back(std::move(r));
    }
    rec->detections(to_ns(frame.stamp_s), "kinect", part, look, result.processing_time_ms, out);
  });
}

void record_sighting(CellBackend& backend, hal::TimeNs stamp_ns, int roi_x, int roi_y, int roi_w,
                     int roi_h, const WristSighting& seen) {
  record::RunRecording* rec = backend.recording();
  if (!rec) return;
  guarded("a webcam look", [&] {
    record::SightingRecord s;
    s.roi_u = roi_x, s.roi_v = roi_y, s.roi_w = roi_w, s.roi_h = roi_h;
    s.located = seen.located;
    s.measured = seen.measured;
    s.edge = seen.edge;
    s.p_base_part = seen.p_base_part;
    s.belt_yaw_rad = seen.belt_yaw_rad;
    s.blob_u = seen.blob_px.x(), s.blob_v = seen.blob_px.y(), s.blob_area_px = seen.blob_area_px;
    s.silhouette_u = seen.silhouette_px.x(), s.silhouette_v = seen.silhouette_px.y();
    s.silhouette_area_px = seen.silhouette_area_px;
    rec->sighting(static_cast<std::uint64_t>(std::max<hal::TimeNs>(0, stamp_ns)), "webcam", s);
  });
}

void record_localizations(CellBackend& backend, hal::TimeNs stamp_ns,
                          const std::vector<tracking::Detection>& located) {
  record::RunRecording* rec = backend.recording();
  if (!rec) return;
  guarded("the tracking's localizations", [&] {
    std::vector<record::LocalizationRecord> out;
    out.reserve(located.size());
    for (const tracking::Detection& d : located) {
      record::LocalizationRecord r;
      r.p_base = d.p_base;
      r.height_m = d.height_m;
      r.area_m2 = d.area_m2;
      r.u = d.centroid_px.x(), r.v = d.centroid_px.y();
      r.radius_px =
          d.metres_per_px > 0 ? std::sqrt(std::max(0.0, d.area_m2) / M_PI) / d.metres_per_px : 0.0;
      r.valid_px = d.valid_px;
      r.target = d.kind == tracking::DetectionKind::kTarget;
      out.push_back(r);
    }
    rec->localizations(static_cast<std::uint64_t>(std::max<hal::TimeNs>(0, stamp_ns)), "kinect",
                       out);
  });
}

void InterceptionTrace::record(CellBackend& backend, double t_s, int part,
                               const tracking::PartEstimate& est,
                               const tracking::MotionTarget& target) {
  record::RunRecording* rec = backend.recording();
  if (!rec) return;
  if (any_ && target.phase == last_phase_ && t_s - last_t_s_ < min_interval_s - 1e-9) return;
  any_ = true;
  last_t_s_ = t_s;
  last_phase_ = target.phase;
  guarded("an interception period", [&] {
    record::InterceptionRecord r;
    r.part = part;
    r.phase = tracking::to_string(target.phase);
    r.estimate_valid = est.valid;
    r.p_estimate = est.p;
    r.v_estimate = est.v;
    r.p_target = target.pose.translation();
    r.v_target = target.velocity.head<3>();
    r.time_to_go_s = target.time_to_go_s;
    r.close_gripper = target.close_gripper;
    rec->interception(to_ns(t_s), r);
  });
}

void record_grasp_verdict(CellBackend& backend, const PostPickContext& ctx,
                          const PostPickCheck& check) {
  record::RunRecording* rec = backend.recording();
  if (!rec || check.verdict.empty()) return;
  guarded("a grasp verdict", [&] {
    rec->grasp_verdict(to_ns(backend.time_s()), ctx.type, ctx.stable_pose, check.verdict,
                       check.action == PostPickCheck::Action::place ? "place" : "regrasp",
                       check.skew_estimate_rad, check.calculation_ms);
  });
}

PartRegistry::Observer part_state_recorder(CellBackend& backend) {
  if (!backend.recording()) return {};
  return [&backend](const PartRegistry& reg, const PartEntry& e, bool forgotten) {
    record::RunRecording* rec = backend.recording();
    if (!rec) return;
    guarded("a part state", [&] {
      record::PartStateRecord s;
      s.part = e.id;
      s.state = to_string(e.state);
      s.state_code = static_cast<int>(e.state);
      s.t_s = e.timeline.empty() ? e.arrival_s : e.timeline.back().t_s;
      s.type = e.type;
      s.outcome = to_string(e.outcome);
      s.cause = to_string(e.cause);
      s.forgotten = forgotten;
      for (const PartEntry& p : reg.parts())
        if (!p.finished() && !(forgotten && p.id == e.id))
          s.queue.push_back({p.id, to_string(p.state), p.type});
      // stamped when published (cell time goes forward; a light-sensor edge is stamped earlier)
      rec->part_state(to_ns(backend.time_s()), s);
    });
  };
}

}  // namespace trackpick::cell
