#include "trackpick/cell/tracking_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <deque>

#include "trackpick/cell/camera_wait.hpp"
#include "trackpick/cell/cell_recording.hpp"
#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/eye_to_hand_intercept.hpp"
#include "trackpick/cell/interceptor.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pause_hold.hpp"
#include "trackpick/cell/stop_recovery.hpp"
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
  parts_.set_observer(part_state_recorder(backend_));  // the recording's /parts/state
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
  const double now = backend_.time_s();
  constexpr double kTrailPeriodS = 0.01;  // 3 mm of belt at 0.3 m/s between samples
  if (trail_.empty() || now - trail_last_t_ >= kTrailPeriodS - 1e-9) {
    trail_.add(now, conv.status().encoder_counts);
    trail_last_t_ = now;
  }
  hal::LightEdge e;
  while (conv.pop_edge(e))
    if (e.blocked) {
      // the count at the edge's own time (the trail between the samples around it), not the
      // count now: a poll late by a skill's length would give parts that came seconds apart
      // one count, and the later one would pass for the rest of the earlier one
      const double t = static_cast<double>(e.stamp_ns) * 1e-9;
      const auto counts = static_cast<std::int64_t>(std::llround(trail_.counts_at(t)));
      arrivals_.push_back({t, counts, parts_.arrive(t, counts)});
    }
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
  record_localizations(backend_, frame_.stamp_ns, dets_);
  return true;
}

// The Kinect's background reference of the empty tracking window, taken by the runtime before
// the line runs (the belt stands): the segmentation window set, then a frame every half of the
// camera's period until the segmenter has its reference or the time is up, the camera off and
// the Kinect's pose corrected from the belt plane.
class TrackingCell::ReferenceCapture final : public CellTask {
 public:
  explicit ReferenceCapture(TrackingCell& c) : c_(c) {}
  bool ready() const { return c_.seg_.reference_ready(); }

 private:
  Step step() override {
    if (!begun_) {
      begun_ = true;
      if (!begin()) return Step::done();
      return Step::wait(half_period_s_);
    }
    (void)c_.kinect_frame(t0_);
    if (!c_.seg_.reference_ready() && c_.backend_.time_s() < deadline_)
      return Step::wait(half_period_s_);
    c_.end_reference();
    return Step::done();
  }
  bool begin() {
    auto& cam = c_.backend_.kinect();
    if (!cam.active() && cam.activate() != hal::Result::kOk) return false;
    const std::optional<tracking::SegmenterParams> sp = c_.segmentation_window();
    if (!sp) return false;
    c_.seg_ = tracking::BackgroundSegmenter(*sp);
    const double rate = std::max(1.0, cam.rate_hz());
    half_period_s_ = 1.0 / rate / 2;
    t0_ = c_.backend_.time_s() + c_.config_.reference_settle_s;
    deadline_ = t0_ + 2.0 + sp->reference_frames / rate;
    return true;
  }
  TrackingCell& c_;
  bool begun_ = false;
  double t0_ = 0, deadline_ = 0, half_period_s_ = 0;
};

std::optional<tracking::SegmenterParams> TrackingCell::segmentation_window() {
  // the segmentation window: the belt from just upstream of the light sensor to its exit end,
  // up to 0.2 m above it (parts upstream stay out of the reference and the tracking)
  const hal::Intrinsics in = backend_.kinect().intrinsics();
  if (in.width <= 0 || in.height <= 0) return std::nullopt;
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
  return sp;
}

void TrackingCell::end_reference() {
  (void)backend_.kinect().deactivate();
  if (!seg_.reference_ready() || !config_.belt_plane_correction) return;
  // the last background frame (the empty belt) against the belt's known top surface
  Pose C;
  double tilt = 0, dz = 0;
  if (belt_plane_correction(frame_, backend_.T_base_kinect(), config_.belt, seg_.params().roi, C,
                            tilt, dz)) {
    kinect_correction_ = C;
    spdlog::info("Kinect pose corrected from the belt plane: tilt {:.2f} deg, height {:+.1f} mm",
                 tilt, 1000 * dz);
  } else {
    spdlog::warn(
        "no belt-plane correction of the Kinect pose (too few belt points, or implausible)");
  }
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

ReachWindow TrackingCell::reachable_window(const Pose& T_grasp, double s0, double hover_m) {
  ReachWindow w = cell::reachable_window(
      kin_, backend_.model(), T_grasp, config_.belt.direction, s0, config_.belt.s_exit,
      config_.reach_step_m, hover_m, config_.lift_height_m, measured_q(backend_.core().state()));
  if (!waits_for_reach()) {
    if (w.s_enter > s0) w = ReachWindow{s0, s0 - config_.reach_step_m};
    return w;
  }
  // the continuous line: the hand meets no part farther upstream than its meeting point
  w.s_enter = std::max(w.s_enter, config_.belt.s_of(config_.base.pick_point_base) +
                                      config_.continuous.meet_after_sensor_m);
  return w;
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

TrackingCell::InterceptRun TrackingCell::intercept_task(int part, const Pose& T_base_part,
                                                        const grasp::GraspChoice& choice,
                                                        const ReachWindow& window) {
  InterceptJob job;
  job.part = part;
  job.T_base_part = T_base_part;
  job.choice = choice;
  job.s_enter = window.s_enter;
  job.s_exit = window.s_exit;
  job.belt_running = config_.continuous.enabled;
  job.t_pose_s = backend_.time_s();
  // above the grasp with the open fingertips clear of the part's top (a standing hexbar)
  job.hover_m = hover_height(choice.grasp->part, choice, T_base_part);
  if (config_.base.verbose && job.hover_m > config_.hover_height_m + 1e-9)
    spdlog::info(
        "  hover raised to {:.3f} m above the grasp: the part's top would run into an open finger "
        "at {:.3f} m",
        job.hover_m, config_.hover_height_m);
  auto task = std::make_unique<EyeToHandIntercept>(
      TrackEnv{backend_, kin_, config_, pick_place_.config().speed_factor,
               [this] { poll_arrivals(); }, &trail_},
      *sensor_, std::move(job));
  const EyeToHandIntercept* t = task.get();
  return {std::move(task), [t] { return t->outcome(); }, [t] { return t->phase(); }};
}

double TrackingCell::travel_since(std::int64_t counts) const {
  const auto& cs = backend_.conveyor().status();
  return cs.counts_per_metre > 0
             ? static_cast<double>(cs.encoder_counts - counts) / cs.counts_per_metre
             : 0.0;
}

std::unique_ptr<CellTask> TrackingCell::stop_recovery(RunSummary& summary, const grasp::Grasp* g) {
  const double lift = config_.base.recovery_lift_m;
  if (!g)
    return std::make_unique<StopRecovery>(backend_, pick_place_, lift, summary,
                                          backend_.core().faults());
  return std::make_unique<StopRecovery>(backend_, pick_place_, lift, summary, *g,
                                        config_.gripper_timeout_s);
}

void TrackingCell::keep_clear_of_belt_parts(int id) {
  const hal::ConveyorStatus& cs = backend_.conveyor().status();
  const Eigen::Vector3d v = cs.running
                                ? Eigen::Vector3d(cs.speed_setpoint_mps * config_.belt.direction)
                                : Eigen::Vector3d::Zero();
  std::vector<PickPlace::BeltPart> others;
  for (const PartOnBelt& p : parts_on_belt(parts_, id, config_.belt, cs.encoder_counts,
                                           cs.counts_per_metre, config_.belt_end_s))
    others.push_back(PickPlace::BeltPart{p.type, p.T_base_part, v});
  pick_place_.set_belt_parts(std::move(others));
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
    parts_.forget(arrivals_.front().part);
    arrivals_.pop_front();
  }
  // the edges an interception dropped as its part's own (the eye-in-hand task pops them)
  std::vector<int> gone;
  for (const PartEntry& p : parts_.parts())
    if (p.state == PartState::arrived &&
        std::none_of(arrivals_.begin(), arrivals_.end(),
                     [&p](const Arrival& a) { return a.part == p.id; }))
      gone.push_back(p.id);
  for (int id : gone) parts_.forget(id);
}

void TrackingCell::locate_at_rest(PartFlow& f) {
  const double travel = travel_since(f.arrival.counts);
  const Eigen::Vector3d pick_point = config_.base.pick_point_base + travel * config_.belt.direction;
  statics_.set_pick_point(pick_point);
  f.true_id = nearest_true_part(backend_.ground_truth(), pick_point, &f.truth);
}

void TrackingCell::finish_look(PartFlow& f, LineState& line) {
  if (f.seen != StaticCell::Look::found) return;
  f.det.T_base_part = kinect_correction_ * f.det.T_base_part;
  const auto& models = recognizer_.db().models;
  // the part's length along the belt from its mesh (a model of the recognizer's database; a
  // scripted recognition may name none of them)
  if (f.det.model_index >= 0 && static_cast<std::size_t>(f.det.model_index) < models.size()) {
    const auto& m = models[static_cast<std::size_t>(f.det.model_index)];
    double lo = 1e9, hi = -1e9;
    for (const auto& v : m.mesh.vertices) {
      const double sv = config_.belt.s_of(f.det.T_base_part * v.cast<double>());
      lo = std::min(lo, sv), hi = std::max(hi, sv);
    }
    if (hi > lo) line.last_length_m = hi - lo + config_.edge_margin_m;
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
  ReachWindow w =
      reachable_window(f.choice.T_tool, s0, hover_height(det.type, f.choice, det.T_base_part));
  if (w.length_m() < 2 * config_.reach_step_m) {
    // the grasp's other equivalents (its symmetry: the hand turned about the approach axis) when
    // the one closest to the wrist now is out of reach here (seed 1 part 29, a bracket flat on its
    // base, in eye in hand); the fingers still clear of the rails, the place replanned
    const Eigen::Matrix3d R_now = kin_.tool_at(measured_q(backend_.core().state())).linear();
    for (const grasp::GraspChoice& c : grasp::OperationDb::equivalents(f.choice, R_now)) {
      if (!pick_place_.fingers_clear_of_rails(c, c.grasp->opening_m)) continue;
      const ReachWindow w_c =
          reachable_window(c.T_tool, s0, hover_height(det.type, c, det.T_base_part));
      PickPlace::PlacePlan plan_c;
      PickOutcome out_c;
      if (w_c.length_m() >= 2 * config_.reach_step_m && w_c.length_m() > w.length_m() &&
          pick_place_.plan_place(det.type, c, det.T_base_part, plan_c, out_c)) {
        f.choice = c;
        f.plan = plan_c;
        w = w_c;
      }
    }
  }
  f.s_enter = w.s_enter;
  f.s_exit = w.s_exit;
  if (config_.base.verbose)
    spdlog::info(
        "part {}: {} recognized at s = {:.3f} m, grasp z {:.3f} m; reachable from s = {:.3f} to "
        "{:.3f} m",
        f.rec.index, det.type, s0, f.choice.T_tool.translation().z(), f.s_enter, f.s_exit);
  if (w.length_m() < 2 * config_.reach_step_m)
    let_pass(FailureCause::unreachable, "the grasp is out of reach on the belt");
}

bool TrackingCell::record_intercept(PartFlow& f, const InterceptOutcome& io, RunSummary& summary) {
  GroundTruth* gt = backend_.ground_truth();
  const double v_belt = config_.base.belt_speed_mps;
  PartRecord& rec = f.rec;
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
  if (io.lifted && io.object_detected) return true;
  rec.outcome = is_missed(io.cause) ? PartOutcome::missed : PartOutcome::passed;
  record_failure(summary, rec, io.cause, io.failure);
  return false;
}

std::unique_ptr<CellTask> TrackingCell::record_place(PartFlow& f, const PickOutcome& po,
                                                     RunSummary& summary) {
  PartRecord& rec = f.rec;
  if (po.failure == PickFailure::object_lost) {
    rec.outcome = PartOutcome::dropped;
    record_failure(summary, rec, FailureCause::object_lost, po.reason);
  } else {
    rec.outcome = PartOutcome::dropped;
    record_failure(summary, rec, to_cause(po.failure),
                   std::string("place: ") + to_string(po.failure) +
                       (po.reason.empty() ? "" : ": " + po.reason));
    if (po.failure == PickFailure::safety_stop)
      return std::make_unique<StopRecovery>(backend_, pick_place_, config_.base.recovery_lift_m,
                                            summary, po.safety_flags);
  }
  return nullptr;
}

// ---- the tasks of a run

class TrackingCell::ArrivalWatch final : public CellTask {
 public:
  ArrivalWatch(TrackingCell& c, RunSummary& summary)
      : c_(c), summary_(summary), running_(c.backend_.conveyor().status().running) {}

 private:
  Step step() override {
    c_.poll_arrivals();
    // the times the running belt was stopped
    const bool running = c_.backend_.conveyor().status().running;
    if (running_ && !running) ++summary_.belt_stops;
    running_ = running;
    return Step::wait(SkillRun::poll_period_s());
  }
  TrackingCell& c_;
  RunSummary& summary_;
  bool running_;
};

// One part at a time at the light sensor (the thesis's flow): wait, look with the belt stopped,
// plan, intercept on the moving belt, place with the belt stopped, restart the belt.
class TrackingCell::LineFlow final : public CellTask {
 public:
  LineFlow(TrackingCell& c, int parts, RunSummary& summary, const std::atomic<bool>* stop,
           const RunProgress& progress)
      : c_(c), parts_(parts), summary_(summary), stop_(stop), progress_(progress) {
    line_.last_progress_s = c_.backend_.time_s();
  }

 private:
  enum class S : std::uint8_t {
    next_part,
    wait_begin,
    wait_test,
    wait_after,
    look_begin,
    look_at_rest,
    look_frame,
    look_judge,
    nudge,
    nudge_done,
    plan,
    intercept,
    go_home,
    check,
    place,
    resolve,
    recovering,
    end_part,
    end_record,
    gripper,
    end_stopped,
    end_next,
  };
  Step step() override {
    switch (s_) {
      case S::next_part:
        return next_part();
      case S::wait_begin:
        wait0_ = now();
        c_.drop_own_edges(line_);
        return go(S::wait_test);
      case S::wait_test:
        return wait_test();
      case S::wait_after:
        return wait_after();
      case S::look_begin:
        return look_begin();
      case S::look_at_rest:
        c_.locate_at_rest(f_);
        if (f_.true_id >= 0) f_.rec.true_type = f_.truth.type;
        return start_look();
      case S::look_frame:
        return look_frame();
      case S::look_judge:
        return look_judge();
      case S::nudge:
        return nudge();
      case S::nudge_done:
        return nudge_done();
      case S::plan:
        return plan();
      case S::intercept:
        return intercept();
      case S::go_home:
        return go_home();
      case S::check:
        return check();
      case S::place:
        return place();
      case S::resolve:
        return resolve();
      case S::recovering:
        return recovering();
      case S::end_part:
        return end_part();
      case S::end_record:
        return end_record();
      case S::gripper:
        return gripper();
      case S::end_stopped:
        return end_stopped();
      case S::end_next:
        return end_next();
    }
    return Step::done();
  }

  Step go(S s) {
    s_ = s;
    return Step::next();
  }
  double now() const { return c_.backend_.time_s(); }
  void state(PartState st) { c_.parts_.set_state(f_.arrival.part, st, now()); }
  Step end_run(const std::string& why) {
    summary_.stop_reason = why;
    summary_.interrupted = true;
    return Step::done();
  }

  Step next_part() {
    if (handled_ >= parts_) return Step::done();
    if (stop_ && stop_->load()) return end_run("interrupted");
    return go(S::wait_begin);
  }

  // 1. a part at the light sensor (the watch records every edge; progress reported meanwhile).
  // The operator's pause holds here, between parts, with the belt (no part passes meanwhile; the
  // wait for the part begins again once resumed)
  Step wait_test() {
    if (stop_ && stop_->load()) {
      hold_.end(now(), summary_);
    } else if (hold_.hold_belt(c_.backend_.run_control(), c_.backend_.conveyor(), now(),
                               summary_)) {
      wait0_ = now();
      return Step::wait(0.05);
    }
    if (!c_.arrivals_.empty()) return go(S::look_begin);
    if (now() - wait0_ >= c_.config_.base.arrival_timeout_s || (stop_ && stop_->load()))
      return end_run((stop_ && stop_->load())
                         ? std::string("interrupted")
                         : fmt::format("no part reached the light sensor for {:.0f} s",
                                       c_.config_.base.arrival_timeout_s));
    s_ = S::wait_after;
    return Step::wait(0.01);
  }
  Step wait_after() {
    c_.drop_own_edges(line_);
    if (progress_ && now() - line_.last_progress_s > 1.0) {
      line_.last_progress_s = now();
      if (GroundTruth* gt = c_.backend_.ground_truth()) summary_.parts_fed = gt->parts_fed();
      summary_.sim_time_s = now();
      progress_(summary_);
    }
    return go(S::wait_test);
  }

  // 2. the belt stops once for the static recognition, where the part is by now (it passed the
  // sensor while the arm was busy, or just now)
  Step look_begin() {
    c_.backend_.conveyor().stop();
    f_ = PartFlow{};
    f_.arrival = c_.arrivals_.front();
    c_.arrivals_.pop_front();
    line_.have_last = true;
    line_.last_arrival_counts = f_.arrival.counts;
    line_.last_length_m = c_.config_.unknown_part_length_m;
    f_.rec.index = static_cast<int>(summary_.parts.size()) + 1;
    f_.rec.arrival_s = f_.arrival.t;
    s_ = S::look_at_rest;
    return Step::wait(c_.config_.base.settle_s);
  }
  Step start_look() {
    c_.statics_.begin_look(f_.rec);
    if (!frame_.start(c_.backend_, c_.backend_.kinect(), c_.config_.base.frame_timeout_s)) {
      f_.seen = StaticCell::Look::no_frame;
      return go(S::look_judge);
    }
    return go(S::look_frame);
  }
  Step look_frame() {
    if (!frame_.poll(c_.backend_, c_.backend_.kinect(), c_.statics_.look_frame()))
      return Step::wait(frame_.period_s());
    f_.seen =
        frame_.got() ? c_.statics_.recognize_frame(f_.rec, f_.det) : StaticCell::Look::no_frame;
    return go(S::look_judge);
  }
  Step look_judge() {
    const auto& base = c_.config_.base;
    if (f_.seen == StaticCell::Look::found ||
        f_.rec.recognition_attempts >= base.recognition_attempts) {
      c_.finish_look(f_, line_);
      if (f_.seen == StaticCell::Look::found)
        c_.parts_.recognized(f_.arrival.part, f_.det.type, f_.det.T_base_part,
                             c_.backend_.conveyor().status().encoder_counts, now());
      return go(S::plan);
    }
    ++summary_.recognition_retries;
    if (f_.seen == StaticCell::Look::unknown && base.belt_speed_mps > 0) {
      // not recognized where it stands: the belt moves it on a little for another view (seed 1
      // part 29, a bracket on its side at the sensor: the Kinect saw its front face and a sliver
      // of its top as two clusters, twice; 4 cm on, a different view)
      auto& conv = c_.backend_.conveyor();
      conv.start();
      nudge_c0_ = conv.status().encoder_counts;
      nudge_i_ = 0;
      return go(S::nudge);
    }
    return start_look();
  }
  Step nudge() {
    auto& conv = c_.backend_.conveyor();
    if (nudge_i_ < 200 && conv.status().counts_per_metre > 0 &&
        c_.travel_since(nudge_c0_) < c_.config_.relook_nudge_m) {
      ++nudge_i_;
      return Step::wait(0.01);
    }
    conv.stop();
    s_ = S::nudge_done;
    return Step::wait(c_.config_.base.settle_s);
  }
  Step nudge_done() {
    const double travel = c_.travel_since(f_.arrival.counts);
    const double before = travel - c_.travel_since(nudge_c0_);
    c_.locate_at_rest(f_);
    if (c_.config_.base.verbose)
      spdlog::info("part {}: belt on {:.3f} m for another look", f_.rec.index, travel - before);
    return start_look();
  }

  Step plan() {
    c_.plan_part(f_, summary_);
    if (f_.rec.cause != FailureCause::none) return go(S::end_part);
    state(PartState::planned);
    // 3. track and intercept on the moving belt
    ++f_.rec.grasp_attempts;
    if (GroundTruth* gt = c_.backend_.ground_truth()) gt->label_phase("track start");
    f_.intercept = c_.intercept_task(f_.rec.index, f_.det.T_base_part, f_.choice,
                                     ReachWindow{f_.s_enter, f_.s_exit});
    state(PartState::approach);
    return go(S::intercept);
  }
  Step intercept() {
    const double wait = f_.intercept.task->tick();
    state(f_.intercept.phase());  // approach, track, close: as the task has come
    if (!f_.intercept.task->finished()) return Step::wait(wait);
    const InterceptOutcome io = f_.intercept.outcome();
    f_.intercept = {};
    if (!c_.record_intercept(f_, io, summary_)) {
      if (c_.backend_.core().core_state() == control::CoreState::fault)
        return recover(f_.choice.grasp, S::end_part);
      f_.placed = PickOutcome{};
      f_.sequence = c_.pick_place_.go_initial_task(f_.placed);
      return go(S::go_home);
    }
    state(PartState::lift);
    // 4. the place as the static cell does it; the belt stands meanwhile (one part at a time)
    c_.backend_.conveyor().stop();
    f_.t_place = now();
    f_.placed = PickOutcome{};
    f_.sequence = c_.check_held_task(f_.rec, f_.plan, f_.placed, summary_);
    return go(S::check);
  }
  // the grasp check (eye in hand) before the place
  Step check() {
    if (f_.sequence) {
      const double wait = f_.sequence->tick();
      if (!f_.sequence->finished()) return Step::wait(wait);
    }
    state(PartState::place);
    c_.keep_clear_of_belt_parts(f_.arrival.part);
    f_.sequence = c_.pick_place_.place_task(*f_.choice.grasp, f_.plan, f_.placed);
    return go(S::place);
  }
  Step go_home() {
    const double wait = f_.sequence->tick();
    if (!f_.sequence->finished()) return Step::wait(wait);
    f_.sequence.reset();
    if (f_.placed.failure != PickFailure::none) {
      spdlog::warn("back to the initial point failed: {}", f_.placed.reason);
      if (c_.backend_.core().core_state() != control::CoreState::idle)
        return recover(f_.choice.grasp, S::end_part);
    }
    return go(S::end_part);
  }
  Step place() {
    const double wait = f_.sequence->tick();
    if (!f_.sequence->finished()) return Step::wait(wait);
    f_.sequence.reset();
    if (!f_.placed.success) {
      recovery_ = c_.record_place(f_, f_.placed, summary_);
      if (recovery_) {
        state(PartState::recover);
        after_recovery_ = S::end_part;
        return go(S::recovering);
      }
      return go(S::end_part);
    }
    resolve_tries_ = 0;
    return go(S::resolve);
  }
  // the part comes to rest on the platform shortly after the release
  Step resolve() {
    if (resolve_tries_ == 30) {  // 30 looks 0.1 s apart
      StaticCell::not_on_platform(f_.rec);
    } else if (!c_.statics_.placement_decided(f_.rec, f_.true_id, f_.t_place)) {
      ++resolve_tries_;
      return Step::wait(0.1);
    }
    if (f_.rec.outcome != PartOutcome::placed_correct) ++summary_.failures[f_.rec.cause];
    return go(S::end_part);
  }

  // after a safety stop: the stop's recovery as a task (StopRecovery: the belt stopped, the core
  // reset, the hand opened where a grasp was chosen, the arm home), then `then`
  Step recover(const grasp::Grasp* g, S then) {
    state(PartState::recover);
    recovery_ = c_.stop_recovery(summary_, g);
    after_recovery_ = then;
    return go(S::recovering);
  }
  Step recovering() {
    const double wait = recovery_->tick();
    if (!recovery_->finished()) return Step::wait(wait);
    recovery_.reset();
    return go(after_recovery_);
  }

  // 5. the record finished, the belt runs for the next part
  Step end_part() {
    if (c_.backend_.core().core_state() == control::CoreState::fault)
      return recover(f_.choice.grasp, S::end_record);
    return go(S::end_record);
  }
  Step end_record() {
    auto& core = c_.backend_.core();
    finish_record();
    if (core.core_state() != control::CoreState::idle) {
      summary_.stop_reason = fmt::format(
          "the cell does not recover from the stop (core {}, faults: {})",
          control::to_string(core.core_state()), control::describe_safety_flags(core.faults()));
      summary_.interrupted = true;
      return gripper_then(S::end_stopped);
    }
    c_.poll_arrivals();
    auto& conv = c_.backend_.conveyor();
    (void)conv.set_speed(c_.config_.base.belt_speed_mps);
    conv.start();
    return gripper_then(S::end_next);
  }
  // a gripper in fault re-activated (StaticCell::gripper_recovery) before the record goes into
  // the summary, then `then`
  Step gripper_then(S then) {
    gripper_ = c_.statics_.gripper_recovery();
    after_gripper_ = then;
    return go(gripper_ ? S::gripper : then);
  }
  Step gripper() {
    const double wait = gripper_->tick();
    if (!gripper_->finished()) return Step::wait(wait);
    gripper_.reset();
    return go(after_gripper_);
  }
  Step end_stopped() {
    c_.statics_.finish_part(summary_, f_.rec);
    return Step::done();
  }
  Step end_next() {
    c_.statics_.finish_part(summary_, f_.rec);
    if (progress_) progress_(summary_);
    ++handled_;
    return go(S::next_part);
  }
  // the registry's final state, and its timeline into the record
  void finish_record() {
    const int id = f_.arrival.part;
    if (!c_.parts_.contains(id)) return;
    if (!c_.parts_.at(id).finished())
      c_.parts_.finish(id, final_state(f_.rec.outcome), f_.rec.outcome, f_.rec.cause,
                       f_.rec.failure, now());
    f_.rec.states = c_.parts_.at(id).timeline;
  }

  TrackingCell& c_;
  int parts_;
  RunSummary& summary_;
  const std::atomic<bool>* stop_;
  const RunProgress& progress_;
  S s_ = S::next_part;
  LineState line_;
  PartFlow f_;
  FreshFrameWait frame_;
  int handled_ = 0;
  double wait0_ = 0;
  std::int64_t nudge_c0_ = 0;
  int nudge_i_ = 0;
  int resolve_tries_ = 0;
  std::unique_ptr<CellTask> recovery_;  // after a safety stop
  S after_recovery_ = S::end_part;
  std::unique_ptr<CellTask> gripper_;  // a gripper in fault re-activated
  S after_gripper_ = S::end_next;
  PauseHold hold_;
};

void TrackingCell::run(int parts, RunSummary& summary, const std::atomic<bool>* stop,
                       const RunProgress& progress) {
  GroundTruth* gt = backend_.ground_truth();
  if (gt) gt->set_feed_limit(parts);
  auto& conv = backend_.conveyor();
  const double v_belt = config_.base.belt_speed_mps;
  summary.belt_speed_mps = v_belt;
  summary.velocity_ratio_cap = config_.velocity_ratio;
  summary.strategy = config_.strategy;
  summary.continuous = config_.continuous.enabled;
  auto end_early = [&](const std::string& why) {
    summary.stop_reason = why;
    summary.interrupted = true;
  };
  // setting up the line (before any part): the initial point, the background reference of the
  // empty tracking window (the belt stands meanwhile)
  {
    std::string why;
    if (!pick_place_.go_initial(&why)) return end_early("cannot reach the initial point: " + why);
  }
  conv.stop();
  if (sensor_ == static_cast<BeltPartSensor*>(this)) {  // the Kinect pipeline's own reference
    ReferenceCapture reference(*this);
    CellRuntime(backend_).run(reference);
    if (!reference.ready())
      return end_early("no Kinect background reference (camera inactive or no frames)");
  }
  (void)conv.set_speed(v_belt);
  conv.start();
  hal::LightEdge e;
  while (conv.pop_edge(e)) {
  }
  arrivals_.clear();
  trail_.clear();
  ArrivalWatch watch(*this, summary);
  if (config_.continuous.enabled) return run_line(parts, summary, stop, progress, watch);
  LineFlow flow(*this, parts, summary, stop, progress);
  CellRuntime(backend_).run({&flow}, {&watch});
  statics_.finish_run(summary);
}

}  // namespace trackpick::cell
