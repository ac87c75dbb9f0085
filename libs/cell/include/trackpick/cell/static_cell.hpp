#pragma once
/// @file Static fetching (thesis §2.2, §5.4, Fig. 7.5): the belt runs, the light sensor fires,
/// the belt stops, the Kinect recognizes type and pose, the operation database gives the grasp,
/// the arm picks the part and places it on its type's platform, the belt restarts. Failures are
/// handled: "unknown" or low confidence → one more look, then the part is let pass; a grasp
/// that closes on nothing → retreat, look again, one retry; a safety stop → recorded, reset,
/// continue. Runs on any CellBackend (the simulated cell or real devices).
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/part_registry.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/perception/recognizer.hpp"

namespace trackpick::cell {

/// The run's failure cause of a pick-and-place failure.
FailureCause to_cause(PickFailure f) noexcept;

/// Settings of the static cycle. Values without a thesis source are assumed (reason given).
struct StaticCellConfig {
  double belt_speed_mps = 0.08;  ///< belt speed while parts come in [m/s] (the cell file's)
  double settle_s = 0.4;         ///< wait after the belt stopped before looking (assumed:
                                 ///< the belt stops within ~0.1 s, parts settle after)
  int recognition_attempts = 2;  ///< issue #7: retry once
  int grasp_attempts = 2;        ///< issue #7: one retry after a close on nothing
  Eigen::Vector3d pick_point_base =
      Eigen::Vector3d::Zero();       ///< belt top under the light
                                     ///< sensor beam, base frame: a part stopped by the sensor
                                     ///< lies near it [m]
  double pick_zone_radius_m = 0.15;  ///< detections farther from pick_point are other parts
  double arrival_timeout_s = 30.0;   ///< no part at the sensor this long → the run ends (assumed:
                                     ///< several feeder intervals plus the belt travel)
  double frame_timeout_s = 1.0;      ///< no new Kinect frame this long → camera failure
  double beam_clear_timeout_s = 15.0;  ///< after restarting, the part must leave the beam
  double recovery_lift_m = 0.08;       ///< after a safety stop the tool first rises this much
                                       ///< (assumed: clears the 15 mm rails and a standing part)
  /// The belt restarts once the part is released and the arm leaves the platform for the initial
  /// point (the next part comes while the arm gets there; it is looked at with the arm home),
  /// rather than once the arm is back at the initial point
  bool restart_on_way_back = false;
  std::vector<std::string> platform_names;  ///< platform index → name (ground-truth check)
  bool verbose = false;                     ///< log every look and every step (diagnostics)
  /// When set, every look that ends "unknown" leaves its Kinect frame there as a snapshot that
  /// `trackpick recognize --snapshot` replays: `part<N>_look<K>/` with kinect_depth.png (16-bit
  /// mm), kinect_rgb.png and camera.yaml (intrinsics, T_base_camera, the working area).
  std::string unknown_frames_dir;
};

/// The true part on the belt nearest to `p` (horizontally, within 0.25 m), or -1 (also when
/// `gt` is null); `out` gets it.
int nearest_true_part(const GroundTruth* gt, const Eigen::Vector3d& p, TruePart* out);

/// Called after every part and about once per second of cell time.
using RunProgress = std::function<void(const RunSummary&)>;

/// What finds the parts in a Kinect frame for the static look: the cell's recognizer, unless
/// StaticCell::set_recognition() puts another in its place (the scripted recognition of the
/// fake-backend tests, as BeltPartSensor scripts the tracking look).
using FrameRecognition =
    std::function<perception::RecognitionResult(const perception::RgbdFrame& frame)>;

class StaticCell {
 public:
  /// All references must outlive the cell.
  StaticCell(CellBackend& backend, perception::Recognizer& recognizer, PickPlace& pick_place,
             StaticCellConfig config);

  /// Handle `parts` parts (or until `stop` turns true, or no more parts arrive), filling
  /// `summary` as it goes (its records are valid after every part): the fetch runs as a task of
  /// the cell runtime, every part with its record and state in parts().
  void run(int parts, RunSummary& summary, const std::atomic<bool>* stop = nullptr,
           const RunProgress& progress = {});
  /// Every part the run has seen, with its state timeline (valid during and after run()).
  const PartRegistry& parts() const noexcept { return parts_; }

  /// The last Kinect frame recognized and its result (for the report overlay).
  const perception::RgbdFrame& last_frame() const noexcept { return last_frame_; }
  const perception::RecognitionResult& last_result() const noexcept { return last_result_; }
  /// Cell time window of the first part placed correctly ([-1, -1] when none), for the plots.
  double example_cycle_t0() const noexcept { return example_t0_; }
  double example_cycle_t1() const noexcept { return example_t1_; }

  // ---- the steps of the cycle, shared with the tracking cell (tracking_cell.hpp)

  /// Outcome of one look.
  enum class Look { found, unknown, no_frame };
  /// One look in halves for a task: the attempt counted (then a fresh Kinect frame into
  /// look_frame(), FreshFrameWait), ...
  void begin_look(PartRecord& rec) const noexcept { ++rec.recognition_attempts; }
  hal::RgbdFrame& look_frame() noexcept { return hal_frame_; }
  /// ... and that frame recognized (the belt stands): the best detection near the pick point
  /// with enough confidence goes to `det`; `rec` gets the attempt, type, pose and confidence.
  Look recognize_frame(PartRecord& rec, perception::Detection& det);
  /// After a safety stop, in halves for a task (StopRecovery, the fetch flow): the stop counted
  /// and logged (`faults`: the stop's fault bits, read before anything reset the core), the
  /// recovery as a task (PickPlace::recover_task into `out`: reset, lift, initial point), ...
  std::unique_ptr<CellTask> begin_recovery(RunSummary& summary, std::uint32_t faults,
                                           PickOutcome& out);
  /// ... and its end logged when it failed.
  static void end_recovery(const PickOutcome& out);
  /// After a place started at `since_s`, one look at the placements: true when the part
  /// `true_id` is on its type's platform (correct or wrong) from the ground truth (a real cell
  /// trusts the sequence), `rec` then has its outcome; else the task asks again 0.1 s later, at
  /// most 30 times, then not_on_platform() (dropped).
  bool placement_decided(PartRecord& rec, int true_id, double since_s) const;
  static void not_on_platform(PartRecord& rec);
  /// The recognition's pose errors against the true pose into `rec` (symmetry-aware:
  /// translation_error_mm, rotation_error_deg); nothing when `det` names no model.
  void record_pose_error(PartRecord& rec, const perception::Detection& det,
                         const Pose& T_base_part_true) const;
  /// End of one part's cycle: its cycle time (light sensor to now), the example cycle (the first
  /// part placed correctly), the record appended, fed and collision counts from the ground
  /// truth, cell time and counts. The flows run gripper_recovery() just before it (the continuous
  /// line's arm job before it serves the next part).
  void finish_part(RunSummary& summary, PartRecord& rec);
  /// A gripper in fault (a fault code it reported, issue #29) is reset, activated and opened
  /// again, so that the next part finds it working, as a task for the flow to run (none when it
  /// is not in fault): the reset and activation at its first tick, then the opening (a
  /// GripperAction, 5 s at the most, when the core holds) a SkillRun.
  std::unique_ptr<CellTask> gripper_recovery();
  /// End of a run, after the runtime returned (no task runs any more): the belt stopped and
  /// 50 ms let pass for the world to settle, fed and collision counts, a pending record for
  /// every part fed that never reached the light sensor, cell time and counts.
  void finish_run(RunSummary& summary);
  /// Verbose: the part contact events since the last call (time, geoms, gripper state, phase),
  /// under the record `index` (-1: after the last part).
  void log_part_contacts(int index);
  const StaticCellConfig& config() const noexcept { return config_; }
  /// The looks' recognition instead of the recognizer (empty: the recognizer again).
  void set_recognition(FrameRecognition recognition) { recognition_ = std::move(recognition); }
  /// Where look() expects the part (the tracking cell recognizes parts that moved past the
  /// light sensor while the arm was busy).
  void set_pick_point(const Eigen::Vector3d& p_base) noexcept { config_.pick_point_base = p_base; }

 private:
  /// The run's flow of parts as a task (static_cell.cpp).
  class FetchFlow;
  void log_arrival(const PartRecord& rec, int true_id, const TruePart& truth) const;
  void save_unknown_frame(const PartRecord& rec) const;  // config_.unknown_frames_dir
  void log_falls();  // -v: parts that fell off the belt since the last call

  CellBackend& backend_;
  perception::Recognizer& recognizer_;
  PickPlace& pick_place_;
  StaticCellConfig config_;
  PartRegistry parts_;
  FrameRecognition recognition_;  // empty: recognizer_
  hal::RgbdFrame hal_frame_;
  perception::RgbdFrame last_frame_;
  perception::RecognitionResult last_result_;
  double example_t0_ = -1.0, example_t1_ = -1.0;
  int fell_seen_ = 0;                     // verbose: parts seen fallen so far
  int part_contacts_seen_ = 0;            // part contacts counted into the records so far
  std::size_t part_contacts_logged_ = 0;  // verbose: part contact events printed so far
};

}  // namespace trackpick::cell
