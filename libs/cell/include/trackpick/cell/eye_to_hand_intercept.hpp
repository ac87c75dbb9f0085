#pragma once
/// @file The interception of one part, eye to hand, as a task of the cell runtime (cell_task.hpp):
/// the part located by the Kinect tracker where it stands, the hand opened, the arm over the
/// part's path, then every application period the part's estimate from the belt Kalman filter
/// (Kinect measurements fused with the encoder), the interception strategy's target (the
/// Interceptor plug-in) to the TrackTarget skill, the close, the lift or the retreat.
///
///     locate ─► open_hand ─► to_hover ─► track ─┬─► (lifted) ─────────────► end ─► done
///                                               ├─► retreat ──────────────► end
///                                               └─► (core stopped) brake ─► end
///
/// On the continuous line (InterceptJob::belt_running) the belt runs throughout: the part is
/// located on the move, the hand opens through the gripper channel while the arm goes to the hover
/// (no open_hand state), and the hover waits as far ahead as the belt carries the part meanwhile.
///
/// Every failure (part lost, out of reach, window too short, closed on nothing, safety stop,
/// time-out, a device that cannot be activated) ends the task with its FailureCause and a detail.
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "trackpick/cell/belt_part_sensor.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/encoder_speed.hpp"
#include "trackpick/cell/encoder_trail.hpp"
#include "trackpick/cell/interceptor.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/cell/track_support.hpp"
#include "trackpick/cell/tracking_cell.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/tracking/part_queue.hpp"

namespace trackpick::cell {

/// What a tracking task runs on (all references outlive the task).
struct TrackEnv {
  CellBackend& backend;
  control::ArmKinematics& kin;
  const TrackingCellConfig& config;
  double speed_factor = 1.0;  ///< of the transfer moves (the sequence's)
  /// Called every application period: the light sensor's edges meanwhile (the next part).
  std::function<void()> poll_arrivals;
  /// The encoder's recent counts by time (the continuous line carries a part seen in a frame
  /// along the belt with it); null: the part is carried by nothing (the belt stands until the
  /// track starts).
  const EncoderTrail* trail = nullptr;
};

/// The part to intercept and what the cell chose for it.
struct InterceptJob {
  int part = 0;                         ///< its number in the run (the recording's)
  Pose T_base_part = Pose::Identity();  ///< recognized, the belt standing
  grasp::GraspChoice choice;            ///< its grasp (non-null)
  double s_enter = -1e9;                ///< where its window begins along the belt [m]
  double s_exit = 0;                    ///< end of its window along the belt [m]
  double hover_m = 0.06;                ///< the hover over the grasp [m]
  /// The continuous line: the belt runs through the whole interception. `T_base_part` and the
  /// grasp hold at `t_pose_s` and are carried along the belt (TrackEnv::trail); the part is located
  /// on the move, the arm is sent to wait as far ahead as the belt carries the part during the
  /// transfer, and the belt is not stopped once the part is lifted.
  bool belt_running = false;
  double t_pose_s = 0;  ///< [s]
};

class EyeToHandIntercept final : public CellTask {
 public:
  enum class State : std::uint8_t { locate, open_hand, to_hover, track, retreat, brake, end, done };
  /// @throws Error on an unknown strategy.
  EyeToHandIntercept(TrackEnv env, BeltPartSensor& sensor, InterceptJob job);
  State state() const noexcept { return state_; }
  /// The part's state in the cell's flow the task has brought it to: approach until the part
  /// is followed, then track, close once the fingers were commanded to close (PartRegistry).
  PartState phase() const noexcept {
    if (tail_.closed) return PartState::close;
    return tracked_ ? PartState::track : PartState::approach;
  }
  /// The result (complete once finished()).
  const InterceptOutcome& outcome() const noexcept { return io_; }

 private:
  Step step() override;
  Step start_locate();
  Step locate();
  Step start_open_hand();
  Step open_hand();
  Step start_to_hover();
  Step to_hover();
  Step start_track();
  Step track();
  /// Kinect frames, the light sensor and the encoder into the queue; the part's estimate now.
  void sense(double t, const tracking::ToolState& tool, tracking::PartEstimate& est, bool& gone);
  /// The strategy's status this period, or the retreat's once aborted.
  Step after_target(double t, const tracking::ToolState& tool, tracking::InterceptStatus status,
                    bool gone, const tracking::PartEstimate& est);
  Step brake();
  Step start_end();
  Step end();
  Step fail(FailureCause cause, std::string detail);
  void setup_strategy(double t_start);
  /// The belt's travel from `t0` to `t1` [m] on the encoder trail (0 without one).
  double travel(double t0, double t1) const;
  /// The continuous line: the job's pose, the grasp and the located point carried to `t` [s].
  void carry_to(double t);
  /// The hover's meeting point ahead of the part: `lead_m` plus, on a running belt, the belt's
  /// travel while the arm gets there (the transfer's duration, found by planning it twice).
  HoverChoice choose_meet(const HoverRequest& base, double& extra_m);

  TrackEnv env_;
  BeltPartSensor& sensor_;
  InterceptJob job_;
  State state_ = State::locate;
  InterceptOutcome io_;
  GroundTruth* labels_ = nullptr;
  tracking::BeltFrame belt_;
  Pose T_grasp_ = Pose::Identity(), T_part_tool_ = Pose::Identity();
  Eigen::Quaterniond q_part_ = Eigen::Quaterniond::Identity();
  double s_sensor_ = 0;
  bool entered_ = false;  // the current state's first call was made
  // locate
  double t_asked_ = 0, best_ = 0;
  Eigen::Vector3d p_seen_ = Eigen::Vector3d::Constant(NAN), offset_ = Eigen::Vector3d::Zero();
  double t_seen_ = 0;  // when p_seen_ holds [s]
  std::vector<tracking::Detection> dets_;
  // the skills (they live until the core let go of them)
  SkillRun run_;
  HandOpening open_;
  std::optional<control::JointMove> move_;
  std::optional<control::TrackTarget> track_;
  double lead_m_ = 0;
  double t_at_hover_ = -1;  // when the arm reached the hover [s]
  // the continuous line: where the part is when the track begins (the hover `lead_m_` ahead of
  // it); later than the transfer's end when the part is seen upstream of the arm's reach [m]
  double s_track_from_ = -1e9;
  // track
  std::unique_ptr<Interceptor> strategy_;
  std::optional<tracking::PartQueue> queue_;
  int id_ = -1;
  double t_start_ = 0, v_track_ = 0;
  std::optional<EncoderSpeed> enc_;
  InterceptTail tail_;    // the speed peak, the belt stop, the close, the retreat, the end
  bool tracked_ = false;  // the part was followed (the track state began)
  double t_trace_ = -1;
  tracking::MotionTarget target_;
};

}  // namespace trackpick::cell
