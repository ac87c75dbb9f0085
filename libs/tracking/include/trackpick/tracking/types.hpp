#pragma once
/// @file Plain data types shared by the tracking layer: camera intrinsics, the belt frame and
/// the tracking window. Both the simulation and real devices feed the trackers with these.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

#include "trackpick/common/pose.hpp"
#include "trackpick/hal/distortion.hpp"

namespace trackpick::tracking {

/// Pinhole intrinsics of a camera (pixels). Depth images hold z along the optical axis [m].
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< focal lengths and principal point [px]
  int width = 0, height = 0;              ///< image size [px]
  /// Lens distortion (k1, k2, p1, p2, k3), as hal::Intrinsics::dist; zero = ideal pinhole.
  std::array<double, 5> dist{};

  /// True when focal lengths are positive, finite and the size is non-empty.
  bool valid() const noexcept;
  /// Ray direction through pixel (u, v) in the camera frame, z component 1. Real-time safe.
  /// Undoes the lens distortion when `dist` is not zero.
  Eigen::Vector3d ray(double u, double v) const noexcept {
    Eigen::Vector3d r((u - cx) / fx, (v - cy) / fy, 1.0);
    if (dist[0] != 0.0 || dist[1] != 0.0 || dist[2] != 0.0 || dist[3] != 0.0 || dist[4] != 0.0)
      hal::undistort_normalized(dist, r.x(), r.y(), r.x(), r.y());
    return r;
  }
  /// Pixel of a camera-frame point (z > 0 assumed). Real-time safe.
  Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const noexcept {
    return {fx * p_camera.x() / p_camera.z() + cx, fy * p_camera.y() / p_camera.z() + cy};
  }
};

/// The conveyor in the base frame: a horizontal surface at height `surface_z`, moving along the
/// unit horizontal `direction`; belt coordinate s [m] = direction · (p − origin).
/// The tracking window is s in [s_start, s_exit]: parts are tracked inside it, and a part past
/// s_exit is released as missed (it is never chased off the reachable area).
struct BeltFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();      ///< a point on the belt centre line [m]
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< unit travel direction (horizontal)
  double surface_z = 0.0;                                ///< belt surface height in base [m]
  double s_start = 0.0;                                  ///< window start boundary [m]
  double s_exit = 1.0;                                   ///< window exit boundary [m]
  double half_width = 0.2;                               ///< half belt width [m]

  /// Belt coordinate of a point [m]. Real-time safe.
  double s_of(const Eigen::Vector3d& p) const noexcept { return direction.dot(p - origin); }
  /// Lateral offset of a point from the centre line (horizontal, signed, left positive) [m].
  double lateral_of(const Eigen::Vector3d& p) const noexcept {
    return Eigen::Vector3d::UnitZ().cross(direction).dot(p - origin);
  }
  /// Point on the belt surface at belt coordinate s and lateral offset l [m].
  Eigen::Vector3d point_at(double s, double lateral = 0.0) const noexcept {
    Eigen::Vector3d p =
        origin + s * direction + lateral * Eigen::Vector3d::UnitZ().cross(direction);
    p.z() = surface_z;
    return p;
  }
  /// Throws trackpick::Error naming the field when the frame is malformed (direction not unit
  /// horizontal, window empty, NaN).
  void validate() const;
};

}  // namespace trackpick::tracking
