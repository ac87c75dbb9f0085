#pragma once
/// @file What the tracking tasks (eye to hand, eye in hand) share: the tool's state from the
/// core, the tracking skill's message, the gripper command beside it, the belt stop once a part
/// is lifted, the speed peak's record and the contact phase labels.
#include <cstdint>
#include <limits>
#include <string>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/control/arm_kinematics.hpp"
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

}  // namespace trackpick::cell
