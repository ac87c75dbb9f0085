#pragma once
/// @file Dynamic fetching, eye to hand (thesis ch. 6.2, §7.2, Fig. 7.7): the part is recognized
/// at the light sensor with the belt stopped once (type, pose, grasp: the static cell's look),
/// then the belt moves on and the part is tracked with the Kinect (background segmentation →
/// localization → belt Kalman filter fused with the encoder, libs/tracking) and grasped on the
/// fly by the selected interception strategy through the control core's TrackTarget skill:
///
/// - `thesis` (§7.2): follow above the part; once it passes the strike coordinate, one
///   prediction: a fast move from above the part down to the predicted grasp (the compensation
///   from v_arm, v_conveyor and their ratio), close as the part arrives, move with it while the
///   fingers close, lift straight up.
/// - `rendezvous` (ours): the target state is the predicted grasp pose with the belt velocity as
///   target velocity, refreshed every cycle; descend velocity-matched, close when aligned, lift
///   with the belt velocity blended out; abort and retreat when the rendezvous cannot complete
///   inside the window.
///
/// Then the part is placed as the static cell places it (PickPlace::place_held). A part past the
/// exit boundary of its tracking window — the belt span where this part's grasp, hover and lift
/// poses are reachable, found by IK before the belt restarts — is released as missed: the arm
/// never chases it off the reachable area, and no target goes below the belt surface.
///
/// One part at a time: the belt stops at the light sensor for the recognition, runs during the
/// interception, and stands while the arm places (the next part then waits upstream, as in the
/// static cell). Runs on any CellBackend (the sim, or real devices).
#include <algorithm>
#include <atomic>
#include <deque>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/static_cell.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/tracking/belt_kalman.hpp"
#include "trackpick/tracking/interception.hpp"
#include "trackpick/tracking/localization.hpp"
#include "trackpick/tracking/part_queue.hpp"
#include "trackpick/tracking/segmentation.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::cell {

/// Interception strategies of the tracking scenarios.
enum class InterceptStrategy { thesis, rendezvous };
/// "thesis" | "rendezvous". @throws Error naming the valid values otherwise.
InterceptStrategy parse_strategy(const std::string& text);
const char* to_string(InterceptStrategy s) noexcept;

/// The correction C (base <- base as the Kinect pose puts it) that brings the empty belt's points
/// of a depth frame (inside `roi`, seen through `T_base_kinect`) onto the belt's known top
/// surface: a plane fitted to the belt points (perception::fit_plane: RANSAC, then a least-squares
/// refit on its inliers within 4 mm), levelled
/// about the Kinect's centre (a camera tilt turns the scene about it) and moved to the surface
/// height. Only the tilt about the horizontal axes and the height are observable this way (not
/// the shifts along the surface nor the turn about the vertical). False (C untouched) with
/// fewer than 200 belt points or a correction over 3 deg / 30 mm.
bool belt_plane_correction(const hal::RgbdFrame& frame, const Pose& T_base_kinect,
                           const tracking::BeltFrame& belt, const cv::Rect& roi, Pose& C,
                           double& tilt_deg, double& dz_m);

/// Settings of the tracking cycle. Values without a thesis source are assumed (reason given).
struct TrackingCellConfig {
  /// Recognition at the light sensor, retries, pick point, platform names; its belt speed is the
  /// tracking speed.
  StaticCellConfig base;
  InterceptStrategy strategy = InterceptStrategy::rendezvous;
  /// The belt in the base frame; `s_start` .. `s_exit` bound every window (the per-part exit is
  /// the end of the reachable span, never beyond this one).
  tracking::BeltFrame belt;
  tracking::ThesisParams thesis;
  tracking::RendezvousParams rendezvous;
  tracking::SegmenterParams segmenter;  ///< roi is set from the belt window at start-up
  tracking::LocalizerParams localizer;
  tracking::KalmanParams kalman;
  tracking::QueueParams queue;
  /// The velocity ratio of the thesis (§7.2, v_arm / v_conveyor; its working limit 1.4) as a
  /// setting: > 0 caps the tool speed while tracking (the rendezvous and the thesis strategy's
  /// fast move) at this × the belt speed; 0 = the table 4-1 tool speed.
  double velocity_ratio = 0.0;
  /// The tool speed while tracking a belt at `v_belt`: the rendezvous limit (table 4-1), capped
  /// at velocity_ratio × v_belt when a ratio is set.
  double tracking_speed(double v_belt) const {
    return velocity_ratio > 0 ? std::min(rendezvous.limits.v_max_mps, velocity_ratio * v_belt)
                              : rendezvous.limits.v_max_mps;
  }
  double hover_height_m = 0.06;  ///< above the grasp while following [m]; assumed: the static
                                 ///< approach distance (the arm's tool-down reach over the belt)
  double lift_height_m = 0.06;   ///< lift above the grasp before the place [m]; same reason
  double hover_clearance_m = 0.015;  ///< the part's top below the open fingertips at the hover at
                                     ///< least [m]; assumed: recognition height error, following
                                     ///< error and the approach's dip stay below it
  double close_time_s = 0.7;  ///< gripper closing while the motion stays matched [s]; assumed:
                              ///< the 3-finger gripper at full speed closes ~40 mm in 0.4 s
  /// Tool centre above the belt surface at least [m]. run_tracking_config sets it from the cell:
  /// half the finger pad length plus the tuning file's tracking.min_tool_height_above_pad_m
  /// (0.02 + 0.012 m in the shipped cell; assumed: the following error and the descent's dip stay
  /// below it).
  double min_tool_height_m = 0.028;
  double reach_step_m = 0.01;  ///< resolution of the reachable-span scan along the belt [m]
  /// Eye to hand, rendezvous: the arm waits over the part's path this long (× belt speed, plus the
  /// tool's v²/2a to take up the belt speed) ahead of where it was recognized [s]; assumed: the
  /// belt's start and the first frames
  double rendezvous_lead_s = 0.2;
  /// Eye to hand: the track's IK chain (hover, grasp, lift along the belt) is checked clear of the
  /// IK's limit-avoidance bands and of joint 2's singular 0 over this belt travel from the hover
  /// point [m]; assumed: an interception's travel (about 0.25 m at 0.1 m/s)
  double track_span_m = 0.35;
  /// ... and the joint speeds it takes at the tracking tool speed within this share of their
  /// limits (the IK chain's |dq/ds| x tool speed; a track near a singularity needs several times
  /// the limits); assumed: TrackTarget's own joint budget is 80 %, the rest is for the descent
  double track_joint_speed_share = 0.4;
  double track_timeout_s = 20.0;  ///< an interception taking longer is aborted [s]; assumed
  double step_s = 0.005;          ///< application loop period while tracking [s] (targets are
                                  ///< extrapolated by TrackTarget between posts)
  double encoder_window_s = 0.1;  ///< encoder speed from the counts over this window [s]; assumed:
                                  ///< 1 % quantization at 0.1 m/s with 10 000 counts/m
  double reference_settle_s = 0.1;  ///< Kinect warm-up before the background frames [s]
  /// Eye to hand: correct the Kinect pose from the empty belt in the background frame (its
  /// points fitted to a plane, which must be the belt's known top surface: the tilt of the
  /// Kinect about the two horizontal axes and its height error), applied to the recognized pose
  /// and every tracking measurement. A 1 deg tilt moves the belt points ~16 mm sideways at the
  /// Kinect's 0.9 m; the belt plane sees the tilt, not the shifts along the belt surface.
  bool belt_plane_correction = false;
  double occlusion_radius_m = 0.10;  ///< part measurements this close (horizontally) to the tool
                                     ///< are not fused: the hand merges with or hides the part's
                                     ///< top (the encoder carries the estimate meanwhile); assumed:
                                     ///< the open hand's half span
};

/// What one interception did (for the record and the tests).
struct InterceptOutcome {
  bool lifted = false;                      ///< lifted clear with the gripper closed
  bool object_detected = false;             ///< gripper reported an object after the lift
  FailureCause cause = FailureCause::none;  ///< why not lifted with the object
  std::string failure;                      ///< its detail ("" when lifted with the object)
  /// Set the cause and its detail.
  void fail(FailureCause c, std::string detail) {
    cause = c;
    failure = std::move(detail);
  }
  double peak_tool_speed_mps = 0;
  double grasp_travel_m = -1;  ///< belt travel of the part from the sensor at the close [m]
  double duration_s = 0;       ///< belt restart to the end of the interception [s]
  int frames = 0, fused = 0;   ///< Kinect frames segmented, part measurements fused
  int webcam_updates = -1;     ///< eye in hand: webcam updates fused before the grasp
  double belt_yaw_correction_deg = std::numeric_limits<double>::quiet_NaN();  ///< eye in hand: R_c
  double belt_travel_lifting_m =
      -1;  ///< belt travel from the lift's start to the intercept's end [m]
};

class TrackingCell {
 public:
  /// All references must outlive the cell. @throws Error on an invalid belt frame or params.
  TrackingCell(CellBackend& backend, perception::Recognizer& recognizer, PickPlace& pick_place,
               TrackingCellConfig config);
  virtual ~TrackingCell() = default;

  /// Handle `parts` parts (or until `stop` turns true, or no more parts arrive), filling
  /// `summary` as it goes (its records are valid after every part).
  void run(int parts, RunSummary& summary, const std::atomic<bool>* stop = nullptr,
           const RunProgress& progress = {});

  const perception::RgbdFrame& last_frame() const noexcept { return statics_.last_frame(); }
  const perception::RecognitionResult& last_result() const noexcept {
    return statics_.last_result();
  }
  double example_cycle_t0() const noexcept { return statics_.example_cycle_t0(); }
  double example_cycle_t1() const noexcept { return statics_.example_cycle_t1(); }

 protected:
  static constexpr double kGripperTimeout = 4.0;  // [s] as the static sequence (pick_place.cpp)
  static constexpr double kRetreatTimeout =
      3.0;  // [s] retreat straight up: well under a second (assumed)

  /// The measured tool speed's peak over an interception (diagnostics): when, the phase of the
  /// target commanded then (the cell's own follow and retreat targets included), and the thesis
  /// strategy's phase while it has the arm.
  struct SpeedPeak {
    double speed_mps = 0;
    double t_s = 0;  ///< since the belt restart [s]
    tracking::InterceptPhase target_phase = tracking::InterceptPhase::kFollow;
    bool seen = false;    ///< a speed was offered
    bool thesis = false;  ///< thesis_phase is set (the thesis strategy had the arm)
    tracking::InterceptPhase thesis_phase = tracking::InterceptPhase::kFollow;
    /// Keep (speed, t, phases) when faster than the peak so far; `th` the thesis interceptor
    /// while it has the arm, else null.
    void offer(double speed, double t, tracking::InterceptPhase target,
               const tracking::ThesisInterceptor* th) noexcept {
      if (!(speed > speed_mps)) return;
      speed_mps = speed;
      t_s = t;
      target_phase = target;
      seen = true;
      thesis = th != nullptr;
      if (th) thesis_phase = th->phase();
    }
    /// The verbose log line: the peak against the commanded peak and the cap [m/s].
    void log(double commanded_peak_mps, double cap_mps) const;
  };

  /// The phase a part contact is attributed to while intercepting (SimBackend::label_phase): the
  /// target's phase ("approach", "descend", ...), or "thesis <phase>" from the thesis interceptor's
  /// own phase while it has the arm (`thesis` non-null). Static strings.
  static const char* contact_phase_label(const tracking::MotionTarget& target,
                                         const tracking::ThesisInterceptor* thesis) noexcept;
  /// The belt runs only while a part is intercepted: it stops once the closed hand has lifted the
  /// part `kLiftM` clear (so the next part, which may have passed the light sensor meanwhile,
  /// waits there for its recognition), and the belt's travel from the lift's start is kept.
  struct BeltStopOnLift {
    static constexpr double kLiftM =
        0.01;  ///< [m] assumed: above the contact margin, well under the 0.06 m lift
    bool stopped = false;
    std::int64_t counts_at_lift = 0;
    bool lifting = false;
    /// Once per cycle: the hand `closed`, the interceptor's `status` (lifting once it is kLifting
    /// or kDone), `lift_m` the tool above the grasp [m].
    void update(hal::Conveyor& conv, bool closed, tracking::InterceptStatus status,
                double lift_m) noexcept;
    /// The belt's travel since the lift began [m]; -1 when it never began.
    double travel_m(const hal::Conveyor& conv) const noexcept;
  };
  /// Make the core let go of the skill it runs: a controlled stop when it runs one (the stop
  /// skill is the core's own), advanced until the arm is at rest (idle) or the core faulted.
  /// Call before a skill object the core may still run goes out of scope.
  void release_core();
  /// The tracking target as a TrackTarget message at cell time `t` [s].
  static control::TrackTargetMsg to_msg(const tracking::MotionTarget& m, double t);
  /// Open the hand to the grasp's opening (a GripperAction skill, the arm holding); false with
  /// `why` when it did not finish.
  bool open_hand(const grasp::Grasp& g, std::string& why);
  /// The end of an interception: the tracking skill stopped (unless faulted), the gripper's
  /// object flag into `io`, the hand opened again when it `closed` without a lift.
  void end_intercept(InterceptOutcome& io, bool closed, const grasp::Grasp& g);
  /// The rendezvous parameters with the cell's hover and lift heights, close time and lowest tool
  /// height.
  tracking::RendezvousParams rendezvous_params() const;
  bool capture_reference();
  /// Belt coordinate up to which the part's grasp, hover and lift poses stay reachable when the
  /// part (now at `s0`) moves along the belt.
  double reachable_exit(const Pose& T_base_tool_grasp, double s0, double hover_m);
  /// The hover height above the grasp for the part of `type` at `T_base_part` in `choice`: the
  /// configured one; where the part carried under the waiting hand would touch an open finger
  /// there (within hover_clearance_m), raised until the part's top is hover_clearance_m below the
  /// fingertips (a standing hexbar, 80 mm tall, ran into a finger as it came under the hand and
  /// was pushed over: seed 1 part 35). The eye-in-hand cell chooses its follow height and the
  /// height its descent starts from with fingers_clear_aside (EyeInHandCell::intercept).
  virtual double hover_height(const std::string& type, const grasp::GraspChoice& choice,
                              const Pose& T_base_part) const;
  /// Whether the open fingers of the hand `h_m` above the grasp `choice` keep `clearance_m` from
  /// the part of `type` at `T_base_part` while it comes `travel_m` along `dir` (base frame, unit)
  /// to under the hand (PickPlace::part_passes_fingers), or ride that much above its top. The one
  /// test of every height the hand waits, follows or descends at over a part.
  bool fingers_clear_at(const std::string& type, const grasp::GraspChoice& choice,
                        const Pose& T_base_part, double h_m, const Eigen::Vector3d& dir,
                        double travel_m, double clearance_m) const;
  /// Whether the open fingers of the hand `h_m` above the grasp `choice` (of the part of `type`
  /// at `T_base_part`) keep `clearance_m` from the part wherever the hand is between `d` aside
  /// (its horizontal part, from the grasp) and over the grasp: the follower's axes join the
  /// target each at its own time, so the hand moves anywhere in the rectangle of d's components
  /// along and across the belt, not on the straight line (a finger met a bracket's leg in stable
  /// pose 4 9 mm across, 3 mm along from the grasp, 36 mm above it, off the line from 13 mm
  /// across, 14 mm along). fingers_clear_at along the belt at 5 shifts across, 0 to d's.
  bool fingers_clear_aside(const std::string& type, const grasp::GraspChoice& choice,
                           const Pose& T_base_part, double h_m, Eigen::Vector3d d,
                           double clearance_m) const;
  /// One Kinect frame segmented and localized into `dets_` (false when none new).
  bool kinect_frame(double t_min);
  /// Track and grasp the recognized part on the moving belt (the Kinect, eye to hand; the
  /// eye-in-hand cell overrides it with the wrist webcam).
  virtual InterceptOutcome intercept(const Pose& T_base_part, const grasp::GraspChoice& choice,
                                     double s_exit);
  /// After a lift with the part, the belt stopped, before the place: the eye-in-hand cell runs
  /// the grasp check here (it may turn `plan`); nothing in eye to hand.
  virtual void check_held(PartRecord& /*rec*/, PickPlace::PlacePlan& /*plan*/, PickOutcome& /*out*/,
                          RunSummary& /*summary*/) {}
  /// Close, or open to the grasp's opening, through the core's gripper channel (beside the
  /// active skill). False when the core has no gripper attached.
  bool set_gripper(bool close, const grasp::Grasp& g);
  tracking::ToolState tool_state();
  /// Pop the light-sensor edges: every arrival is remembered with the encoder count then.
  void poll_arrivals();

  struct Arrival {
    double t = 0;             // edge time [s]
    std::int64_t counts = 0;  // encoder counts when it was seen
  };
  std::deque<Arrival> arrivals_;

  CellBackend& backend_;
  perception::Recognizer& recognizer_;
  PickPlace& pick_place_;
  TrackingCellConfig config_;
  StaticCell statics_;
  control::ArmKinematics kin_;
  tracking::BackgroundSegmenter seg_;
  tracking::CameraIntrinsics K_;
  std::optional<tracking::Localizer> loc_;  // made with the first frame's intrinsics
  hal::RgbdFrame frame_;
  double frame_t_ = 0;  // capture time of the last frame [s]
  std::vector<tracking::Detection> dets_;
  Pose kinect_correction_ =
      Pose::Identity();  // base <- base as the Kinect pose puts it (belt plane)
};

}  // namespace trackpick::cell
