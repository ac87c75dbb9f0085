#pragma once
/// @file What a cell run did: one record per part and the run's summary, written as
/// `summary.json` (atomically: a reader never sees a half-written file, an interrupted run
/// still leaves the summary of what was done).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/perception/stable_poses.hpp"

namespace trackpick::cell {

/// Scenarios of `trackpick run` (thesis §2.2 static fetching, ch. 6 dynamic fetching).
enum class Scenario { static_fetch, eye_to_hand, eye_in_hand };
/// "static" | "eye-to-hand" | "eye-in-hand". @throws Error naming the valid values otherwise.
Scenario parse_scenario(const std::string& text);
const char* to_string(Scenario s) noexcept;

/// Outcome of one part.
enum class PartOutcome {
  placed_correct,  ///< on the platform of its true type
  placed_wrong,    ///< on another platform
  passed,          ///< the cell let it pass (recognition failed twice, or grasp failed twice)
  dropped,         ///< lost during the transfer
  missed,          ///< fell off the belt end without the cell acting on it
  pending,         ///< still on the belt when the run ended
};
const char* to_string(PartOutcome o) noexcept;

/// Why a part was not placed correctly, or what else went wrong in a run (the summary counts
/// them by cause; PartRecord::failure keeps the detail text).
enum class FailureCause {
  none,
  no_kinect_frame,     ///< the Kinect gave no frame to recognize from
  not_recognized,      ///< recognition: unknown or low confidence on every look
  no_grasp,            ///< the operation database has no grasp for the type and stable pose
  no_place,            ///< no place spot for the type
  unreachable,         ///< no reachable pose or IK solution for a via point or a follow pose
  outside_window,      ///< the part is outside its tracking window when tracking begins
  window_too_short,    ///< the window ran out before the interception could complete
  passed_exit,         ///< the part passed its exit boundary while being tracked
  part_lost,           ///< the tracker does not see the part
  device_unavailable,  ///< a camera could not be activated or has no valid intrinsics
  motion_failed,       ///< a motion was refused, failed or did not finish
  timed_out,           ///< the interception took longer than its time-out
  safety_stop,         ///< the core went to fault
  gripper_failed,      ///< the gripper action failed, or no gripper is attached
  closed_on_nothing,   ///< the gripper closed on nothing
  regrasp,             ///< the grasp check found the part skewed and it was not re-grasped
  object_lost,         ///< the object was no longer held after the transfer
  placed_wrong,        ///< placed on another platform than its type's
  not_on_platform,     ///< released, but not at rest on a platform
  no_webcam_frame,     ///< the grasp check had no (or a bad) webcam frame
  beam_blocked,        ///< the light sensor stayed blocked after the belt restarted
  not_arrived,         ///< fed, but did not reach the light sensor before the run ended
  for_another_robot,   ///< on a line of several robots: assigned to another one, it passed on
  paused,              ///< its window passed while the cell was paused (the continuous line)
};
/// The cause's name as summary.json writes it (snake_case, e.g. "window_too_short").
const char* to_string(FailureCause c) noexcept;
/// Whether a part that ended with cause `c` was let pass by the belt (missed) rather than given
/// up by the cell (passed): the window ran out or it passed its exit boundary.
bool is_missed(FailureCause c) noexcept;

/// Where a part is in the cell's flow (PartRegistry). A part's record holds every change, so a
/// run shows each part's timeline; placed, passed, missed and dropped are final.
enum class PartState : std::uint8_t {
  arrived,     ///< the light sensor saw it (its encoder count stamped)
  recognized,  ///< type and pose from the Kinect (the pose stamped with the encoder count)
  planned,     ///< grasp, place and window chosen
  approach,    ///< the arm moves to it (the static pick, the interception's approach)
  track,       ///< followed on the moving belt
  close,       ///< the gripper closes on it
  lift,        ///< lifted off the belt
  verify,      ///< the grasp check looks at it in the hand
  place,       ///< carried to its platform and released
  placed,      ///< on a platform (final)
  passed,      ///< let pass by the cell: not recognized, no grasp, out of reach (final)
  missed,      ///< the belt took it out of reach before it was lifted (final)
  dropped,     ///< lost or not released onto a platform (final)
  recover,     ///< the cell recovers from a stop while serving it
};
/// The state's name as summary.json writes it ("arrived", ...).
const char* to_string(PartState s) noexcept;
/// Whether `s` ends a part's way through the cell.
bool is_final(PartState s) noexcept;

/// One state change of a part.
struct PartTransition {
  PartState state = PartState::arrived;
  double t_s = 0.0;  ///< cell time [s]
};

/// One part's story.
struct PartRecord {
  int index = 0;                ///< 1, 2, ... in arrival order at the light sensor
  std::string true_type;        ///< ground truth (sim); "" on a real cell
  std::string recognized_type;  ///< "unknown" when recognition failed
  int stable_pose = -1;         ///< recognized stable pose
  double confidence = 0.0;
  double translation_error_mm = -1.0;  ///< recognized vs true pose (symmetry-aware); -1 unknown
  double rotation_error_deg = -1.0;
  /// The point of the true part (its frame [m]) the recognized origin stands for: the origin of
  /// the symmetric equivalent nearest to it (simulation; NaN unknown). The report compares the
  /// tracking's estimate of the part with the true path of this point.
  Eigen::Vector3d tracked_point_part = Eigen::Vector3d::Constant(std::nan(""));
  int recognition_attempts = 0;
  int grasp_attempts = 0;
  PartOutcome outcome = PartOutcome::pending;
  FailureCause cause = FailureCause::none;  ///< why it was not placed correctly
  std::string failure;                      ///< the detail of `cause` ("" when placed correctly)
  double arrival_s = 0.0;                   ///< light-sensor time [s]
  double cycle_s = 0.0;                     ///< light sensor -> belt restarted [s]
  double recognition_ms = 0.0;              ///< processing time of the last recognition
  std::string verification;  ///< grasp check verdict of each grasp, in order, ", "-separated
                             ///< (correct | skewed_cw | skewed_ccw | no_part | no webcam frame); ""
                             ///< when none ran
  double verification_skew_deg =
      std::numeric_limits<double>::quiet_NaN();  ///< estimated skew of a skewed grasp
  bool corrected = false;  ///< a skewed grasp was corrected (place yaw turned, or re-grasped)
  int part_contacts = 0;   ///< unplanned arm/gripper-part contacts while this part was handled
                           ///< (since the last part's record; GroundTruth::part_contacts)
  std::vector<PartTransition> states;  ///< its state timeline (PartRegistry); empty when none kept
  // tracking scenarios (-1 / "" otherwise)
  double peak_tool_speed_mps = -1.0;  ///< measured tool speed peak during the interception [m/s]
  double grasp_travel_m =
      -1.0;               ///< part travel from the light sensor to where the gripper closed [m]
  double track_s = -1.0;  ///< belt restart to lifted clear (or abort) [s]
  double belt_travel_lifting_m =
      -1.0;                 ///< belt travel while the held part was lifted [m]: the
                            ///< belt stops once it is clear (TrackingCell::BeltStopOnLift)
  int webcam_updates = -1;  ///< eye in hand: webcam tracking updates before the grasp
  double belt_yaw_correction_deg =
      std::numeric_limits<double>::quiet_NaN();  ///< eye in hand:
                                                 ///< the Hough belt-edge yaw correction R_c applied
                                                 ///< (NaN: no edge seen)
};

/// The faults the run was made under (`faults:` of the cell file or `--faults`) and what they
/// did: frames the camera decorators dropped, the belt speed factors applied, the extrinsic
/// error of the Kinect pose the cell used.
struct FaultRecord {
  std::string spec = "none";  ///< as `--faults` takes it
  double drop_fraction = 0.0, latency_s = 0.0, belt_speed_change = 0.0;
  double extrinsic_translation_m = 0.0, extrinsic_rotation_deg = 0.0;
  std::uint64_t seed = 0;  ///< the seed used (the run's when the spec has none)
  std::uint64_t kinect_frames = 0, kinect_dropped = 0;  ///< frames through the Kinect decorator
  std::uint64_t webcam_frames = 0, webcam_dropped = 0;
  double belt_factor_min = 1.0, belt_factor_max = 1.0;  ///< belt speed / set-point while running
  double extrinsic_applied_mm = 0.0, extrinsic_applied_deg = 0.0;  ///< used vs true Kinect pose
};

/// The run.
struct RunSummary {
  Scenario scenario = Scenario::static_fetch;
  std::uint64_t seed = 0;
  int parts_requested = 0;
  int parts_fed = 0;     ///< parts the feeder put on the belt
  int parts_picked = 0;  ///< grasps that held the part (gripper reported an object)
  int parts_placed_correct = 0;
  int parts_placed_wrong = 0;
  int parts_missed = 0;  ///< fell off the belt or were let pass
  /// On a line of several robots (docs/line.md): parts recognized here that the line assigned to
  /// another robot and that passed on (not in `parts`, not missed).
  int parts_passed_on = 0;
  int parts_dropped = 0;
  int grasp_retries = 0;
  int recognition_retries = 0;
  int safety_stops = 0;
  int collisions = 0;
  int part_contacts = 0;      ///< unplanned arm/gripper-part contacts (GroundTruth::part_contacts)
  double mean_cycle_s = 0.0;  ///< mean light-sensor-to-restart time of placed parts [s]
  /// Placed correctly per minute of cell time, from the first arrival to the last outcome
  double parts_per_minute = 0.0;
  int belt_stops = 0;  ///< times the cell stopped the running belt
  /// The operator's pauses (run_control.hpp): holds between parts, and the cell time they took
  int pauses = 0;
  double paused_s = 0.0;
  bool continuous = false;  ///< the continuous line (the belt never stops for a pick)
  double sim_time_s = 0.0;  ///< cell time of the run [s]
  double wall_time_s = 0.0;
  bool interrupted = false;              ///< stopped by the user (Ctrl-C) or the time limit
  std::string stop_reason;               ///< "" when it ran to the end
  std::map<FailureCause, int> failures;  ///< cause -> count (part failures and run events)
  std::vector<PartRecord> parts;
  int verified_correct = 0;  ///< grasp checks that found the part held correctly
  int verified_skewed = 0;   ///< grasp checks that found it skewed (cw or ccw)
  int corrected = 0;         ///< skewed grasps corrected (place yaw turned, or re-grasped)
  // tracking scenarios (written for them only)
  double belt_speed_mps = 0.0;      ///< belt speed while parts are tracked [m/s]
  double velocity_ratio_cap = 0.0;  ///< the set cap (TrackingCellConfig::velocity_ratio; 0 = none)
  double velocity_ratio = 0.0;  ///< largest measured tool speed of any interception ÷ belt speed
  std::string strategy;         ///< interception strategy ("thesis" | "rendezvous")
  FaultRecord faults;           ///< written as "faults" in every summary
};

/// Record that `rec` ends with `cause` (its detail `detail`; the cause's name when empty) and
/// count the cause in `summary.failures`.
void record_failure(RunSummary& summary, PartRecord& rec, FailureCause cause,
                    const std::string& detail);

/// Translation error [m] of an estimated part pose against the true one, symmetry-aware: the
/// smallest distance of the estimate's origin to the origin of any symmetric equivalent of the
/// true pose (the part's symmetries `sym` are rotations about its centre of mass `com_part`,
/// part frame; a continuous symmetry sweeps the origin round the axis). A recognition that
/// found a symmetric equivalent of the part is then not reported off by where its origin went.
double symmetric_translation_error(const perception::Symmetry& sym, const Eigen::Vector3d& com_part,
                                   const Pose& T_est, const Pose& T_true);
/// The origin of the symmetric equivalent of the true pose nearest to the estimate's origin, in
/// the true part's frame [m] (the point symmetric_translation_error() measures to).
Eigen::Vector3d symmetric_equivalent_origin(const perception::Symmetry& sym,
                                            const Eigen::Vector3d& com_part, const Pose& T_est,
                                            const Pose& T_true);

/// Recompute the counters derived from `parts` (placed/missed/dropped, mean cycle time).
void finalize_counts(RunSummary& s);

/// The summary as JSON text (keys as in the README).
std::string summary_json(const RunSummary& s);
/// Write `summary_json` to `path` through a temporary file and a rename.
/// @throws Error naming the path when it cannot be written.
void write_summary(const std::filesystem::path& path, const RunSummary& s);

/// The parts' records as a run finishes them, one JSON line each (the object summary.json's
/// `parts[]` holds), appended and flushed at once: a run that ends anyhow keeps every finished
/// part, and the bytes written grow with the run's length only (summary.json, written whole,
/// is rewritten less often as a run grows: run.cpp).
class PartLog {
 public:
  /// Create (or empty) the file. @throws Error naming the path when it cannot be written.
  explicit PartLog(std::filesystem::path path);
  /// One part's line. @throws Error naming the path when it cannot be written.
  void append(const PartRecord& p, Scenario scenario);
  std::size_t lines() const noexcept { return lines_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::size_t lines_ = 0;
};

}  // namespace trackpick::cell
