#pragma once
/// @file `trackpick run`: the main job on the embedded simulated cell. Builds the cell from the
/// cell file, the model database (cached), the operation database and the sequence, runs the
/// scenario, and leaves in the output folder summary.json (rewritten after every part, so an
/// interrupted run still has a valid one), report.html with its plots, the Kinect overlay,
/// the control log and, with video, cell.mp4.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/line_member.hpp"
#include "trackpick/cell/run_control.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/static_cell.hpp"
#include "trackpick/cell/tracking_cell.hpp"

namespace trackpick::cell {

struct RunOptions {
  Scenario scenario = Scenario::static_fetch;
  int parts = 10;
  std::uint64_t seed = 1;
  std::string config;  ///< cell file ("" → <data>/cell.yaml)
  /// Robot file (`--robot`, .yaml or .urdf) in place of the cell file's robot.file ("": the cell
  /// file's). The sequence's initial point is the cell file's initial_q_deg when it has one value
  /// per joint of this arm, else the arm's home posture.
  std::string robot;
  std::string grasps;  ///< operation database ("" → <data>/grasps.yaml)
  /// Part types the feeder puts on the belt (`--types`); empty: the cell file's spawner.types.
  std::vector<std::string> types;
  std::string out_dir = "runs/latest";
  bool video = false;     ///< overview camera → cell.mp4 (ffmpeg)
  bool report = true;     ///< report.html and plots
  std::string cache_dir;  ///< model DB cache ("" → default_cache_dir())
  bool verbose = false;   ///< log every look and every step
  /// Tracking scenarios: interception strategy and belt speed [m/s] (0: the cell file's).
  std::string strategy = "rendezvous";
  double belt_speed_mps = 0.0;
  /// Tracking scenarios: the tool speed while tracking capped at this × the belt speed (0: none;
  /// nullopt: the tuning file's tracking.velocity_ratio, as the CLI does without the option)
  std::optional<double> velocity_ratio = 0.0;
  bool verify_grasps = true;   ///< grasp check after every grasp (issue #9; shipped verifier model)
  std::string verifier_model;  ///< "" → data/verifier/grasp_verifier.model (and its .skew)
  bool webcam_frames = false;  ///< save every grasp check's webcam frame to OUT/webcam/
  double grasp_yaw_error_deg = 0.0;  ///< fault injection: every grasp closes turned by U(-x, x) deg
  /// a skewed grasp whose estimate is within this is turned out at the place pose, beyond it the
  /// part is put back and grasped anew (0: every skewed grasp is re-grasped; nullopt: the tuning
  /// file's grasp_check.max_yaw_correction_deg, as the CLI does without the option)
  std::optional<double> max_yaw_correction_deg = 30.0;
  /// Fault injection (model/faults.hpp), as `--faults` takes it: "" keeps the cell file's
  /// `faults:` section, "none" turns it off, else this spec replaces it.
  std::string faults;
  /// Recording (docs/recording.md): OUT/run.mcap with the control channels at this rate [Hz]
  /// (1..1000; 0: no run.mcap); live view on this port (-1 off, 0 a free one).
  double record_rate_hz = 100.0;
  int live_port = -1;
  /// Camera frames in the recording and live view (`--record-images`): of the frames the cell
  /// grabs, at most this many per second per camera (0: every one; -1: none).
  double record_images_hz = 5.0;
  /// BackendRequest's observers (e.g. the DDS bridge of `--dds`; not owned, nullptr: none).
  control::LogSink* control_observer = nullptr;
  record::RunObserver* run_observer = nullptr;
  /// Tracking scenarios: the continuous line (the belt never stops for a pick; `--continuous`).
  bool continuous = false;
  /// The feeder: parts this far apart along the belt, uniform in [min, max] [m] (`--spacing`;
  /// 0: the cell file's spawner interval), or this many parts per minute (`--rate`; 0: none).
  double spacing_min_m = 0.0, spacing_max_m = 0.0;
  double rate_ppm = 0.0;
  /// One robot of a line of several (`trackpick line`, line_member.hpp; not owned, nullptr:
  /// alone): the continuous line takes the parts the member assigns it and ends when it says.
  LineMember* line_member = nullptr;
  /// The operator's pause and tool speed while the run goes on (run_control.hpp; e.g. the DDS
  /// bridge's commands; not owned, nullptr: none).
  const RunControl* control = nullptr;
};

/// The feeder's spacing from `--spacing`: "METRES" or "MIN:MAX" (random, uniform) into the
/// options. @throws Error naming the text when it is not one or two numbers.
void parse_spacing(const std::string& text, RunOptions& options);
/// `--record-images off|all|HZ` into options.record_images_hz (-1, 0, HZ).
/// @throws Error naming the option and the text.
void parse_record_images(const std::string& text, RunOptions& options);

/// What the run left behind.
struct RunArtifacts {
  std::string summary_json, report_html, control_log, overlay_png, video;
  std::vector<std::string> warnings;
};

/// Refuse bad options before anything is built (unknown scenario handled by parse_scenario;
/// parts out of 1..10000, an unknown strategy, a belt speed out of
/// range, a bad fault spec, an output path that is a file or cannot be created or written).
/// @throws Error naming the problem.
void validate_run_options(const RunOptions& options);

/// The pieces run_cell() builds a scenario from (tests build cells from them too):
/// the recognizer's working area on the belt (`T_base_belt`: the belt frame in the base frame),
perception::RecognizerConfig run_recognizer_config(const model::CellConfig& cell,
                                                   const Pose& T_base_belt,
                                                   const CellSettings& settings);
/// the static look and place settings (the tuning file's; the belt speed from the options or the
/// cell file),
/// @throws Error when the options' belt speed is over the conveyor's.
StaticCellConfig run_static_config(const model::CellConfig& cell, const std::string& cell_file,
                                   const Pose& T_base_world, const RunOptions& options,
                                   const CellSettings& settings);
/// and the tracking scenarios' settings on this cell (the tuning file's, with the belt frame,
/// window, strike threshold and lowest tool height from the cell's geometry).
TrackingCellConfig run_tracking_config(const model::CellConfig& cell, const Pose& T_base_world,
                                       const StaticCellConfig& static_config,
                                       const std::string& strategy, double velocity_ratio,
                                       const CellSettings& settings);

/// The depths and counts a long run is checked by (`trackpick eval soak`), read while it runs.
struct RunGauges {
  double t_s = 0.0;  ///< cell time [s]
  LineGauges line;   ///< the tracking cell's queues (zeros for static fetching)
  /// the control logger (zeros without a control log): records written, refused by the full
  /// ring, sequence gaps, and the ring's high-water mark of its capacity
  std::uint64_t log_written = 0, log_dropped = 0, log_gaps = 0;
  std::size_t log_ring_high_water = 0, log_ring_capacity = 0;
  /// the recording's session (zeros without one): messages, refused, queue high-water marks
  std::uint64_t record_messages = 0, record_dropped = 0;
  std::uint64_t record_queue_high_water_bytes = 0, record_queue_high_water_messages = 0;
};
/// Called with the progress (after every part and about once per simulated second).
using RunMonitor = std::function<void(const RunSummary&, const RunGauges&)>;

/// Run the scenario on the backend `make_backend` builds from the cell file (the simulated cell:
/// simcell::sim_backend_factory()). `stop` (e.g. set by SIGINT) ends it early with a valid
/// summary; `progress` is called after every part and about once per simulated second, and
/// `monitor` (when given) right after it with the gauges, and once more after the backend
/// finished (the logger's and the recording's final counts).
/// @throws Error / ConfigError naming the problem (config, data files, backend, output folder).
RunSummary run_cell(const RunOptions& options, const BackendFactory& make_backend,
                    const std::atomic<bool>* stop, const RunProgress& progress,
                    RunArtifacts* artifacts = nullptr, const RunMonitor& monitor = {});

}  // namespace trackpick::cell
