#include "trackpick/cell/run.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/eye_in_hand_cell.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/model_cache.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/report.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/faults.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/perception/overlay.hpp"
#include "trackpick/record/run_recording.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

namespace fs = std::filesystem;

void validate_run_options(const RunOptions& o) {
  (void)parse_strategy(o.strategy);
  if (!std::isfinite(o.belt_speed_mps) || o.belt_speed_mps < 0 || o.belt_speed_mps > 0.5)
    throw Error(fmt::format(
        "--belt-speed {} out of range: (0, 0.5] m/s (the conveyor's limit), 0 = the cell file's",
        o.belt_speed_mps));
  if (o.max_yaw_correction_deg &&
      !(*o.max_yaw_correction_deg >= 0 && *o.max_yaw_correction_deg <= 45))
    throw Error(fmt::format("--max-yaw-correction-deg {} out of range [0, 45] deg",
                            *o.max_yaw_correction_deg));
  if (!o.faults.empty()) (void)model::parse_fault_spec(o.faults);
  if (o.velocity_ratio &&
      !(*o.velocity_ratio == 0 || (*o.velocity_ratio > 1 && *o.velocity_ratio <= 50)))
    throw Error(fmt::format(
        "--velocity-ratio {} out of range: (1, 50] (the arm must outrun the belt), 0 = no cap",
        *o.velocity_ratio));
  if (!(o.record_rate_hz == 0 || (o.record_rate_hz >= 1 && o.record_rate_hz <= 1000)))
    throw Error(fmt::format("--record-rate {} out of range: 1..1000 Hz, 0 = no recording",
                            o.record_rate_hz));
  if (!(o.record_images_hz == -1 || o.record_images_hz == 0 ||
        (o.record_images_hz >= 0.1 && o.record_images_hz <= 100)))
    throw Error(fmt::format(
        "--record-images {} out of range: 0.1..100 Hz, 'all' (every frame), 'off' (none)",
        o.record_images_hz));
  if (o.live_port < -1 || o.live_port > 65535)
    throw Error(fmt::format("--live {} out of range 0..65535 (0 = a free port)", o.live_port));
  if (o.line_member && !o.continuous)
    throw Error("a robot of a line runs the continuous line (--continuous)");
  if (o.continuous && o.scenario == Scenario::static_fetch)
    throw Error(
        "--continuous: only the tracking scenarios (eye-to-hand, eye-in-hand) pick from "
        "a belt that keeps running");
  if (o.spacing_min_m != 0 || o.spacing_max_m != 0) {
    if (!(o.spacing_min_m >= 0.05 && o.spacing_min_m <= 5.0) ||
        !(o.spacing_max_m >= o.spacing_min_m && o.spacing_max_m <= 5.0))
      throw Error(
          fmt::format("--spacing {}:{} out of range: 0.05..5 m, the maximum not below the minimum",
                      o.spacing_min_m, o.spacing_max_m));
    if (o.rate_ppm != 0) throw Error("--spacing and --rate: give one of them");
  }
  if (o.rate_ppm != 0 && !(o.rate_ppm >= 0.5 && o.rate_ppm <= 120))
    throw Error(fmt::format("--rate {} out of range: 0.5..120 parts per minute", o.rate_ppm));
  if (o.parts < 1 || o.parts > 10000)
    throw Error(fmt::format("--parts {} out of range 1..10000", o.parts));
  if (o.out_dir.empty()) throw Error("--out: empty output folder");
  const fs::path out(o.out_dir);
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw Error("--out " + o.out_dir + ": exists and is not a folder");
  fs::create_directories(out, ec);
  if (ec) throw Error("--out " + o.out_dir + ": cannot create the folder (" + ec.message() + ")");
  const fs::path probe = out / (".write-test." + std::to_string(::getpid()));
  {
    std::ofstream f(probe);
    if (!f || !(f << "x")) throw Error("--out " + o.out_dir + ": folder is not writable");
  }
  fs::remove(probe, ec);
  if (!o.config.empty() && !fs::exists(o.config))
    throw Error("--config " + o.config + ": no such file");
  if (!o.grasps.empty() && !fs::exists(o.grasps))
    throw Error("--grasps " + o.grasps + ": no such file");
}

void parse_spacing(const std::string& text, RunOptions& o) {
  auto number = [&](const std::string& t) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != t.size() || !std::isfinite(v))
      throw Error("--spacing " + text + ": not a distance in metres (METRES or MIN:MAX)");
    return v;
  };
  const std::size_t colon = text.find(':');
  o.spacing_min_m = number(text.substr(0, colon));
  o.spacing_max_m = colon == std::string::npos ? o.spacing_min_m : number(text.substr(colon + 1));
}

void parse_record_images(const std::string& text, RunOptions& o) {
  if (text == "off") {
    o.record_images_hz = -1;
    return;
  }
  if (text == "all") {
    o.record_images_hz = 0;
    return;
  }
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !(v >= 0.1 && v <= 100))
    throw Error("--record-images " + text +
                ": not 'off', 'all' or a rate in Hz (0.1..100) of the frames the cell grabs");
  o.record_images_hz = v;
}

// --spacing / --rate: the feeder's interval from the belt speed (parts `spacing` apart on a belt
// that keeps running); the singulating feeder's entry clearance kept below the spacing
void apply_feed(const RunOptions& o, double v_belt, model::CellConfig& cell) {
  auto& sp = cell.spawner;
  if (o.rate_ppm > 0) {
    sp.interval_min_s = sp.interval_max_s = 60.0 / o.rate_ppm;
    sp.entry_clearance_m = std::min(sp.entry_clearance_m, 0.9 * v_belt * sp.interval_min_s);
  } else if (o.spacing_min_m > 0 && v_belt > 0) {
    sp.interval_min_s = o.spacing_min_m / v_belt;
    sp.interval_max_s = o.spacing_max_m / v_belt;
    sp.entry_clearance_m = std::min(sp.entry_clearance_m, 0.9 * o.spacing_min_m);
  }
}

// the recognizer's working area: the belt top (the tuning file's margin inside its sides: the
// rails stay out)
perception::RecognizerConfig run_recognizer_config(const model::CellConfig& cell,
                                                   const Pose& T_base_belt,
                                                   const CellSettings& settings) {
  const perception::RecognizerConfig area = perception::belt_recognizer_config(
      T_base_belt, -cell.conveyor.length_m / 2, cell.conveyor.length_m / 2,
      cell.conveyor.width_m / 2 - settings.recognition_side_margin_m,
      settings.recognition_max_height_m);
  perception::RecognizerConfig c = settings.recognizer;
  c.area_min = area.area_min;
  c.area_max = area.area_max;
  c.belt_normal_base = area.belt_normal_base;
  return c;
}

// the tracking cells on this cell: the tuning file's settings with the belt frame in the base
// frame, the tracking window from just upstream of the light sensor to just before the belt end
// (each part's window also ends where its grasp leaves the arm's reach), the strike threshold
// at the sensor (plus the file's offset) and the lowest tool height from the finger pads
TrackingCellConfig run_tracking_config(const model::CellConfig& cell, const Pose& T_base_world,
                                       const StaticCellConfig& sc, const std::string& strategy,
                                       double velocity_ratio, const CellSettings& settings) {
  TrackingCellConfig tc = settings.tracking;
  tc.velocity_ratio = velocity_ratio;
  tc.base = sc;
  tc.strategy = strategy;
  const auto& cv = cell.conveyor;
  tc.belt.origin =
      T_base_world * Eigen::Vector3d(cv.center_xy.x(), cv.center_xy.y(), cv.top_height_m);
  tc.belt.direction = (T_base_world.linear() * Eigen::Vector3d::UnitX()).normalized();
  tc.belt.surface_z = tc.belt.origin.z();
  tc.belt.half_width = cv.width_m / 2;
  tc.belt.s_start = cv.light_sensor_x_m - settings.window_start_before_sensor_m;
  tc.belt.s_exit = cv.length_m / 2 - settings.window_end_before_belt_end_m;
  tc.belt_end_s = cv.length_m / 2;
  tc.thesis.strike_s_m = cv.light_sensor_x_m + settings.strike_after_sensor_m;
  tc.min_tool_height_m = cell.gripper.pad_length_m / 2 + settings.min_tool_height_above_pad_m;
  return tc;
}

StaticCellConfig run_static_config(const model::CellConfig& cell, const std::string& cell_file,
                                   const Pose& T_base_world, const RunOptions& o,
                                   const CellSettings& settings) {
  StaticCellConfig sc = settings.statics;
  sc.belt_speed_mps = cell.conveyor.initial_speed_mps > 0 ? cell.conveyor.initial_speed_mps
                                                          : settings.default_belt_speed_mps;
  if (o.belt_speed_mps > 0) {
    if (o.belt_speed_mps > cell.conveyor.max_speed_mps)
      throw Error(fmt::format("--belt-speed {} above the conveyor's max_speed_mps {} ({})",
                              o.belt_speed_mps, cell.conveyor.max_speed_mps, cell_file));
    sc.belt_speed_mps = o.belt_speed_mps;
  }
  sc.pick_point_base =
      T_base_world * Eigen::Vector3d(cell.conveyor.center_xy.x() + cell.conveyor.light_sensor_x_m,
                                     cell.conveyor.center_xy.y(), cell.conveyor.top_height_m);
  for (const auto& p : cell.platforms) sc.platform_names.push_back(p.name);
  sc.verbose = o.verbose;
  sc.unknown_frames_dir =
      (fs::path(o.out_dir) / "unknown_frames").string();  // the frames a look could not recognize
  return sc;
}

namespace {

// the faults the backend injects and what they did so far (none: the record stays "none")
void record_faults(CellBackend& b, FaultRecord& r) {
  const FaultInjection* fi = b.fault_injection();
  if (!fi) return;
  const model::FaultConfig& f = fi->fault_config();
  r.spec = model::to_spec(f);
  r.drop_fraction = f.drop_fraction;
  r.latency_s = f.latency_s;
  r.belt_speed_change = f.belt_speed_change;
  r.extrinsic_translation_m = f.extrinsic_translation_m;
  r.extrinsic_rotation_deg = f.extrinsic_rotation_deg;
  r.seed = fi->fault_seed();
  const hal::CameraFaultCounters k = fi->kinect_fault_counters(), w = fi->webcam_fault_counters();
  r.kinect_frames = k.received;
  r.kinect_dropped = k.dropped;
  r.webcam_frames = w.received;
  r.webcam_dropped = w.dropped;
  const hal::Conveyor& conv = b.conveyor();
  r.belt_factor_min = conv.min_speed_factor();
  r.belt_factor_max = conv.max_speed_factor();
  const Pose E = fi->kinect_extrinsic_error();
  r.extrinsic_applied_mm = 1000.0 * E.translation().norm();
  r.extrinsic_applied_deg = Eigen::AngleAxisd(E.linear()).angle() * 180.0 / M_PI;
}

}  // namespace

namespace {

// --types: feed only these part types (the simulator checks the names); a stable pose of one
// without a grasp is warned of
void apply_types(const RunOptions& o, const grasp::OperationDb& opdb,
                 const std::string& grasps_file, model::CellConfig& cell) {
  if (o.types.empty()) return;
  cell.spawner.types = o.types;
  for (const auto& p : model::load_parts((fs::path(cell.data_dir) / cell.parts_dir).string())) {
    if (std::find(o.types.begin(), o.types.end(), p.name) == o.types.end()) continue;
    for (std::size_t k = 0; k < p.stable_poses.size(); ++k)
      if (!opdb.find(p.name, static_cast<int>(k)))
        spdlog::warn("{}: no grasp for stable pose {} in {}", p.name, k, grasps_file);
  }
}

// -v: where every part ended, and the collisions (simulation only)
void log_final_truth(const CellBackend& backend) {
  const GroundTruth* gt = backend.ground_truth();
  if (!gt) return;
  spdlog::info("fed {}, missed {}", gt->parts_fed(), gt->parts_missed());
  for (const auto& p : gt->parts())
    spdlog::info("part body {} {} phase {} at ({:.3f}, {:.3f}, {:.3f})", p.id, p.type,
                 static_cast<int>(p.phase), p.T_base_part.translation().x(),
                 p.T_base_part.translation().y(), p.T_base_part.translation().z());
  for (const auto& c : gt->collision_log())
    spdlog::info("collision at {:.3f} s: {} with {}", c.t_s, c.arm_body, c.other);
}

// OUT/kinect_overlay.png: the last recognition over its frame
void write_overlay(const fs::path& out, const perception::RgbdFrame& last_frame,
                   const perception::RecognitionResult& last_result, const perception::ModelDb& db,
                   RunArtifacts& art) {
  if (last_frame.depth.z_m.empty()) return;
  art.overlay_png = "kinect_overlay.png";
  try {
    perception::write_recognition_overlay((out / art.overlay_png).string(), last_frame, last_result,
                                          db);
  } catch (const std::exception& e) {
    art.warnings.push_back(std::string("overlay: ") + e.what());
    art.overlay_png.clear();
  }
}

RunGauges run_gauges(CellBackend& backend, const TrackingCell* tracking) {
  RunGauges g;
  g.t_s = backend.time_s();
  if (tracking) g.line = tracking->line_gauges();
  if (const control::Logger* log = backend.control_logger()) {
    g.log_written = log->written();
    g.log_dropped = log->dropped();
    g.log_gaps = log->sequence_gaps();
    g.log_ring_high_water = log->ring_high_water();
    g.log_ring_capacity = control::Logger::kRingCapacity;
  }
  if (const record::RunRecording* rec = backend.recording()) {
    const record::RecordStats st = rec->stats();
    g.record_messages = st.messages;
    g.record_dropped = st.dropped;
    g.record_queue_high_water_bytes = st.queue_high_water_bytes;
    g.record_queue_high_water_messages = st.queue_high_water_messages;
  }
  return g;
}

}  // namespace

namespace {

// What a run writes as its parts finish: every finished part into parts.jsonl at once (and its
// outcome into the recording); summary.json, written whole, after every part for the first 20,
// then once the parts grew by a twentieth (a long run would write bytes growing with the square
// of its length otherwise: 70 GB for 10 000 parts), and at the end.
class RunFiles {
 public:
  RunFiles(const fs::path& out, std::string summary_json, record::RunRecording* recording,
           std::chrono::steady_clock::time_point wall0)
      : log_(out / "parts.jsonl"),
        summary_json_(std::move(summary_json)),
        recording_(recording),
        wall0_(wall0) {}
  void progress(const RunSummary& s, double t_s) {
    log_new_parts(s, recording_, t_s);
    if (s.parts.size() < written_ + std::max<std::size_t>(1, written_ / 20)) return;
    RunSummary copy = s;
    copy.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
    write_summary(summary_json_, copy);
    written_ = s.parts.size();
  }
  // the records the run's end made (parts fed, never seen; the recording is closed by now)
  void finish(const RunSummary& s) { log_new_parts(s, nullptr, 0.0); }

 private:
  void log_new_parts(const RunSummary& s, record::RunRecording* recording, double t_s) {
    for (; logged_ < s.parts.size(); ++logged_) {
      const PartRecord& p = s.parts[logged_];
      log_.append(p, s.scenario);
      if (recording)  // one outcome per part in the recording
        recording->outcome(static_cast<std::uint64_t>(std::llround(t_s * 1e9)), p.index,
                           p.true_type.empty() ? p.recognized_type : p.true_type,
                           to_string(p.outcome), p.outcome == PartOutcome::placed_correct,
                           p.translation_error_mm);
    }
  }
  PartLog log_;
  std::string summary_json_;
  record::RunRecording* recording_;
  std::chrono::steady_clock::time_point wall0_;
  std::size_t written_ = 0, logged_ = 0;
};

}  // namespace

namespace {
// what the run asks of its backend
BackendRequest backend_request(const RunOptions& o) {
  BackendRequest request;
  request.seed = o.seed;
  request.out_dir = o.out_dir;
  if (o.video) request.video_path = (fs::path(o.out_dir) / "cell.mp4").string();
  request.record_rate_hz = o.record_rate_hz;  // recording and live view (docs/recording.md)
  request.live_port = o.live_port;
  request.record_images_hz = o.record_images_hz;
  request.control_observer = o.control_observer;
  request.run_observer = o.run_observer;
  return request;
}
}  // namespace

RunSummary run_cell(const RunOptions& o, const BackendFactory& make_backend,
                    const std::atomic<bool>* stop, const RunProgress& progress,
                    RunArtifacts* artifacts, const RunMonitor& monitor) {
  validate_run_options(o);
  const auto wall0 = std::chrono::steady_clock::now();
  const fs::path out(o.out_dir);
  RunArtifacts art;
  art.summary_json = (out / "summary.json").string();

  const std::string cell_file = o.config.empty() ? robot::data_path("cell.yaml") : o.config;
  model::CellConfig cell = model::load_cell_config(cell_file);
  cell.seed = o.seed;
  if (!o.robot.empty()) {
    if (!fs::exists(o.robot)) throw Error("--robot: file not found: " + o.robot);
    cell.robot_file = fs::absolute(o.robot).string();  // (data_dir / an absolute path = the path)
  }
  if (!o.faults.empty()) cell.faults = model::parse_fault_spec(o.faults);
  if (cell.faults.any()) spdlog::info("faults: {}", model::to_spec(cell.faults));
  const std::string grasps_file = o.grasps.empty() ? robot::data_path("grasps.yaml") : o.grasps;
  const grasp::OperationDb opdb = grasp::OperationDb::load(grasps_file);
  apply_types(o, opdb, grasps_file, cell);
  apply_feed(o, o.belt_speed_mps > 0 ? o.belt_speed_mps : cell.conveyor.initial_speed_mps, cell);
  const CellSettings settings = load_cell_settings(cell);
  SequenceConfig sequence = load_sequence_config(cell_file, cell);
  settings.sequence.apply(sequence);

  // the model database of the cell's parts (cached after the first run)
  perception::DbParams params;
  params.units = perception::MeshUnits::metres;
  const std::string parts_dir = (fs::path(cell.data_dir) / cell.parts_dir).string();
  bool built = false;
  const perception::ModelDb db = load_or_build_model_db(
      parts_dir, params, o.cache_dir.empty() ? default_cache_dir() : o.cache_dir,
      [](std::size_t done, std::size_t total, const std::string& name) {
        spdlog::info("model DB: {}/{} {}", done, total, name);
      },
      &built);
  if (built) spdlog::info("model DB built and cached");

  if (!make_backend) throw Error("run: no backend factory");
  const std::unique_ptr<CellBackend> backend_owner = make_backend(cell, backend_request(o));
  if (!backend_owner) throw Error("run: the backend factory built no backend");
  CellBackend& backend = *backend_owner;
  backend.set_run_control(o.control);
  record::RunRecording* const recording = backend.recording();
  if (recording && recording->live_port() != 0)
    spdlog::info("live view: ws://127.0.0.1:{} (Foxglove WebSocket)", recording->live_port());
  if (!o.robot.empty() && sequence.initial_q_count != backend.model().dof()) {
    // the cell file's initial point is another arm's: start from this arm's home posture
    const robot::RobotModel& arm = backend.model();
    sequence.initial_q.setZero();
    for (int i = 0; i < arm.dof(); ++i) sequence.initial_q[i] = arm.home[i];
    sequence.initial_q_count = arm.dof();
    spdlog::info("robot {}: {} joints, the job starts from its home posture", arm.name, arm.dof());
  }
  const Pose T_base_world = backend.model().T_world_base.inverse();
  perception::Recognizer recognizer(
      db, run_recognizer_config(cell, T_base_world * model::T_world_belt(cell.conveyor), settings));
  PickPlace pick_place(backend, opdb, sequence, cell, part_stable_up(cell));
  const std::unique_ptr<GraspChecker> grasp_check =
      install_grasp_check(backend, cell, pick_place, o, settings.grasp_check);  // issue #9

  const StaticCellConfig sc = run_static_config(cell, cell_file, T_base_world, o, settings);
  const double velocity_ratio = o.velocity_ratio.value_or(settings.tracking.velocity_ratio);
  std::optional<StaticCell> static_cell;
  std::unique_ptr<TrackingCell> tracking_cell;  // eye to hand, or eye in hand (derived)
  TrackingCellConfig tc;
  if (o.scenario != Scenario::static_fetch) {
    tc = run_tracking_config(cell, T_base_world, sc, parse_strategy(o.strategy), velocity_ratio,
                             settings);
    tc.continuous.enabled = o.continuous;
  }
  if (o.scenario == Scenario::static_fetch) {
    static_cell.emplace(backend, recognizer, pick_place, sc);
  } else if (o.scenario == Scenario::eye_to_hand) {
    tracking_cell = std::make_unique<TrackingCell>(backend, recognizer, pick_place, tc);
  } else {
    EyeInHandConfig eih = settings.eye_in_hand;
    if (o.webcam_frames) eih.frame_dir = (out / "webcam_tracking").string();
    // the Kinect levelled from the empty belt's plane as for eye to hand (the tuning file's
    // tracking.belt_plane_correction): the recognized pose the webcam tracking starts from, and
    // its height (the webcam corrects the position on the belt only)
    tracking_cell = std::make_unique<EyeInHandCell>(backend, recognizer, pick_place, tc, eih);
  }
  if (tracking_cell) tracking_cell->set_line_member(o.line_member);

  RunSummary summary;
  summary.scenario = o.scenario;
  summary.seed = o.seed;
  summary.parts_requested = o.parts;
  record_faults(backend, summary.faults);
  write_summary(art.summary_json, summary);
  RunFiles files(out, art.summary_json, recording, wall0);
  auto on_progress = [&](const RunSummary& s) {
    files.progress(s, backend.time_s());
    if (progress) progress(s);
    if (monitor) monitor(s, run_gauges(backend, tracking_cell.get()));
  };
  if (static_cell)
    static_cell->run(o.parts, summary, stop, on_progress);
  else
    tracking_cell->run(o.parts, summary, stop, on_progress);
  const perception::RgbdFrame& last_frame =
      static_cell ? static_cell->last_frame() : tracking_cell->last_frame();
  const perception::RecognitionResult& last_result =
      static_cell ? static_cell->last_result() : tracking_cell->last_result();
  if (o.verbose) log_final_truth(backend);
  try {
    backend.finish();
  } catch (const std::exception& e) {  // the video failed: the run and its summary stand
    art.warnings.push_back(std::string("video: ") + e.what());
  }
  const BackendArtifacts made = backend.artifacts();
  if (o.video) {
    if (!made.video_error.empty())
      art.warnings.push_back("video stopped early: " + made.video_error);
    if (fs::exists(out / "cell.mp4")) art.video = "cell.mp4";
    spdlog::info("video: {} frames of the overview camera", made.video_frames);
  }
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  record_faults(backend, summary.faults);
  finalize_counts(summary);
  files.finish(summary);
  write_summary(art.summary_json, summary);
  if (monitor) monitor(summary, run_gauges(backend, tracking_cell.get()));  // the final counts

  art.control_log = made.control_log;
  write_overlay(out, last_frame, last_result, db, art);
  if (o.report) {
    ReportInputs ri;
    ri.out_dir = out;
    ri.control_log = art.control_log;
    ri.cycle_t0_s =
        static_cell ? static_cell->example_cycle_t0() : tracking_cell->example_cycle_t0();
    ri.cycle_t1_s =
        static_cell ? static_cell->example_cycle_t1() : tracking_cell->example_cycle_t1();
    ri.overlay_png = art.overlay_png;
    ri.video = art.video;
    if (fs::exists(out / "run.mcap")) ri.recording = out / "run.mcap";  // closed by finish()
    for (auto& w : write_report(summary, ri)) art.warnings.push_back(std::move(w));
    art.report_html = (out / "report.html").string();
  }
  if (artifacts) *artifacts = std::move(art);
  return summary;
}

}  // namespace trackpick::cell
