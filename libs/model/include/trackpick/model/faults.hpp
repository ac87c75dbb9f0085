#pragma once
/// @file The faults a cell is qualified under (issue #8): camera frames dropped and delivered
/// late (both cameras, HAL decorators: hal/camera_faults.hpp), the belt not holding its speed
/// (hal/belt_speed_profile.hpp), and an error in the Kinect extrinsics the cell uses; and the
/// timed device faults of issue #29 (a camera that stops delivering, the gripper not answering or
/// reporting a fault, an encoder glitch, a belt speed step, the arm's link lost, a safety stop;
/// hal/device_faults.hpp). Set by the `faults:` section of the cell file or `--faults
/// drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1,kinect_stop=20/3`; the simulated cell applies
/// them (trackpick::simcell::SimBackend). All off by default.
#include <Eigen/Geometry>

#include <cstdint>
#include <string>

#include "trackpick/hal/belt_speed_profile.hpp"
#include "trackpick/hal/camera_faults.hpp"
#include "trackpick/hal/device_faults.hpp"

namespace trackpick {
class ConfigNode;
}

namespace trackpick::model {

/// A device fault at one moment of the run (issue #29): it begins at cell time `at_s` [s] from
/// the start of the run (< 0: off) and has one value: how long it lasts [s] (kinect_stop,
/// webcam_stop, gripper_silent, arm_link), the encoder counts of the jump (encoder_glitch) or the
/// belt speed factor (belt_step); gripper_fault and safety_stop have none (0).
struct TimedFault {
  double at_s = -1.0;
  double value = 0.0;
  bool on() const noexcept { return at_s >= 0.0; }
  bool operator==(const TimedFault&) const = default;
};

/// What to inject, with the allowed ranges.
struct FaultConfig {
  static constexpr double kMaxDrop = 0.9;          ///< drop fraction range [0, 0.9]
  static constexpr double kMaxLatencyS = 0.5;      ///< latency range [0, 0.5] s
  static constexpr double kMaxBeltChange = 0.5;    ///< belt speed change range [0, 0.5] (±50 %)
  static constexpr double kMaxExtrinsicM = 0.05;   ///< extrinsic translation range [0, 0.05] m
  static constexpr double kMaxExtrinsicDeg = 5.0;  ///< extrinsic rotation range [0, 5] deg

  double drop_fraction = 0.0;  ///< camera frames lost, each with this probability
  double latency_s = 0.0;      ///< camera frames delivered this long after capture [s]
  double belt_speed_change =
      0.0;  ///< belt speed departs from its set-point by up to ± this fraction
  double extrinsic_translation_m =
      0.0;  ///< Kinect extrinsics used off the true mounting by this distance [m]
  double extrinsic_rotation_deg = 0.0;  ///< ... and this rotation [deg] (seeded directions)
  std::uint64_t seed = 0;  ///< seed of drops, belt profile and directions; 0: the cell's seed

  // timed device faults (issue #29), ranges in faults.cpp (kTimedFaults) and docs/faults.md
  static constexpr double kMaxAtS = 86400.0;  ///< fault time range [0, 86400] s
  TimedFault kinect_stop;                     ///< the Kinect delivers no frame for `value` s
  TimedFault webcam_stop;                     ///< the webcam delivers no frame for `value` s
  TimedFault gripper_silent;  ///< the gripper answers no read or write for `value` s
  TimedFault gripper_fault;   ///< the gripper reports a fault code (latched until reset_fault())
  TimedFault encoder_glitch;  ///< the belt encoder jumps by `value` counts (and stays off by them)
  TimedFault belt_step;       ///< the belt runs at `value` × its set-point from then on
  TimedFault arm_link;        ///< the arm's joint group answers no read or write for `value` s
  TimedFault safety_stop;     ///< the core's external stop input trips (a safety stop)

  bool any() const noexcept;
  /// Any timed device fault on.
  bool timed() const noexcept;
  bool cameras() const noexcept {
    return drop_fraction > 0 || latency_s > 0 || kinect_stop.on() || webcam_stop.on();
  }
  bool operator==(const FaultConfig&) const = default;
};

/// Parse a `--faults` spec: comma-separated `key=value` with keys drop (fraction), latency [s],
/// belt (fraction), extrinsic (`METRES/DEGREES`), seed, and the timed faults `kinect_stop=T/D`,
/// `webcam_stop=T/D`, `gripper_silent=T/D`, `gripper_fault=T`, `encoder_glitch=T/COUNTS`,
/// `belt_step=T/FACTOR`, `arm_link=T/D`, `safety_stop=T` (T: cell time [s], D: duration [s]);
/// "none" or "" is no fault.
/// @throws Error naming the item, the key and its range on bad syntax or values.
FaultConfig parse_fault_spec(const std::string& text);
/// The spec text of `f` (parse_fault_spec(to_spec(f)) == f; "none" when no fault).
std::string to_spec(const FaultConfig& f);
/// Read a `faults:` section (keys drop_fraction, latency_s, belt_speed_change,
/// extrinsic_translation_m, extrinsic_rotation_deg, seed; and the timed faults as maps:
/// `kinect_stop: {at_s: 20, duration_s: 3}`, `encoder_glitch: {at_s: 20, counts: 5000}`,
/// `belt_step: {at_s: 20, factor: 1.3}`, `safety_stop: {at_s: 20}`; each optional).
/// @throws ConfigError naming the key and its range.
FaultConfig read_fault_config(const ConfigNode& n);

/// The seed the faults use: f.seed, or `cell_seed` when it is 0.
std::uint64_t fault_seed(const FaultConfig& f, std::uint64_t cell_seed) noexcept;
/// The decorator settings of camera `camera_index` (0 Kinect, 1 webcam: independent drops).
hal::CameraFaults camera_faults(const FaultConfig& f, std::uint64_t seed, int camera_index);
/// The belt profile settings.
hal::BeltSpeedFaults belt_faults(const FaultConfig& f, std::uint64_t seed);
/// The gripper, conveyor and arm-link decorator settings of the timed faults (cell time 0 is
/// clock 0 of the devices).
hal::GripperFaults gripper_faults(const FaultConfig& f);
hal::ConveyorFaults conveyor_faults(const FaultConfig& f);
hal::JointLinkFaults arm_link_faults(const FaultConfig& f);
/// The extrinsic error as T_true_used, in the camera's optical frame: the used camera pose is
/// T_base_camera_true · T_true_used; its translation has exactly extrinsic_translation_m and its
/// rotation exactly extrinsic_rotation_deg, along/about uniformly random (seeded) directions.
Eigen::Isometry3d extrinsic_error(const FaultConfig& f, std::uint64_t seed);

}  // namespace trackpick::model
