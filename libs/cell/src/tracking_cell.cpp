#include "trackpick/cell/tracking_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <deque>

#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/perception/plane_fit.hpp"
#include "trackpick/perception/stable_poses.hpp"
#include "trackpick/robot/ik.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

namespace {

constexpr double kMotionTimeout = 15.0;
// a part's own light-sensor edges: within its length along the belt (plus this) of its first
constexpr double kEdgeMargin = 0.02;  // [m]; assumed: the beam's width and the encoder's delay
constexpr double kUnknownPartLength = 0.15;  // [m] when not recognized: below the feeder's 0.28 m
                                             // entry clearance, above the parts' lengths (assumed)
// a part not recognized where it stands is moved on this far for another look [m]; assumed: a
// different view of it, well inside the window (0.3-0.5 m)
constexpr double kRelookNudgeM = 0.04;

Pose translated(const Pose& T, const Eigen::Vector3d& d) {
  Pose out = T;
  out.translation() += d;
  return out;
}

// The IK chain of a track: from the solution q at the hover pose over the grasp G0, the hover,
// grasp and lift poses stepped along the belt (each solve warm-started from the last, as the RT
// IK follows the track). Records how far the chain stays inside the joint limits without jumps,
// and over the first `span_m` the smallest clearance of joints 1-5 from the band next to their
// limits where the IK's limit avoidance acts (negative inside it: there the per-cycle IK drifts in
// the null space), of joint 6 from its limit, and of joint 2 from its singular 0.
struct TrackChain {
  control::JointVector q = control::JointVector::Zero();  // at the hover pose over G0
  double reach_m = -1;  // chain inside the limits up to this belt travel from G0 [m]
  double limit_clearance =
      1e9;  // min over the span, joints 1-6: distance to the avoidance band [rad]
  double shoulder_clearance = 1e9;  // min over the span of |q2| [rad]
  double joint_rate = 0;  // max over the span and the joints of |dq/ds| / v_max [s/m]: x the tool's
                          // speed along the belt = the share of a joint's speed limit the track
                          // takes (large where it passes near a singularity: joint 2 through 0 with
                          // joint 3 at 90 deg turns joints 1 and 3 at several rad/s: part 5 of seed
                          // 1 under the faults, part 13 fault-free)
  double t_move = 0;      // rest-to-rest joint move to q [s]
};

void walk_track(control::ArmKinematics& kin, const robot::RobotModel& model, const Pose& G0,
                const Eigen::Vector3d& dir, const double (&heights)[3], double max_travel_m,
                double step_m, double span_m, TrackChain& c) {
  const robot::IkOptions ik_opts;
  control::JointVector q = c.q;
  control::JointVector last[3];  // the solution at each height one step back
  c.reach_m = -1;
  for (double ds = 0; ds <= max_travel_m + 1e-9; ds += step_m) {
    for (int k = 0; k < 3; ++k) {
      const double h = heights[k];
      control::JointVector next;
      const Pose T = translated(translated(G0, ds * dir), Eigen::Vector3d(0, 0, h));
      // 0.03 rad from the limits: the safety's 1 deg, and some
      if (ik_chain_step(kin, model, T, q, next, 0.03, 0.3).stop != IkStepStop::none) return;
      for (int i = 0; i < control::kDof; ++i) {
        const auto& j = model.joints[static_cast<std::size_t>(i)];
        if (ds <= span_m && i < control::kDof - 1) {
          // joint 6 tilts the hand down over the belt: it works inside its band (about 90 deg of
          // its
          // +-100 deg) on every solution; 0.1 rad from its limit then (the eye-in-hand follow
          // margin)
          const double band = i == 5 ? 0.1 : ik_opts.limit_margin * (j.upper - j.lower);
          c.limit_clearance =
              std::min(c.limit_clearance, std::min(next[i] - j.lower, j.upper - next[i]) - band);
        }
      }
      if (ds <= span_m) {
        c.shoulder_clearance = std::min(c.shoulder_clearance, std::abs(next[1]));
        if (ds > 0)
          for (int i = 0; i < control::kDof; ++i) {
            const double vmax = model.joints[static_cast<std::size_t>(i)].max_velocity;
            if (vmax > 0)
              c.joint_rate =
                  std::max(c.joint_rate, std::abs(next[i] - last[k][i]) / (step_m * vmax));
          }
      }
      last[k] = next;
      q = next;
    }
    c.reach_m = ds;
  }
}

}  // namespace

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

InterceptStrategy parse_strategy(const std::string& text) {
  if (text == "thesis") return InterceptStrategy::thesis;
  if (text == "rendezvous") return InterceptStrategy::rendezvous;
  throw Error("unknown strategy '" + text + "' (valid: thesis, rendezvous)");
}

const char* to_string(InterceptStrategy s) noexcept {
  switch (s) {
    case InterceptStrategy::thesis:
      return "thesis";
    case InterceptStrategy::rendezvous:
      return "rendezvous";
  }
  return "?";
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

void TrackingCell::SpeedPeak::log(double commanded_peak_mps, double cap_mps) const {
  spdlog::info(
      "  tool speed: measured peak {:.4f} m/s at {:.2f} s (target phase {}, thesis phase {}), "
      "commanded peak {:.4f} m/s, "
      "cap {:.4f} m/s",
      speed_mps, t_s, seen ? tracking::to_string(target_phase) : "-",
      seen && thesis ? tracking::to_string(thesis_phase) : "-", commanded_peak_mps, cap_mps);
}

const char* TrackingCell::contact_phase_label(const tracking::MotionTarget& target,
                                              const tracking::ThesisInterceptor* thesis) noexcept {
  if (!thesis) return tracking::to_string(target.phase);
  switch (thesis->phase()) {
    case tracking::InterceptPhase::kFollow:
      return "thesis follow";
    case tracking::InterceptPhase::kStrike:
      return "thesis strike";
    case tracking::InterceptPhase::kApproach:
      return "thesis approach";
    case tracking::InterceptPhase::kDescend:
      return "thesis descend";
    case tracking::InterceptPhase::kClose:
      return "thesis close";
    case tracking::InterceptPhase::kLift:
      return "thesis lift";
    case tracking::InterceptPhase::kDone:
      return "thesis done";
    case tracking::InterceptPhase::kRetreat:
      return "thesis retreat";
  }
  return "thesis ?";
}

void TrackingCell::release_core() {
  control::ControlCore& core = backend_.core();
  if (core.core_state() != control::CoreState::active) return;
  core.request_stop();
  // the stop skill (the core's own) takes over at the next cycle; wait for it to bring the arm
  // to rest so the caller goes on from idle (a jerk-limited stop takes well under 2 s)
  for (int i = 0; i < 400 && core.core_state() != control::CoreState::idle &&
                  core.core_state() != control::CoreState::fault;
       ++i)
    backend_.advance(0.005);
}

control::TrackTargetMsg TrackingCell::to_msg(const tracking::MotionTarget& m, double t) {
  control::TrackTargetMsg msg;
  msg.stamp_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
  const Eigen::Vector3d r = rotation_vector(m.pose.linear());
  for (int i = 0; i < 3; ++i) {
    msg.position[i] = m.pose.translation()[i];
    msg.rotvec[i] = r[i];
    msg.velocity[i] = m.velocity[i];
  }
  return msg;
}

bool TrackingCell::open_hand(const grasp::Grasp& g, std::string& why) {
  control::GripperAction open(backend_.gripper(), kGripperTimeout);
  if (open.set_opening(g.opening_m, hal_mode(g.mode), g.force_n) &&
      backend_.run_skill(open, kGripperTimeout) == control::SkillStatus::done)
    return true;
  why = *open.error() ? open.error() : "did not finish";
  return false;
}

void TrackingCell::end_intercept(InterceptOutcome& io, bool closed, const grasp::Grasp& g) {
  auto& core = backend_.core();
  // end the tracking skill with a controlled stop (the OTG's target was at rest for a lift or a
  // retreat), then hand over
  if (core.core_state() != control::CoreState::fault) {
    core.request_stop();
    for (int i = 0; i < 400 && core.core_state() != control::CoreState::idle; ++i)
      backend_.advance(0.005);
  }
  {
    const control::RobotState st = core.state();
    io.object_detected = !st.gripper_fault && st.gripper_object_detected;
  }
  if (io.lifted && !io.object_detected)
    io.fail(FailureCause::closed_on_nothing, "the gripper closed on nothing");
  if (!io.lifted && closed) (void)set_gripper(false, g);
}

tracking::RendezvousParams TrackingCell::rendezvous_params() const {
  tracking::RendezvousParams rp = config_.rendezvous;
  rp.hover_height_m = config_.hover_height_m;
  rp.lift_height_m = config_.lift_height_m;
  rp.close_time_s = config_.close_time_s;
  rp.min_tool_height_m = config_.min_tool_height_m;
  return rp;
}

tracking::ToolState TrackingCell::tool_state() {
  const control::RobotState s = backend_.core().state();
  tracking::ToolState tool;
  Pose T;
  control::Jacobian J;
  control::JointVector qd;
  for (int i = 0; i < control::kDof; ++i) qd[i] = s.qd[i];
  kin_.tool_and_jacobian_at(measured_q(s), T, J);
  tool.T_base_tool = T;
  const Vector6d twist = J * qd;
  tool.v = twist.head<3>();
  tool.t = backend_.time_s();
  return tool;
}

bool TrackingCell::set_gripper(bool close, const grasp::Grasp& g) {
  // beside the running TrackTarget (a GripperAction skill would replace it and hold the joints)
  hal::GripperCommand c;
  c.activate = true;
  c.mode = hal_mode(g.mode);
  c.position = close ? 255 : hal::gripper_position_for_opening(g.opening_m);
  c.speed = 255;
  c.force =
      static_cast<std::uint8_t>(std::lround(255.0 * (g.force_n - hal::kGripperMinForceN) /
                                            (hal::kGripperMaxForceN - hal::kGripperMinForceN)));
  c.go = true;
  return backend_.core().command_gripper(c);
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
  return h_m >= pick_place_.part_top_above_fingertips(type, choice, T_base_part) + clearance_m ||
         pick_place_.part_passes_fingers(type, choice, T_base_part, h_m, dir, travel_m,
                                         clearance_m);
}

bool TrackingCell::fingers_clear_aside(const std::string& type, const grasp::GraspChoice& choice,
                                       const Pose& T_base_part, double h_m, Eigen::Vector3d d,
                                       double clearance_m) const {
  const Eigen::Vector3d& belt_dir = config_.belt.direction;
  d.z() = 0;
  const double along = d.dot(belt_dir);
  const Eigen::Vector3d across = d - along * belt_dir;
  const Eigen::Vector3d dir = along >= 0 ? belt_dir : Eigen::Vector3d(-belt_dir);
  constexpr int kAcross = 4;
  for (int i = 0; i <= kAcross; ++i) {
    Pose T_shifted =
        T_base_part;  // the part as the hand sees it this far across from over the grasp
    T_shifted.translation() -= (static_cast<double>(i) / kAcross) * across;
    if (!fingers_clear_at(type, choice, T_shifted, h_m, dir, std::abs(along), clearance_m))
      return false;
  }
  return true;
}

void TrackingCell::BeltStopOnLift::update(hal::Conveyor& conv, bool closed,
                                          tracking::InterceptStatus status,
                                          double lift_m) noexcept {
  const bool lifting_now = closed && (status == tracking::InterceptStatus::kLifting ||
                                      status == tracking::InterceptStatus::kDone);
  if (!lifting_now || stopped) return;
  if (!lifting) {
    lifting = true;
    counts_at_lift = conv.status().encoder_counts;
  }
  if (lift_m > kLiftM) {
    conv.stop();
    stopped = true;
  }
}

double TrackingCell::BeltStopOnLift::travel_m(const hal::Conveyor& conv) const noexcept {
  const auto& cs = conv.status();
  if (!lifting || !(cs.counts_per_metre > 0)) return -1.0;
  return static_cast<double>(cs.encoder_counts - counts_at_lift) / cs.counts_per_metre;
}

double TrackingCell::reachable_exit(const Pose& T_grasp, double s0, double hover_m) {
  const Eigen::Vector3d dir = config_.belt.direction;
  control::JointVector prefer = measured_q(backend_.core().state()), q;
  double s_ok = s0 - config_.reach_step_m;
  for (double ds = 0; s0 + ds <= config_.belt.s_exit + 1e-9; ds += config_.reach_step_m) {
    const Pose G = translated(T_grasp, ds * dir);
    bool ok = true;
    for (double h : {hover_m, 0.0, config_.lift_height_m}) {
      if (!solve_via_point(kin_, backend_.model(), translated(G, Eigen::Vector3d(0, 0, h)), prefer,
                           q)) {
        ok = false;
        break;
      }
      prefer = q;
    }
    if (!ok) break;
    s_ok = s0 + ds;
  }
  return s_ok;
}

InterceptOutcome TrackingCell::intercept(const Pose& T_base_part, const grasp::GraspChoice& choice,
                                         double s_exit) {
  InterceptOutcome io;
  GroundTruth* labels = backend_.ground_truth();  // the phase labels of the part contacts (sim)
  const grasp::Grasp& g = *choice.grasp;
  auto& core = backend_.core();
  auto& conv = backend_.conveyor();
  auto& cam = backend_.kinect();
  const double v_belt = config_.base.belt_speed_mps;
  tracking::BeltFrame belt = config_.belt;
  belt.s_exit = s_exit;
  // the grasp raised where it would bring the fingertips too close to the belt: the moving belt
  // drags fingers that touch it (a stopped belt does not)
  Pose T_grasp = choice.T_tool;
  T_grasp.translation().z() =
      std::max(T_grasp.translation().z(), belt.surface_z + config_.min_tool_height_m);
  const Pose T_part_tool = T_base_part.inverse() * T_grasp;
  const Eigen::Quaterniond q_part(T_base_part.linear());
  const double s_sensor = belt.s_of(config_.base.pick_point_base);
  // above the grasp with the open fingertips clear of the part's top (a standing hexbar)
  const double hover_m = hover_height(g.part, choice, T_base_part);
  if (config_.base.verbose && hover_m > config_.hover_height_m + 1e-9)
    spdlog::info(
        "  hover raised to {:.3f} m above the grasp: the part's top would run into an open finger "
        "at {:.3f} m",
        hover_m, config_.hover_height_m);

  // 1. the part where it stands, as the Kinect tracker sees it (arm away, belt stopped): the
  // offset from that point to the recognized part origin is kept (the orientation does not change)
  if (!cam.active() && cam.activate() != hal::Result::kOk) {
    io.fail(FailureCause::device_unavailable, "Kinect cannot be activated");
    return io;
  }
  Eigen::Vector3d p_seen = Eigen::Vector3d::Constant(NAN);
  {
    const double t_asked = backend_.time_s();
    double best = 0.08;  // assumed: the part's footprint centre is within 8 cm of its origin
    while (!p_seen.allFinite() && backend_.time_s() - t_asked < config_.base.frame_timeout_s) {
      backend_.advance(0.01);
      if (!kinect_frame(t_asked)) continue;
      for (const auto& d : dets_) {
        if (d.kind != tracking::DetectionKind::kTarget) continue;
        const double dist = (d.p_base - T_base_part.translation()).head<2>().norm();
        if (dist < best) {
          best = dist;
          p_seen = d.p_base;
        }
      }
    }
  }
  if (!p_seen.allFinite()) {
    io.fail(FailureCause::part_lost, "the Kinect tracker does not see the recognized part");
    (void)cam.deactivate();
    return io;
  }
  const Eigen::Vector3d offset = T_base_part.translation() - p_seen;
  (void)cam.deactivate();  // no rendering while the arm gets ready

  double lead_m = 0;  // the hover point's lead along the belt over the part [m]
  // 2. open to the grasp's opening before the track (its first move kicks the wrist), then go
  // above the part
  {
    std::string why;
    if (!open_hand(g, why)) {
      io.fail(FailureCause::gripper_failed, "gripper open: " + why);
      return io;
    }
    // a transfer in joint space to an IK solution of the hover pose (as the static cell's
    // transfers): a straight line from the initial point (0.6 m and 60 deg of tool turn away)
    // leaves the redundancy to the per-cycle IK, which drove the arm through the shoulder
    // singularity (joint 2 through 0; joint 7 past its speed limit, then joint 6 past its
    // position limit in the lift of the recovery).
    // The rendezvous waits ahead of the part, over its path (a conveyor-tracking robot's wait
    // position): the part arrives under the hand while the tool takes up the belt speed, so the
    // intercept needs no catch-up from behind (at a velocity-ratio cap of 1.2 only 0.2 x the belt
    // speed would be left for it).
    if (config_.strategy == InterceptStrategy::rendezvous) {
      const double a_tool = config_.rendezvous.limits.a_max_mps2;
      lead_m = v_belt * config_.rendezvous_lead_s +
               (a_tool > 0 ? v_belt * v_belt / (2.0 * a_tool) : 0.0);
    }
    const double v_track = config_.tracking_speed(v_belt);
    const Pose G_meet = translated(T_grasp, lead_m * belt.direction);
    const Pose T_hover = translated(G_meet, Eigen::Vector3d(0, 0, hover_m));
    const control::JointVector q_now = measured_q(backend_.core().state());
    // of the hover pose's IK solutions (from here and from the via-point seeds), the quickest to
    // reach whose track along the belt keeps every joint out of the IK's limit-avoidance band and
    // joint 2 off its singular 0, else the one farthest from both
    const double heights[3] = {hover_m, 0.0, config_.lift_height_m};
    const double travel = std::max(0.0, s_exit - (belt.s_of(T_base_part.translation()) + lead_m));
    const control::JointMotionLimits jl = control::JointMotionLimits::from_model(backend_.model());
    TrackChain longest;
    QuickestChoice<TrackChain> choice;
    for (const SeededIk& sol : tool_down_solutions(kin_, backend_.model(), T_hover, q_now)) {
      TrackChain c;
      c.q = sol.q;
      walk_track(kin_, backend_.model(), G_meet, belt.direction, heights, travel,
                 config_.reach_step_m, config_.track_span_m, c);
      if (c.reach_m < std::min(travel, config_.track_span_m) - 1e-9) {  // not along the whole track
        if (c.reach_m > longest.reach_m) longest = c;
        continue;
      }
      c.t_move = joint_move_time(jl, q_now, c.q);
      const double share = c.joint_rate * v_track;  // of a joint's speed limit along the track
      if (config_.base.verbose)
        spdlog::info(
            "  hover seed {}: reach {:.2f} m, limit clearance {:+.3f} rad, |q2| >= {:.3f} rad, "
            "joint speed share {:.2f}, move {:.2f} s",
            sol.seed, c.reach_m, c.limit_clearance, c.shoulder_clearance, share, c.t_move);
      choice.offer(c, c.t_move, c.limit_clearance >= 0 && share <= config_.track_joint_speed_share,
                   std::min(c.limit_clearance, config_.track_joint_speed_share - share));
    }
    if (!choice.found() && longest.reach_m >= 2 * config_.reach_step_m) {
      // none along the whole track: the one reaching farthest (the window ends there; the planner
      // refuses when the rendezvous does not fit in it)
      choice.fallback = longest;
      choice.have_fallback = true;
    }
    if (!choice.found()) {
      io.fail(FailureCause::unreachable,
              "to the hover point: no IK solution whose track along the belt stays inside the "
              "joint limits");
      return io;
    }
    const TrackChain& chosen = choice.chosen();
    if (config_.base.verbose)
      spdlog::info(
          "  hover {:.3f} m ahead: q2 {:+.3f}, q3 {:+.3f}, q6 {:+.3f} rad ({}), track reachable "
          "{:.2f} m",
          lead_m, chosen.q[1], chosen.q[2], chosen.q[5],
          choice.have_best ? "clear" : "best available", chosen.reach_m);
    s_exit = std::min(s_exit, belt.s_of(T_base_part.translation()) + lead_m + chosen.reach_m);
    belt.s_exit = s_exit;
    control::JointMove mv(jl);
    mv.set_tool_speed_limit(backend_.model().max_tool_speed);
    if (!mv.set_target(chosen.q, pick_place_.config().speed_factor) ||
        backend_.run_skill(mv, kMotionTimeout) != control::SkillStatus::done) {
      io.fail(FailureCause::motion_failed,
              std::string("to the hover point: ") + (*mv.error() ? mv.error() : "failed"));
      return io;
    }
  }

  // 3. the belt moves on; track and intercept
  tracking::QueueParams qp = config_.queue;
  qp.nominal_belt_speed_mps = v_belt;
  qp.auto_register = false;  // one part at a time: only the recognized one is tracked
  tracking::PartQueue queue(qp, belt, config_.kalman);
  tracking::PartInfo info;
  info.q_base_part = q_part;
  int id = -1;
  if (cam.activate() != hal::Result::kOk) {
    io.fail(FailureCause::device_unavailable, "Kinect cannot be activated");
    return io;
  }
  (void)conv.set_speed(v_belt);
  conv.start();
  const double t_start = backend_.time_s();
  if (queue.register_part(1, t_start, p_seen, info, false, &id) !=
      tracking::RegisterStatus::kRegistered) {
    io.fail(FailureCause::outside_window, "the part is outside its tracking window");
    return io;
  }
  // the tool speed while tracking: the table 4-1 limit, or the velocity ratio × the belt speed
  const double v_track = config_.tracking_speed(v_belt);
  control::ToolMotionLimits tool_limits;
  tool_limits.v_max = v_track;
  tool_limits.a_max = config_.rendezvous.limits.a_max_mps2;
  control::TrackTarget track(control::JointMotionLimits::from_model(backend_.model()), tool_limits,
                             0.5);
  if (!core.start(track)) {
    io.fail(FailureCause::motion_failed, "the core refused the tracking skill");
    return io;
  }
  tracking::RendezvousParams rp = rendezvous_params();
  rp.hover_height_m = hover_m;
  rp.limits.v_max_mps = v_track;
  tracking::RendezvousPlanner planner(rp, belt);
  planner.start(T_part_tool, t_start);
  tracking::ThesisParams tp = config_.thesis;
  tp.hover_height_m = hover_m;
  tp.v_arm_mps = std::min(tp.v_arm_mps, v_track);
  tp.a_arm_mps2 =
      tool_limits.a_max;  // the fast move and the speed-up under the part: TrackTarget's
  tp.j_arm_mps3 = tool_limits.j_max;
  tp.close_time_s = config_.close_time_s;
  tp.lift_height_m = config_.lift_height_m;
  // eye to hand closes once the tool is over the grasp (as the strike's speed-up ends there), not
  // waiting for it to move with the part (ThesisParams' default; the eye-in-hand cell's check,
  // close_speed_tol_mps, is off here): with it, seed 1 at cap 1.4 and 0.10 m/s placed 48/50
  // against 50/50 (measured ratio 1.41 against 1.45: part 45's close during the catch-up)
  // the strike threshold inside this part's window (halfway when the window is short)
  tp.strike_s_m = std::min(tp.strike_s_m, 0.5 * (belt.s_of(T_base_part.translation()) + s_exit));
  tracking::ThesisInterceptor thesis(tp, belt);
  thesis.start(T_part_tool);

  EncoderSpeed enc(config_.encoder_window_s);
  SpeedPeak peak;
  bool closed = false, retreating = false;
  BeltStopOnLift belt_stop;
  double t_trace = -1;
  double t_retreat = 0;
  tracking::MotionTarget target;
  target.pose = translated(T_grasp, Eigen::Vector3d(0, 0, hover_m));
  while (true) {
    backend_.advance(config_.step_s);
    const double t = backend_.time_s();
    if (core.core_state() != control::CoreState::active) {
      // a safety stop (the core brakes, then latches the fault) or the skill failed: the cell's
      // stop takes the belt with it (a touching hand is not dragged on), and waits for the arm
      // to stand
      conv.stop();
      for (int i = 0; i < 600 && core.core_state() == control::CoreState::stopping; ++i)
        backend_.advance(0.005);
      if (core.core_state() == control::CoreState::fault)
        io.fail(FailureCause::safety_stop,
                "safety stop: " + control::describe_safety_flags(core.faults()));
      else
        io.fail(FailureCause::motion_failed, std::string("tracking skill ended: ") +
                                                 (*track.error() ? track.error() : "stopped"));
      break;
    }
    // Kinect: part measurements, except while the hand is over the part (their blobs merge, or
    // the hand hides the part's top: those points would pull the estimate)
    const tracking::ToolState tool = tool_state();
    while (kinect_frame(t_start)) {
      ++io.frames;
      std::vector<tracking::Detection> keep;
      for (const auto& d : dets_)
        if (d.kind == tracking::DetectionKind::kTarget &&
            (d.p_base - tool.T_base_tool.translation()).head<2>().norm() >
                config_.occlusion_radius_m)
          keep.push_back(d);
      const tracking::AssociationStats st = queue.update(frame_t_, keep);
      io.fused += st.fused;
    }
    poll_arrivals();  // the next part may pass the sensor meanwhile
    // encoder: belt speed over the window
    {
      const auto& cs = conv.status();
      double t_mid = 0, v = 0;
      if (enc.add(t, cs.encoder_counts, cs.counts_per_metre, t_mid, v))
        queue.update_encoder(t_mid, v);
    }
    queue.advance(t);
    tracking::QueueEvent ev;
    bool gone = false;
    while (queue.pop_event(ev))
      if (ev.id == id && (ev.kind == tracking::QueueEventKind::kMissed ||
                          ev.kind == tracking::QueueEventKind::kLost))
        gone = true;
    const tracking::Track* tr = queue.find(id);
    tracking::PartEstimate est;
    if (tr) {
      est = tracking::make_estimate(tr->kf.predicted(t), q_part);
      est.p += offset;
    }
    peak.offer(tool.v.norm(), t - t_start, target.phase,
               config_.strategy == InterceptStrategy::thesis ? &thesis : nullptr);

    tracking::InterceptStatus status = tracking::InterceptStatus::kTracking;
    if (retreating) {
      status = tracking::InterceptStatus::kAborted;
    } else if (config_.strategy == InterceptStrategy::rendezvous) {
      if (gone && !closed) planner.abort();
      // the point to meet as it is now: TrackTarget leads it (one intercept model, the skill's)
      status = planner.update(est, tool, t, target);
    } else {
      // the thesis strategy through the close (moving with the part) and the lift straight up;
      // the part gone past its window before the fingers close on it: missed
      const bool striking = thesis.phase() == tracking::InterceptPhase::kStrike;
      status = gone && !thesis.closing() ? tracking::InterceptStatus::kAborted
                                         : thesis.update(est, tool, t, target);
      if (config_.base.verbose && !striking && thesis.phase() == tracking::InterceptPhase::kStrike)
        spdlog::info(
            "  {:.2f} s strike at part s {:.3f}: compensation {:.3f} m, move {:.2f} s, v_arm "
            "{:.3f} m/s",
            t - t_start, thesis.strike_made_s(), thesis.strike().compensation_m,
            thesis.strike().move_time_s, tp.v_arm_mps);
    }

    if (target.close_gripper && !closed) {
      closed = true;
      if (!set_gripper(true, g)) {
        io.fail(FailureCause::gripper_failed, "the control core has no gripper attached");
        break;
      }
      if (est.valid) io.grasp_travel_m = belt.s_of(est.p) - s_sensor;
    }
    if (status == tracking::InterceptStatus::kAborted ||
        status == tracking::InterceptStatus::kBadInput) {
      if (!retreating) {
        retreating = true;
        t_retreat = t;
        io.fail(gone ? FailureCause::passed_exit : FailureCause::window_too_short,
                gone ? "missed: the part passed its exit boundary"
                : config_.strategy == InterceptStrategy::rendezvous
                    ? "missed: the rendezvous is not feasible inside the window"
                    : std::string("missed: ") +
                          (*thesis.abort_reason() ? thesis.abort_reason() : "aborted"));
        // straight up to the hover height from where the tool is, at rest (never towards the belt;
        // the hover height was found reachable along the window)
        target.pose = tool.T_base_tool;
        target.pose.translation().z() =
            std::max(tool.T_base_tool.translation().z(), T_grasp.translation().z() + hover_m);
        target.velocity.setZero();
        target.close_gripper = false;
      }
      if (labels) labels->label_phase("retreat");
      track.post_target(to_msg(target, t));
      if (t - t_retreat > kRetreatTimeout || tracking::at_rest_at(tool, target.pose.translation()))
        break;
      continue;
    }
    if (labels)
      labels->label_phase(contact_phase_label(
          target, config_.strategy == InterceptStrategy::thesis ? &thesis : nullptr));
    track.post_target(to_msg(target, t));
    if (config_.base.verbose && t - t_trace >= 0.1) {
      t_trace = t;
      const Eigen::Vector3d pt = tool.T_base_tool.translation(), pg = target.pose.translation();
      spdlog::info(
          "  {:.2f} s phase {} st {}: tool ({:.3f}, {:.3f}, {:.3f}) v {:.3f}, target ({:.3f}, "
          "{:.3f}, {:.3f}) v {:.3f}, part s {:.3f}",
          t - t_start, static_cast<int>(target.phase), static_cast<int>(status), pt.x(), pt.y(),
          pt.z(), tool.v.norm(), pg.x(), pg.y(), pg.z(), target.velocity.head<3>().norm(),
          est.valid ? belt.s_of(est.p) : -9.0);
    }
    // the belt stops once the part is lifted clear: running on through the lift, at 0.1 m/s the
    // thesis's 2.8 s track carried the belt 0.28 m, the feeder's spacing, and each next part was
    // seen farther downstream until one was out of reach (seed 1 at ratio 1.4: parts 23 and 27)
    belt_stop.update(conv, closed, status,
                     tool.T_base_tool.translation().z() - T_grasp.translation().z());
    if (status == tracking::InterceptStatus::kDone) {
      io.lifted = true;
      break;
    }
    if (t - t_start > config_.track_timeout_s) {
      io.fail(FailureCause::timed_out, "interception timed out");
      break;
    }
  }
  io.duration_s = backend_.time_s() - t_start;
  io.peak_tool_speed_mps = peak.speed_mps;
  io.belt_travel_lifting_m = belt_stop.travel_m(conv);
  if (config_.base.verbose) peak.log(track.peak_speed(), v_track);
  (void)cam.deactivate();
  end_intercept(io, closed, g);
  return io;
}

void TrackingCell::run(int parts, RunSummary& summary, const std::atomic<bool>* stop,
                       const RunProgress& progress) {
  GroundTruth* gt = backend_.ground_truth();
  if (gt) gt->set_feed_limit(parts);
  auto& conv = backend_.conveyor();
  const double v_belt = config_.base.belt_speed_mps;
  summary.belt_speed_mps = v_belt;
  summary.velocity_ratio_cap = config_.velocity_ratio;
  summary.strategy = to_string(config_.strategy);
  auto end_early = [&](const std::string& why) {
    summary.stop_reason = why;
    summary.interrupted = true;
  };
  // after a stop while tracking: the belt stands, the fault is reset, the hand lets the part go
  // where it is (it is missed; it rides on when the belt restarts), then straight up and home
  auto recover = [&](RunSummary& sum, const grasp::Grasp& g) {
    auto& core = backend_.core();
    conv.stop();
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
    statics_.recover_from_safety_stop(sum, faults);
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
  double last_progress = backend_.time_s();
  int handled = 0;
  bool have_last = false;
  std::int64_t last_arrival_counts = 0;
  double last_length_m = 0;
  while (handled < parts) {
    if (stop && stop->load()) {
      end_early("interrupted");
      break;
    }
    // 1. wait for a part at the light sensor; the edges the last part makes itself as the rest of
    // it passes the beam (a bracket's legs break it twice; a missed part rides through) are no
    // arrivals: those within its length along the belt of its own edge
    const double wait0 = backend_.time_s();
    auto drop_own_edges = [&] {
      const auto& cs = conv.status();
      while (!arrivals_.empty() && have_last && cs.counts_per_metre > 0 &&
             static_cast<double>(arrivals_.front().counts - last_arrival_counts) /
                     cs.counts_per_metre <
                 last_length_m) {
        if (config_.base.verbose)
          spdlog::info("light-sensor edge at {:.2f} s: the last part itself", arrivals_.front().t);
        arrivals_.pop_front();
      }
    };
    drop_own_edges();
    while (arrivals_.empty() && backend_.time_s() - wait0 < config_.base.arrival_timeout_s) {
      if (stop && stop->load()) break;
      backend_.advance(0.01);
      poll_arrivals();
      drop_own_edges();
      if (progress && backend_.time_s() - last_progress > 1.0) {
        last_progress = backend_.time_s();
        if (gt) summary.parts_fed = gt->parts_fed();
        summary.sim_time_s = backend_.time_s();
        progress(summary);
      }
    }
    if (arrivals_.empty()) {
      end_early((stop && stop->load())
                    ? std::string("interrupted")
                    : fmt::format("no part reached the light sensor for {:.0f} s",
                                  config_.base.arrival_timeout_s));
      break;
    }
    // 2. stop the belt once for the static recognition, where the part is by now (it passed the
    // sensor while the arm was busy, or just now)
    conv.stop();
    const Arrival arrival = arrivals_.front();
    arrivals_.pop_front();
    have_last = true;
    last_arrival_counts = arrival.counts;
    last_length_m = kUnknownPartLength;
    PartRecord rec;
    rec.index = static_cast<int>(summary.parts.size()) + 1;
    rec.arrival_s = arrival.t;
    backend_.advance(config_.base.settle_s);
    // the belt's travel since the encoder showed `counts` [m] (0 while its scale is unknown)
    auto travel_since = [&conv](std::int64_t counts) {
      const auto& cs = conv.status();
      return cs.counts_per_metre > 0
                 ? static_cast<double>(cs.encoder_counts - counts) / cs.counts_per_metre
                 : 0.0;
    };
    const double travel = travel_since(arrival.counts);
    const Eigen::Vector3d pick_point =
        config_.base.pick_point_base + travel * config_.belt.direction;
    statics_.set_pick_point(pick_point);
    TruePart truth;
    int true_id = nearest_true_part(gt, pick_point, &truth);
    if (true_id >= 0) rec.true_type = truth.type;
    perception::Detection det;
    StaticCell::Look seen = statics_.look(rec, det);
    while (seen != StaticCell::Look::found &&
           rec.recognition_attempts < config_.base.recognition_attempts) {
      ++summary.recognition_retries;
      if (seen == StaticCell::Look::unknown && v_belt > 0) {
        // not recognized where it stands: the belt moves it on a little for another view (seed 1
        // part 29, a bracket on its side at the sensor: the Kinect saw its front face and a sliver
        // of its top as two clusters, twice; 4 cm on, a different view)
        conv.start();
        const std::int64_t c0 = conv.status().encoder_counts;
        for (int i = 0;
             i < 200 && conv.status().counts_per_metre > 0 && travel_since(c0) < kRelookNudgeM; ++i)
          backend_.advance(0.01);
        conv.stop();
        backend_.advance(config_.base.settle_s);
        const double moved = travel_since(arrival.counts);
        const Eigen::Vector3d pick_now =
            config_.base.pick_point_base + moved * config_.belt.direction;
        statics_.set_pick_point(pick_now);
        true_id = nearest_true_part(gt, pick_now, &truth);
        if (config_.base.verbose)
          spdlog::info("part {}: belt on {:.3f} m for another look", rec.index, moved - travel);
      }
      seen = statics_.look(rec, det);
    }
    auto let_pass = [&](FailureCause cause, const std::string& why) {
      rec.outcome = PartOutcome::passed;
      record_failure(summary, rec, cause, why);
    };
    grasp::GraspChoice choice;
    PickPlace::PlacePlan plan;
    PickOutcome out;
    double s_exit = 0;
    if (seen == StaticCell::Look::found) {
      det.T_base_part = kinect_correction_ * det.T_base_part;
      if (det.model_index >= 0) {  // the part's length along the belt from its mesh
        const auto& m = recognizer_.db().models[static_cast<std::size_t>(det.model_index)];
        double lo = 1e9, hi = -1e9;
        for (const auto& v : m.mesh.vertices) {
          const double sv = config_.belt.s_of(det.T_base_part * v.cast<double>());
          lo = std::min(lo, sv), hi = std::max(hi, sv);
        }
        if (hi > lo) last_length_m = hi - lo + kEdgeMargin;
      }
    }
    if (seen != StaticCell::Look::found) {
      if (seen == StaticCell::Look::no_frame)
        let_pass(FailureCause::no_kinect_frame, "no Kinect frame");
      else
        let_pass(FailureCause::not_recognized, "recognition: unknown or low confidence");
    } else {
      if (true_id >= 0) statics_.record_pose_error(rec, det, truth.T_base_part);
      choice = pick_place_.select_grasp(det.type, det.T_base_part, -1);
      if (!choice.grasp) {
        let_pass(FailureCause::no_grasp, "no grasp for " + det.type);
      } else if (!pick_place_.plan_place(det.type, choice, det.T_base_part, plan, out)) {
        let_pass(to_cause(out.failure), out.reason);
      } else {
        const double s0 = config_.belt.s_of(det.T_base_part.translation());
        s_exit = reachable_exit(choice.T_tool, s0, hover_height(det.type, choice, det.T_base_part));
        if (s_exit - s0 < 2 * config_.reach_step_m) {
          // the grasp's other equivalents (its symmetry: the hand turned about the approach axis)
          // when the one closest to the wrist now is out of reach here (seed 1 part 29, a bracket
          // flat on its base, in eye in hand); the fingers still clear of the rails, the place
          // replanned
          const Eigen::Matrix3d R_now = kin_.tool_at(measured_q(backend_.core().state())).linear();
          for (const grasp::GraspChoice& c : grasp::OperationDb::equivalents(choice, R_now)) {
            if (!pick_place_.fingers_clear_of_rails(c, c.grasp->opening_m)) continue;
            const double s_c =
                reachable_exit(c.T_tool, s0, hover_height(det.type, c, det.T_base_part));
            PickPlace::PlacePlan plan_c;
            PickOutcome out_c;
            if (s_c - s0 >= 2 * config_.reach_step_m && s_c > s_exit &&
                pick_place_.plan_place(det.type, c, det.T_base_part, plan_c, out_c)) {
              choice = c;
              plan = plan_c;
              s_exit = s_c;
            }
          }
        }
        if (config_.base.verbose)
          spdlog::info(
              "part {}: {} recognized at s = {:.3f} m, grasp z {:.3f} m; reachable up to s = "
              "{:.3f} m",
              rec.index, det.type, s0, choice.T_tool.translation().z(), s_exit);
        if (s_exit - s0 < 2 * config_.reach_step_m)
          let_pass(FailureCause::unreachable, "the grasp is out of reach on the belt");
      }
    }
    if (rec.cause == FailureCause::none) {
      // 3. track and intercept on the moving belt
      ++rec.grasp_attempts;
      if (gt) gt->label_phase("track start");
      const InterceptOutcome io = intercept(det.T_base_part, choice, s_exit);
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
            rec.index, det.type, io.failure.empty() ? "lifted" : io.failure, io.duration_s,
            io.frames, io.fused, io.peak_tool_speed_mps, io.grasp_travel_m);
      if (io.object_detected) ++summary.parts_picked;
      if (io.lifted && io.object_detected) {
        // 4. the place as the static cell does it; the belt stands meanwhile (one part at a time)
        conv.stop();
        const double t_place = backend_.time_s();
        PickOutcome po;
        check_held(rec, plan, po, summary);
        if (pick_place_.place_held(*choice.grasp, plan, po)) {
          statics_.resolve_placement(rec, true_id, t_place);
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
      } else {
        rec.outcome = is_missed(io.cause) ? PartOutcome::missed : PartOutcome::passed;
        record_failure(summary, rec, io.cause, io.failure);
        if (backend_.core().core_state() == control::CoreState::fault) {
          recover(summary, *choice.grasp);
        } else {
          std::string why;
          if (!pick_place_.go_initial(&why)) {
            spdlog::warn("back to the initial point failed: {}", why);
            if (backend_.core().core_state() != control::CoreState::idle)
              recover(summary, *choice.grasp);
          }
        }
      }
    }
    if (backend_.core().core_state() == control::CoreState::fault) {
      if (choice.grasp)
        recover(summary, *choice.grasp);
      else
        statics_.recover_from_safety_stop(summary, backend_.core().faults());
    }
    if (backend_.core().core_state() != control::CoreState::idle) {
      end_early(fmt::format("the cell does not recover from the stop (core {}, faults: {})",
                            control::to_string(backend_.core().core_state()),
                            control::describe_safety_flags(backend_.core().faults())));
      statics_.finish_part(summary, rec);
      break;
    }
    poll_arrivals();
    // 5. the belt runs for the next part
    (void)conv.set_speed(v_belt);
    conv.start();
    statics_.finish_part(summary, rec);
    ++handled;
    if (progress) progress(summary);
  }
  statics_.finish_run(summary);
}

}  // namespace trackpick::cell
