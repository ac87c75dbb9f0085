#include "trackpick/cell/eye_in_hand_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <filesystem>
#include <limits>
#include <optional>

#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/tracking/pose_modification.hpp"

namespace trackpick::cell {

namespace {

constexpr std::size_t kMaxPartPoints = 400;  // mesh vertices projected for the ROI
constexpr int kMaxFramesWritten = 300;       // diagnostics
// joint 6: its ±100° caps the tool-down height over the belt (data/cell.yaml), the joint the
// tracking skill's catch-up drives into its limit when the follow pose is high
constexpr int kTiltJoint = 5;
constexpr double kTailMargin = 0.02;  // the part's upstream end this far past the beam [m]; assumed
constexpr double kBeltStartup = 0.2;  // the belt up to speed after its restart [s]; assumed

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

tracking::KalmanParams eye_in_hand_kalman(const tracking::KalmanParams& base,
                                          const EyeInHandConfig& eih) {
  tracking::KalmanParams kp = base;
  kp.sigma_v0_lateral_mps = eih.sigma_v_lateral_mps;
  kp.q_lateral = std::min(kp.q_lateral, eih.sigma_v_lateral_mps * eih.sigma_v_lateral_mps);
  return kp;
}

EyeInHandCell::EyeInHandCell(CellBackend& backend, perception::Recognizer& recognizer,
                             PickPlace& pick_place, TrackingCellConfig config, EyeInHandConfig eih)
    : TrackingCell(backend, recognizer, pick_place, std::move(config)),
      eih_(std::move(eih)),
      webcam_seg_(eih_.webcam),
      edge_(eih_.edge) {
  if (!(eih_.roi_margin_px >= 0) || !(eih_.sigma_webcam_m > 0) ||
      !(eih_.max_yaw_correction_deg > 0) || !(eih_.view_tol_m > 0) ||
      !(eih_.sigma_recognized_m > 0) || !(eih_.sigma_v_lateral_mps > 0) ||
      !(eih_.follow_lead_m >= 0) || !(eih_.finger_clearance_m >= 0) ||
      !(eih_.blob_area_ratio > 0 && eih_.blob_area_ratio <= 1) || eih_.policy.min_updates < 1 ||
      !(eih_.close_speed_tol_mps > 0) || !(eih_.close_wait_s >= 0))
    throw Error(
        "eye-in-hand cell: roi_margin_px >= 0, sigma_webcam_m > 0, max_yaw_correction_deg > 0, "
        "view_tol_m > 0, "
        "sigma_recognized_m > 0, sigma_v_lateral_mps > 0, follow_lead_m >= 0, finger_clearance_m "
        ">= 0, blob_area_ratio in (0, 1], policy.min_updates >= 1, "
        "close_speed_tol_mps > 0, close_wait_s >= 0");
  if (!eih_.frame_dir.empty()) std::filesystem::create_directories(eih_.frame_dir);
}

InterceptOutcome EyeInHandCell::intercept(const Pose& T_base_part, const grasp::GraspChoice& choice,
                                          double s_exit) {
  InterceptOutcome io;
  GroundTruth* labels = backend_.ground_truth();  // the phase labels of the part contacts (sim)
  io.webcam_updates = 0;
  last_grasp_valid_ = false;
  const grasp::Grasp& g = *choice.grasp;
  const grasp::GraspChoice& chosen = choice;  // (plan_view's own `choice` is its candidates')
  auto& core = backend_.core();
  auto& conv = backend_.conveyor();
  auto& cam = backend_.webcam();
  const double v_belt = config_.base.belt_speed_mps;
  tracking::BeltFrame belt = config_.belt;
  belt.s_exit = s_exit;
  // the taught grasp, raised where the fingertips would come too close to the moving belt (as
  // the eye-to-hand cell), then revised by the revision database (past grasps of this type and
  // stable pose, §6.3.2)
  Pose T_taught = choice.T_tool;
  T_taught.translation().z() =
      std::max(T_taught.translation().z(), belt.surface_z + config_.min_tool_height_m);
  Pose T_grasp = pick_place_.revised_grasp(
      PostPickContext{g.part, g.stable_pose, T_base_part, T_taught, T_taught});
  T_grasp.translation().z() =
      std::max(T_grasp.translation().z(), belt.surface_z + config_.min_tool_height_m);
  const Pose T_part_tool = T_base_part.inverse() * T_grasp;
  const Pose T_part_tool_taught = T_base_part.inverse() * T_taught;
  const Eigen::Quaterniond q_part(T_base_part.linear());
  const Eigen::Matrix3d R_part = T_base_part.linear();
  const double s_sensor = belt.s_of(config_.base.pick_point_base);
  const double belt_yaw = std::atan2(belt.direction.y(), belt.direction.x());
  // the part's mesh (for the ROI) and its top above the belt (the plane of the webcam's blob)
  part_points_.clear();
  part_mesh_ = nullptr;
  double top_z = belt.surface_z;
  for (const auto& m : recognizer_.db().models) {
    if (m.name != g.part) continue;
    part_mesh_ = &m.mesh;
    const std::size_t stride = std::max<std::size_t>(1, m.mesh.vertices.size() / kMaxPartPoints);
    for (std::size_t i = 0; i < m.mesh.vertices.size(); i += stride) {
      part_points_.push_back(m.mesh.vertices[i].cast<double>());
      top_z = std::max(top_z, (T_base_part * part_points_.back()).z());
    }
  }
  if (part_points_.empty()) {
    io.fail(FailureCause::no_grasp, "eye in hand: no mesh of " + g.part + " in the model database");
    return io;
  }
  const double part_height = top_z - belt.surface_z;
  const hal::Intrinsics in = cam.intrinsics();
  tracking::CameraIntrinsics K;
  K.fx = in.fx, K.fy = in.fy, K.cx = in.cx, K.cy = in.cy, K.width = in.width, K.height = in.height;
  if (!K.valid()) {
    io.fail(FailureCause::device_unavailable, "webcam: no valid intrinsics");
    return io;
  }
  const Pose T_flange_webcam = backend_.T_flange_webcam();
  const Pose T_tool_flange = backend_.model().T_flange_tool.inverse();
  const cv::Rect full(0, 0, K.width, K.height);

  // the follow pose over the part at `p` (origin) with the calibration rotation: the grasp raised
  // by the hover height, shifted so that the webcam's optical axis meets the part's centre (the
  // webcam sits beside the palm: over the grasp the part would show at the lower image border),
  // and led downstream along the belt by the follow lead (the part comes to the hand)
  double follow_h = config_.hover_height_m;  // lowered below where the wrist nears its limit
  // (the share of that shift: the least of 0, 1/4 .. 1 that keeps the whole part inside the image
  // with a border, chosen at the arrival: the less the tool is off the grasp, the shorter the way
  // to it under the velocity-ratio cap)
  double view_share = 1.0;
  auto view_pose = [&](const Pose& T_cmd, const Eigen::Vector3d& p) {
    Pose T = T_cmd;
    T.translation().z() += follow_h;
    Eigen::Vector3d hit;
    if (tracking::intersect_plane(K, T * T_tool_flange * T_flange_webcam, K.cx, K.cy, top_z, hit)) {
      const Pose T_bp = part_pose(q_part, p);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (const auto& q : part_points_) c += T_bp * q;
      c /= static_cast<double>(part_points_.size());
      T.translation().head<2>() += view_share * (c - hit).head<2>();
    }
    T.translation() += eih_.follow_lead_m * belt.direction;
    return T;
  };
  auto choose_view_share = [&](const Pose& T_cmd, const Eigen::Vector3d& p) {
    const Pose T_bp = part_pose(q_part, p);
    const double b = eih_.view_border_px;
    for (double share : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      view_share = share;
      const Pose T_webcam_base = (view_pose(T_cmd, p) * T_tool_flange * T_flange_webcam).inverse();
      bool in_view = true;
      for (const auto& q : part_points_) {
        const Eigen::Vector3d pc = T_webcam_base * (T_bp * q);
        const Eigen::Vector2d uv = pc.z() > 0.02 ? K.project(pc) : Eigen::Vector2d(-1e9, -1e9);
        if (uv.x() < b || uv.y() < b || uv.x() > K.width - 1 - b || uv.y() > K.height - 1 - b) {
          in_view = false;
          break;
        }
      }
      if (in_view) return;
    }
    view_share = 1.0;
  };

  tracking::RendezvousParams rp = rendezvous_params();
  rp.bound_slack = eih_.bound_slack;
  rp.hover_pos_tol_m = eih_.descend_pos_tol_m;
  // the tool speed while tracking: the table 4-1 limit, capped at the velocity ratio × the belt
  // speed; the planner's bound takes one relative speed for every direction, the one across the
  // belt (the descent), sqrt(v_track² − v²)
  const double v_track = config_.tracking_speed(v_belt);
  const double v_across = std::sqrt(std::max(0.0, v_track * v_track - v_belt * v_belt));
  if (!(v_across > 0)) {
    io.fail(FailureCause::window_too_short,
            fmt::format(
                "missed: a tool speed of {:.3f} m/s does not catch up with the belt at {:.3f} m/s",
                v_track, v_belt));
    return io;
  }
  rp.limits.v_max_mps = v_belt + v_across;
  // from the last update to the end of the close: the descent from the follow height h across the
  // belt's motion, the velocity matching, the close
  auto t_grasp = [&](double h) {
    return tracking::rest_to_rest_time(h, v_across, config_.rendezvous.limits.a_max_mps2) +
           eih_.grasp_slack_s + config_.close_time_s;
  };

  // 1. open to the grasp's opening (the belt still stands)
  {
    std::string why;
    if (!open_hand(g, why)) {
      io.fail(FailureCause::gripper_failed, "gripper open: " + why);
      return io;
    }
  }
  // 2. the belt moves on; the arm goes straight over the part (no pre-pick pose) and follows it
  if (!cam.active() && cam.activate() != hal::Result::kOk) {
    io.fail(FailureCause::device_unavailable, "webcam cannot be activated");
    return io;
  }
  (void)conv.set_speed(v_belt);
  conv.start();
  const double t_start = backend_.time_s();
  // the light-sensor edges this part makes itself as the rest of it passes the beam (a bracket's
  // legs break it twice) are no arrivals: those until its upstream end is past the sensor
  double s_tail = std::numeric_limits<double>::infinity();
  for (const auto& q : part_points_) s_tail = std::min(s_tail, belt.s_of(T_base_part * q));
  const double t_tail_clear =
      t_start + kBeltStartup + std::max(0.0, s_sensor - s_tail + kTailMargin) / v_belt;
  auto poll_new_arrivals = [&] {
    poll_arrivals();
    while (!arrivals_.empty() && arrivals_.front().t < t_tail_clear) {
      if (config_.base.verbose)
        spdlog::info("  light-sensor edge at {:.2f} s: the tracked part itself",
                     arrivals_.front().t - t_start);
      arrivals_.pop_front();
    }
  };
  // the part's state: the recognized position (belt stopped), the encoder's speed, the webcam
  // a part carried by the belt does not move across it: its velocity is the belt's, along the
  // belt (the encoder's); the webcam's corrections go to the position, never to a lateral drift
  // that the seconds without updates during the descent would integrate (seed 1 under the
  // faults: 10-20 mm across the belt at the close)
  tracking::BeltKalman kf(eye_in_hand_kalman(config_.kalman, eih_), belt.direction);
  kf.init(t_start, T_base_part.translation(), Eigen::Vector3d::Zero(), eih_.sigma_recognized_m);
  // diagnostics (-v, simulation only): the estimate against the true part nearest to it
  auto log_truth = [&](const char* what, const Eigen::Vector3d& p_est, double t_rel) {
    const GroundTruth* gt = backend_.ground_truth();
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
            Eigen::AngleAxisd(R_part.transpose() * tp.T_base_part.linear()).angle() * 180.0 / M_PI;
      }
    }
    spdlog::info(
        "  {} {:.2f} s: estimate - truth ({:+.1f}, {:+.1f}, {:+.1f}) mm, {:.1f} deg (body {}), "
        "filter speed {:.4f} m/s",
        what, t_rel, 1e3 * d.x(), 1e3 * d.y(), 1e3 * d.z(), angle, id,
        kf.predicted(kf.time()).v.norm());
  };
  EncoderSpeed enc(config_.encoder_window_s);
  auto feed_encoder = [&](double t) {
    const auto& cs = conv.status();
    double t_mid = 0, v = 0;
    if (enc.add(t, cs.encoder_counts, cs.counts_per_metre, t_mid, v))
      (void)kf.update_encoder(t_mid, v);
  };
  // the move overhead (no pre-pick pose): as soon as the recognition gives the part, a joint move
  // at the full tool speed (table 4-1, the static transfers' cap) to the follow pose over where
  // the part will be when the arm arrives, aimed a little downstream of it (the part catches up
  // while the tool takes up the belt speed from rest: v²/2a plus the jerk ramp); the lead from the
  // move's own planned duration (restarted with the refined lead until it agrees). Before the arm
  // moves: the follow pose keeps joint 6 inside its limit by a margin (lowered over the grasp
  // where needed), the follow poses stay reachable without a jump along the belt up to the end of
  // the grasp, and the joint-space path stays above the belt (else the straight line)
  {
    const Eigen::Vector3d p0 = T_base_part.translation();
    const double a_tool = config_.rendezvous.limits.a_max_mps2;
    const double x_ahead = v_belt * v_belt / (2 * a_tool) + eih_.takeover_lead_s * v_belt;
    // from the arrival to the end of the close, following at height h
    auto t_after = [&](double h) {
      return eih_.policy.min_updates * eih_.policy.min_interval_s + t_grasp(h);
    };
    const control::JointMotionLimits jl = control::JointMotionLimits::from_model(backend_.model());
    const robot::RobotModel& model = backend_.model();
    const control::JointVector q_now = measured_q(core.state());
    const double z_now = kin_.tool_at(q_now).translation().z();
    auto inside = [&](const control::JointVector& q, double margin) {
      for (int i = 0; i < control::kDof; ++i) {
        const auto& j = model.joints[static_cast<std::size_t>(i)];
        const double m = i == kTiltJoint ? std::max(margin, eih_.track_joint_margin_rad)
                                         : eih_.track_joint_margin_rad;
        if (q[i] < j.lower + m || q[i] > j.upper - m) return false;
      }
      return true;
    };
    // the follow poses as the part goes on from the arrival to the end of the grasp, IK
    // warm-started like the tracking skill's: no joint near its limit, no jump
    auto track_ok = [&](const control::JointVector& q_arrive, const Eigen::Vector3d& p_aim) {
      control::JointVector q = q_arrive, next;
      const double travel = v_belt * t_after(follow_h);
      const int n = std::max(1, static_cast<int>(std::ceil(travel / 0.02)));
      for (int k = 1; k <= n; ++k) {
        const Eigen::Vector3d p = p_aim + (travel * k / n) * belt.direction;
        if (kin_.solve(view_pose(part_pose(q_part, p) * T_part_tool, p), q, next) !=
                control::IkOutcome::ok ||
            !inside(next, 0.0) || (next - q).cwiseAbs().maxCoeff() > 0.3) {
          if (config_.base.verbose) {
            std::string qs;
            for (int i = 0; i < control::kDof; ++i) qs += fmt::format(" {:+.3f}", next[i]);
            spdlog::info("  follow track fails {} cm on (h {:.2f}): q{} jump {:.3f}",
                         100 * travel * k / n, follow_h, qs, (next - q).cwiseAbs().maxCoeff());
          }
          return false;
        }
        q = next;
      }
      return true;
    };
    // the first follow height tried: the cell's hover height, or where the open fingertips are
    // hover_clearance_m above the part's top if that is higher (a hexbar standing on end)
    grasp::GraspChoice c_part = chosen;
    c_part.T_tool = T_base_part * T_part_tool;
    const double h_top = pick_place_.part_top_above_fingertips(g.part, c_part, T_base_part) +
                         eih_.finger_clearance_m;
    const double h_first =
        std::max(config_.hover_height_m, std::ceil(h_top / 0.005 - 1e-6) * 0.005);
    struct ViewPlan {
      Pose T = Pose::Identity();
      control::JointVector q = control::JointVector::Zero();
      double s_arrive = 0;
    };
    std::string why;
    auto plan_view = [&](double lead, ViewPlan& vp) {
      const Eigen::Vector3d p_arr = p0 + lead * v_belt * belt.direction,
                            p_aim = p_arr + x_ahead * belt.direction;
      vp.s_arrive = belt.s_of(p_arr);
      // the window must hold the updates and the grasp from the lowest follow height at least
      auto fits = [&](double h) {
        return vp.s_arrive + v_belt * t_after(h) <= s_exit - rp.exit_margin_m;
      };
      if (!fits(eih_.min_follow_height_m)) {
        why = fmt::format(
            "missed: the window is too short for the webcam tracking (over the part at s = {:.2f} "
            "m after {:.1f} s, "
            "reachable up to {:.2f} m)",
            vp.s_arrive, lead, s_exit);
        return false;
      }
      // the follow pose over the part at the arrival; of its IK solutions (the wrist configurations
      // the seeds of solve_via_point lead to) the quickest to reach from here that keeps joint 6
      // the follow margin inside its limits, at the highest follow height that has one, else the
      // one with the most joint-6 margin; and the follow track along the belt from it; a height
      // whose descent the window cannot hold is skipped (a part recognized downstream after a
      // long cycle is followed lower: at ratio 1.2 the 6 cm descent takes 1.9 s)
      const Pose T_g = part_pose(q_part, p_aim) * T_part_tool;
      const auto& j6 = model.joints[kTiltJoint];
      struct Candidate {
        ViewPlan plan;
        double h = -1, share = 1.0;
      };
      QuickestChoice<Candidate> choice;
      int n_fit = 0, n_finger = 0;  // heights the window holds; of them, those a finger blocks
      double h_fit = -1;            // the highest of them
      for (double h = h_first; h >= eih_.min_follow_height_m - 1e-9; h -= 0.01) {
        if (!fits(h)) continue;
        ++n_fit;
        if (h_fit < 0) h_fit = h;
        follow_h = h;
        choose_view_share(T_g, p_aim);
        const Pose T = view_pose(T_g, p_aim);
        // the open fingers clear the part (a hexbar standing on end reaches above them at the
        // lowered heights: seed 1 parts 8, 23, 35 at ratio 1.2 were pushed over) at the view pose
        // and on the way from it to over the grasp
        const Pose T_bp_arr = part_pose(q_part, p_arr);
        grasp::GraspChoice c_arr = chosen;
        c_arr.T_tool = T_bp_arr * T_part_tool;
        const Eigen::Vector3d d = T.translation() - c_arr.T_tool.translation();
        if (!fingers_clear_aside(g.part, c_arr, T_bp_arr, d.z(), d, eih_.finger_clearance_m)) {
          if (config_.base.verbose)
            spdlog::info(
                "  follow height {:.3f} m: the open fingers would come within {:.3f} m of the part "
                "(its top {:.3f} m above the fingertips)",
                h, eih_.finger_clearance_m, h_top - eih_.finger_clearance_m);
          ++n_finger;
          continue;
        }
        // ... and on the last third of the joint move there
        auto arrival_clear = [&](const control::JointVector& q) {
          return holds_on_joint_line(kin_, q_now, q, 20, 14, 20, [&](const Pose& T_tool) {
            grasp::GraspChoice c_k = chosen;
            c_k.T_tool = T_tool;
            return fingers_clear_at(g.part, c_k, T_bp_arr, 0.0, belt.direction, 0.0,
                                    eih_.finger_clearance_m);
          });
        };
        bool joints_ok = false, arrival_blocked = false;
        for (const SeededIk& sol : tool_down_solutions(kin_, model, T, q_now)) {
          const control::JointVector& q = sol.q;
          if (!inside(q, 0.0) || !track_ok(q, p_aim)) continue;
          joints_ok = true;
          if (!arrival_clear(q)) {
            if (config_.base.verbose)
              spdlog::info(
                  "  follow height {:.3f} m: an open finger would touch the part on the way there",
                  h);
            arrival_blocked = true;
            continue;
          }
          const double margin = std::min(j6.upper - q[kTiltJoint], q[kTiltJoint] - j6.lower);
          choice.offer({{T, q, vp.s_arrive}, h, view_share}, joint_move_time(jl, q_now, q),
                       margin >= eih_.follow_joint_margin_rad, margin);
        }
        if (joints_ok && arrival_blocked && !choice.found()) ++n_finger;
        if (choice.have_best) break;
      }
      if (!choice.found()) {
        why = n_finger > 0 && n_finger == n_fit ? fmt::format(
                                                      "missed: an open finger would touch the part "
                                                      "at every follow height the window holds "
                                                      "({:.2f} m down to {:.2f} m over the grasp)",
                                                      h_fit, eih_.min_follow_height_m)
                                                : "missed: no follow pose over the part keeps the "
                                                  "joints inside their limits along the belt";
        return false;
      }
      // the quickest at the first height that has one (the heights go down), else the most joint-6
      // margin
      follow_h = choice.chosen().h;
      view_share = choice.chosen().share;
      vp.T = choice.chosen().plan.T;
      vp.q = choice.chosen().plan.q;
      return true;
    };
    auto give_up = [&](const std::string& reason, FailureCause cause) {
      if (core.core_state() == control::CoreState::active) {
        core.request_stop();
        for (int i = 0; i < 400 && core.core_state() != control::CoreState::idle; ++i)
          backend_.advance(0.005);
      }
      io.fail(cause, reason);
      io.duration_s = backend_.time_s() - t_start;
      conv.stop();
      (void)cam.deactivate();
    };
    // first lead: the slowest joint rest to rest, or the tool at its limit, to the pose over the
    // part now
    double lead = 0;
    {
      ViewPlan now;
      if (!plan_view(0.0, now)) return give_up(why, FailureCause::unreachable), io;
      lead = joint_move_time(jl, q_now, now.q);
      lead =
          std::max(lead, tracking::rest_to_rest_time(
                             (now.T.translation() - tool_state().T_base_tool.translation()).norm(),
                             config_.rendezvous.limits.v_max_mps, a_tool));
    }
    ViewPlan vp;
    if (!plan_view(lead, vp)) return give_up(why, FailureCause::unreachable), io;
    if (config_.base.verbose) {
      std::string dq;
      for (int i = 0; i < control::kDof; ++i)
        dq += fmt::format(
            " {:+.2f}/{:.2f}", vp.q[i] - q_now[i],
            tracking::rest_to_rest_time(std::abs(vp.q[i] - q_now[i]), jl.v_max[i], jl.a_max[i]));
      spdlog::info("  to the part: first lead {:.2f} s, dq/t{}, tool {:.3f} m", lead, dq,
                   (vp.T.translation() - tool_state().T_base_tool.translation()).norm());
    }
    // the joint-space path above the belt: the tool never below the lower of its two ends
    const double z_low = std::min(z_now, vp.T.translation().z()) - 0.01;
    const bool joint_path =
        holds_on_joint_line(kin_, q_now, vp.q, 20, 1, 20,
                            [&](const Pose& T_tool) { return T_tool.translation().z() >= z_low; });
    std::array<std::optional<control::JointMove>, 3> jmoves;
    std::array<std::optional<control::CartesianMove>, 3> lmoves;
    std::uint64_t finished0 = 0;
    const char* move_error = "";
    for (std::size_t k = 0; k < jmoves.size(); ++k) {
      const double t_k = backend_.time_s();
      bool ok = false;
      if (joint_path) {
        auto& mv = jmoves[k].emplace(jl);
        mv.set_tool_speed_limit(config_.rendezvous.limits.v_max_mps);
        ok = mv.set_target(vp.q, pick_place_.config().speed_factor) && core.start(mv);
        move_error = mv.error();
      } else {
        auto& mv = lmoves[k].emplace(jl);
        ok = mv.set_target(vp.T, pick_place_.config().speed_factor) && core.start(mv);
        move_error = mv.error();
      }
      if (!ok)
        return give_up(std::string("to the part: ") + (*move_error ? move_error : "refused"),
                       FailureCause::motion_failed),
               io;
      backend_.advance(0.002);
      feed_encoder(backend_.time_s());
      finished0 = core.skills_finished();  // a preempted move counts as finished
      const double arrive = t_k + (joint_path ? jmoves[k]->duration() : lmoves[k]->duration());
      if (k + 1 == jmoves.size() || std::abs(arrive - (t_start + lead)) * v_belt < 0.003) break;
      lead = arrive - t_start;
      if (!plan_view(lead, vp)) return give_up(why, FailureCause::unreachable), io;
    }
    control::SkillStatus st = control::SkillStatus::running;
    while (backend_.time_s() - t_start < config_.track_timeout_s) {
      backend_.advance(config_.step_s);
      feed_encoder(backend_.time_s());
      poll_new_arrivals();
      const control::RobotState rs = core.state();
      if (rs.skills_finished > finished0 || rs.state == control::CoreState::fault) {
        // the core holds after the move (its status is the hold's by the next cycles): done when
        // the tool is at the target
        st = rs.state != control::CoreState::fault &&
                     (tool_state().T_base_tool.translation() - vp.T.translation()).norm() < 0.005
                 ? control::SkillStatus::done
                 : control::SkillStatus::failed;
        break;
      }
    }
    if (st != control::SkillStatus::done) {
      io.fail(FailureCause::motion_failed,
              std::string("to the part: ") + (*move_error ? move_error : "did not finish") +
                  fmt::format(" (status {}, after {:.2f} s)", static_cast<int>(st),
                              backend_.time_s() - t_start));
      // on the time-out the move still runs: the core must let go of it before it goes out of
      // scope (a skill lives until it finished, ControlCore::start)
      release_core();
      (void)cam.deactivate();
      return io;
    }
    // an abort retreats straight up to the follow height (reachable along the belt), never to the
    // planner's default retreat height (above the arm's tool-down reach over the belt)
    rp.hover_height_m = follow_h;
    rp.retreat_height_m = vp.T.translation().z() - belt.surface_z;
    if (config_.base.verbose)
      spdlog::info(
          "  over the part after {:.2f} s ({}, lead {:.2f} s), follow height {:.3f} m, view shift "
          "share {:.2f}, joint 6 {:.3f} rad (IK {:.3f})",
          backend_.time_s() - t_start, joint_path ? "joint move" : "line", lead, follow_h,
          view_share, core.state().q[5], vp.q[5]);
  }
  control::ToolMotionLimits tool_limits;
  tool_limits.v_max = v_track;
  tool_limits.a_max = config_.rendezvous.limits.a_max_mps2;
  control::TrackTarget track(control::JointMotionLimits::from_model(backend_.model()), tool_limits,
                             0.5);
  if (!core.start(track)) {
    (void)cam.deactivate();
    io.fail(FailureCause::motion_failed, "the core refused the tracking skill");
    return io;
  }
  tracking::RendezvousPlanner planner(rp, belt);
  bool planner_on = false;
  // the thesis strategy (§7.2, Fig. 7.8): after the webcam updates (the part's y decides when they
  // end) one prediction and the fast move to hold it, as eye to hand; then the close moving with
  // the part and the lift straight up (the eye-to-hand cell's)
  const bool thesis_mode = config_.strategy == InterceptStrategy::thesis;
  tracking::ThesisParams tp = config_.thesis;
  tp.strike_s_m = -std::numeric_limits<double>::infinity();  // the strike at the last update,
  // from directly over the grasp at the follow height (the view pose is beside it: the straight
  // strike from there swept a finger onto a bracket's leg, a following-error stop)
  tp.hover_height_m = follow_h;
  tp.align_tol_m = eih_.descend_pos_tol_m;
  tp.close_speed_tol_mps = eih_.close_speed_tol_mps;  // the close once the tool moves with the part
  tp.close_wait_s = eih_.close_wait_s;
  tp.v_arm_mps = std::min(tp.v_arm_mps, v_track);
  tp.a_arm_mps2 =
      tool_limits.a_max;  // the fast move and the speed-up under the part: TrackTarget's
  tp.j_arm_mps3 = tool_limits.j_max;
  tp.exit_margin_m = rp.exit_margin_m;
  tp.retreat_height_m = rp.retreat_height_m;
  tp.close_time_s = config_.close_time_s;
  tp.lift_height_m = config_.lift_height_m;
  tracking::ThesisInterceptor thesis(tp, belt);
  bool thesis_on = false;  // the thesis strategy has the arm (strike, close, lift)
  auto thesis_step = [&](const tracking::PartEstimate& e, const tracking::ToolState& tl, double tn,
                         tracking::MotionTarget& target) {
    const tracking::InterceptStatus st = thesis.update(e, tl, tn, target);
    if (st == tracking::InterceptStatus::kAborted || st == tracking::InterceptStatus::kBadInput)
      if (io.failure.empty())
        io.fail(
            FailureCause::window_too_short,
            std::string("missed: ") + (*thesis.abort_reason() ? thesis.abort_reason() : "aborted"));
    if (config_.base.verbose && st != tracking::InterceptStatus::kAborted &&
        thesis.strike_made_t() == tn)
      spdlog::info(
          "  {:.2f} s strike at part s {:.3f}: compensation {:.3f} m, move {:.2f} s, v_arm {:.3f} "
          "m/s",
          tn - t_start, thesis.strike_made_s(), thesis.strike().compensation_m,
          thesis.strike().move_time_s, tp.v_arm_mps);
    return st;
  };
  tracking::EyeInHandPolicy policy(eih_.policy);
  std::vector<double> yaw_corrections;
  Eigen::Matrix3d R_c = Eigen::Matrix3d::Identity();
  Eigen::Vector3d view_offset =
      Eigen::Vector3d::Constant(1e3);       // follow pose − part origin (none yet)
  std::deque<tracking::ToolState> history;  // the tool over the last second (flange at capture)
  bool closed = false, retreating = false;
  BeltStopOnLift belt_stop;
  double t_retreat = 0, t_trace = -1;
  SpeedPeak peak;
  Pose T_close_part = T_base_part, T_close_cmd = T_grasp;
  tracking::MotionTarget target;
  target.pose = T_grasp;
  target.pose.translation().z() += follow_h;

  // one webcam frame: segment the part in the ROI of its projected mesh, locate it, offer the
  // update; the Hough belt edge in the upper image → R_c
  auto process_frame = [&](double tf) {
    const tracking::BeltState sf = kf.predicted(tf);
    const tracking::ToolState* tool_f = nullptr;
    for (const auto& h : history)
      if (!tool_f || std::abs(h.t - tf) < std::abs(tool_f->t - tf)) tool_f = &h;
    if (!tool_f || std::abs(tool_f->t - tf) > 0.02) return;
    const Pose T_bp_f = part_pose(q_part, sf.p);
    // the tool near the follow pose (the view over the part), in the frame moving with the part
    if ((tool_f->T_base_tool.translation() - (sf.p + view_offset)).head<2>().norm() >
        eih_.view_tol_m)
      return;
    const Pose T_base_flange = tool_f->T_base_tool * T_tool_flange;
    const Pose T_base_webcam = T_base_flange * T_flange_webcam;
    const Pose T_webcam_base = T_base_webcam.inverse();
    double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
    for (const auto& p : part_points_) {
      const Eigen::Vector3d pc = T_webcam_base * (T_bp_f * p);
      if (pc.z() < 0.02) return;
      const Eigen::Vector2d uv = K.project(pc);
      u0 = std::min(u0, uv.x()), v0 = std::min(v0, uv.y()), u1 = std::max(u1, uv.x()),
      v1 = std::max(v1, uv.y());
    }
    const double m = eih_.roi_margin_px;
    const cv::Rect roi(static_cast<int>(std::floor(u0 - m)), static_cast<int>(std::floor(v0 - m)),
                       static_cast<int>(std::ceil(u1 - u0 + 2 * m)),
                       static_cast<int>(std::ceil(v1 - v0 + 2 * m)));
    const cv::Rect inside = roi & full;
    const cv::Mat rgb(K.height, K.width, CV_8UC3, webcam_frame_.rgb.data.data());
    bool used = false;
    // the whole part in view (a cut part's centroid moves with the image border)
    if (inside.area() >= 0.95 * roi.area() && inside.area() > 0) {
      webcam_seg_.set_roi(inside);
      tracking::WebcamBlob blob;
      tracking::Detection d;
      if (webcam_seg_.segment(rgb, blob) == tracking::WebcamStatus::kOk &&
          tracking::locate_from_webcam(blob, K, T_base_flange, T_flange_webcam, belt.surface_z,
                                       part_height, tf, d) == tracking::WebcamStatus::kOk) {
        ++io.frames;
        // where the blob's point sits on the part: the part's mesh as the webcam sees it at the
        // predicted pose (its silhouette's centroid on the same plane); the vector to the origin
        // does not depend on the prediction's error, only on the view
        Eigen::Vector2d c_px;
        Eigen::Vector3d p_blob;
        Eigen::Vector3d offset = Eigen::Vector3d::Constant(NAN);
        double sil_area = 0;
        // a blob far from the area the part's silhouette has there is a part of it (the segment
        // of an edge, a part cut by the fingers' shadow): its centroid is not the part's (seed 1
        // part 8 at ratio 1.2: 358 px against ~10^4, 30 mm off)
        if (silhouette_centroid(K, T_webcam_base, T_bp_f, inside, c_px, sil_area) &&
            blob.area_px >= eih_.blob_area_ratio * sil_area &&
            blob.area_px * eih_.blob_area_ratio <= sil_area &&
            tracking::intersect_plane(K, T_base_webcam, c_px.x(), c_px.y(), top_z, p_blob))
          offset = sf.p - p_blob;
        else if (config_.base.verbose)
          spdlog::info(
              "  webcam {:.3f} s: blob {:.0f} px against the silhouette's {:.0f} px: no "
              "measurement",
              tf - t_start, blob.area_px, sil_area);
        if (offset.allFinite()) {
          const Eigen::Vector3d z = d.p_base + offset;
          if (config_.base.verbose)
            spdlog::info(
                "  webcam {:.3f} s: innovation ({:+.1f}, {:+.1f}, {:+.1f}) mm, blob {:.0f} px / "
                "{:.0f} (mesh {:.0f}, {:.0f} / blob {:.0f}, {:.0f})",
                tf - t_start, 1e3 * (z - sf.p).x(), 1e3 * (z - sf.p).y(), 1e3 * (z - sf.p).z(),
                blob.area_px, sil_area, c_px.x(), c_px.y(), blob.centroid_px.x(),
                blob.centroid_px.y());
          // an update counts once the filter fused it (one its gate refused is no tracking update:
          // seed 1 part 8 under the faults went down on two)
          const double jump = (z - sf.p).norm();
          if (policy.update_due(tf) && jump <= eih_.policy.max_jump_m &&
              kf.update_position(tf, z, eih_.sigma_webcam_m) == tracking::KalmanStatus::kFused &&
              policy.offer(tf, jump)) {
            ++io.webcam_updates;
            ++io.fused;
            used = true;
          }
        }
      }
    }
    // moving calibration: the belt direction in the image as the cell file has it, to pick the
    // conveyor edge among the Hough lines
    const Eigen::Vector3d a = T_webcam_base * belt.point_at(belt.s_of(sf.p));
    const Eigen::Vector3d b = T_webcam_base * belt.point_at(belt.s_of(sf.p) + 0.1);
    if (a.z() > 0.02 && b.z() > 0.02) {
      const Eigen::Vector2d du = K.project(b) - K.project(a);
      edge_.params().expected_angle_rad = tracking::wrap_line_angle(std::atan2(du.y(), du.x()));
      tracking::BeltEdge edge;
      double yaw = 0;
      if (edge_.detect(rgb, edge) == tracking::BeltEdgeStatus::kOk &&
          tracking::belt_yaw_from_edge(edge, K, T_base_webcam, belt.surface_z, yaw)) {
        const double c = tracking::yaw_correction(yaw, belt_yaw);
        if (std::abs(c) <= eih_.max_yaw_correction_deg * M_PI / 180.0) {
          yaw_corrections.push_back(c);
          double mean = 0;
          for (double y : yaw_corrections) mean += y;
          mean /= static_cast<double>(yaw_corrections.size());
          R_c = tracking::yaw_rotation(mean);
          io.belt_yaw_correction_deg = mean * 180.0 / M_PI;
        }
      }
    }
    if (!eih_.frame_dir.empty() && frames_written_ < kMaxFramesWritten) {
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      cv::rectangle(bgr, inside, used ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 1);
      cv::imwrite((std::filesystem::path(eih_.frame_dir) /
                   fmt::format("track_{:04d}.png", frames_written_++))
                      .string(),
                  bgr);
    }
  };

  while (true) {
    backend_.advance(config_.step_s);
    const double t = backend_.time_s();
    if (core.core_state() != control::CoreState::active) {
      // a safety stop brakes first (stopping), then latches the fault: the belt stops with it,
      // and the reason is read once the arm stands (as eye to hand does)
      if (core.core_state() != control::CoreState::idle) conv.stop();
      for (int i = 0; i < 600 && core.core_state() == control::CoreState::stopping; ++i)
        backend_.advance(0.005);
      if (core.core_state() == control::CoreState::fault)
        io.fail(FailureCause::safety_stop,
                "safety stop: " + control::describe_safety_flags(core.faults()));
      else
        io.fail(FailureCause::motion_failed,
                std::string("tracking skill ended: ") +
                    (*track.error() ? track.error()
                                    : fmt::format("stopped (core {})",
                                                  control::to_string(core.core_state()))));
      break;
    }
    const tracking::ToolState tool = tool_state();
    history.push_back(tool);
    while (history.size() > 2 && t - history.front().t > 1.0) history.pop_front();
    peak.offer(tool.v.norm(), t - t_start, target.phase, thesis_on ? &thesis : nullptr);
    feed_encoder(t);
    // webcam: every new frame until the descent (then the hand fills the view)
    for (hal::FrameResult r = cam.grab(webcam_frame_); r != hal::FrameResult::kNoNewFrame;
         r = cam.grab(webcam_frame_)) {
      if (r == hal::FrameResult::kFault) {
        spdlog::warn("webcam fault: {}", cam.fault_message());
        (void)cam.reset_fault();
        (void)cam.activate();
        break;
      }
      if (r != hal::FrameResult::kNewFrame) break;
      const double tf = static_cast<double>(webcam_frame_.stamp_ns) * 1e-9;
      if (!planner_on && tf >= t_start && webcam_frame_.rgb.width == K.width &&
          webcam_frame_.rgb.height == K.height)
        process_frame(tf);
    }
    poll_new_arrivals();
    // pose modification (§6.3.2): the part as the filter had it at its last update, the aim-off
    // ΔP = V_c·Δt to the command time, the calibration rotation R_c
    const tracking::BeltState s = kf.predicted(kf.time());
    const Eigen::Vector3d dP = tracking::aim_off(s.v, t - kf.time());
    const Pose T_cmd = tracking::next_command(part_pose(q_part, s.p) * T_part_tool, R_c, dP);
    tracking::PartEstimate est;
    est.p = s.p + dP;
    est.v = s.v;
    est.q_base_part = q_part;
    est.t = t;
    est.valid = true;
    const double s_part = belt.s_of(est.p);

    tracking::InterceptStatus status = tracking::InterceptStatus::kTracking;
    if (!planner_on) {
      const bool ready = policy.grasp_allowed();
      // too late once the updates still due and the grasp would end past the window (never
      // chase the part towards the end of the reach)
      const int due = std::max(0, eih_.policy.min_updates - policy.updates());
      const bool late = s_part + v_belt * (due * eih_.policy.min_interval_s + t_grasp(follow_h)) >
                        s_exit - rp.exit_margin_m;
      if ((ready || late) && config_.base.verbose) log_truth("grasp start", est.p, t - t_start);
      if (ready || late) {
        // the grasp as the planner meets it: T_part_tool re-oriented by R_c about the tool point
        Pose T_pt = T_part_tool;
        T_pt.linear() = R_part.transpose() * R_c * R_part * T_part_tool.linear();
        if (thesis_mode) {
          thesis.start(T_pt);
          thesis_on = true;
        } else {
          // the descent starts with the move over the grasp: straight to the lowest height down
          // to which the open fingers clear the part, at every height on the way, on its way from
          // where it is now to under the hand (the follower's axes join the target each at its
          // own time: the tool may be low while still aside; a bracket's leg in stable pose 4
          // met a finger 36 mm above the grasp, 9 mm aside, where the grasp height itself was
          // clear)
          const Pose T_bp_now = part_pose(q_part, est.p);
          grasp::GraspChoice c_now = chosen;
          c_now.T_tool = T_bp_now * T_pt;
          Eigen::Vector3d d = tool.T_base_tool.translation() - c_now.T_tool.translation();
          d.z() = 0;
          const double dn = d.norm();
          if (dn > 1e-9) d *= (dn + eih_.descend_pos_tol_m) / dn;  // with the follower's error
          double h_clear = follow_h;
          for (double h = follow_h - 0.005; h > -1e-9; h -= 0.005) {
            if (!fingers_clear_aside(g.part, c_now, T_bp_now, h, d, eih_.finger_clearance_m)) break;
            h_clear = std::max(0.0, h);
          }
          planner.set_hover_height(h_clear);
          planner.start(T_pt, t);
          if (config_.base.verbose)
            spdlog::info(
                "  descent from the follow height {:.3f} m straight to {:.3f} m over the grasp, "
                "{:.3f} m aside",
                follow_h, h_clear, dn);
        }
        planner_on = true;
        if (config_.base.verbose) {
          const Eigen::Vector3d d = tool.T_base_tool.translation() - T_cmd.translation();
          spdlog::info(
              "  {:.2f} s grasp starts: tool - grasp ({:+.3f}, {:+.3f}, {:+.3f}) m, along the belt "
              "{:+.3f} m, tool v {:.3f}",
              t - t_start, d.x(), d.y(), d.z(), d.dot(belt.direction), tool.v.norm());
        }
        (void)cam.deactivate();
        if (!ready) {
          planner.abort();
          thesis_on = false;
          io.fail(FailureCause::window_too_short,
                  fmt::format("missed: {} of {} webcam updates when the window ran out",
                              policy.updates(), eih_.policy.min_updates));
        }
      } else {
        // follow over the part, the gripper's yaw on the belt's (R_c)
        target.pose = view_pose(T_cmd, est.p);
        view_offset = target.pose.translation() - est.p;
        target.velocity.setZero();
        target.velocity.head<3>() = s.v;
        target.close_gripper = false;
        target.phase = tracking::InterceptPhase::kApproach;
      }
    }
    if (planner_on)
      status = thesis_on ? thesis_step(est, tool, t, target) : planner.update(est, tool, t, target);

    if (target.close_gripper && !closed) {
      closed = true;
      if (!set_gripper(true, g)) {
        io.fail(FailureCause::gripper_failed, "the control core has no gripper attached");
        break;
      }
      io.grasp_travel_m = s_part - s_sensor;
      T_close_part = part_pose(q_part, est.p);
      T_close_cmd = target.pose;
      if (config_.base.verbose) log_truth("close", est.p, t - t_start);
    }
    if (status == tracking::InterceptStatus::kAborted ||
        status == tracking::InterceptStatus::kBadInput) {
      if (!retreating) {
        retreating = true;
        t_retreat = t;
        if (config_.base.verbose)
          spdlog::info(
              "  {:.2f} s abort (status {}): tool ({:.3f}, {:.3f}, {:.3f}) v {:.3f}, part s {:.3f} "
              "of {:.3f}, bound {:.2f} s",
              t - t_start, static_cast<int>(status), tool.T_base_tool.translation().x(),
              tool.T_base_tool.translation().y(), tool.T_base_tool.translation().z(), tool.v.norm(),
              s_part, s_exit, planner.last_bound_s());
        if (io.failure.empty())
          io.fail(FailureCause::window_too_short,
                  "missed: the rendezvous is not feasible inside the window");
      }
      if (labels) labels->label_phase("retreat");
      track.post_target(to_msg(target, t));
      if (t - t_retreat > kRetreatTimeout || tracking::at_rest_at(tool, target.pose.translation()))
        break;
      continue;
    }
    if (labels) labels->label_phase(contact_phase_label(target, thesis_on ? &thesis : nullptr));
    track.post_target(to_msg(target, t));
    if (config_.base.verbose && t - t_trace >= 0.1) {
      t_trace = t;
      const Eigen::Vector3d pt = tool.T_base_tool.translation(), pg = target.pose.translation();
      spdlog::info(
          "  {:.2f} s phase {} updates {}: tool ({:.3f}, {:.3f}, {:.3f}) v {:.3f}, target ({:.3f}, "
          "{:.3f}, {:.3f}), part s {:.3f}",
          t - t_start, static_cast<int>(target.phase), io.webcam_updates, pt.x(), pt.y(), pt.z(),
          tool.v.norm(), pg.x(), pg.y(), pg.z(), s_part);
    }
    // the belt stops once the part is lifted clear (as in eye to hand)
    belt_stop.update(conv, closed, status,
                     tool.T_base_tool.translation().z() - T_close_cmd.translation().z());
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
  poll_new_arrivals();
  end_intercept(io, closed, g);
  if (io.lifted && io.object_detected) {
    // for the grasp check: the part where it was grasped, the grasp commanded (revision, R_c,
    // aim-off) and the taught one there
    last_grasp_ = PostPickContext{g.part, g.stable_pose, T_close_part, T_close_cmd,
                                  T_close_part * T_part_tool_taught};
    last_grasp_valid_ = true;
  }
  return io;
}

bool EyeInHandCell::silhouette_centroid(const tracking::CameraIntrinsics& K,
                                        const Pose& T_webcam_base, const Pose& T_base_part,
                                        const cv::Rect& roi, Eigen::Vector2d& centroid_px,
                                        double& area_px) {
  if (!part_mesh_ || roi.area() <= 0) return false;
  silhouette_.create(roi.height, roi.width, CV_8UC1);
  silhouette_.setTo(0);
  const Pose T = T_webcam_base * T_base_part;
  cv::Point tri[3];
  for (const auto& f : part_mesh_->triangles) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d pc =
          T * part_mesh_->vertices[static_cast<std::size_t>(f[k])].cast<double>();
      if (pc.z() < 0.02) return false;
      const Eigen::Vector2d uv = K.project(pc);
      tri[k] = cv::Point(static_cast<int>(std::lround(uv.x())) - roi.x,
                         static_cast<int>(std::lround(uv.y())) - roi.y);
    }
    cv::fillConvexPoly(silhouette_, tri, 3, cv::Scalar(255));
  }
  const cv::Moments m = cv::moments(silhouette_, true);
  if (m.m00 <= 0) return false;
  centroid_px = {m.m10 / m.m00 + roi.x, m.m01 / m.m00 + roi.y};
  area_px = m.m00;
  return true;
}

void EyeInHandCell::check_held(PartRecord& rec, PickPlace::PlacePlan& plan, PickOutcome& out,
                               RunSummary& summary) {
  if (!last_grasp_valid_) return;
  if (pick_place_.check_held(last_grasp_, plan, out)) record_grasp_check(out, rec, summary);
  last_grasp_valid_ = false;
}

}  // namespace trackpick::cell
