#include "trackpick/cell/tracking_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <deque>

#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/eye_to_hand_intercept.hpp"
#include "trackpick/cell/interceptor.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/perception/plane_fit.hpp"
#include "trackpick/perception/stable_poses.hpp"
#include "trackpick/robot/ik.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

bool belt_plane_correction(const hal::RgbdFrame& f, const Pose& T_base_kinect,
                           const tracking::BeltFrame& belt, const cv::Rect& roi, Pose& C,
                           double& tilt_deg, double& dz_m) {
  const int w = f.depth.width, h = f.depth.height;
  if (w <= 0 || h <= 0 ||
      f.depth.data.size() < static_cast<std::size_t>(w) * static_cast<std::size_t>(h))
    return false;
  const double fx = f.intrinsics.fx, fy = f.intrinsics.fy, cx = f.intrinsics.cx,
               cy = f.intrinsics.cy;
  std::vector<Eigen::Vector3d> pts;
  for (int v = std::max(0, roi.y); v < std::min(h, roi.y + roi.height); v += 3)
    for (int u = std::max(0, roi.x); u < std::min(w, roi.x + roi.width); u += 3) {
      const double z = f.depth.data[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) +
                                    static_cast<std::size_t>(u)];
      if (!(z > 0.1)) continue;
      const Eigen::Vector3d p =
          T_base_kinect * Eigen::Vector3d((u - cx) * z / fx, (v - cy) * z / fy, z);
      const double s = belt.s_of(p);
      // the belt top well inside its sides (the rails stay out), within 3 cm of its height
      if (std::abs(belt.lateral_of(p)) > belt.half_width - 0.03 || s < belt.s_start ||
          s > belt.s_exit || std::abs(p.z() - belt.surface_z) > 0.03)
        continue;
      pts.push_back(p);
    }
  if (pts.size() < 200) return false;
  // the belt top as the Kinect sees it (perception's plane fit: RANSAC, then the least-squares
  // refit), within 10 deg of level; its inliers within 4 mm (about 2.5 sigma of the depth noise)
  perception::PlaneFitParams pp;
  pp.max_angle_rad = 10.0 * M_PI / 180.0;
  pp.threshold_m = 0.004;
  const perception::PlaneFit plane = perception::fit_plane(pts, pp);
  if (!plane.found || plane.inliers < 200) return false;
  const Eigen::Vector3d n_seen = plane.normal;
  const Eigen::Quaterniond level =
      Eigen::Quaterniond::FromTwoVectors(n_seen, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d c = T_base_kinect.translation();
  Pose R = Pose::Identity();
  R.linear() = level.toRotationMatrix();
  R.translation() = c - R.linear() * c;
  // the seen plane's point over the belt origin, levelled: its height error
  const Eigen::Vector3d o(
      belt.origin.x(), belt.origin.y(),
      -(n_seen.x() * belt.origin.x() + n_seen.y() * belt.origin.y() + plane.d) / n_seen.z());
  dz_m = belt.surface_z - (R * o).z();
  tilt_deg = Eigen::AngleAxisd(level).angle() * 180.0 / M_PI;
  if (tilt_deg > 3.0 || std::abs(dz_m) > 0.03) return false;
  C = Eigen::Translation3d(0, 0, dz_m) * R;
  return true;
}

std::string parse_strategy(const std::string& text) {
  (void)interceptor_traits(text);  // throws, naming the valid ones
  return text;
}

TrackingCell::TrackingCell(CellBackend& backend, perception::Recognizer& recognizer,
                           PickPlace& pick_place, TrackingCellConfig config)
    : backend_(backend),
      recognizer_(recognizer),
      pick_place_(pick_place),
      config_(std::move(config)),
      statics_(backend, recognizer, pick_place, config_.base),
      kin_(backend.model()),
      seg_(config_.segmenter) {
  config_.belt.validate();
  if (!(config_.base.belt_speed_mps > 0))
    throw Error("tracking cell: the belt speed must be > 0 m/s");
  if (!(config_.hover_height_m > 0) || !(config_.lift_height_m > 0))
    throw Error("tracking cell: hover and lift heights must be > 0 m");
  if (!(config_.hover_clearance_m >= 0))
    throw Error("tracking cell: hover_clearance_m must be >= 0 m");
  if (!(config_.step_s > 0) || config_.step_s > 0.05)
    throw Error("tracking cell: step_s must be in (0, 0.05] s");
}

bool TrackingCell::open_hand(const grasp::Grasp& g, std::string& why) {
  HandOpening open;
  if (open.run(backend_, g, config_.gripper_timeout_s)) return true;
  why = open.failure();
  return false;
}

tracking::RendezvousParams rendezvous_params(const TrackingCellConfig& config) {
  tracking::RendezvousParams rp = config.rendezvous;
  rp.hover_height_m = config.hover_height_m;
  rp.lift_height_m = config.lift_height_m;
  rp.close_time_s = config.close_time_s;
  rp.min_tool_height_m = config.min_tool_height_m;
  return rp;
}

tracking::ToolState TrackingCell::tool_state() { return measured_tool_state(backend_, kin_); }

bool TrackingCell::set_gripper(bool close, const grasp::Grasp& g) {
  return command_gripper(backend_.core(), close, g);
}

void TrackingCell::poll_arrivals() {
  auto& conv = backend_.conveyor();
  hal::LightEdge e;
  while (conv.pop_edge(e))
    if (e.blocked)
      arrivals_.push_back({static_cast<double>(e.stamp_ns) * 1e-9, conv.status().encoder_counts});
}

bool TrackingCell::kinect_frame(double t_min) {
  auto& cam = backend_.kinect();
  const hal::FrameResult r = cam.grab(frame_);
  if (r == hal::FrameResult::kFault) {
    spdlog::warn("Kinect fault: {}", cam.fault_message());
    (void)cam.reset_fault();
    (void)cam.activate();
    return false;
  }
  if (r != hal::FrameResult::kNewFrame) return false;
  const double t = static_cast<double>(frame_.stamp_ns) * 1e-9;
  if (t < t_min) return false;
  frame_t_ = t;
  dets_.clear();
  const int w = frame_.rgb.width, h = frame_.rgb.height;
  if (w <= 0 || h <= 0 || frame_.depth.width != w || frame_.depth.height != h) return false;
  if (!loc_) {
    K_.fx = frame_.intrinsics.fx;
    K_.fy = frame_.intrinsics.fy;
    K_.cx = frame_.intrinsics.cx;
    K_.cy = frame_.intrinsics.cy;
    K_.width = w;
    K_.height = h;
    loc_.emplace(config_.localizer, K_, config_.belt);
  }
  // views on the device buffers (no copy); the colour difference is channel-order blind, so the
  // RGB frame goes in as it is
  const cv::Mat rgb(h, w, CV_8UC3, frame_.rgb.data.data());
  const cv::Mat depth(h, w, CV_32FC1, frame_.depth.data.data());
  if (seg_.feed(rgb, depth) != tracking::SegmentStatus::kOk) return seg_.reference_ready();
  loc_->localize_all(seg_, depth, kinect_correction_ * backend_.T_base_kinect(), t, dets_);
  return true;
}

bool TrackingCell::capture_reference() {
  auto& cam = backend_.kinect();
  if (!cam.active() && cam.activate() != hal::Result::kOk) return false;
  // the segmentation window: the belt from just upstream of the light sensor to its exit end,
  // up to 0.2 m above it (parts upstream stay out of the reference and the tracking)
  const hal::Intrinsics in = cam.intrinsics();
  if (in.width <= 0 || in.height <= 0) return false;
  const Pose T_kinect_base = backend_.T_base_kinect().inverse();
  double u0 = in.width, u1 = 0, v0 = in.height, v1 = 0;
  for (double s : {config_.belt.s_start, config_.belt.s_exit})
    for (double l : {-config_.belt.half_width, config_.belt.half_width})
      for (double z : {0.0, 0.2}) {
        const Eigen::Vector3d p =
            T_kinect_base * (config_.belt.point_at(s, l) + Eigen::Vector3d(0, 0, z));
        if (p.z() <= 0.05) continue;
        const double u = in.fx * p.x() / p.z() + in.cx, v = in.fy * p.y() / p.z() + in.cy;
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
      }
  const int x0 = std::clamp(static_cast<int>(std::floor(u0)), 0, in.width - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(v0)), 0, in.height - 1);
  const int x1 = std::clamp(static_cast<int>(std::ceil(u1)), x0 + 1, in.width);
  const int y1 = std::clamp(static_cast<int>(std::ceil(v1)), y0 + 1, in.height);
  tracking::SegmenterParams sp = config_.segmenter;
  sp.roi = cv::Rect(x0, y0, x1 - x0, y1 - y0);
  seg_ = tracking::BackgroundSegmenter(sp);
  const double t0 = backend_.time_s() + config_.reference_settle_s;
  const double deadline = t0 + 2.0 + sp.reference_frames / std::max(1.0, cam.rate_hz());
  while (!seg_.reference_ready() && backend_.time_s() < deadline) {
    backend_.advance(1.0 / std::max(1.0, cam.rate_hz()) / 2);
    (void)kinect_frame(t0);
  }
  (void)cam.deactivate();
  if (seg_.reference_ready() && config_.belt_plane_correction) {
    // the last background frame (the empty belt) against the belt's known top surface
    Pose C;
    double tilt = 0, dz = 0;
    if (belt_plane_correction(frame_, backend_.T_base_kinect(), config_.belt, sp.roi, C, tilt,
                              dz)) {
      kinect_correction_ = C;
      spdlog::info("Kinect pose corrected from the belt plane: tilt {:.2f} deg, height {:+.1f} mm",
                   tilt, 1000 * dz);
    } else {
      spdlog::warn(
          "no belt-plane correction of the Kinect pose (too few belt points, or implausible)");
    }
  }
  return seg_.reference_ready();
}

double TrackingCell::hover_height(const std::string& type, const grasp::GraspChoice& choice,
                                  const Pose& T_base_part) const {
  // the part comes under the hand from upstream (the rendezvous waits ahead of it; 0.3 m: beyond
  // the hand's reach along the belt). Not fingers_clear_aside with d 0.3 m along the belt: that
  // one flattens d and takes the travel as d·direction and the shift across as the rest, equal
  // to this only for a level belt direction whose products round exactly, and five times over
  if (fingers_clear_at(type, choice, T_base_part, config_.hover_height_m, config_.belt.direction,
                       0.3, config_.hover_clearance_m))
    return config_.hover_height_m;
  return pick_place_.part_top_above_fingertips(type, choice, T_base_part) +
         config_.hover_clearance_m;
}

bool TrackingCell::fingers_clear_at(const std::string& type, const grasp::GraspChoice& choice,
                                    const Pose& T_base_part, double h_m, const Eigen::Vector3d& dir,
                                    double travel_m, double clearance_m) const {
  return cell::fingers_clear_at(pick_place_, type, choice, T_base_part, h_m, dir, travel_m,
                                clearance_m);
}

bool TrackingCell::fingers_clear_aside(const std::string& type, const grasp::GraspChoice& choice,
                                       const Pose& T_base_part, double h_m, Eigen::Vector3d d,
                                       double clearance_m) const {
  return cell::fingers_clear_aside(pick_place_, config_.belt.direction, type, choice, T_base_part,
                                   h_m, d, clearance_m);
}

double TrackingCell::reachable_exit(const Pose& T_grasp, double s0, double hover_m) {
  return cell::reachable_exit(kin_, backend_.model(), T_grasp, config_.belt.direction, s0,
                              config_.belt.s_exit, config_.reach_step_m, hover_m,
                              config_.lift_height_m, measured_q(backend_.core().state()));
}

bool TrackingCell::activate_sensor() {
  auto& cam = backend_.kinect();
  return cam.active() || cam.activate() == hal::Result::kOk;
}

void TrackingCell::deactivate_sensor() { (void)backend_.kinect().deactivate(); }

bool TrackingCell::next_frame(double t_min, double& t_frame,
                              std::vector<tracking::Detection>& detections) {
  if (!kinect_frame(t_min)) return false;
  t_frame = frame_t_;
  detections = dets_;
  return true;
}

InterceptOutcome TrackingCell::intercept(const Pose& T_base_part, const grasp::GraspChoice& choice,
                                         double s_exit) {
  InterceptJob job;
  job.T_base_part = T_base_part;
  job.choice = choice;
  job.s_exit = s_exit;
  // above the grasp with the open fingertips clear of the part's top (a standing hexbar)
  job.hover_m = hover_height(choice.grasp->part, choice, T_base_part);
  if (config_.base.verbose && job.hover_m > config_.hover_height_m + 1e-9)
    spdlog::info(
        "  hover raised to {:.3f} m above the grasp: the part's top would run into an open finger "
        "at {:.3f} m",
        job.hover_m, config_.hover_height_m);
  EyeToHandIntercept task(TrackEnv{backend_, kin_, config_, pick_place_.config().speed_factor,
                                   [this] { poll_arrivals(); }},
                          *this, std::move(job));
  CellRuntime(backend_).run(task);
  return task.outcome();
}

double TrackingCell::travel_since(std::int64_t counts) const {
  const auto& cs = backend_.conveyor().status();
  return cs.counts_per_metre > 0
             ? static_cast<double>(cs.encoder_counts - counts) / cs.counts_per_metre
             : 0.0;
}

void TrackingCell::recover(RunSummary& summary, const grasp::Grasp& g) {
  auto& core = backend_.core();
  backend_.conveyor().stop();
  for (int i = 0; i < 200 && core.core_state() == control::CoreState::stopping; ++i)
    backend_.advance(0.005);
  const std::uint32_t faults = core.faults();  // the stop's, before the reset clears them
  for (int i = 0; i < 20 && core.core_state() == control::CoreState::fault; ++i) {
    core.reset();
    backend_.advance(0.05);
  }
  std::string why;
  if (core.core_state() == control::CoreState::idle && !open_hand(g, why))
    spdlog::warn("opening the hand after the stop failed: {}", why);
  statics_.recover_from_safety_stop(summary, faults);
}

// the edges the last part makes itself as the rest of it passes the beam (a bracket's legs break
// it twice; a missed part rides through) are no arrivals: those within its length along the belt
// of its own edge
void TrackingCell::drop_own_edges(const LineState& line) {
  const auto& cs = backend_.conveyor().status();
  while (!arrivals_.empty() && line.have_last && cs.counts_per_metre > 0 &&
         static_cast<double>(arrivals_.front().counts - line.last_arrival_counts) /
                 cs.counts_per_metre <
             line.last_length_m) {
    if (config_.base.verbose)
      spdlog::info("light-sensor edge at {:.2f} s: the last part itself", arrivals_.front().t);
    arrivals_.pop_front();
  }
}

bool TrackingCell::wait_for_arrival(LineState& line, RunSummary& summary,
                                    const std::atomic<bool>* stop, const RunProgress& progress) {
  GroundTruth* gt = backend_.ground_truth();
  const double wait0 = backend_.time_s();
  drop_own_edges(line);
  while (arrivals_.empty() && backend_.time_s() - wait0 < config_.base.arrival_timeout_s) {
    if (stop && stop->load()) break;
    backend_.advance(0.01);
    poll_arrivals();
    drop_own_edges(line);
    if (progress && backend_.time_s() - line.last_progress_s > 1.0) {
      line.last_progress_s = backend_.time_s();
      if (gt) summary.parts_fed = gt->parts_fed();
      summary.sim_time_s = backend_.time_s();
      progress(summary);
    }
  }
  if (!arrivals_.empty()) return true;
  summary.stop_reason = (stop && stop->load())
                            ? std::string("interrupted")
                            : fmt::format("no part reached the light sensor for {:.0f} s",
                                          config_.base.arrival_timeout_s);
  summary.interrupted = true;
  return false;
}

void TrackingCell::look_at_arrival(PartFlow& f, LineState& line, RunSummary& summary) {
  GroundTruth* gt = backend_.ground_truth();
  auto& conv = backend_.conveyor();
  // the belt stops once for the static recognition, where the part is by now (it passed the
  // sensor while the arm was busy, or just now)
  conv.stop();
  f.arrival = arrivals_.front();
  arrivals_.pop_front();
  line.have_last = true;
  line.last_arrival_counts = f.arrival.counts;
  line.last_length_m = config_.unknown_part_length_m;
  f.rec.index = static_cast<int>(summary.parts.size()) + 1;
  f.rec.arrival_s = f.arrival.t;
  backend_.advance(config_.base.settle_s);
  const double travel = travel_since(f.arrival.counts);
  const Eigen::Vector3d pick_point = config_.base.pick_point_base + travel * config_.belt.direction;
  statics_.set_pick_point(pick_point);
  f.true_id = nearest_true_part(gt, pick_point, &f.truth);
  if (f.true_id >= 0) f.rec.true_type = f.truth.type;
  f.seen = statics_.look(f.rec, f.det);
  while (f.seen != StaticCell::Look::found &&
         f.rec.recognition_attempts < config_.base.recognition_attempts) {
    ++summary.recognition_retries;
    if (f.seen == StaticCell::Look::unknown && config_.base.belt_speed_mps > 0) {
      // not recognized where it stands: the belt moves it on a little for another view (seed 1
      // part 29, a bracket on its side at the sensor: the Kinect saw its front face and a sliver
      // of its top as two clusters, twice; 4 cm on, a different view)
      conv.start();
      const std::int64_t c0 = conv.status().encoder_counts;
      for (int i = 0; i < 200 && conv.status().counts_per_metre > 0 &&
                      travel_since(c0) < config_.relook_nudge_m;
           ++i)
        backend_.advance(0.01);
      conv.stop();
      backend_.advance(config_.base.settle_s);
      const double moved = travel_since(f.arrival.counts);
      const Eigen::Vector3d pick_now =
          config_.base.pick_point_base + moved * config_.belt.direction;
      statics_.set_pick_point(pick_now);
      f.true_id = nearest_true_part(gt, pick_now, &f.truth);
      if (config_.base.verbose)
        spdlog::info("part {}: belt on {:.3f} m for another look", f.rec.index, moved - travel);
    }
    f.seen = statics_.look(f.rec, f.det);
  }
  if (f.seen == StaticCell::Look::found) {
    f.det.T_base_part = kinect_correction_ * f.det.T_base_part;
    if (f.det.model_index >= 0) {  // the part's length along the belt from its mesh
      const auto& m = recognizer_.db().models[static_cast<std::size_t>(f.det.model_index)];
      double lo = 1e9, hi = -1e9;
      for (const auto& v : m.mesh.vertices) {
        const double sv = config_.belt.s_of(f.det.T_base_part * v.cast<double>());
        lo = std::min(lo, sv), hi = std::max(hi, sv);
      }
      if (hi > lo) line.last_length_m = hi - lo + config_.edge_margin_m;
    }
  }
}

void TrackingCell::plan_part(PartFlow& f, RunSummary& summary) {
  auto let_pass = [&](FailureCause cause, const std::string& why) {
    f.rec.outcome = PartOutcome::passed;
    record_failure(summary, f.rec, cause, why);
  };
  if (f.seen != StaticCell::Look::found) {
    if (f.seen == StaticCell::Look::no_frame)
      let_pass(FailureCause::no_kinect_frame, "no Kinect frame");
    else
      let_pass(FailureCause::not_recognized, "recognition: unknown or low confidence");
    return;
  }
  const perception::Detection& det = f.det;
  if (f.true_id >= 0) statics_.record_pose_error(f.rec, det, f.truth.T_base_part);
  f.choice = pick_place_.select_grasp(det.type, det.T_base_part, -1);
  if (!f.choice.grasp) return let_pass(FailureCause::no_grasp, "no grasp for " + det.type);
  if (!pick_place_.plan_place(det.type, f.choice, det.T_base_part, f.plan, f.out))
    return let_pass(to_cause(f.out.failure), f.out.reason);
  const double s0 = config_.belt.s_of(det.T_base_part.translation());
  f.s_exit = reachable_exit(f.choice.T_tool, s0, hover_height(det.type, f.choice, det.T_base_part));
  if (f.s_exit - s0 < 2 * config_.reach_step_m) {
    // the grasp's other equivalents (its symmetry: the hand turned about the approach axis) when
    // the one closest to the wrist now is out of reach here (seed 1 part 29, a bracket flat on its
    // base, in eye in hand); the fingers still clear of the rails, the place replanned
    const Eigen::Matrix3d R_now = kin_.tool_at(measured_q(backend_.core().state())).linear();
    for (const grasp::GraspChoice& c : grasp::OperationDb::equivalents(f.choice, R_now)) {
      if (!pick_place_.fingers_clear_of_rails(c, c.grasp->opening_m)) continue;
      const double s_c = reachable_exit(c.T_tool, s0, hover_height(det.type, c, det.T_base_part));
      PickPlace::PlacePlan plan_c;
      PickOutcome out_c;
      if (s_c - s0 >= 2 * config_.reach_step_m && s_c > f.s_exit &&
          pick_place_.plan_place(det.type, c, det.T_base_part, plan_c, out_c)) {
        f.choice = c;
        f.plan = plan_c;
        f.s_exit = s_c;
      }
    }
  }
  if (config_.base.verbose)
    spdlog::info(
        "part {}: {} recognized at s = {:.3f} m, grasp z {:.3f} m; reachable up to s = {:.3f} m",
        f.rec.index, det.type, s0, f.choice.T_tool.translation().z(), f.s_exit);
  if (f.s_exit - s0 < 2 * config_.reach_step_m)
    let_pass(FailureCause::unreachable, "the grasp is out of reach on the belt");
}

void TrackingCell::intercept_and_place(PartFlow& f, RunSummary& summary) {
  GroundTruth* gt = backend_.ground_truth();
  const double v_belt = config_.base.belt_speed_mps;
  PartRecord& rec = f.rec;
  ++rec.grasp_attempts;
  if (gt) gt->label_phase("track start");
  const InterceptOutcome io = intercept(f.det.T_base_part, f.choice, f.s_exit);
  if (gt) gt->label_phase(io.lifted && io.object_detected ? "place" : "return");
  rec.peak_tool_speed_mps = io.peak_tool_speed_mps;
  rec.grasp_travel_m = io.grasp_travel_m;
  rec.track_s = io.duration_s;
  rec.belt_travel_lifting_m = io.belt_travel_lifting_m;
  rec.webcam_updates = io.webcam_updates;
  rec.belt_yaw_correction_deg = io.belt_yaw_correction_deg;
  summary.velocity_ratio = std::max(summary.velocity_ratio, io.peak_tool_speed_mps / v_belt);
  if (config_.base.verbose)
    spdlog::info(
        "part {} {}: {} after {:.2f} s, {} frames, {} fused, peak tool {:.3f} m/s, closed at "
        "+{:.3f} m",
        rec.index, f.det.type, io.failure.empty() ? "lifted" : io.failure, io.duration_s, io.frames,
        io.fused, io.peak_tool_speed_mps, io.grasp_travel_m);
  if (io.object_detected) ++summary.parts_picked;
  if (!(io.lifted && io.object_detected)) {
    rec.outcome = is_missed(io.cause) ? PartOutcome::missed : PartOutcome::passed;
    record_failure(summary, rec, io.cause, io.failure);
    if (backend_.core().core_state() == control::CoreState::fault) {
      recover(summary, *f.choice.grasp);
    } else {
      std::string why;
      if (!pick_place_.go_initial(&why)) {
        spdlog::warn("back to the initial point failed: {}", why);
        if (backend_.core().core_state() != control::CoreState::idle)
          recover(summary, *f.choice.grasp);
      }
    }
    return;
  }
  // 4. the place as the static cell does it; the belt stands meanwhile (one part at a time)
  backend_.conveyor().stop();
  const double t_place = backend_.time_s();
  PickOutcome po;
  check_held(rec, f.plan, po, summary);
  if (pick_place_.place_held(*f.choice.grasp, f.plan, po)) {
    statics_.resolve_placement(rec, f.true_id, t_place);
    if (rec.outcome != PartOutcome::placed_correct) ++summary.failures[rec.cause];
  } else if (po.failure == PickFailure::object_lost) {
    rec.outcome = PartOutcome::dropped;
    record_failure(summary, rec, FailureCause::object_lost, po.reason);
  } else {
    rec.outcome = PartOutcome::dropped;
    record_failure(summary, rec, to_cause(po.failure),
                   std::string("place: ") + to_string(po.failure) +
                       (po.reason.empty() ? "" : ": " + po.reason));
    if (po.failure == PickFailure::safety_stop)
      statics_.recover_from_safety_stop(summary, po.safety_flags);
  }
}

void TrackingCell::run(int parts, RunSummary& summary, const std::atomic<bool>* stop,
                       const RunProgress& progress) {
  GroundTruth* gt = backend_.ground_truth();
  if (gt) gt->set_feed_limit(parts);
  auto& conv = backend_.conveyor();
  const double v_belt = config_.base.belt_speed_mps;
  summary.belt_speed_mps = v_belt;
  summary.velocity_ratio_cap = config_.velocity_ratio;
  summary.strategy = config_.strategy;
  auto end_early = [&](const std::string& why) {
    summary.stop_reason = why;
    summary.interrupted = true;
  };
  {
    std::string why;
    if (!pick_place_.go_initial(&why)) return end_early("cannot reach the initial point: " + why);
  }
  // the background reference of the empty tracking window (the belt stands meanwhile)
  conv.stop();
  if (!capture_reference())
    return end_early("no Kinect background reference (camera inactive or no frames)");
  (void)conv.set_speed(v_belt);
  conv.start();
  poll_arrivals();
  arrivals_.clear();
  LineState line;
  line.last_progress_s = backend_.time_s();
  for (int handled = 0; handled < parts; ++handled) {
    if (stop && stop->load()) {
      end_early("interrupted");
      break;
    }
    if (!wait_for_arrival(line, summary, stop, progress)) break;
    PartFlow f;
    look_at_arrival(f, line, summary);
    plan_part(f, summary);
    if (f.rec.cause == FailureCause::none) intercept_and_place(f, summary);
    if (backend_.core().core_state() == control::CoreState::fault) {
      if (f.choice.grasp)
        recover(summary, *f.choice.grasp);
      else
        statics_.recover_from_safety_stop(summary, backend_.core().faults());
    }
    if (backend_.core().core_state() != control::CoreState::idle) {
      end_early(fmt::format("the cell does not recover from the stop (core {}, faults: {})",
                            control::to_string(backend_.core().core_state()),
                            control::describe_safety_flags(backend_.core().faults())));
      statics_.finish_part(summary, f.rec);
      break;
    }
    poll_arrivals();
    // 5. the belt runs for the next part
    (void)conv.set_speed(v_belt);
    conv.start();
    statics_.finish_part(summary, f.rec);
    if (progress) progress(summary);
  }
  statics_.finish_run(summary);
}

}  // namespace trackpick::cell
