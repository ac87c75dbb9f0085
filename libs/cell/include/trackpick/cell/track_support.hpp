#pragma once
/// @file What the tracking tasks (eye to hand, eye in hand) share: the tool's state from the
/// core, the tracking skill's message, the gripper command beside it, the belt stop once a part
/// is lifted, the speed peak's record, the contact phase labels, the hand opened before the track
/// and the interception's tail (the retreat, the brake after a stop, the controlled stop and the
/// hand-over).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/cell_recording.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/tracking/interception.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::cell {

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

/// The tool's measured pose and velocity (FK and Jacobian of the measured joints) at the
/// backend's time.
tracking::ToolState measured_tool_state(CellBackend& backend, control::ArmKinematics& kin);
/// The tracking target as a TrackTarget message at cell time `t` [s].
control::TrackTargetMsg track_msg(const tracking::MotionTarget& m, double t);
/// Close, or open to the grasp's opening, through the core's gripper channel (beside the active
/// skill: a GripperAction skill would replace the motion and hold the joints). False when the core
/// has no gripper attached.
bool command_gripper(control::ControlCore& core, bool close, const grasp::Grasp& g);

/// The phase a part contact is attributed to while intercepting (GroundTruth::label_phase): the
/// target's phase ("approach", "descend", ...), or "thesis <phase>" from the thesis interceptor's
/// own phase while it has the arm (`thesis` non-null). Static strings.
const char* contact_phase_label(const tracking::MotionTarget& target,
                                const tracking::ThesisInterceptor* thesis) noexcept;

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
  /// Keep (speed, t, phases) when faster than the peak so far; `th` the thesis interceptor while
  /// it has the arm, else null.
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

/// The belt runs only while a part is intercepted (the thesis's stop-at-the-sensor flow): it stops
/// once the closed hand has lifted the part `kLiftM` clear (so the next part, which may have
/// passed the light sensor meanwhile, waits there for its recognition), and the belt's travel from
/// the lift's start is kept.
struct BeltStopOnLift {
  static constexpr double kLiftM =
      0.01;  ///< [m] assumed: above the contact margin, well under the 0.06 m lift
  bool stopped = false;
  std::int64_t counts_at_lift = 0;
  bool lifting = false;
  bool keep_running = false;  ///< the continuous line: the lift is noted, the belt never stopped
  /// Once per cycle: the hand `closed`, the interceptor's `status` (lifting once it is kLifting
  /// or kDone), `lift_m` the tool above the grasp [m].
  void update(hal::Conveyor& conv, bool closed, tracking::InterceptStatus status,
              double lift_m) noexcept;
  /// The belt's travel since the lift began [m]; -1 when it never began.
  double travel_m(const hal::Conveyor& conv) const noexcept;
};

/// Waiting, without blocking, for the arm to stand after a stop: polled every `period_s` up to
/// `polls` times while the core is in a state `busy` names (CellTask states use it).
struct CoreStopWait {
  static constexpr double period_s = 0.005;  ///< [s]
  int polls = 400;
  int done = 0;
  /// Start: `request` asks the core for a controlled stop first.
  void begin(control::ControlCore& core, bool request, int max_polls) noexcept {
    if (request) core.request_stop();
    polls = max_polls;
    done = 0;
  }
  /// True while waiting goes on (one more period to wait): the core still `stopping`, or not yet
  /// `idle` when `until_idle`; a fault ends the wait when `fault_ends`.
  bool wait_more(const control::ControlCore& core, bool until_idle, bool fault_ends) noexcept {
    const control::CoreState s = core.core_state();
    const bool busy = until_idle ? s != control::CoreState::idle &&
                                       !(fault_ends && s == control::CoreState::fault)
                                 : s == control::CoreState::stopping;
    if (!busy || done >= polls) return false;
    ++done;
    return true;
  }
};

/// The end of an interception, once the arm stands: the gripper's object flag into `io` (closed on
/// nothing after a lift without one), and the hand opened again when it `closed` without a lift.
void finish_intercept(control::ControlCore& core, InterceptOutcome& io, bool closed,
                      const grasp::Grasp& g);

/// The hand opened to a grasp's opening (a GripperAction skill, the arm holding): run without
/// blocking by a task (start(), then poll() every SkillRun::poll_period_s()), or blocking.
class HandOpening {
 public:
  /// Start; false when the gripper or the core refused it (failure() says why).
  bool start(CellBackend& backend, const grasp::Grasp& g, double timeout_s);
  /// One poll; true once the run is over (opened() then says how).
  bool poll(CellBackend& backend) { return run_.poll(backend); }
  bool opened() const noexcept { return run_.status() == control::SkillStatus::done; }
  /// Blocking (CellBackend::run_skill): true when opened.
  bool run(CellBackend& backend, const grasp::Grasp& g, double timeout_s);
  /// Why it did not open: the skill's error, or "did not finish".
  std::string failure() const;

 private:
  bool set(CellBackend& backend, const grasp::Grasp& g, double timeout_s);
  SkillRun run_;
  std::optional<control::GripperAction> open_;  // lives until the core let go of it
};

/// The tail of an interception task, the same for eye to hand and eye in hand: each tracking
/// period's target posted with its contact phase label, the belt stop on the lift, the lift's end
/// and the time-out; the retreat after an abort; the brake after the core stopped (a safety stop
/// or the skill's failure); the end (the record, a controlled stop unless faulted, the gripper's
/// object flag, the hand opened again after a close without a lift).
class InterceptTail {
 public:
  SpeedPeak peak;
  BeltStopOnLift belt_stop;
  InterceptionTrace trace;  ///< each period's estimate and target into the recording
  bool closed = false;      ///< the fingers were commanded to close

  /// One tracking period's target to the skill at cell time `t` [s], labelled with its phase
  /// (`thesis` the thesis interceptor while it has the arm, else null; `labels` may be null).
  static void post(GroundTruth* labels, control::TrackTarget& track,
                   const tracking::MotionTarget& target, const tracking::ThesisInterceptor* thesis,
                   double t);
  /// After post(): the belt stopped once the part is `lift_m` clear; kDone → lifted; `t_rel` [s]
  /// past `timeout_s` → timed out. True when the interception ends now (`io` says how).
  bool ends_after(hal::Conveyor& conv, tracking::InterceptStatus status, double lift_m,
                  double t_rel, double timeout_s, InterceptOutcome& io);
  /// Whether the retreat began (the first retreat() call was made).
  bool retreating() const noexcept { return retreating_; }
  /// One period of the retreat at `t` [s] to `target` (labelled "retreat"): true once it is over,
  /// at rest at the target or `timeout_s` [s] after it began.
  bool retreat(GroundTruth* labels, control::TrackTarget& track,
               const tracking::MotionTarget& target, const tracking::ToolState& tool, double t,
               double timeout_s);
  /// The core left `active` while tracking: the belt stopped with it (`stop_belt`), then wait
  /// up to `max_s` [s] for the arm to stand (brake()).
  void begin_brake(CellBackend& backend, bool stop_belt, double max_s);
  /// True while the arm still brakes (wait CoreStopWait::period_s); once over, `io` has the
  /// safety stop (the core faulted) or the tracking skill's end.
  bool braking(CellBackend& backend, const control::TrackTarget& track, InterceptOutcome& io);
  /// The end begins: the record into `io` (the time since `t_start` [s], the speed peak, the
  /// belt's travel while lifting), then a controlled stop unless faulted, waited up to `max_s`.
  void begin_end(CellBackend& backend, InterceptOutcome& io, double t_start,
                 const control::TrackTarget& track, double v_track, bool verbose, double max_s);
  /// True while the arm still comes to rest; once over, finish_intercept() was done.
  bool ending(CellBackend& backend, InterceptOutcome& io, const grasp::Grasp& g);

 private:
  CoreStopWait stop_wait_;
  bool retreating_ = false;
  double t_retreat_ = 0;
};

/// CoreStopWait's poll count for a wait of `seconds`.
int stop_polls(double seconds) noexcept;

}  // namespace trackpick::cell
