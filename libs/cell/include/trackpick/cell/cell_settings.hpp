#pragma once
/// @file The cell's tuning: every setting of the recognizer, the static cycle, the sequence's grasp
/// clearances, the tracking cycle, the two interception strategies, eye in hand (webcam tracker,
/// update policy, belt-edge detector), the belt Kalman filter, the Kinect segmentation and
/// localization, the part queue and the grasp check, in one YAML file the cell file names
/// (`tuning: cell_tuning.yaml`, relative to the data folder as the cell file's other files;
/// data/cell_tuning.yaml is the shipped one, every value commented with its unit and reason).
///
/// Loading is strict: an unknown key is refused (typo protection), a wrong value (out of range,
/// NaN, infinite, not a number, not an integer, not true/false) is a ConfigError naming the
/// file, the key path, the value and the allowed range with its unit. A key left out keeps its
/// default, today's value (an older tuning file, or a cell file without `tuning:`, still loads
/// and runs as before). The defaults are the settings structs' own plus the cell's choices
/// (CellSettings()).
///
/// Values that follow from the cell's geometry stay derived from it (run_static_config,
/// run_tracking_config, run_recognizer_config), each with a tuning offset in the file: the
/// recognizer's working area over the belt top, the tracking window's bounds from the light
/// sensor and the belt's end, the thesis strike coordinate from the light sensor, the lowest tool
/// height from the finger pad length, the static belt speed from the conveyor's initial speed.
#include <string>
#include <vector>

#include "trackpick/cell/eye_in_hand_cell.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/static_cell.hpp"
#include "trackpick/cell/tracking_cell.hpp"
#include "trackpick/common/config.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/perception/recognizer.hpp"

namespace trackpick::cell {

/// The tuning file's grasp-planning clearances of the sequence (the via points stay in the cell
/// file's `sequence:` section, load_sequence_config).
struct SequenceTuning {
  double finger_clearance_m = SequenceConfig{}.finger_clearance_m;
  double part_clearance_m = SequenceConfig{}.part_clearance_m;
  double max_grasp_raise_m = SequenceConfig{}.max_grasp_raise_m;
  double min_pad_contact = SequenceConfig{}.min_pad_contact;
  double motion_timeout_s = SequenceConfig{}.motion_timeout_s;
  double gripper_timeout_s = SequenceConfig{}.gripper_timeout_s;
  double line_limit_margin_deg = SequenceConfig{}.line_limit_margin_deg;
  double recovery_clearance_deg = SequenceConfig{}.recovery_clearance_deg;
  double grasp_raise_step_m = SequenceConfig{}.grasp_raise_step_m;
  double opening_step_m = SequenceConfig{}.opening_step_m;
  double finger_sweep_step_m = SequenceConfig{}.finger_sweep_step_m;
  int rail_check_samples = SequenceConfig{}.rail_check_samples;
  int path_check_samples = SequenceConfig{}.path_check_samples;
  double path_clearance_m = SequenceConfig{}.path_clearance_m;
  bool cap_velocity_only = SequenceConfig{}.cap_velocity_only;
  double pre_pick_joint_margin_deg = SequenceConfig{}.pre_pick_joint_margin_deg;
  bool pre_pick_joint_move = SequenceConfig{}.pre_pick_joint_move;
  bool open_while_moving = SequenceConfig{}.open_while_moving;
  bool direct_to_pre_place = SequenceConfig{}.direct_to_pre_place;
  double moving_part_allowance_s = SequenceConfig{}.moving_part_allowance_s;
  bool quickest_place_yaw = SequenceConfig{}.quickest_place_yaw;
  bool narrow_place_open = SequenceConfig{}.narrow_place_open;
  bool narrow_pre_grasp = SequenceConfig{}.narrow_pre_grasp;
  /// Into a sequence loaded from the cell file.
  void apply(SequenceConfig& sequence) const noexcept;
};

/// Everything the tuning file sets. Fields of the embedded configs that the cell derives from
/// the cell file or the run's options (StaticCellConfig: belt_speed_mps, pick_point_base,
/// platform_names, verbose, unknown_frames_dir; TrackingCellConfig: base, strategy, belt,
/// min_tool_height_m, thesis.strike_s_m; the parameters the cells set per part, e.g. the
/// interceptors' hover heights or the ROIs) are not read from the file and keep their defaults
/// here.
struct CellSettings {
  std::string source;  ///< the tuning file read ("" when the cell file names none)

  StaticCellConfig statics;  ///< `static:`
  /// `static.default_belt_speed_mps`: the belt speed when the cell file's
  /// conveyor.initial_speed_mps is 0 [m/s]
  double default_belt_speed_mps = 0.08;
  /// `recognition.side_margin_m`: the recognizer's working area (the belt top) ends this far
  /// inside the belt's sides [m]; assumed: the rails stay out
  double recognition_side_margin_m = 0.01;
  /// `recognition.max_height_m`: ... and reaches this high above the belt top [m] (the parts are
  /// below 0.1 m)
  double recognition_max_height_m = 0.2;
  /// `recognition:` the recognizer's settings (its working area and belt normal are set from the
  /// belt by run_recognizer_config)
  perception::RecognizerConfig recognizer;
  SequenceTuning sequence;      ///< `pick_place:`
  TrackingCellConfig tracking;  ///< `tracking:`, `interception:`, `kalman:`, `segmentation:`, ...
  /// `tracking.window_start_before_sensor_m`: the tracking window starts this far upstream of
  /// the light sensor [m]; assumed: a part stopped by the sensor lies just past it
  double window_start_before_sensor_m = 0.10;
  /// `tracking.window_end_before_belt_end_m`: ... and ends this far before the belt's end [m]
  /// (each part's window also ends where its grasp leaves the arm's reach)
  double window_end_before_belt_end_m = 0.05;
  /// `tracking.min_tool_height_above_pad_m`: the tool centre keeps half the finger pad length
  /// (cell file: gripper.pad_length_m) plus this above the belt surface [m]; assumed: the
  /// following error and the descent's dip stay below it
  double min_tool_height_above_pad_m = 0.012;
  /// `interception.thesis.strike_after_sensor_m`: the thesis strike threshold this far downstream
  /// of the light sensor [m] (assumed: seed 1 at ratio 1.4 placed 50/50 at the sensor, 49/50
  /// 10 cm past it)
  double strike_after_sensor_m = 0.0;
  EyeInHandConfig eye_in_hand;   ///< `eye_in_hand:`
  GraspCheckConfig grasp_check;  ///< `grasp_check:`

  /// Today's values: the settings structs' defaults and the cell's own choices (the velocity
  /// ratio 1.4, the thesis's working limit; the Kinect levelled from the belt plane; the encoder
  /// carrying a track 30 s without a camera update).
  CellSettings();
};

/// The tuning of a loaded cell file (`cell.tuning_file`, from its `tuning:` key); the defaults
/// when it names none. @throws ConfigError naming the file, the field, the value and the range.
CellSettings load_cell_settings(const model::CellConfig& cell);
/// A tuning file. @throws ConfigError as above.
CellSettings load_cell_settings_file(const std::string& tuning_file);
/// A parsed tuning document (the fuzz harness and the tests).
CellSettings parse_cell_settings(const ConfigNode& root);
/// Every key path the tuning file takes ("tracking.hover_height_m", ...), in the file's order.
std::vector<std::string> cell_settings_keys();

}  // namespace trackpick::cell
