#pragma once
/// @file The faults a cell is qualified under (issue #8): camera frames dropped and delivered
/// late (both cameras, HAL decorators: hal/camera_faults.hpp), the belt not holding its speed
/// (hal/belt_speed_profile.hpp), and an error in the Kinect extrinsics the cell uses. Set by the
/// `faults:` section of the cell file or `--faults
/// drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1`; the simulated cell applies them
/// (trackpick::simcell::SimBackend). All off by default.
#include <Eigen/Geometry>

#include <cstdint>
#include <string>

#include "trackpick/hal/belt_speed_profile.hpp"
#include "trackpick/hal/camera_faults.hpp"

namespace trackpick {
class ConfigNode;
}

namespace trackpick::model {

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

  bool any() const noexcept;
  bool cameras() const noexcept { return drop_fraction > 0 || latency_s > 0; }
  bool operator==(const FaultConfig&) const = default;
};

/// Parse a `--faults` spec: comma-separated `key=value` with keys drop (fraction), latency [s],
/// belt (fraction), extrinsic (`METRES/DEGREES`), seed; "none" or "" is no fault.
/// @throws Error naming the item, the key and its range on bad syntax or values.
FaultConfig parse_fault_spec(const std::string& text);
/// The spec text of `f` (parse_fault_spec(to_spec(f)) == f; "none" when no fault).
std::string to_spec(const FaultConfig& f);
/// Read a `faults:` section (keys drop_fraction, latency_s, belt_speed_change,
/// extrinsic_translation_m, extrinsic_rotation_deg, seed; each optional).
/// @throws ConfigError naming the key and its range.
FaultConfig read_fault_config(const ConfigNode& n);

/// The seed the faults use: f.seed, or `cell_seed` when it is 0.
std::uint64_t fault_seed(const FaultConfig& f, std::uint64_t cell_seed) noexcept;
/// The decorator settings of camera `camera_index` (0 Kinect, 1 webcam: independent drops).
hal::CameraFaults camera_faults(const FaultConfig& f, std::uint64_t seed, int camera_index);
/// The belt profile settings.
hal::BeltSpeedFaults belt_faults(const FaultConfig& f, std::uint64_t seed);
/// The extrinsic error as T_true_used, in the camera's optical frame: the used camera pose is
/// T_base_camera_true · T_true_used; its translation has exactly extrinsic_translation_m and its
/// rotation exactly extrinsic_rotation_deg, along/about uniformly random (seeded) directions.
Eigen::Isometry3d extrinsic_error(const FaultConfig& f, std::uint64_t seed);

}  // namespace trackpick::model
