#pragma once
/// @file The simulated cell as one YAML file (data/cell.yaml): robot, conveyor with encoder and
/// light sensor, gripper, cameras with poses, parts and spawner, platforms, seed. Loading is
/// strict: unknown keys, missing fields and out-of-range values raise a ConfigError naming the
/// key path and the allowed range.
#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/model/faults.hpp"

namespace trackpick::model {

struct ConveyorConfig {
  double length_m = 1.0;                 ///< §7.2: "the distance on the conveyor is only 1 meter"
  double width_m = 0.30;                 ///< assumed
  double top_height_m = 0.80;            ///< belt surface above the floor, assumed
  Eigen::Vector2d center_xy{0.0, 0.45};  ///< belt centre in the world [m]; belt runs along +x
  double max_speed_mps = 0.5;            ///< §7.2 experiments; HAL limit
  double initial_speed_mps = 0.0;
  bool start_running = false;
  double belt_friction = 0.8;                 ///< rubber belt against parts, assumed
  double drive_force_n = 400.0;               ///< velocity-loop force limit of the drive, assumed
  double drive_gain = 2000.0;                 ///< velocity actuator gain [N s/m], assumed
  double encoder_counts_per_metre = 10000.0;  ///< assumed (e.g. 1000 ppr x4 on a 0.4 m roller)
  double light_sensor_x_m = -0.15;         ///< sensor position along the belt from its centre [m]
  double light_sensor_height_m = 0.008;    ///< beam height above the belt [m]
  double light_sensor_off_delay_s = 0.05;  ///< beam must stay clear this long before a new edge
};

struct GripperConfig {
  double mass_kg = 2.3;           ///< Table 4-4
  double pad_friction = 0.4;      ///< §4.1.3 rubber on the fingers
  double finger_gain = 3000.0;    ///< finger position loop [N/m], assumed
  double basic_spread_m = 0.035;  ///< half distance between the two fingers, basic mode (assumed)
  double wide_spread_m = 0.055;   ///< wide mode, assumed
  double pinch_spread_m = 0.018;  ///< pinch mode, assumed
  double pad_length_m = 0.040;    ///< pad size along the finger (tool z), assumed
  double pad_width_m = 0.030;     ///< pad size across, assumed
};

struct CameraConfig {
  std::string name;
  std::string mount = "world";                         ///< "world" or "flange"
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< in the world / flange frame [m]
  Eigen::Vector3d look_at = Eigen::Vector3d::UnitX();  ///< target point in the same frame [m]
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();       ///< approximate image-up direction
  double fovy_deg = 43.0;
  int width = 640;
  int height = 480;
  double rate_hz = 30.0;
  bool depth = false;        ///< RGB-D (Kinect) vs RGB
  double min_range_m = 0.5;  ///< Kinect v1 valid range, see sim/depth_model.hpp
  double max_range_m = 4.0;
  bool depth_noise = true;
  double noise_at_1m_m = 0.0015;     ///< axial sigma at 1 m (issue #4, Khoshelham & Elberink 2012)
  double disparity_step_px = 0.125;  ///< Kinect v1 disparity quantization (1/8 px)
  double baseline_m = 0.075;         ///< Kinect v1 IR projector-camera baseline
  double max_incidence_deg = 78.0;   ///< grazing surfaces beyond this return no depth, assumed
  /// The floor's checker texture in this camera's images; false draws the floor untextured in the
  /// texture's mean colour (the texture fill is most of llvmpipe's raster time; depth unchanged).
  bool floor_texture = true;
  /// Calibrated mounting (`trackpick calibrate extrinsics | hand-eye --out`): an OpenCV
  /// FileStorage file, a relative path taken from the cell file's directory; "" = none (the cell
  /// then uses the mounting above). Checked to exist when the file is loaded; read by the cell
  /// backend.
  std::string calibration;
};

struct PlatformConfig {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< centre of the top surface [m]
  Eigen::Vector2d size_xy{0.25, 0.25};
};

struct SpawnerConfig {
  bool enabled = true;
  double first_at_s = 0.2;
  double interval_min_s = 3.0;
  double interval_max_s = 5.0;
  double lateral_offset_m = 0.05;           ///< uniform in [-value, value] across the belt
  double yaw_range_rad = 3.14159265358979;  ///< uniform in [-value, value]
  double entry_x_m = -0.42;                 ///< spawn position along the belt from its centre
  std::vector<std::string> types;           ///< part names to feed (random order)
  int pool_per_type = 4;
  int max_parts = 0;  ///< stop feeding after this many parts (0: no limit)
  /// A part is fed only when no part on the belt is closer than this to the entry along the
  /// belt (a singulating feeder: parts never land on each other while the belt stands) [m].
  double entry_clearance_m = 0.16;
  /// Parts resting on a platform are taken away after this long (the downstream station
  /// empties the platforms; the placement stays recorded) [s]. 0: never.
  double clear_platforms_after_s = 2.0;
};

struct CarrierConfig {
  Eigen::Vector3d home{0.0, 0.45, 1.05};  ///< tool centre at home [m]
  double mass_kg = 4.0;
  /// palm (flange) to pad centres of the carrier's gripper [m]; 0: the gripper's default. The
  /// grasp scene sets the arm's tool depth so that its webcam sees the fingers as the arm's does.
  double tool_depth_m = 0.0;
};

/// A printed checkerboard in the cell for camera calibration (not in the cell file: the
/// calibration tools add it). Visual only: no contact, no mass. Board frame: corner (0, 0) of the
/// inner corners at the origin, corner (c, r) at (c, r, 0) * square_m, the printed face toward -z
/// (OpenCV's board frame: z points away from a camera that sees the face).
struct CalibrationBoardConfig {
  /// "gripper": a plate clamped between the fingers (moves with the palm); "world": fixed.
  std::string mount = "gripper";
  int cols = 8, rows = 5;  ///< inner corners
  double square_m = 0.03;
  double margin_m = 0.015;  ///< white border around the outer squares
  /// The board frame in the tool frame (mount "gripper") or in the world (mount "world").
  Pose T_mount_board = Pose::Identity();
};

struct CellConfig {
  std::string source;    ///< file it was read from
  std::string data_dir;  ///< directory relative paths resolve against
  std::uint64_t seed = 1;
  double timestep_s = 0.001;
  std::string robot_file;  ///< robot model (empty: a Cartesian gantry carrier holds the gripper)
  std::vector<double> robot_initial_q;  ///< empty: the model's home configuration
  /// How the control core commands the arm: "torque" (its joint controller's torques), "position"
  /// or "velocity" (the reference, the drive's own servo closes the loop; control/hal_io.hpp).
  std::string robot_command_mode = "torque";
  double robot_rotor_inertia_kgm2 =
      0.0;  ///< motor rotor inertia for reflected armature (0 = none, as the model)
  CarrierConfig carrier;
  std::string parts_dir = "parts";
  ConveyorConfig conveyor;
  GripperConfig gripper;
  std::vector<CameraConfig> cameras;  ///< "kinect", "webcam", "overview"
  std::vector<PlatformConfig> platforms;
  SpawnerConfig spawner;
  bool shadows = false;
  bool antialias = false;  ///< 4x MSAA; off by default: ~4x the fill cost on llvmpipe
  double part_friction =
      0.5;             ///< parts against floor, platforms and each other (aluminium), assumed
  FaultConfig faults;  ///< `faults:` (optional): what the cell is qualified under (faults.hpp)
  std::optional<CalibrationBoardConfig> calibration_board;  ///< none by default
  /// The application's tuning file (`tuning:`, relative to the data folder as the robot file;
  /// checked to exist at load, read by libs/cell: cell_settings.hpp); "" = none, the defaults.
  std::string tuning_file;
  const CameraConfig& camera(const std::string& name) const;
};

/// Load a cell file. Relative paths in it resolve against `data_dir` (default: the
/// TRACKPICK_DATA environment variable, else the file's directory). @throws ConfigError.
CellConfig load_cell_config(const std::string& path, const std::string& data_dir = "");
/// Check cross-field consistency (e.g. sensor on the belt); @throws ConfigError.
void validate(const CellConfig& c);
/// The data directory: TRACKPICK_DATA, else the source tree's data/ (where cell.yaml is).
std::string default_data_dir();
/// The belt frame in the world frame: origin at the belt's centre on its top surface, x along
/// the travel, z up.
Pose T_world_belt(const ConveyorConfig& conveyor);

}  // namespace trackpick::model
