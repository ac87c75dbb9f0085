#pragma once
/// @file The simulated cell as a cell::CellBackend: one sim::World (MuJoCo arm, gripper, belt,
/// parts, cameras), the sim HAL devices, and the control core (ControlCore + PassiveSkills +
/// Logger) driven by the Executive in lockstep: every 1 ms control cycle is followed by one physics
/// step. Deterministic for a seed (no wall clock anywhere in the loop); runs as fast as the machine
/// allows. Poses handed out are in the robot base frame. The cell file's `faults:` section
/// (sim/faults.hpp) is applied here: kinect()/webcam() are then the HAL fault decorators around
/// the sim cameras, the conveyor runs the belt speed profile, T_base_kinect() carries the
/// extrinsic error; with a timed device fault (docs/faults.md) gripper(), conveyor() and the
/// core's joints are the HAL decorators of hal/device_faults.hpp, and the safety stop trips the
/// core's external stop input (control::kExternalStop).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/camera_extrinsics.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/hal/camera_faults.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::record {
class RunRecording;  // record/run_recording.hpp
}

namespace trackpick::simcell {

/// How the simulated cell is built.
struct SimBackendOptions {
  /// Seed of the world (spawner, sensor noise); 0 keeps the config's seed.
  std::uint64_t seed = 0;
  /// Directory for the binary control log (`control.tplog`, see control/logger.hpp); empty:
  /// no log.
  std::string out_dir;
  /// Overview camera video (cameras.overview of the cell file) written to this MP4 file while
  /// the cell runs, at `video_fps` of simulated time; empty: none. Needs `cameras`.
  std::string video_path;
  double video_fps = 15.0;
  /// Offscreen rendering and 30 Hz camera streaming (Kinect RGB-D, webcam). Off: no GL context,
  /// kinect()/webcam() stay inactive (grab() returns kInvalidState) and the sim runs faster.
  bool cameras = true;
  /// Safety file (tolerances, workspace, capsules); empty: <data_dir>/control/safety.yaml.
  /// Its fixed obstacles are replaced by the ones of the cell config (floor, conveyor with
  /// rails, platforms, in the base frame): the cell file is the one description of the cell.
  std::string safety_yaml;
  /// Full core configuration (gains, monitors, safety) instead of
  /// sim_core_config(model, safety_yaml); the obstacles are still taken from the cell.
  std::optional<control::ControlCoreConfig> core_config;
  /// Recording (docs/recording.md): with out_dir, `run.mcap` beside control.tplog, the control
  /// channels at this rate [Hz] (1..1000; 0: no run.mcap).
  double record_rate_hz = 100.0;
  /// Live view: serve the Foxglove WebSocket protocol on 127.0.0.1 at this port (0: a free port,
  /// see recording()->live_port(); -1: off).
  int live_port = -1;
  /// Camera frames in the recording and the live view: of the frames the cell grabs, this many
  /// per second per camera (0: every one; -1: none).
  double record_images_hz = 5.0;
  /// cell::BackendRequest's: the control log's records also to this sink (with out_dir: the log
  /// feeds it), the recording's detections and part states also to this observer; either turns
  /// the recording on. Not owned.
  control::LogSink* control_observer = nullptr;
  record::RunObserver* run_observer = nullptr;
  /// The simulated world's own side, called before every physics step (the lockstep plant's, not
  /// the controller's): a section of a line of several robots hands parts in and out here and
  /// waits for its upstream neighbour's progress (line/section_link.hpp). Empty: none.
  std::function<void(sim::World&)> before_step;
};

/// Controller settings tuned for the simulated arm: load_core_config() with the gains of the
/// sim (see sim_backend.cpp for the tuning and the measured following errors).
control::ControlCoreConfig sim_core_config(const robot::RobotModel& model,
                                           const std::string& safety_yaml);

/// The factory run_cell() takes: a SimBackend of the cell model with the request's seed, control
/// log folder and video.
cell::BackendFactory sim_backend_factory();

/// The simulated cell. Construct, then advance()/run_skill() from one application thread.
/// Not copyable.
class SimBackend final : public cell::CellBackend,
                         public cell::GroundTruth,
                         public cell::Disturbance,
                         public cell::FaultInjection {
 public:
  /// Build everything and activate the devices. The arm starts at the config's initial
  /// configuration (robot.initial_q, else the model's home) and holds it.
  /// @throws Error / ConfigError naming what failed (robot file, parts, GL, log directory).
  explicit SimBackend(model::CellConfig config, SimBackendOptions options = {});
  ~SimBackend() override;
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  // ---- cell::CellBackend
  const robot::RobotModel& model() const override;
  control::ControlCore& core() override;
  hal::Gripper& gripper() override;
  hal::Conveyor& conveyor() override;
  hal::RgbdCamera& kinect() override;
  hal::RgbCamera& webcam() override;
  /// The mounting the cell works with (camera_extrinsics.hpp): the calibration file of the cell
  /// file (cameras.kinect.calibration) when given, else the sim's true mounting;
  /// set_T_base_kinect() overrides it; times the extrinsic error of the faults (identity without).
  Pose T_base_kinect() const override;
  /// The same for the webcam (cameras.webcam.calibration); set_T_flange_webcam() overrides it.
  Pose T_flange_webcam() const override;
  double time_s() const override;
  /// Lockstep cycles until `seconds` more of simulated time passed (rounded to whole 1 ms
  /// cycles). Each cycle: conveyor read, control cycle (joints read, skill, IK, control, joints
  /// write), conveyor write, one physics step (cameras render inside when due), passive tick.
  void advance(double seconds) override;
  /// Starts `skill`, then advances in 1 ms cycles until the core reports it finished (done or
  /// failed), faults, or `timeout_s` passed (then request_stop() and the stop is run out).
  control::SkillStatus run_skill(control::ActiveSkill& skill, double timeout_s) override;
  const cell::GroundTruth* ground_truth() const override { return this; }
  cell::GroundTruth* ground_truth() override { return this; }
  cell::Disturbance* disturbance() override { return this; }
  const cell::FaultInjection* fault_injection() const override { return this; }
  cell::SkillPeaks last_skill_peaks() const override {
    return {last_peak_following_, last_peak_tool_speed_};
  }
  cell::BackendArtifacts artifacts() const override;

  // ---- cell::GroundTruth
  /// Every non-parked part, in the base frame.
  std::vector<cell::TruePart> parts() const override;
  /// Contact episodes so far (see sim::World::collision_episodes()).
  int collisions() const override;
  std::vector<cell::TrueCollision> collision_log() const override;
  /// Unplanned part contact episodes (see sim::World::part_contact_episodes()).
  int part_contacts() const override;
  std::vector<cell::TruePartContact> part_contact_events(std::size_t from) const override;
  void label_phase(const char* label) override;
  std::vector<cell::TruePlacement> placements() const override;
  int parts_fed() const override;
  int parts_missed() const override;
  void set_feed_limit(int n) override;

  // ---- cell::Disturbance
  /// Applied to the MuJoCo palm body at the tool point (sim::World::set_tool_wrench()).
  void set_tool_wrench(const Eigen::Vector3d& force_base_N,
                       const Eigen::Vector3d& torque_base_Nm) override;

  // ---- sim extras (tests, tools)
  sim::World& world();
  const sim::World& world() const;
  const model::CellConfig& cell_config() const;
  /// Pose of the world frame in the base frame (robot model's T_world_base inverted).
  Pose T_base_world() const;
  void set_T_base_kinect(const Pose& T) { T_base_kinect_override_ = T; }
  void set_T_flange_webcam(const Pose& T) { T_flange_webcam_override_ = T; }
  /// The mountings as loaded (with their sources), before any override.
  const cell::CameraExtrinsics& extrinsics() const;
  /// The sim's true camera mountings (ground truth: calibration errors, never decisions).
  Pose true_T_base_kinect() const;
  Pose true_T_flange_webcam() const;
  /// The faults applied (cell config's `faults:`), and what the camera decorators did so far
  /// (zeros without camera faults).
  const model::FaultConfig& faults() const;

  // ---- cell::FaultInjection
  const model::FaultConfig& fault_config() const override { return faults(); }
  std::uint64_t fault_seed() const override;
  hal::CameraFaultCounters kinect_fault_counters() const override;
  hal::CameraFaultCounters webcam_fault_counters() const override;
  Pose kinect_extrinsic_error() const override;

  // ---- sim extras
  /// The collision episodes with names and times.
  const std::vector<sim::ArmContact>& collision_events() const;
  /// Path of the control log ("" when none).
  std::string control_log_path() const;
  /// The run's recording and live view (nullptr when neither was asked for); finish() closes it.
  record::RunRecording* recording() override;
  const control::Logger* control_logger() const override;
  /// Stop the logger thread and write the log trailer, close the video and the recording
  /// (idempotent; the destructor calls it).
  void finish() override;
  /// Simulated seconds per wall-clock second spent inside advance()/run_skill() so far.
  double real_time_factor() const;
  /// Frames written to the overview video so far, and why the video stopped ("" = fine).
  int video_frames() const;
  std::string video_error() const;
  /// Peak following error of any joint during the last run_skill() [rad].
  double last_peak_following_error() const { return last_peak_following_; }
  /// Tool speed peak [m/s] (measured, from FK of the measured joints) during the last
  /// run_skill().
  double last_peak_tool_speed() const { return last_peak_tool_speed_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::optional<Pose> T_base_kinect_override_;
  std::optional<Pose> T_flange_webcam_override_;
  double last_peak_following_ = 0;
  double last_peak_tool_speed_ = 0;
};

}  // namespace trackpick::simcell
