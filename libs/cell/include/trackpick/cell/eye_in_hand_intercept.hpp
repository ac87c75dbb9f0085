#pragma once
/// @file The interception of one part, eye in hand (thesis §6.3, Fig. 7.8), as a task of the cell
/// runtime (cell_task.hpp): the hand opened, the move overhead (restarted with the refined lead),
/// the follow over the part with the wrist webcam's updates fused into a belt Kalman filter, then
/// the interception strategy (the Interceptor plug-in) to the TrackTarget skill, the close, the
/// lift or the retreat.
///
///     begin ─► open_hand ─► move_started (─► restart) ─► to_part ─► track ─┬─► (lifted) ─► end
///                                 │                         │              ├─► retreat ──► end
///                                 └─► (no plan) give_up     └─► release    └─► brake ────► end
///
/// Every failure (the part lost by the webcam, out of reach, window too short, closed on
/// nothing, safety stop, time-out, a device that cannot be activated) ends the task with its
/// FailureCause and a detail. The webcam's pipeline sits behind WristPartSensor (the eye-in-hand
/// cell's; a test scripts it).
#include <array>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/types.hpp>

#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/encoder_trail.hpp"
#include "trackpick/cell/eye_in_hand_cell.hpp"
#include "trackpick/cell/interceptor.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/track_support.hpp"
#include "trackpick/cell/wrist_part_sensor.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/tracking/belt_kalman.hpp"

namespace trackpick::cell {

/// What an eye-in-hand interception runs on (all references outlive the task).
struct EyeInHandEnv {
  CellBackend& backend;
  control::ArmKinematics& kin;
  const TrackingCellConfig& config;
  const EyeInHandConfig& eih;
  /// The grasp revision (the revision database), the part's top against the fingertips and the
  /// finger clearance checks (the part meshes), the transfer moves' speed factor.
  const PickPlace& pick_place;
  /// Called every application period: the light sensor's edges meanwhile (the next part); those
  /// before `t_own` [s] are the tracked part's own as the rest of it passes the beam.
  std::function<void(double t_own)> poll_arrivals;
  /// The encoder's recent counts by time (the continuous line carries the recognized pose along
  /// the belt to the start of the follow); null: not needed (the belt stands until then).
  const EncoderTrail* trail = nullptr;
};

/// The part to intercept and what the cell chose for it.
struct EyeInHandJob {
  int part = 0;                         ///< its number in the run (the recording's)
  Pose T_base_part = Pose::Identity();  ///< recognized, the belt standing
  grasp::GraspChoice choice;            ///< its grasp (non-null)
  double s_exit = 0;                    ///< end of its window along the belt [m]
  /// Its mesh vertices (part frame; a subsample): the view planning, its top and tail. Empty:
  /// no mesh of the type (the task fails with no_grasp).
  std::vector<Eigen::Vector3d> part_points;
  /// The continuous line: the belt runs throughout; `T_base_part` holds at `t_pose_s` [s] and is
  /// carried along the belt (EyeInHandEnv::trail) to the follow's start, the hand opens through
  /// the gripper channel on the way, and the belt is never stopped for this part.
  bool belt_running = false;
  double t_pose_s = 0;
};

class EyeInHandIntercept final : public CellTask {
 public:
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
  /// `env`, `sensor` and what `job` points to must outlive the task.
  EyeInHandIntercept(EyeInHandEnv env, WristPartSensor& sensor, EyeInHandJob job);
  State state() const noexcept { return state_; }
  /// The part's state in the cell's flow the task has brought it to: approach until the part
  /// is followed, then track, close once the fingers were commanded to close (PartRegistry).
  PartState phase() const noexcept {
    if (tail_.closed) return PartState::close;
    return tracked_ ? PartState::track : PartState::approach;
  }
  /// The result (complete once finished()).
  const InterceptOutcome& outcome() const noexcept { return io_; }
  /// After a lift with the part: the grasp as made, for the grasp check (the part where it was
  /// grasped, the grasp commanded with revision, R_c and aim-off, the taught one there); else
  /// null.
  const PostPickContext* grasp_context() const noexcept {
    return grasp_valid_ ? &grasp_ctx_ : nullptr;
  }
  /// How many times the move overhead was started (restarted with the refined lead).
  int overhead_moves() const noexcept { return moves_started_; }

 private:
  struct ViewPlan {
    Pose T = Pose::Identity();
    control::JointVector q = control::JointVector::Zero();
    double s_arrive = 0;
  };
  Step step() override;
  Step begin();
  Step open_hand();
  /// The hand open: the belt runs, the follow begins from the recognized pose.
  Step begin_follow();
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
  /// The measured position fused when the policy takes it; true when it counted.
  bool fuse(double tf, const tracking::BeltState& sf, const WristSighting& seen);
  /// The conveyor edge's yaw `yaw` [rad] seen: R_c.
  void calibrate_yaw(double yaw);
  void begin_grasp(double t, const tracking::ToolState& tool, const tracking::PartEstimate& est,
                   const Pose& T_cmd, bool ready);
  tracking::InterceptStatus strategy_step(const tracking::PartEstimate& e,
                                          const tracking::ToolState& tl, double tn);

  EyeInHandEnv env_;
  WristPartSensor& sensor_;
  const TrackingCellConfig& cfg_;
  const EyeInHandConfig& eih_;
  CellBackend& b_;
  int part_ = 0;      // its number in the run
  Pose T_base_part_;  // the recognized pose (carried to the follow's start on a running belt)
  bool belt_running_ = false;
  double t_pose_s_ = 0;
  const grasp::GraspChoice chosen_;
  const std::vector<Eigen::Vector3d> part_points_;  // the part's mesh vertices (part frame)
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
  HandOpening open_;
  double t_start_ = 0, t_tail_clear_ = 0;
  std::optional<tracking::BeltKalman> kf_;
  std::optional<EncoderSpeed> enc_;
  // the move overhead
  double a_tool_ = 0, x_ahead_ = 0, h_top_ = 0, h_first_ = 0, lead_ = 0, z_now_ = 0;
  control::JointMotionLimits jl_;
  control::JointVector q_now_ = control::JointVector::Zero();
  std::string why_;  // why plan_view() found no follow pose, and its cause
  FailureCause why_cause_ = FailureCause::unreachable;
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
  InterceptTail tail_;    // the speed peak, the belt stop, the close, the retreat, the end
  bool tracked_ = false;  // the part was followed (the track state began)
  double t_trace_ = -1;
  Pose T_close_part_ = Pose::Identity(), T_close_cmd_ = Pose::Identity();
  tracking::MotionTarget target_;
  double thesis_v_arm_ = 0;
  PostPickContext grasp_ctx_;
  bool grasp_valid_ = false;
  int moves_started_ = 0;
};

}  // namespace trackpick::cell
