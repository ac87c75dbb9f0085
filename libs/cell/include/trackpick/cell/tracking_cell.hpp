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
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/belt_part_sensor.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/encoder_trail.hpp"
#include "trackpick/cell/line_member.hpp"
#include "trackpick/cell/part_registry.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/static_cell.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/cell/track_support.hpp"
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

/// The interception strategy named `text` (a registered Interceptor: "thesis", "rendezvous").
/// @return the name. @throws Error naming the valid ones otherwise.
std::string parse_strategy(const std::string& text);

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

/// The continuous line: the belt never stops for a pick; parts are recognized on the moving belt,
/// queued, and taken in the order the scheduler chooses (continuous_line.cpp).
struct ContinuousLineConfig {
  bool enabled = false;
  /// A part is first looked at once it is this far past the light sensor [m]; assumed: most of
  /// it past the beam, well before the window's reachable part
  double look_after_m = 0.05;
  /// ... and again, when not recognized, each time it moved on this much more [m]; assumed: a
  /// different view of it
  double relook_after_m = 0.03;
  int look_attempts = 3;  ///< looks at a part before it passes as not recognized
  /// The arm needs at least this long from where it is to the close on a part [s]: a part whose
  /// window ends sooner is not begun (it passes as missed); assumed: the transfer to the hover,
  /// the descent and the close at the shipped caps
  double reach_time_s = 3.0;
  /// The arm waits for the next part at a ready pose beside the belt, tool down: this far
  /// downstream of the light sensor [m], this far across from the belt's centre line (negative:
  /// toward the arm) [m] and this high above the belt [m]; assumed: past where the Kinect looks at
  /// arriving parts, early in the reachable window, outside the parts' way
  double ready_after_sensor_m = 0.15;
  double ready_lateral_m = -0.22;
  double ready_height_m = 0.08;
  /// The hand waits for a part (the rendezvous's hover) no farther upstream than this far
  /// downstream of the light sensor [m], even where the part comes into reach sooner: a part
  /// taken sooner is carried to a platform upstream over the parts that follow it
  double meet_after_sensor_m = 0.0;
  /// After a place the arm goes straight on from above the platform, to the next part or the
  /// ready pose, rather than first back to the sequence's initial point
  bool skip_initial_after_place = false;
};

/// Settings of the tracking cycle. Values without a thesis source are assumed (reason given).
struct TrackingCellConfig {
  /// Recognition at the light sensor, retries, pick point, platform names; its belt speed is the
  /// tracking speed.
  StaticCellConfig base;
  /// The interception strategy: a registered Interceptor's name (interceptor.hpp).
  std::string strategy = "rendezvous";
  /// The belt in the base frame; `s_start` .. `s_exit` bound every window (the per-part exit is
  /// the end of the reachable span, never beyond this one).
  tracking::BeltFrame belt;
  /// The belt's downstream end along it [m]: a part carried past it has left the belt.
  double belt_end_s = 0.5;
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
  // the tracking tasks' skill bounds (eye to hand and eye in hand)
  double motion_timeout_s = 15.0;  ///< a transfer move (as the sequence's) [s]; assumed
  double gripper_timeout_s = 4.0;  ///< a gripper action (as the sequence's) [s]; assumed
  double retreat_timeout_s = 3.0;  ///< the retreat straight up (well under a second) [s]; assumed
  double brake_wait_s = 3.0;       ///< a safety stop's brake waited at the most [s]; assumed
  double stop_wait_s = 2.0;        ///< a controlled stop waited at the most [s]; assumed
  double locate_period_s = 0.01;   ///< Kinect polling while locating the part [s]
  /// A part's own light-sensor edges: within its length along the belt plus this of its first [m];
  /// assumed: the beam's width and the encoder's delay
  double edge_margin_m = 0.02;
  /// The length along the belt of a part not recognized [m]: below the feeder's 0.28 m entry
  /// clearance, above the parts' lengths (assumed)
  double unknown_part_length_m = 0.15;
  /// A part not recognized where it stands is moved on this far for another look [m]; assumed: a
  /// different view of it, well inside the window (0.3-0.5 m)
  double relook_nudge_m = 0.04;
  /// eye to hand: the part's footprint centre is looked for this far around its recognized
  /// origin where it stands [m]; assumed
  double locate_radius_m = 0.08;
  ContinuousLineConfig continuous;
};

/// The rendezvous parameters of `config` with its hover and lift heights, close time and lowest
/// tool height.
tracking::RendezvousParams rendezvous_params(const TrackingCellConfig& config);

/// What a tracking cell holds now that could grow with the length of a run (long-run checks,
/// `trackpick eval soak`): all but the records are bounded by the parts on the belt or a window.
struct LineGauges {
  std::size_t line_parts = 0;  ///< the continuous line's queue (parts on the line, until finished)
  std::size_t arrivals = 0;    ///< light-sensor edges not yet taken up
  int in_flight = 0;           ///< registry parts not in a final state
  std::size_t records = 0;     ///< registry records kept (one per part seen: the summary's)
  std::size_t trail_samples = 0, trail_capacity = 0;  ///< EncoderTrail
};

/// The eye-to-hand tracking cell; its Kinect pipeline is the BeltPartSensor of the interception
/// task.
class TrackingCell : private BeltPartSensor {
 public:
  /// All references must outlive the cell. @throws Error on an invalid belt frame or params.
  TrackingCell(CellBackend& backend, perception::Recognizer& recognizer, PickPlace& pick_place,
               TrackingCellConfig config);
  virtual ~TrackingCell() = default;

  /// Handle `parts` parts (or until `stop` turns true, or no more parts arrive), filling
  /// `summary` as it goes (its records are valid after every part).
  void run(int parts, RunSummary& summary, const std::atomic<bool>* stop = nullptr,
           const RunProgress& progress = {});

  /// Every part the line has seen, with its state (valid during and after run()).
  const PartRegistry& parts() const noexcept { return parts_; }
  /// The depths of its queues and buffers now (continuous_line.cpp).
  LineGauges line_gauges() const noexcept;
  const perception::RgbdFrame& last_frame() const noexcept { return statics_.last_frame(); }
  const perception::RecognitionResult& last_result() const noexcept {
    return statics_.last_result();
  }
  double example_cycle_t0() const noexcept { return statics_.example_cycle_t0(); }
  double example_cycle_t1() const noexcept { return statics_.example_cycle_t1(); }
  /// The look at the light sensor recognized by `recognition` instead of the recognizer (empty:
  /// the recognizer again; StaticCell::set_recognition).
  void set_recognition(FrameRecognition recognition) {
    statics_.set_recognition(std::move(recognition));
  }
  /// The eye-to-hand interception's part sensor instead of the cell's Kinect pipeline (which
  /// then takes no background reference at the run's start); it must outlive the run. Null: the
  /// Kinect pipeline again. The stop-at-sensor flow only: the continuous line looks through the
  /// pipeline itself.
  void set_part_sensor(BeltPartSensor* sensor) noexcept {
    sensor_ = sensor ? sensor : static_cast<BeltPartSensor*>(this);
  }
  /// The continuous line as one robot of several on one belt (line_member.hpp): it takes only
  /// the parts `member` says are its own and ends when the member says the line ended (no
  /// arrival time-out). It must outlive the run. Null: the cell alone on its belt.
  void set_line_member(LineMember* member) noexcept { member_ = member; }

 protected:
  /// The stretch of belt over which the part's grasp, hover and lift poses stay reachable when the
  /// part (now at `s0`) moves along the belt: from where it comes into reach (and no sooner than
  /// the continuous line's meeting point) when the interception waits for it there
  /// (waits_for_reach()), else from `s0` only (empty when `s0` is out of reach).
  ReachWindow reachable_window(const Pose& T_base_tool_grasp, double s0, double hover_m);
  /// Whether the interception can wait ahead of a part seen upstream of the arm's reach until the
  /// part comes into it (eye to hand: the hand waits over the part's path); the eye-in-hand cell
  /// follows the part from where it is.
  /// The stop-at-sensor flows do not (their belt stands while the arm moves to the hover).
  virtual bool waits_for_reach() const noexcept { return config_.continuous.enabled; }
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
  // BeltPartSensor: the Kinect pipeline above
  bool activate_sensor() override;
  void deactivate_sensor() override;
  bool next_frame(double t_min, double& t_frame,
                  std::vector<tracking::Detection>& detections) override;
  /// The interception of one part as a task of the cell runtime and how to read its outcome
  /// once it finished.
  struct InterceptRun {
    std::unique_ptr<CellTask> task;
    std::function<InterceptOutcome()> outcome;
    /// Where the task has brought the part so far (approach, track, close).
    std::function<PartState()> phase;
  };
  /// Track and grasp the recognized part on the moving belt (the Kinect, eye to hand; the
  /// eye-in-hand cell overrides it with the wrist webcam).
  /// `part` is its number in the run (the recording's).
  /// `window`: the stretch of belt it can be taken in (reachable_window()).
  virtual InterceptRun intercept_task(int part, const Pose& T_base_part,
                                      const grasp::GraspChoice& choice, const ReachWindow& window);
  /// After a lift with the part, the belt stopped, before the place: the eye-in-hand cell's
  /// grasp check as a task for the flow to run (it may turn `plan`; its verdict goes into `rec`
  /// and `summary` once it finished); none in eye to hand. The references must outlive the task.
  virtual std::unique_ptr<CellTask> check_held_task(PartRecord& /*rec*/,
                                                    PickPlace::PlacePlan& /*plan*/,
                                                    PickOutcome& /*out*/, RunSummary& /*summary*/) {
    return nullptr;
  }
  /// Close, or open to the grasp's opening, through the core's gripper channel (beside the
  /// active skill). False when the core has no gripper attached.
  bool set_gripper(bool close, const grasp::Grasp& g);
  tracking::ToolState tool_state();
  /// Pop the light-sensor edges: every arrival is remembered with the encoder count then, and
  /// gets its record in parts() at once.
  void poll_arrivals();

  /// A light-sensor edge: a part arriving.
  struct Arrival {
    double t = 0;             ///< edge time [s]
    std::int64_t counts = 0;  ///< encoder counts when it was seen
    int part = 0;             ///< its record in parts()
  };
  // what the eye-in-hand cell's interception reads and drives
  std::deque<Arrival>& arrivals() noexcept { return arrivals_; }
  CellBackend& backend() noexcept { return backend_; }
  const TrackingCellConfig& config() const noexcept { return config_; }
  PickPlace& pick_place() noexcept { return pick_place_; }
  perception::Recognizer& recognizer() noexcept { return recognizer_; }
  control::ArmKinematics& kinematics() noexcept { return kin_; }
  const EncoderTrail& encoder_trail() const noexcept { return trail_; }

 private:
  /// One part's way through the cell: its record and what the cell saw and chose for it.
  struct PartFlow {
    PartRecord rec;
    Arrival arrival;
    perception::Detection det;
    StaticCell::Look seen = StaticCell::Look::no_frame;
    grasp::GraspChoice choice;
    PickPlace::PlacePlan plan;
    PickOutcome out;
    double s_enter = 0;  ///< where its window begins along the belt (comes into reach) [m]
    double s_exit = 0;   ///< end of its window along the belt [m]
    int true_id = -1;    ///< the true part (simulation), -1 unknown
    TruePart truth;
    InterceptRun intercept;              ///< while it is intercepted
    std::unique_ptr<CellTask> sequence;  ///< while it is placed (or the arm goes home)
    PickOutcome placed;                  ///< the place sequence's outcome
    double t_place = 0;                  ///< when the place began [s]
  };
  /// What the run keeps between parts: the last part's light-sensor count and its length along
  /// the belt (its own edges are no arrivals).
  struct LineState {
    bool have_last = false;
    std::int64_t last_arrival_counts = 0;
    double last_length_m = 0;
    double last_progress_s = 0;
  };
  /// The light-sensor watch: a task that polls the edges every control cycle, so every part
  /// gets its record the moment it arrives, whatever the arm is doing (tracking_cell.cpp).
  class ArrivalWatch;
  /// The Kinect's background reference of the empty belt as a task (tracking_cell.cpp).
  class ReferenceCapture;
  /// The segmenter's parameters with its window: the belt's image from upstream of the light
  /// sensor to its exit end, up to 0.2 m above it (none without the Kinect's intrinsics).
  std::optional<tracking::SegmenterParams> segmentation_window();
  /// After the reference frames: the camera off, the Kinect's pose corrected from the belt plane
  /// in the last one (when on and the reference is ready).
  void end_reference();
  /// The line's flow of parts as a task over PartFlow and the registry: wait for an arrival,
  /// look, plan, intercept, place, finish the record (tracking_cell.cpp).
  class LineFlow;
  /// The continuous line (continuous_line.cpp): a part on it, the queue two tasks share (the
  /// looker: arrivals, looks on the moving belt, plans, placements, parts let pass; the arm job:
  /// the scheduler's choice, interception and place), and its run.
  struct LinePart;
  struct LineQueue;
  class LineLooker;
  class ArmJob;
  void run_line(int parts, RunSummary& summary, const std::atomic<bool>* stop,
                const RunProgress& progress, CellTask& watch);
  /// The ready pose's joints (ContinuousLineConfig): of its tool-down IK solutions inside the
  /// joint limits (5 deg margin), the quickest to reach from the initial point; none when the
  /// pose is out of reach.
  std::optional<control::JointVector> ready_configuration();
  /// Where a queued part is now along the belt (its pose carried from its frame) [m].
  double carried_s(const LinePart& p) const;
  /// Its registry entry and record finished, the record into the summary.
  void finish_line_part(LineQueue& q, LinePart& p);
  /// Drop the edges the last part makes itself as the rest of it passes the beam (and the
  /// records of edges the interception dropped as the part's own).
  void drop_own_edges(const LineState& line);
  /// The part's place in the pick point, its true part (simulation) once the belt stood.
  void locate_at_rest(PartFlow& f);
  /// After the looks: the recognized pose corrected, the part's length along the belt.
  void finish_look(PartFlow& f, LineState& line);
  /// Its grasp, the place planned, its window along the belt (the grasp's equivalents where
  /// the first is out of reach); a part that cannot be taken passes with its cause.
  void plan_part(PartFlow& f, RunSummary& summary);
  /// The record after the interception; false when the part was not lifted (the record then
  /// says why).
  bool record_intercept(PartFlow& f, const InterceptOutcome& io, RunSummary& summary);
  /// The record after the place sequence; after a safety stop in it, the stop's recovery as a
  /// task for the flow to run (StopRecovery), else none.
  std::unique_ptr<CellTask> record_place(PartFlow& f, const PickOutcome& po, RunSummary& summary);
  /// After a stop while tracking, as a task (StopRecovery): the belt stands, the fault is reset,
  /// the hand lets the part go where it is (it is missed; it rides on when the belt restarts),
  /// the arm goes home. Without a grasp (`g` null): only the static cell's recovery, of the
  /// faults the core shows now.
  std::unique_ptr<CellTask> stop_recovery(RunSummary& summary, const grasp::Grasp* g);
  /// The place of part `id` keeps clear of the other parts the line knows on the belt (let
  /// pass, missed, waiting), carried to now and moving with the belt when it runs.
  void keep_clear_of_belt_parts(int id);
  /// The belt's travel since the encoder showed `counts` [m] (0 while its scale is unknown).
  double travel_since(std::int64_t counts) const;

  std::deque<Arrival> arrivals_;
  const LineQueue* line_ = nullptr;  // the continuous line's queue while run_line() runs
  EncoderTrail trail_;               // the encoder's counts by time (poll_arrivals), every 10 ms
  double trail_last_t_ = 0;
  PartRegistry parts_;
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
      Pose::Identity();            // base <- base as the Kinect pose puts it (belt plane)
  BeltPartSensor* sensor_ = this;  // the interception's part sensor (set_part_sensor)
  LineMember* member_ = nullptr;   // one robot of a line (set_line_member)
};

}  // namespace trackpick::cell
