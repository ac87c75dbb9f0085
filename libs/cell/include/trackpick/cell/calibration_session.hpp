#pragma once
/// @file Camera calibration on a cell (thesis §5.3): the arm moves a checkerboard in front of the
/// Kinect (board clamped in the gripper) or the wrist webcam over a fixed board, through
/// planned poses on the control core (joint moves, not set states), and one frame is grabbed
/// per pose with the flange pose from the measured joints. The views then go to Zhang
/// (intrinsics) and hand-eye (extrinsics). Application thread; works on any CellBackend.
#include <cstdint>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/control/types.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/perception/calibration.hpp"

namespace trackpick::cell {

/// Which camera looks at the board.
enum class CalibCamera : std::uint8_t { kinect, webcam };
/// "kinect" | "webcam". @throws Error naming the text.
CalibCamera parse_calib_camera(const std::string& text);

/// A board clamped between the fingers (handle between the pads, the printed squares beyond the
/// finger tips, the face toward +x of the tool): the tool-frame pose of its board frame.
Pose gripper_board_pose(const perception::Board& board);
/// A board lying face up on the belt in the working area (belt frame at its top centre, x along
/// travel): its world pose, board centre at belt x = `x_along_belt_m`.
Pose belt_board_pose(const model::CellConfig& cell, const perception::Board& board,
                     double x_along_belt_m = -0.15);
/// The cell config with the board added (mount "gripper" for the Kinect, "world" on the belt for
/// the webcam), the spawner off and the belt stopped.
model::CellConfig with_calibration_board(model::CellConfig cell, CalibCamera camera,
                                         const perception::Board& board);

/// One captured view.
struct CalibrationView {
  std::string name;  ///< "view_00", ...
  perception::GreyImage image;
  Pose T_base_flange =
      Pose::Identity();  ///< measured (FK of the joints) when the frame was grabbed
  bool found = false;    ///< board corners detected
  std::vector<Eigen::Vector2d> corners;
};

struct CaptureOptions {
  int views = 15;
  std::uint64_t seed = 1;
  double speed = 0.5;  ///< joint-move speed factor (0, 1]
  /// Nominal board pose for planning only: in the tool frame (Kinect) or the base frame
  /// (webcam). The solvers never use it.
  Pose T_nominal_board = Pose::Identity();
  /// Lowest height any board corner and the tool may take in the base frame [m] (above the belt).
  double min_height_base_m = 0.35;
  std::string save_dir;  ///< write the views as PNG here when set
  /// Configuration the arm goes to first; IK solutions are taken closest to it and at most
  /// `max_joint_offset_rad` from it on every joint (one arm posture family, short moves).
  control::JointVector q_start = control::JointVector::Zero();
  bool move_to_start = false;
  double max_joint_offset_rad = 1.6;
};

struct CaptureReport {
  std::vector<CalibrationView> views;
  int candidates_tried = 0;               ///< sampled poses
  int unreachable = 0;                    ///< no IK inside the limits
  std::vector<std::string> failed_moves;  ///< view name: why
  double cell_time_s = 0;                 ///< cell time the capture took [s]
};

/// Plan `views` board views for `camera`, move there one after the other and grab a frame at
/// each. Uses the backend's T_base_kinect() / T_flange_webcam() and the camera's reported
/// intrinsics only to plan poses that show the whole board. @throws Error when fewer than
/// `views` poses can be planned or the arm faults.
CaptureReport capture_board_views(CellBackend& backend, CalibCamera camera,
                                  const perception::Board& board, const CaptureOptions& options);

/// Extrinsics from captured views: closed-form hand-eye (OpenCV, robot-world for the Kinect,
/// Park AX = XB for the webcam) refined by joint reprojection (perception::refine_hand_eye).
struct ExtrinsicsResult {
  Pose T_parent_camera = Pose::Identity();  ///< T_base_camera (Kinect) or T_flange_camera (webcam)
  Pose T_board = Pose::Identity();  ///< board in the flange (Kinect) or in the base (webcam)
  Pose T_parent_camera_closed_form = Pose::Identity();
  double rms_px = 0;
  int views_used = 0;
};
/// @throws Error with fewer than 3 views where the board was found.
ExtrinsicsResult solve_extrinsics(CalibCamera camera, const std::vector<CalibrationView>& views,
                                  const perception::Board& board, const perception::Intrinsics& K,
                                  const std::vector<double>& dist);

/// Position [m] and angle [rad] between two poses.
struct PoseError {
  double position_m = 0, angle_rad = 0;
};
PoseError pose_error(const Pose& a, const Pose& b);

}  // namespace trackpick::cell
