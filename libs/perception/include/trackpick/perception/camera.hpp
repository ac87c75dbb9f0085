#pragma once
/// @file Pinhole camera model and the plain RGB-D frame every depth source (sim, Kinect) fills.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trackpick/common/pose.hpp"
#include "trackpick/hal/camera.hpp"

namespace trackpick::perception {

/// Pinhole intrinsics [px]: the HAL's type (pixel (u, v) centres at integer coordinates, OpenCV
/// convention), so device frames, calibrations and the model DB share one definition.
using Intrinsics = hal::Intrinsics;

/// Nominal Kinect v1 depth camera (assumed: the ROS/OpenNI defaults), 640x480: the virtual camera
/// of model DBs and synthetic scenes, and what a frame or camera file holds until it is filled.
inline constexpr Intrinsics kKinectV1Intrinsics{525.0, 525.0, 319.5, 239.5, 640, 480};

/// Depth image in metres, row-major; 0 marks an invalid pixel.
struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> z_m;
  void resize(int w, int h) {
    width = w;
    height = h;
    z_m.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0f);
  }
  float at(int u, int v) const {
    return z_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
               static_cast<std::size_t>(u)];
  }
  float& at(int u, int v) {
    return z_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
               static_cast<std::size_t>(u)];
  }
};

/// 8-bit RGB image, row-major, 3 bytes per pixel (may be empty).
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

/// One RGB-D frame with its calibration: what the recognizer consumes.
struct RgbdFrame {
  DepthImage depth;
  RgbImage rgb;
  Intrinsics intrinsics = kKinectV1Intrinsics;
  Pose T_base_camera = Pose::Identity();  ///< camera pose in the robot base frame (extrinsics)
  double stamp_s = 0.0;
};

/// Back-project every valid pixel (every `stride`-th row and column) to camera-frame points [m].
std::vector<Eigen::Vector3f> back_project(const DepthImage& depth, const Intrinsics& K,
                                          int stride = 1);

/// Project a camera-frame point to pixel coordinates (no distortion).
inline Eigen::Vector2d project(const Intrinsics& K, const Eigen::Vector3d& p_camera) {
  return {K.fx * p_camera.x() / p_camera.z() + K.cx, K.fy * p_camera.y() / p_camera.z() + K.cy};
}

/// A camera pose looking from `eye` at `target` (camera z forward, y down in the image);
/// `up_hint` picks the roll (image "up" direction as close as possible to it).
Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
             const Eigen::Vector3d& up_hint);

/// Camera description read from a YAML file: intrinsics, T_base_camera and (optional) working
/// area. Keys: fx fy cx cy width height; T_base_camera: {position: [x,y,z] m, rotvec: [rx,ry,rz]
/// rad} or a 16-element row-major matrix; optional working_area: {min: [..], max: [..]} in base.
struct CameraFile {
  Intrinsics intrinsics = kKinectV1Intrinsics;
  Pose T_base_camera = Pose::Identity();
  bool has_working_area = false;
  Eigen::Vector3d area_min = Eigen::Vector3d::Zero(), area_max = Eigen::Vector3d::Zero();
};
/// @throws ConfigError naming the file and field on a malformed file.
CameraFile load_camera_file(const std::string& path);
/// Write a camera file in the format load_camera_file reads.
void save_camera_file(const std::string& path, const CameraFile& cam);

}  // namespace trackpick::perception
