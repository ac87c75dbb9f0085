#pragma once
/// @file A Kinect snapshot folder: what `trackpick recognize --snapshot DIR` replays and what the
/// cells and `synth-snapshot` write. Files: kinect_depth.png (16-bit millimetres, 0 = invalid),
/// kinect_rgb.png (optional), camera.yaml (intrinsics, T_base_camera, optional working area),
/// truth.txt (optional: the parts that really lay there, when a simulation knows).
#include <string>
#include <vector>

#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/scene_source.hpp"

namespace trackpick::perception {

struct Snapshot {
  RgbdFrame frame;                ///< depth, RGB (empty: none), intrinsics, T_base_camera
  bool has_working_area = false;  ///< the crop the recognizer used
  Eigen::Vector3d area_min = Eigen::Vector3d::Zero(), area_max = Eigen::Vector3d::Zero();
  std::vector<PlacedPart> truth;  ///< type, stable pose, T_base_part (model_index unused)
};

/// Write `s` into folder `dir` (created if missing). Each file is written beside its final name
/// and renamed into place, so a failed write never leaves a half-written file under a snapshot
/// name. Depth is stored in whole millimetres. @throws Error naming the file.
void write_snapshot(const std::string& dir, const Snapshot& s);

/// Read a snapshot folder (camera.yaml, or the older kinect.yaml, is required, as is
/// kinect_depth.png; kinect_rgb.png and truth.txt are optional). @throws Error / ConfigError
/// naming the file and what is wrong with it.
Snapshot read_snapshot(const std::string& dir);

}  // namespace trackpick::perception
