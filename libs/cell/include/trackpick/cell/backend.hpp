#pragma once
/// @file The devices and the control core a cell scenario runs on. The simulated cell (the
/// `simcell` adapter library) and a real cell implement the same interface; scenarios only see
/// this, and the application that runs them (the CLI) chooses and builds the backend. All poses
/// are in the robot base frame.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/cell/run_control.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/control/skill.hpp"
#include "trackpick/hal/camera.hpp"
#include "trackpick/hal/camera_faults.hpp"
#include "trackpick/hal/conveyor.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/faults.hpp"

namespace trackpick::robot {
struct RobotModel;
}
namespace trackpick::record {
class RunRecording;
class RunObserver;
}  // namespace trackpick::record
namespace trackpick::control {
class Logger;
class LogSink;
}  // namespace trackpick::control

namespace trackpick::cell {

/// Where a part really is (known to the simulated cell only; used for metrics, never for
/// decisions).
struct TruePart {
  int id = -1;       ///< pooled body index
  std::string type;  ///< part type name
  enum class Phase { parked, on_belt, held, on_platform, missed } phase = Phase::parked;
  Pose T_base_part = Pose::Identity();
  int stable_pose = -1;
  int platform = -1;  ///< platform index it rests on (on_platform), else -1
};

/// A part that came to rest on a platform (the record stays after the part is taken away).
struct TruePlacement {
  int id = -1;  ///< pooled body index
  std::string type;
  int platform = -1;    ///< platform index (cell config order)
  double time_s = 0.0;  ///< when it came to rest [s, cell time]
};

/// An unplanned contact of the arm or gripper with a part.
struct TruePartContact {
  double t_s = 0.0;  ///< when it began [s, cell time]
  int part = -1;     ///< pooled body index (TruePart::id)
  std::string part_type;
  std::string arm_geom;  ///< "pad_a", "link6", "palm", ...
  std::string part_geom;
  std::string gripper;  ///< "open" | "closing" | "holding" | "releasing"
  std::string phase;    ///< the cell's phase label then ("" when none was set)
  bool target = false;  ///< the part nearest the tool centre (the one being grasped)
};

/// A contact of the arm or gripper with anything but the part being grasped.
struct TrueCollision {
  double t_s = 0.0;      ///< when it began [s, cell time]
  std::string arm_body;  ///< the arm's or gripper's body
  std::string other;     ///< what it touched
};

/// Evaluation-only view of the truth (simulation).
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  virtual std::vector<TruePart> parts() const = 0;
  /// Every placement so far, in order.
  virtual std::vector<TruePlacement> placements() const = 0;
  /// Parts fed onto the belt so far, and parts that fell to the floor.
  virtual int parts_fed() const = 0;
  virtual int parts_missed() const = 0;
  /// Stop feeding after `n` parts in total (0: no limit).
  virtual void set_feed_limit(int n) = 0;
  /// Contacts between the arm/gripper and anything but the part being grasped, so far.
  virtual int collisions() const = 0;
  /// The collisions so far with names and times, in order.
  virtual std::vector<TrueCollision> collision_log() const = 0;
  /// Unplanned arm/gripper contacts with parts so far: any arm link touching a part, the hand
  /// touching a part other than the grasped one, or the grasped one before the close (a finger
  /// sweeping into it on the descent). Also counts those of collisions() that were with parts.
  virtual int part_contacts() const = 0;
  /// The recorded ones from index `from` on (in order; the record may stop before the count).
  virtual std::vector<TruePartContact> part_contact_events(std::size_t from) const = 0;
  /// Label the part contacts beginning from now on with the cell's phase; `label` must outlive
  /// the backend (a string literal).
  virtual void label_phase(const char* label) = 0;
};

/// External forces on the arm: simulation only (a scripted operator's push for hand guiding,
/// disturbance tests). Not a device and not part of the HAL: a real cell has none.
class Disturbance {
 public:
  virtual ~Disturbance() = default;
  /// Force [N] and torque [N m] in the robot base frame acting at the tool centre point, held
  /// from the next cycle on until changed; zeros release it.
  /// @throws Error when a value is not finite.
  virtual void set_tool_wrench(const Eigen::Vector3d& force_base_N,
                               const Eigen::Vector3d& torque_base_Nm) = 0;
  /// Release the push (zero wrench).
  void release() { set_tool_wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()); }
};

/// The faults a backend injects for qualification (the simulated cell applies the cell file's
/// `faults:` section; a real cell injects none) and what they did so far.
class FaultInjection {
 public:
  virtual ~FaultInjection() = default;
  virtual const model::FaultConfig& fault_config() const = 0;
  /// The seed the faults use (the config's, or the run's when it has none).
  virtual std::uint64_t fault_seed() const = 0;
  /// Frames through the camera decorators, and those they dropped.
  virtual hal::CameraFaultCounters kinect_fault_counters() const = 0;
  virtual hal::CameraFaultCounters webcam_fault_counters() const = 0;
  /// The Kinect pose the cell uses relative to the true mounting (T_true_used; identity
  /// without an extrinsic error).
  virtual Pose kinect_extrinsic_error() const = 0;
};

/// Peaks measured over the last CellBackend::run_skill() (0 where the backend cannot measure).
struct SkillPeaks {
  double following_error_rad = 0.0;  ///< any joint's
  double tool_speed_mps = 0.0;       ///< from FK of the measured joints
};

/// What a backend leaves behind when it is finished.
struct BackendArtifacts {
  std::string control_log;  ///< binary control log path ("" none)
  std::string video;        ///< overview video path ("" none)
  int video_frames = 0;
  std::string video_error;  ///< why the video stopped early ("" fine)
};

/// The cell's devices and control core, behind one interface.
class CellBackend {
 public:
  virtual ~CellBackend() = default;

  virtual const robot::RobotModel& model() const = 0;
  /// The 1 kHz control core (runs on the backend's RT thread, or in lockstep in the sim).
  virtual control::ControlCore& core() = 0;
  virtual hal::Gripper& gripper() = 0;
  virtual hal::Conveyor& conveyor() = 0;
  virtual hal::RgbdCamera& kinect() = 0;
  virtual hal::RgbCamera& webcam() = 0;

  /// Kinect optical frame in the base frame (from the calibration file the cell loads).
  virtual Pose T_base_kinect() const = 0;
  /// Webcam optical frame in the flange frame (hand-eye calibration).
  virtual Pose T_flange_webcam() const = 0;

  /// Cell time [s] on the devices' common clock (simulated time in the sim).
  virtual double time_s() const = 0;
  /// Let `seconds` of cell time pass while the core and the devices run (the sim steps in
  /// lockstep, a real cell sleeps). Camera frames, conveyor and light-sensor events keep
  /// coming meanwhile.
  virtual void advance(double seconds) = 0;

  /// Start `skill` on the core and advance until it finished, failed or `timeout_s` passed.
  /// @return the final status (running on timeout; the skill is then stopped).
  virtual control::SkillStatus run_skill(control::ActiveSkill& skill, double timeout_s) = 0;

  /// Ground truth for metrics (nullptr on a real cell).
  virtual const GroundTruth* ground_truth() const { return nullptr; }
  /// The same, writable for the simulation's own settings (the feed limit).
  virtual GroundTruth* ground_truth() { return nullptr; }
  /// External forces on the arm (nullptr on a real cell).
  virtual Disturbance* disturbance() { return nullptr; }
  /// Injected faults (nullptr when the backend injects none).
  virtual const FaultInjection* fault_injection() const { return nullptr; }
  /// Peaks of the last run_skill().
  virtual SkillPeaks last_skill_peaks() const { return {}; }
  /// Stop logging and recording and close their files (idempotent).
  /// @throws Error when a recording could not be completed (the run's results stand).
  virtual void finish() {}
  /// The files the backend wrote (valid after finish()).
  virtual BackendArtifacts artifacts() const { return {}; }
  /// The run's recording and live view (nullptr when neither is on).
  virtual record::RunRecording* recording() { return nullptr; }
  /// The control core's logger (nullptr when the backend keeps no control log): its counts and
  /// its ring's high-water mark, read by long-run checks (`trackpick eval soak`).
  virtual const control::Logger* control_logger() const { return nullptr; }

  /// The operator's pause and speed for this run (run_control.hpp; not owned, nullptr: none).
  void set_run_control(const RunControl* control) noexcept { run_control_ = control; }
  const RunControl* run_control() const noexcept { return run_control_; }
  /// The tool-speed cap of every transfer the cell plans [m/s]: the arm's own
  /// (model().max_tool_speed), lowered by the run control's speed.
  double tool_speed_limit() const;

 private:
  const RunControl* run_control_ = nullptr;
};

/// How the application wants the backend of a run built.
struct BackendRequest {
  std::uint64_t seed = 0;  ///< random seed of the run (feeder, sensor noise, faults)
  std::string out_dir;     ///< folder for the control log ("" none)
  std::string video_path;  ///< overview video ("" none; simulated cells only)
  /// OUT/run.mcap: joint states, tool pose and commands at this rate [Hz] (0: no recording;
  /// docs/recording.md)
  double record_rate_hz = 0.0;
  /// Live view (Foxglove WebSocket) on 127.0.0.1:PORT: -1 off, 0 a free port
  int live_port = -1;
  /// Camera frames the cell grabs, recorded at most this often per camera [Hz] (0: every one;
  /// -1: none)
  double record_images_hz = 5.0;
  /// Also hand the control core's log records to this sink (on the logger's thread; e.g. the DDS
  /// bridge's joint states), and the recording's detections and part states to this observer;
  /// either turns the run's recording on (without a file when record_rate_hz is 0). Not owned:
  /// both outlive the backend. nullptr: none.
  control::LogSink* control_observer = nullptr;
  record::RunObserver* run_observer = nullptr;
};
/// Builds the backend of a run from the cell model (the simulated cell, or real devices).
using BackendFactory = std::function<std::unique_ptr<CellBackend>(const model::CellConfig& cell,
                                                                  const BackendRequest& request)>;

}  // namespace trackpick::cell
