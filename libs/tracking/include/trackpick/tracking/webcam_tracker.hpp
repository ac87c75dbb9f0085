#pragma once
/// @file Eye-in-hand tracking with the wrist webcam (§6.3, Fig. 7.8): segmentation of the part
/// against the belt in a region of interest of the 640×480 image (§2.2), its position from the
/// pixel, the known belt height and the webcam pose T_base_webcam = T_base_flange ·
/// T_flange_webcam, and the update policy: at least three tracking updates before the grasp.
#include <opencv2/core/mat.hpp>

#include <Eigen/Core>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/tracking/detection.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::tracking {

/// Webcam segmentation parameters (assumed values unless cited).
struct WebcamParams {
  cv::Rect roi;                 ///< region of interest (§2.2); empty = whole image
  double color_threshold = 40;  ///< max-channel |pixel − belt colour| [0..255]
  int border_px = 4;            ///< ROI border ring used to estimate the belt colour
  int open_kernel_px = 3, close_kernel_px = 7;
  double min_area_px = 200, max_area_px = 200000;
};

enum class [[nodiscard]] WebcamStatus{kOk, kNoPart, kBadInput, kNoIntersection};

/// Segmented part in the webcam image.
struct WebcamBlob {
  Eigen::Vector2d centroid_px{0, 0};
  double area_px = 0;
  cv::Rect bbox;
  double angle_rad = 0;  ///< orientation of the blob's major axis in the image (moments)
};

/// Segments the part against the belt in the ROI. The belt colour is the per-channel median of
/// the ROI's border ring (the arm keeps the part near the ROI centre). Buffers reused.
class WebcamSegmenter {
 public:
  /// @throws trackpick::Error on invalid params.
  explicit WebcamSegmenter(const WebcamParams& params);
  /// Largest foreground blob of a CV_8UC3 BGR image.
  WebcamStatus segment(const cv::Mat& bgr, WebcamBlob& out);
  const cv::Mat& mask() const noexcept { return mask_; }
  /// Region of interest of the next segment() calls (empty = whole image).
  void set_roi(const cv::Rect& roi) noexcept { params_.roi = roi; }

 private:
  WebcamParams params_;
  cv::Mat fimg_, diff_, dmax_, mask_, open_k_, close_k_;
  std::vector<std::vector<cv::Point>> contours_;
  std::vector<std::uint8_t> ring_[3];
};

/// Intersect the ray through pixel (u, v) of a camera at T_base_camera with the horizontal
/// plane z = plane_z (base). False when the ray is parallel or the plane is behind the camera.
bool intersect_plane(const CameraIntrinsics& K, const Pose& T_base_camera, double u, double v,
                     double plane_z, Eigen::Vector3d& out) noexcept;

/// Part position from the webcam: the blob centroid on the plane at the part's top surface
/// (belt surface + known part height, from the recognized type and stable pose).
WebcamStatus locate_from_webcam(const WebcamBlob& blob, const CameraIntrinsics& K,
                                const Pose& T_base_flange, const Pose& T_flange_webcam,
                                double belt_surface_z, double part_height_m, double t,
                                Detection& out) noexcept;

/// Policy for eye-in-hand updates (§7.2, Fig. 7.8: "three times on tracking"): updates are taken
/// at most every min_interval_s; the grasp is released only after min_updates accepted updates.
struct EyeInHandPolicyParams {
  int min_updates = 3;          ///< §7.2 / §2.2: the arm tracks the object three times
  double min_interval_s = 0.1;  ///< assumed: a fresh webcam frame at 10–30 Hz
  double max_jump_m = 0.03;     ///< an update further than this from the prediction is refused
};

/// Counts accepted updates (RT-safe, no allocation).
class EyeInHandPolicy {
 public:
  explicit EyeInHandPolicy(const EyeInHandPolicyParams& p = {}) noexcept : params_(p) {}
  /// True when an update at t is due (interval elapsed).
  bool update_due(double t) const noexcept {
    return n_ == 0 || t - t_last_ >= params_.min_interval_s;
  }
  /// Offer a measurement at t with its distance from the prediction; true when accepted.
  bool offer(double t, double distance_from_prediction_m) noexcept;
  /// Grasp allowed once min_updates were accepted.
  bool grasp_allowed() const noexcept { return n_ >= params_.min_updates; }
  int updates() const noexcept { return n_; }
  void reset() noexcept {
    n_ = 0;
    t_last_ = 0;
  }

 private:
  EyeInHandPolicyParams params_;
  int n_ = 0;
  double t_last_ = 0;
};

}  // namespace trackpick::tracking
