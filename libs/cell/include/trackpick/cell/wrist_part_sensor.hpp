#pragma once
/// @file The part sensor of an eye-in-hand interception (the wrist webcam's pipeline).
#include <limits>

#include "trackpick/common/pose.hpp"
#include "trackpick/tracking/types.hpp"

namespace trackpick::cell {

/// Where the webcam looked from and where the task predicts the part in that frame.
struct WristView {
  double t_frame = 0;                     ///< the frame's capture time [s]
  Pose T_base_flange = Pose::Identity();  ///< the flange then (the tool's measured history)
  Pose T_base_webcam = Pose::Identity();  ///< ... and the webcam on it
  Pose T_base_part = Pose::Identity();    ///< the part as the filter predicts it then
  double top_z = 0;                       ///< the plane of the part's top (base z) [m]
  double part_height = 0;                 ///< its top above the belt [m]
};

/// What one frame showed.
struct WristSighting {
  bool located = false;   ///< the part's blob was segmented and located in the frame
  bool measured = false;  ///< ... and its silhouette matched: p_base_part is a measurement
  Eigen::Vector3d p_base_part = Eigen::Vector3d::Zero();  ///< the part origin measured (base)
  bool edge = false;  ///< the conveyor edge was seen: belt_yaw_rad is its yaw (base frame)
  double belt_yaw_rad = 0;
  // diagnostics (the -v log)
  double blob_area_px = 0, silhouette_area_px = 0;
  Eigen::Vector2d blob_px = Eigen::Vector2d::Zero(), silhouette_px = Eigen::Vector2d::Zero();
};

/// The wrist-webcam side of an eye-in-hand interception: segmentation of the part in a region
/// around where its mesh projects, its position on the plane of its top, the conveyor edge's
/// yaw (the eye-in-hand cell's pipeline; a test scripts it).
class WristPartSensor {
 public:
  virtual ~WristPartSensor() = default;
  /// The camera's intrinsics (not valid() when it has none).
  virtual tracking::CameraIntrinsics intrinsics() const = 0;
  /// Switch the camera on (false when it cannot be) or off.
  virtual bool activate_sensor() = 0;
  virtual void deactivate_sensor() = 0;
  /// The next new frame captured at `t_min` or later: its capture time [s]. False when there is
  /// none (a camera fault is reported and the camera restarted).
  virtual bool next_frame(double t_min, double& t_frame) = 0;
  /// The part and the belt edge in that frame, seen from `view`.
  virtual WristSighting look(const WristView& view) = 0;
  /// After look(): whether the task fused the measurement (diagnostics: the frame record).
  virtual void fused(bool /*used*/) {}
};

}  // namespace trackpick::cell
