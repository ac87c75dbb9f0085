#pragma once
/// @file Camera calibration (§5.3): intrinsics by Zhang's checkerboard method, camera→robot
/// extrinsics and hand-eye by OpenCV's solvers; results as OpenCV FileStorage YAML. OpenCV inside.
#include <string>
#include <vector>

#include "trackpick/perception/camera.hpp"

namespace trackpick::perception {

/// Checkerboard: inner corners (cols × rows) and square size [m].
struct Board {
  int cols = 9, rows = 6;
  double square_m = 0.025;
};
/// "COLSxROWS" -> cols, rows. @throws Error naming the text.
Board parse_board(const std::string& text, double square_m);

/// Result of an intrinsics calibration.
struct IntrinsicsCalibration {
  Intrinsics K = kKinectV1Intrinsics;
  std::vector<double> dist;  ///< k1 k2 p1 p2 k3
  double rms_px = 0;
  std::vector<std::string> images_used, images_rejected;
};

/// Grey image (8-bit) for calibration.
struct GreyImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;
  std::string name;
};
/// Read every JPEG/PNG of a folder as grey (sorted by name). @throws Error when none.
std::vector<GreyImage> read_images(const std::string& dir);

/// Zhang calibration from checkerboard images (all of one size). `fix_k3`: no sixth-order radial
/// term (OpenCV's advice for lenses that are not wide-angle; k3 = 0). @throws Error when fewer
/// than 3 images show the board or sizes differ.
IntrinsicsCalibration calibrate_intrinsics(const std::vector<GreyImage>& images, const Board& board,
                                           bool fix_aspect, bool fix_k3 = false);

/// Render a checkerboard image seen through a pinhole + distortion camera (synthetic tests, sim):
/// `T_camera_board` places the board (corner (0,0) at the origin, z out of the board plane).
GreyImage render_board_image(const Intrinsics& K, const std::vector<double>& dist,
                             const Board& board, const Pose& T_camera_board, double noise_sigma,
                             unsigned seed);

/// Inner corners of the board in an image, refined to sub-pixel, row-major (`cols` per row) and
/// ordered so that the square diagonally outside corner 0 is black (the board frame of
/// render_board_image and the simulated board). With cols + rows odd that order is unique; with
/// an even sum the board looks the same turned by 180 deg and the order is OpenCV's.
/// @return false when the board is not found.
bool find_board_corners(const GreyImage& image, const Board& board,
                        std::vector<Eigen::Vector2d>& corners);
/// Board-frame positions of the inner corners in the order of find_board_corners() [m].
std::vector<Eigen::Vector3d> board_corner_points(const Board& board);
/// Project camera-frame points through the pinhole + distortion (k1 k2 p1 p2 k3) model [px].
Eigen::Vector2d project_point(const Intrinsics& K, const std::vector<double>& dist,
                              const Eigen::Vector3d& p_camera);

/// Board pose in the camera from one image (find_board_corners + solvePnP); false when not found.
bool board_pose(const GreyImage& image, const Board& board, const Intrinsics& K,
                const std::vector<double>& dist, Pose& T_camera_board);

/// Eye-to-hand (fixed camera, board on the flange): from robot poses T_base_flange[i] and board
/// observations T_camera_board[i], solve T_base_camera (AX = XB, OpenCV calibrateHandEye on the
/// inverted robot poses). @throws Error with fewer than 3 poses.
Pose solve_eye_to_hand(const std::vector<Pose>& T_base_flange,
                       const std::vector<Pose>& T_camera_board);
/// Eye-in-hand (camera on the flange, board fixed): T_flange_camera.
Pose solve_eye_in_hand(const std::vector<Pose>& T_base_flange,
                       const std::vector<Pose>& T_camera_board);
/// Robot-world/hand-eye (AX = ZB, calibrateRobotWorldHandEye) for the fixed camera: returns
/// T_base_camera and the board's pose on the flange.
void solve_robot_world_hand_eye(const std::vector<Pose>& T_base_flange,
                                const std::vector<Pose>& T_camera_board, Pose& T_base_camera,
                                Pose& T_flange_board);
/// Joint reprojection refinement of a hand-eye solution (Levenberg-Marquardt over both unknown
/// poses, every corner of every view): the board seen in view i is at
/// T_camera_board[i] = A^-1 * M[i] * B. Eye to hand: A = T_base_camera, M = T_base_flange,
/// B = T_flange_board. Eye in hand: A = T_flange_camera, M = T_base_flange^-1, B = T_base_board.
/// `A` and `B` hold the start (a closed-form solution) and receive the result.
/// @return the RMS reprojection error [px]. @throws Error when the sizes differ or < 3 views.
double refine_hand_eye(const std::vector<Pose>& M,
                       const std::vector<std::vector<Eigen::Vector2d>>& corners, const Board& board,
                       const Intrinsics& K, const std::vector<double>& dist, Pose& A, Pose& B);

/// Extrinsics by PnP against board corners whose base-frame positions are known.
Pose solve_extrinsics_pnp(const std::vector<Eigen::Vector3d>& points_base,
                          const std::vector<Eigen::Vector2d>& pixels, const Intrinsics& K,
                          const std::vector<double>& dist);

/// Save / load intrinsics as OpenCV FileStorage YAML (camera_matrix, distortion_coefficients,
/// image_width, image_height, rms).
void save_intrinsics_yaml(const std::string& path, const IntrinsicsCalibration& cal);
IntrinsicsCalibration load_intrinsics_yaml(const std::string& path);
/// Save / load a pose as FileStorage YAML (4×4 matrix under `name`).
void save_pose_yaml(const std::string& path, const std::string& name, const Pose& T);
Pose load_pose_yaml(const std::string& path, const std::string& name);

/// A camera's calibrated mounting, as the cell loads it.
struct ExtrinsicsFile {
  std::string camera;  ///< "kinect", "webcam", ...
  std::string parent;  ///< "base" (fixed camera) or "flange" (camera on the wrist)
  Pose T_parent_camera = Pose::Identity();  ///< optical frame (x right, y down, z forward)
  double rms_px = 0;                        ///< reprojection RMS of the calibration
  int views = 0;                            ///< views it was solved from
};
/// Write as OpenCV FileStorage YAML: camera, parent, T_<parent>_camera (4x4), rms_px, views.
void save_extrinsics_yaml(const std::string& path, const ExtrinsicsFile& e);
/// Read and validate (a FileStorage file with the keys above, a finite rigid transform: rotation
/// orthonormal with det +1 within 1e-6, last row 0 0 0 1). @throws Error naming the file and
/// what is wrong.
ExtrinsicsFile load_extrinsics_yaml(const std::string& path);

}  // namespace trackpick::perception
