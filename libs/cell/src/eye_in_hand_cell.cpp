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

#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/interceptor.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/track_support.hpp"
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
constexpr double kGripperTimeout = 4.0;  // [s] as the static sequence (pick_place.cpp)
constexpr double kRetreatTimeout = 3.0;  // [s] retreat straight up: well under a second (assumed)
constexpr int kStopPolls = 400;          // × CoreStopWait::period_s: a controlled stop to rest
constexpr int kBrakePolls = 600;         // × CoreStopWait::period_s: a safety stop's brake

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

// The interception of one part, eye in hand, as a task of the cell runtime (cell_task.hpp):
//
//   open_hand ─► to_part (the move overhead, restarted with the refined lead) ─► track
//   track: follow over the part with webcam updates ─► the strategy's descent, close, lift
//   ─► end; a failure on the way: give_up / release (the core let go of the move) ─► done;
//   the core stopped while tracking: brake ─► end
class EyeInHandCell::InterceptTask final : public CellTask {
 public:
  InterceptTask(EyeInHandCell& cell, const Pose& T_base_part, const grasp::GraspChoice& choice,
                double s_exit);
  const InterceptOutcome& outcome() const noexcept { return io_; }

 private:
  enum class State : std::uint8_t {
    begin,
    open_hand,
    move_started,
    to_part,
    release,
    give_up,
    track,
    brake,
    end,
    done
  };
  struct ViewPlan {
    Pose T = Pose::Identity();
    control::JointVector q = control::JointVector::Zero();
    double s_arrive = 0;
  };
  Step step() override;
  Step begin();
  Step open_hand();
  Step start_move_overhead();
  Step start_move(std::size_t k);
  Step move_started();
  Step to_part();
  Step arrived(control::SkillStatus st);
  Step start_give_up(const std::string& reason, FailureCause cause);
  Step give_up();
  Step release();
  Step start_track();
  Step track();
  Step track_targets(double t, const tracking::ToolState& tool);
  Step start_brake();
  Step brake();
  Step start_end();
  Step end();
  Step finish(FailureCause cause, std::string detail);
  // planners over the part (the follow pose, its view share, the way there)
  Pose view_pose(const Pose& T_cmd, const Eigen::Vector3d& p) const;
  void choose_view_share(const Pose& T_cmd, const Eigen::Vector3d& p);
  double t_grasp(double h) const;
  double t_after(double h) const;
  bool inside(const control::JointVector& q, double margin) const;
  bool track_ok(const control::JointVector& q_arrive, const Eigen::Vector3d& p_aim);
  bool plan_view(double lead, ViewPlan& vp);
  bool follow_height_ok(double h, const Pose& T_g, const Eigen::Vector3d& p_arr,
                        const Eigen::Vector3d& p_aim, double s_arrive, int& n_finger,
                        QuickestChoice<std::pair<ViewPlan, std::array<double, 2>>>& choice);
  // the sensing
  void poll_new_arrivals();
  void feed_encoder(double t);
  void log_truth(const char* what, const Eigen::Vector3d& p_est, double t_rel) const;
  void process_frame(double tf);
  void measure_part(double tf, const tracking::BeltState& sf, const Pose& T_bp_f,
                    const Pose& T_base_flange, const Pose& T_base_webcam, const Pose& T_webcam_base,
                    const cv::Rect& inside, const cv::Mat& rgb, bool& used);
  void calibrate_yaw(const tracking::BeltState& sf, const Pose& T_webcam_base,
                     const Pose& T_base_webcam, const cv::Mat& rgb);
  void begin_grasp(double t, const tracking::ToolState& tool, const tracking::PartEstimate& est,
                   const Pose& T_cmd, bool ready);
  tracking::InterceptStatus strategy_step(const tracking::PartEstimate& e,
                                          const tracking::ToolState& tl, double tn);

  EyeInHandCell& c_;
  const TrackingCellConfig& cfg_;
  const EyeInHandConfig& eih_;
  CellBackend& b_;
  const Pose T_base_part_;
  const grasp::GraspChoice chosen_;
  State state_ = State::begin;
  InterceptOutcome io_;
  GroundTruth* labels_ = nullptr;
  const grasp::Grasp& g_;
  double v_belt_ = 0;
  tracking::BeltFrame belt_;
  Pose T_taught_ = Pose::Identity(), T_grasp_ = Pose::Identity();
  Pose T_part_tool_ = Pose::Identity(), T_part_tool_taught_ = Pose::Identity();
  Eigen::Quaterniond q_part_ = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d R_part_ = Eigen::Matrix3d::Identity();
  double s_sensor_ = 0, belt_yaw_ = 0, top_z_ = 0, part_height_ = 0;
  tracking::CameraIntrinsics K_;
  Pose T_flange_webcam_ = Pose::Identity(), T_tool_flange_ = Pose::Identity();
  cv::Rect full_;
  double follow_h_ = 0, view_share_ = 1.0;
  tracking::RendezvousParams rp_;
  double v_track_ = 0, v_across_ = 0;
  SkillRun run_;
  std::optional<control::GripperAction> open_;
  double t_start_ = 0, t_tail_clear_ = 0;
  std::optional<tracking::BeltKalman> kf_;
  std::optional<EncoderSpeed> enc_;
  // the move overhead
  double a_tool_ = 0, x_ahead_ = 0, h_top_ = 0, h_first_ = 0, lead_ = 0, z_now_ = 0;
  control::JointMotionLimits jl_;
  control::JointVector q_now_ = control::JointVector::Zero();
  std::string why_;
  ViewPlan vp_;
  bool joint_path_ = false;
  std::array<std::optional<control::JointMove>, 3> jmoves_;
  std::array<std::optional<control::CartesianMove>, 3> lmoves_;
  std::size_t move_k_ = 0;
  double t_move_k_ = 0;
  std::uint64_t finished0_ = 0;
  const char* move_error_ = "";
  CoreStopWait stop_wait_;
  // tracking
  std::optional<control::TrackTarget> track_;
  std::unique_ptr<Interceptor> strategy_;
  std::optional<tracking::RendezvousPlanner> late_retreat_;  // a grasp never begun: straight up
  bool planner_on_ = false, use_strategy_ = false;
  std::optional<tracking::EyeInHandPolicy> policy_;
  std::vector<double> yaw_corrections_;
  Eigen::Matrix3d R_c_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d view_offset_ = Eigen::Vector3d::Constant(1e3);  // follow pose − part origin
  std::deque<tracking::ToolState> history_;  // the tool over the last second (flange at capture)
  bool closed_ = false, retreating_ = false;
  BeltStopOnLift belt_stop_;
  double t_retreat_ = 0, t_trace_ = -1;
  SpeedPeak peak_;
  Pose T_close_part_ = Pose::Identity(), T_close_cmd_ = Pose::Identity();
  tracking::MotionTarget target_;
  double thesis_v_arm_ = 0;
};

EyeInHandCell::InterceptTask::InterceptTask(EyeInHandCell& cell, const Pose& T_base_part,
                                            const grasp::GraspChoice& choice, double s_exit)
    : c_(cell),
      cfg_(cell.config()),
      eih_(cell.eih_),
      b_(cell.backend()),
      T_base_part_(T_base_part),
      chosen_(choice),
      g_(*choice.grasp),
      jl_(control::JointMotionLimits::from_model(cell.backend().model())) {
  labels_ = b_.ground_truth();  // the phase labels of the part contacts (sim)
  io_.webcam_updates = 0;
  v_belt_ = cfg_.base.belt_speed_mps;
  belt_ = cfg_.belt;
  belt_.s_exit = s_exit;
}

Step EyeInHandCell::InterceptTask::step() {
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

Step EyeInHandCell::InterceptTask::finish(FailureCause cause, std::string detail) {
  io_.fail(cause, std::move(detail));
  state_ = State::done;
  return Step::done();
}

Step EyeInHandCell::InterceptTask::begin() {
  c_.last_grasp_valid_ = false;
  // the taught grasp, raised where the fingertips would come too close to the moving belt (as
  // the eye-to-hand cell), then revised by the revision database (past grasps of this type and
  // stable pose, §6.3.2)
  T_taught_ = chosen_.T_tool;
  T_taught_.translation().z() =
      std::max(T_taught_.translation().z(), belt_.surface_z + cfg_.min_tool_height_m);
  T_grasp_ = c_.pick_place().revised_grasp(
      PostPickContext{g_.part, g_.stable_pose, T_base_part_, T_taught_, T_taught_});
  T_grasp_.translation().z() =
      std::max(T_grasp_.translation().z(), belt_.surface_z + cfg_.min_tool_height_m);
  T_part_tool_ = T_base_part_.inverse() * T_grasp_;
  T_part_tool_taught_ = T_base_part_.inverse() * T_taught_;
  q_part_ = Eigen::Quaterniond(T_base_part_.linear());
  R_part_ = T_base_part_.linear();
  s_sensor_ = belt_.s_of(cfg_.base.pick_point_base);
  belt_yaw_ = std::atan2(belt_.direction.y(), belt_.direction.x());
  // the part's mesh (for the ROI) and its top above the belt (the plane of the webcam's blob)
  c_.part_points_.clear();
  c_.part_mesh_ = nullptr;
  top_z_ = belt_.surface_z;
  for (const auto& m : c_.recognizer().db().models) {
    if (m.name != g_.part) continue;
    c_.part_mesh_ = &m.mesh;
    const std::size_t stride = std::max<std::size_t>(1, m.mesh.vertices.size() / kMaxPartPoints);
    for (std::size_t i = 0; i < m.mesh.vertices.size(); i += stride) {
      c_.part_points_.push_back(m.mesh.vertices[i].cast<double>());
      top_z_ = std::max(top_z_, (T_base_part_ * c_.part_points_.back()).z());
    }
  }
  if (c_.part_points_.empty())
    return finish(FailureCause::no_grasp,
                  "eye in hand: no mesh of " + g_.part + " in the model database");
  part_height_ = top_z_ - belt_.surface_z;
  const hal::Intrinsics in = b_.webcam().intrinsics();
  K_.fx = in.fx, K_.fy = in.fy, K_.cx = in.cx, K_.cy = in.cy, K_.width = in.width,
  K_.height = in.height;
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
  // 1. open to the grasp's opening (the belt still stands)
  open_.emplace(b_.gripper(), kGripperTimeout);
  if (!open_->set_opening(g_.opening_m, hal_mode(g_.mode), g_.force_n) ||
      !run_.start(b_, *open_, kGripperTimeout))
    return finish(
        FailureCause::gripper_failed,
        std::string("gripper open: ") + (*open_->error() ? open_->error() : "did not finish"));
  state_ = State::open_hand;
  return Step::wait(SkillRun::poll_period_s());
}

Step EyeInHandCell::InterceptTask::open_hand() {
  if (!run_.poll(b_)) return Step::wait(SkillRun::poll_period_s());
  if (run_.status() != control::SkillStatus::done)
    return finish(
        FailureCause::gripper_failed,
        std::string("gripper open: ") + (*open_->error() ? open_->error() : "did not finish"));
  // 2. the belt moves on; the arm goes straight over the part (no pre-pick pose) and follows it
  hal::RgbCamera& cam = b_.webcam();
  if (!cam.active() && cam.activate() != hal::Result::kOk)
    return finish(FailureCause::device_unavailable, "webcam cannot be activated");
  (void)b_.conveyor().set_speed(v_belt_);
  b_.conveyor().start();
  t_start_ = b_.time_s();
  // the light-sensor edges this part makes itself as the rest of it passes the beam (a bracket's
  // legs break it twice) are no arrivals: those until its upstream end is past the sensor
  double s_tail = std::numeric_limits<double>::infinity();
  for (const auto& q : c_.part_points_) s_tail = std::min(s_tail, belt_.s_of(T_base_part_ * q));
  t_tail_clear_ =
      t_start_ + kBeltStartup + std::max(0.0, s_sensor_ - s_tail + kTailMargin) / v_belt_;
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

void EyeInHandCell::InterceptTask::poll_new_arrivals() {
  c_.poll_arrivals();
  while (!c_.arrivals().empty() && c_.arrivals().front().t < t_tail_clear_) {
    if (cfg_.base.verbose)
      spdlog::info("  light-sensor edge at {:.2f} s: the tracked part itself",
                   c_.arrivals().front().t - t_start_);
    c_.arrivals().pop_front();
  }
}

void EyeInHandCell::InterceptTask::feed_encoder(double t) {
  const auto& cs = b_.conveyor().status();
  double t_mid = 0, v = 0;
  if (enc_->add(t, cs.encoder_counts, cs.counts_per_metre, t_mid, v))
    (void)kf_->update_encoder(t_mid, v);
}

// diagnostics (-v, simulation only): the estimate against the true part nearest to it
void EyeInHandCell::InterceptTask::log_truth(const char* what, const Eigen::Vector3d& p_est,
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
Pose EyeInHandCell::InterceptTask::view_pose(const Pose& T_cmd, const Eigen::Vector3d& p) const {
  Pose T = T_cmd;
  T.translation().z() += follow_h_;
  Eigen::Vector3d hit;
  if (tracking::intersect_plane(K_, T * T_tool_flange_ * T_flange_webcam_, K_.cx, K_.cy, top_z_,
                                hit)) {
    const Pose T_bp = part_pose(q_part_, p);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& q : c_.part_points_) c += T_bp * q;
    c /= static_cast<double>(c_.part_points_.size());
    T.translation().head<2>() += view_share_ * (c - hit).head<2>();
  }
  T.translation() += eih_.follow_lead_m * belt_.direction;
  return T;
}

void EyeInHandCell::InterceptTask::choose_view_share(const Pose& T_cmd, const Eigen::Vector3d& p) {
  const Pose T_bp = part_pose(q_part_, p);
  const double bd = eih_.view_border_px;
  for (double share : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    view_share_ = share;
    const Pose T_webcam_base = (view_pose(T_cmd, p) * T_tool_flange_ * T_flange_webcam_).inverse();
    bool in_view = true;
    for (const auto& q : c_.part_points_) {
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
double EyeInHandCell::InterceptTask::t_grasp(double h) const {
  return tracking::rest_to_rest_time(h, v_across_, cfg_.rendezvous.limits.a_max_mps2) +
         eih_.grasp_slack_s + cfg_.close_time_s;
}

// from the arrival to the end of the close, following at height h
double EyeInHandCell::InterceptTask::t_after(double h) const {
  return eih_.policy.min_updates * eih_.policy.min_interval_s + t_grasp(h);
}

bool EyeInHandCell::InterceptTask::inside(const control::JointVector& q, double margin) const {
  const robot::RobotModel& model = b_.model();
  for (int i = 0; i < control::kDof; ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    const double m = i == kTiltJoint ? std::max(margin, eih_.track_joint_margin_rad)
                                     : eih_.track_joint_margin_rad;
    if (q[i] < j.lower + m || q[i] > j.upper - m) return false;
  }
  return true;
}

// the follow poses as the part goes on from the arrival to the end of the grasp, IK warm-started
// like the tracking skill's: no joint near its limit, no jump
bool EyeInHandCell::InterceptTask::track_ok(const control::JointVector& q_arrive,
                                            const Eigen::Vector3d& p_aim) {
  control::JointVector q = q_arrive, next;
  const double travel = v_belt_ * t_after(follow_h_);
  const int n = std::max(1, static_cast<int>(std::ceil(travel / 0.02)));
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector3d p = p_aim + (travel * k / n) * belt_.direction;
    if (c_.kinematics().solve(view_pose(part_pose(q_part_, p) * T_part_tool_, p), q, next) !=
            control::IkOutcome::ok ||
        !inside(next, 0.0) || (next - q).cwiseAbs().maxCoeff() > 0.3) {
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
bool EyeInHandCell::InterceptTask::follow_height_ok(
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
  if (!c_.fingers_clear_aside(g_.part, c_arr, T_bp_arr, d.z(), d, eih_.finger_clearance_m)) {
    if (cfg_.base.verbose)
      spdlog::info(
          "  follow height {:.3f} m: the open fingers would come within {:.3f} m of the part (its "
          "top {:.3f} m above the fingertips)",
          h, eih_.finger_clearance_m, h_top_ - eih_.finger_clearance_m);
    ++n_finger;
    return false;
  }
  auto arrival_clear = [&](const control::JointVector& q) {
    return holds_on_joint_line(c_.kinematics(), q_now_, q, 20, 14, 20, [&](const Pose& T_tool) {
      grasp::GraspChoice c_k = chosen_;
      c_k.T_tool = T_tool;
      return c_.fingers_clear_at(g_.part, c_k, T_bp_arr, 0.0, belt_.direction, 0.0,
                                 eih_.finger_clearance_m);
    });
  };
  bool joints_ok = false, arrival_blocked = false;
  for (const SeededIk& sol : tool_down_solutions(c_.kinematics(), b_.model(), T, q_now_)) {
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
bool EyeInHandCell::InterceptTask::plan_view(double lead, ViewPlan& vp) {
  const Eigen::Vector3d p0 = T_base_part_.translation();
  const Eigen::Vector3d p_arr = p0 + lead * v_belt_ * belt_.direction,
                        p_aim = p_arr + x_ahead_ * belt_.direction;
  vp.s_arrive = belt_.s_of(p_arr);
  // the window must hold the updates and the grasp from the lowest follow height at least
  auto fits = [&](double h) {
    return vp.s_arrive + v_belt_ * t_after(h) <= belt_.s_exit - rp_.exit_margin_m;
  };
  if (!fits(eih_.min_follow_height_m)) {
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
  for (double h = h_first_; h >= eih_.min_follow_height_m - 1e-9; h -= 0.01) {
    if (!fits(h)) continue;
    ++n_fit;
    if (h_fit < 0) h_fit = h;
    if (!follow_height_ok(h, T_g, p_arr, p_aim, vp.s_arrive, n_finger, choice)) continue;
    if (choice.have_best) break;
  }
  if (!choice.found()) {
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
Step EyeInHandCell::InterceptTask::start_move_overhead() {
  a_tool_ = cfg_.rendezvous.limits.a_max_mps2;
  x_ahead_ = v_belt_ * v_belt_ / (2 * a_tool_) + eih_.takeover_lead_s * v_belt_;
  q_now_ = measured_q(b_.core().state());
  z_now_ = c_.kinematics().tool_at(q_now_).translation().z();
  // the first follow height tried: the cell's hover height, or where the open fingertips are
  // hover_clearance_m above the part's top if that is higher (a hexbar standing on end)
  grasp::GraspChoice c_part = chosen_;
  c_part.T_tool = T_base_part_ * T_part_tool_;
  h_top_ = c_.pick_place().part_top_above_fingertips(g_.part, c_part, T_base_part_) +
           eih_.finger_clearance_m;
  h_first_ = std::max(cfg_.hover_height_m, std::ceil(h_top_ / 0.005 - 1e-6) * 0.005);
  // first lead: the slowest joint rest to rest, or the tool at its limit, to the pose over the
  // part now
  {
    ViewPlan now;
    if (!plan_view(0.0, now)) return start_give_up(why_, FailureCause::unreachable);
    lead_ = joint_move_time(jl_, q_now_, now.q);
    lead_ = std::max(lead_,
                     tracking::rest_to_rest_time(
                         (now.T.translation() - c_.tool_state().T_base_tool.translation()).norm(),
                         cfg_.rendezvous.limits.v_max_mps, a_tool_));
  }
  if (!plan_view(lead_, vp_)) return start_give_up(why_, FailureCause::unreachable);
  if (cfg_.base.verbose) {
    std::string dq;
    for (int i = 0; i < control::kDof; ++i)
      dq += fmt::format(
          " {:+.2f}/{:.2f}", vp_.q[i] - q_now_[i],
          tracking::rest_to_rest_time(std::abs(vp_.q[i] - q_now_[i]), jl_.v_max[i], jl_.a_max[i]));
    spdlog::info("  to the part: first lead {:.2f} s, dq/t{}, tool {:.3f} m", lead_, dq,
                 (vp_.T.translation() - c_.tool_state().T_base_tool.translation()).norm());
  }
  // the joint-space path above the belt: the tool never below the lower of its two ends
  const double z_low = std::min(z_now_, vp_.T.translation().z()) - 0.01;
  joint_path_ =
      holds_on_joint_line(c_.kinematics(), q_now_, vp_.q, 20, 1, 20,
                          [&](const Pose& T_tool) { return T_tool.translation().z() >= z_low; });
  return start_move(0);
}

Step EyeInHandCell::InterceptTask::start_move(std::size_t k) {
  move_k_ = k;
  t_move_k_ = b_.time_s();
  bool ok = false;
  if (joint_path_) {
    auto& mv = jmoves_[k].emplace(jl_);
    mv.set_tool_speed_limit(cfg_.rendezvous.limits.v_max_mps);
    ok = mv.set_target(vp_.q, c_.pick_place().config().speed_factor) && b_.core().start(mv);
    move_error_ = mv.error();
  } else {
    auto& mv = lmoves_[k].emplace(jl_);
    ok = mv.set_target(vp_.T, c_.pick_place().config().speed_factor) && b_.core().start(mv);
    move_error_ = mv.error();
  }
  if (!ok)
    return start_give_up(std::string("to the part: ") + (*move_error_ ? move_error_ : "refused"),
                         FailureCause::motion_failed);
  state_ = State::move_started;
  return Step::wait(0.002);
}

Step EyeInHandCell::InterceptTask::move_started() {
  feed_encoder(b_.time_s());
  finished0_ = b_.core().skills_finished();  // a preempted move counts as finished
  const std::size_t k = move_k_;
  const double arrive = t_move_k_ + (joint_path_ ? jmoves_[k]->duration() : lmoves_[k]->duration());
  if (k + 1 < jmoves_.size() && std::abs(arrive - (t_start_ + lead_)) * v_belt_ >= 0.003) {
    lead_ = arrive - t_start_;
    if (!plan_view(lead_, vp_)) return start_give_up(why_, FailureCause::unreachable);
    return start_move(k + 1);
  }
  if (b_.time_s() - t_start_ >= cfg_.track_timeout_s) return arrived(control::SkillStatus::running);
  state_ = State::to_part;
  return Step::wait(cfg_.step_s);
}

Step EyeInHandCell::InterceptTask::to_part() {
  feed_encoder(b_.time_s());
  poll_new_arrivals();
  const control::RobotState rs = b_.core().state();
  if (rs.skills_finished > finished0_ || rs.state == control::CoreState::fault) {
    // the core holds after the move (its status is the hold's by the next cycles): done when the
    // tool is at the target
    return arrived(
        rs.state != control::CoreState::fault &&
                (c_.tool_state().T_base_tool.translation() - vp_.T.translation()).norm() < 0.005
            ? control::SkillStatus::done
            : control::SkillStatus::failed);
  }
  if (b_.time_s() - t_start_ < cfg_.track_timeout_s) return Step::wait(cfg_.step_s);
  return arrived(control::SkillStatus::running);
}

Step EyeInHandCell::InterceptTask::arrived(control::SkillStatus st) {
  if (st != control::SkillStatus::done) {
    io_.fail(FailureCause::motion_failed,
             std::string("to the part: ") + (*move_error_ ? move_error_ : "did not finish") +
                 fmt::format(" (status {}, after {:.2f} s)", static_cast<int>(st),
                             b_.time_s() - t_start_));
    // on the time-out the move still runs: the core must let go of it before the task ends (a
    // skill lives until it finished, ControlCore::start)
    state_ = State::release;
    const bool active = b_.core().core_state() == control::CoreState::active;
    stop_wait_.begin(b_.core(), active, active ? kStopPolls : 0);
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

Step EyeInHandCell::InterceptTask::release() {
  if (stop_wait_.wait_more(b_.core(), true, true)) return Step::wait(CoreStopWait::period_s);
  (void)b_.webcam().deactivate();
  state_ = State::done;
  return Step::done();
}

Step EyeInHandCell::InterceptTask::start_give_up(const std::string& reason, FailureCause cause) {
  const bool active = b_.core().core_state() == control::CoreState::active;
  stop_wait_.begin(b_.core(), active, active ? kStopPolls : 0);
  io_.fail(cause, reason);
  state_ = State::give_up;
  return give_up();
}

Step EyeInHandCell::InterceptTask::give_up() {
  if (stop_wait_.wait_more(b_.core(), true, false)) return Step::wait(CoreStopWait::period_s);
  io_.duration_s = b_.time_s() - t_start_;
  b_.conveyor().stop();
  (void)b_.webcam().deactivate();
  state_ = State::done;
  return Step::done();
}

Step EyeInHandCell::InterceptTask::start_track() {
  control::ToolMotionLimits tool_limits;
  tool_limits.v_max = v_track_;
  tool_limits.a_max = cfg_.rendezvous.limits.a_max_mps2;
  track_.emplace(control::JointMotionLimits::from_model(b_.model()), tool_limits, 0.5);
  if (!b_.core().start(*track_)) {
    (void)b_.webcam().deactivate();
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
  return Step::wait(cfg_.step_s);
}

// one webcam frame: segment the part in the ROI of its projected mesh, locate it, offer the
// update; the Hough belt edge in the upper image → R_c
void EyeInHandCell::InterceptTask::process_frame(double tf) {
  const tracking::BeltState sf = kf_->predicted(tf);
  const tracking::ToolState* tool_f = nullptr;
  for (const auto& h : history_)
    if (!tool_f || std::abs(h.t - tf) < std::abs(tool_f->t - tf)) tool_f = &h;
  if (!tool_f || std::abs(tool_f->t - tf) > 0.02) return;
  const Pose T_bp_f = part_pose(q_part_, sf.p);
  // the tool near the follow pose (the view over the part), in the frame moving with the part
  if ((tool_f->T_base_tool.translation() - (sf.p + view_offset_)).head<2>().norm() >
      eih_.view_tol_m)
    return;
  const Pose T_base_flange = tool_f->T_base_tool * T_tool_flange_;
  const Pose T_base_webcam = T_base_flange * T_flange_webcam_;
  const Pose T_webcam_base = T_base_webcam.inverse();
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const auto& p : c_.part_points_) {
    const Eigen::Vector3d pc = T_webcam_base * (T_bp_f * p);
    if (pc.z() < 0.02) return;
    const Eigen::Vector2d uv = K_.project(pc);
    u0 = std::min(u0, uv.x()), v0 = std::min(v0, uv.y()), u1 = std::max(u1, uv.x()),
    v1 = std::max(v1, uv.y());
  }
  const double m = eih_.roi_margin_px;
  const cv::Rect roi(static_cast<int>(std::floor(u0 - m)), static_cast<int>(std::floor(v0 - m)),
                     static_cast<int>(std::ceil(u1 - u0 + 2 * m)),
                     static_cast<int>(std::ceil(v1 - v0 + 2 * m)));
  const cv::Rect inside = roi & full_;
  const cv::Mat rgb(K_.height, K_.width, CV_8UC3, c_.webcam_frame_.rgb.data.data());
  bool used = false;
  // the whole part in view (a cut part's centroid moves with the image border)
  if (inside.area() >= 0.95 * roi.area() && inside.area() > 0)
    measure_part(tf, sf, T_bp_f, T_base_flange, T_base_webcam, T_webcam_base, inside, rgb, used);
  calibrate_yaw(sf, T_webcam_base, T_base_webcam, rgb);
  if (!eih_.frame_dir.empty() && c_.frames_written_ < kMaxFramesWritten) {
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::rectangle(bgr, inside, used ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 1);
    cv::imwrite((std::filesystem::path(eih_.frame_dir) /
                 fmt::format("track_{:04d}.png", c_.frames_written_++))
                    .string(),
                bgr);
  }
}

// the part's blob in the ROI, located on the plane of its top, fused when the policy takes it
void EyeInHandCell::InterceptTask::measure_part(double tf, const tracking::BeltState& sf,
                                                const Pose& T_bp_f, const Pose& T_base_flange,
                                                const Pose& T_base_webcam,
                                                const Pose& T_webcam_base, const cv::Rect& inside,
                                                const cv::Mat& rgb, bool& used) {
  c_.webcam_seg_.set_roi(inside);
  tracking::WebcamBlob blob;
  tracking::Detection d;
  if (c_.webcam_seg_.segment(rgb, blob) != tracking::WebcamStatus::kOk ||
      tracking::locate_from_webcam(blob, K_, T_base_flange, T_flange_webcam_, belt_.surface_z,
                                   part_height_, tf, d) != tracking::WebcamStatus::kOk)
    return;
  ++io_.frames;
  // where the blob's point sits on the part: the part's mesh as the webcam sees it at the
  // predicted pose (its silhouette's centroid on the same plane); the vector to the origin does
  // not depend on the prediction's error, only on the view
  Eigen::Vector2d c_px;
  Eigen::Vector3d p_blob;
  Eigen::Vector3d offset = Eigen::Vector3d::Constant(NAN);
  double sil_area = 0;
  // a blob far from the area the part's silhouette has there is a part of it (the segment of an
  // edge, a part cut by the fingers' shadow): its centroid is not the part's (seed 1 part 8 at
  // ratio 1.2: 358 px against ~10^4, 30 mm off)
  if (c_.silhouette_centroid(K_, T_webcam_base, T_bp_f, inside, c_px, sil_area) &&
      blob.area_px >= eih_.blob_area_ratio * sil_area &&
      blob.area_px * eih_.blob_area_ratio <= sil_area &&
      tracking::intersect_plane(K_, T_base_webcam, c_px.x(), c_px.y(), top_z_, p_blob))
    offset = sf.p - p_blob;
  else if (cfg_.base.verbose)
    spdlog::info(
        "  webcam {:.3f} s: blob {:.0f} px against the silhouette's {:.0f} px: no measurement",
        tf - t_start_, blob.area_px, sil_area);
  if (!offset.allFinite()) return;
  const Eigen::Vector3d z = d.p_base + offset;
  if (cfg_.base.verbose)
    spdlog::info(
        "  webcam {:.3f} s: innovation ({:+.1f}, {:+.1f}, {:+.1f}) mm, blob {:.0f} px / {:.0f} "
        "(mesh {:.0f}, {:.0f} / blob {:.0f}, {:.0f})",
        tf - t_start_, 1e3 * (z - sf.p).x(), 1e3 * (z - sf.p).y(), 1e3 * (z - sf.p).z(),
        blob.area_px, sil_area, c_px.x(), c_px.y(), blob.centroid_px.x(), blob.centroid_px.y());
  // an update counts once the filter fused it (one its gate refused is no tracking update: seed 1
  // part 8 under the faults went down on two)
  const double jump = (z - sf.p).norm();
  if (policy_->update_due(tf) && jump <= eih_.policy.max_jump_m &&
      kf_->update_position(tf, z, eih_.sigma_webcam_m) == tracking::KalmanStatus::kFused &&
      policy_->offer(tf, jump)) {
    ++io_.webcam_updates;
    ++io_.fused;
    used = true;
  }
}

// moving calibration: the belt direction in the image as the cell file has it, to pick the
// conveyor edge among the Hough lines; its yaw against the cell file's → R_c (the mean)
void EyeInHandCell::InterceptTask::calibrate_yaw(const tracking::BeltState& sf,
                                                 const Pose& T_webcam_base,
                                                 const Pose& T_base_webcam, const cv::Mat& rgb) {
  const Eigen::Vector3d a = T_webcam_base * belt_.point_at(belt_.s_of(sf.p));
  const Eigen::Vector3d b = T_webcam_base * belt_.point_at(belt_.s_of(sf.p) + 0.1);
  if (!(a.z() > 0.02 && b.z() > 0.02)) return;
  const Eigen::Vector2d du = K_.project(b) - K_.project(a);
  c_.edge_.params().expected_angle_rad = tracking::wrap_line_angle(std::atan2(du.y(), du.x()));
  tracking::BeltEdge edge;
  double yaw = 0;
  if (c_.edge_.detect(rgb, edge) != tracking::BeltEdgeStatus::kOk ||
      !tracking::belt_yaw_from_edge(edge, K_, T_base_webcam, belt_.surface_z, yaw))
    return;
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
void EyeInHandCell::InterceptTask::begin_grasp(double t, const tracking::ToolState& tool,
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
    for (double h = follow_h_ - 0.005; h > -1e-9; h -= 0.005) {
      if (!c_.fingers_clear_aside(g_.part, c_now, T_bp_now, h, d, eih_.finger_clearance_m)) break;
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
  (void)b_.webcam().deactivate();
  if (!ready) {
    late_retreat_->abort();
    use_strategy_ = false;
    io_.fail(FailureCause::window_too_short,
             fmt::format("missed: {} of {} webcam updates when the window ran out",
                         policy_->updates(), eih_.policy.min_updates));
  }
}

tracking::InterceptStatus EyeInHandCell::InterceptTask::strategy_step(
    const tracking::PartEstimate& e, const tracking::ToolState& tl, double tn) {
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

Step EyeInHandCell::InterceptTask::track() {
  const double t = b_.time_s();
  if (b_.core().core_state() != control::CoreState::active) return start_brake();
  const tracking::ToolState tool = c_.tool_state();
  history_.push_back(tool);
  while (history_.size() > 2 && t - history_.front().t > 1.0) history_.pop_front();
  peak_.offer(tool.v.norm(), t - t_start_, target_.phase,
              use_strategy_ ? strategy_->thesis() : nullptr);
  feed_encoder(t);
  // webcam: every new frame until the descent (then the hand fills the view)
  hal::RgbCamera& cam = b_.webcam();
  for (hal::FrameResult r = cam.grab(c_.webcam_frame_); r != hal::FrameResult::kNoNewFrame;
       r = cam.grab(c_.webcam_frame_)) {
    if (r == hal::FrameResult::kFault) {
      spdlog::warn("webcam fault: {}", cam.fault_message());
      (void)cam.reset_fault();
      (void)cam.activate();
      break;
    }
    if (r != hal::FrameResult::kNewFrame) break;
    const double tf = static_cast<double>(c_.webcam_frame_.stamp_ns) * 1e-9;
    if (!planner_on_ && tf >= t_start_ && c_.webcam_frame_.rgb.width == K_.width &&
        c_.webcam_frame_.rgb.height == K_.height)
      process_frame(tf);
  }
  poll_new_arrivals();
  return track_targets(t, tool);
}

Step EyeInHandCell::InterceptTask::track_targets(double t, const tracking::ToolState& tool) {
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
  if (target_.close_gripper && !closed_) {
    closed_ = true;
    if (!command_gripper(b_.core(), true, g_)) {
      io_.fail(FailureCause::gripper_failed, "the control core has no gripper attached");
      return start_end();
    }
    io_.grasp_travel_m = s_part - s_sensor_;
    T_close_part_ = part_pose(q_part_, est.p);
    T_close_cmd_ = target_.pose;
    if (cfg_.base.verbose) log_truth("close", est.p, t - t_start_);
  }
  if (status == tracking::InterceptStatus::kAborted ||
      status == tracking::InterceptStatus::kBadInput) {
    if (!retreating_) {
      retreating_ = true;
      t_retreat_ = t;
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
    if (labels_) labels_->label_phase("retreat");
    track_->post_target(track_msg(target_, t));
    if (t - t_retreat_ > kRetreatTimeout || tracking::at_rest_at(tool, target_.pose.translation()))
      return start_end();
    return Step::wait(cfg_.step_s);
  }
  if (labels_)
    labels_->label_phase(
        contact_phase_label(target_, use_strategy_ ? strategy_->thesis() : nullptr));
  track_->post_target(track_msg(target_, t));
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
  belt_stop_.update(b_.conveyor(), closed_, status,
                    tool.T_base_tool.translation().z() - T_close_cmd_.translation().z());
  if (status == tracking::InterceptStatus::kDone) {
    io_.lifted = true;
    return start_end();
  }
  if (t - t_start_ > cfg_.track_timeout_s) {
    io_.fail(FailureCause::timed_out, "interception timed out");
    return start_end();
  }
  return Step::wait(cfg_.step_s);
}

// a safety stop brakes first (stopping), then latches the fault: the belt stops with it, and the
// reason is read once the arm stands (as eye to hand does)
Step EyeInHandCell::InterceptTask::start_brake() {
  if (b_.core().core_state() != control::CoreState::idle) b_.conveyor().stop();
  stop_wait_.begin(b_.core(), false, kBrakePolls);
  state_ = State::brake;
  return brake();
}

Step EyeInHandCell::InterceptTask::brake() {
  control::ControlCore& core = b_.core();
  if (stop_wait_.wait_more(core, false, false)) return Step::wait(CoreStopWait::period_s);
  if (core.core_state() == control::CoreState::fault)
    io_.fail(FailureCause::safety_stop,
             "safety stop: " + control::describe_safety_flags(core.faults()));
  else
    io_.fail(FailureCause::motion_failed,
             std::string("tracking skill ended: ") +
                 (*track_->error()
                      ? track_->error()
                      : fmt::format("stopped (core {})", control::to_string(core.core_state()))));
  return start_end();
}

Step EyeInHandCell::InterceptTask::start_end() {
  io_.duration_s = b_.time_s() - t_start_;
  io_.peak_tool_speed_mps = peak_.speed_mps;
  io_.belt_travel_lifting_m = belt_stop_.travel_m(b_.conveyor());
  if (cfg_.base.verbose) peak_.log(track_->peak_speed(), v_track_);
  (void)b_.webcam().deactivate();
  poll_new_arrivals();
  // the tracking skill ended with a controlled stop (unless faulted), then the hand-over
  const bool faulted = b_.core().core_state() == control::CoreState::fault;
  stop_wait_.begin(b_.core(), !faulted, faulted ? 0 : kStopPolls);
  state_ = State::end;
  return end();
}

Step EyeInHandCell::InterceptTask::end() {
  control::ControlCore& core = b_.core();
  if (stop_wait_.wait_more(core, true, false)) return Step::wait(CoreStopWait::period_s);
  finish_intercept(core, io_, closed_, g_);
  if (io_.lifted && io_.object_detected) {
    // for the grasp check: the part where it was grasped, the grasp commanded (revision, R_c,
    // aim-off) and the taught one there
    c_.last_grasp_ = PostPickContext{g_.part, g_.stable_pose, T_close_part_, T_close_cmd_,
                                     T_close_part_ * T_part_tool_taught_};
    c_.last_grasp_valid_ = true;
  }
  state_ = State::done;
  return Step::done();
}

TrackingCell::InterceptRun EyeInHandCell::intercept_task(const Pose& T_base_part,
                                                         const grasp::GraspChoice& choice,
                                                         double s_exit) {
  auto task = std::make_unique<InterceptTask>(*this, T_base_part, choice, s_exit);
  const InterceptTask* t = task.get();
  return {std::move(task), [t] { return t->outcome(); }};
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
  if (pick_place().check_held(last_grasp_, plan, out)) record_grasp_check(out, rec, summary);
  last_grasp_valid_ = false;
}

}  // namespace trackpick::cell
