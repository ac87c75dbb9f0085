#pragma once
/// @file Where the cell's camera mountings come from: the one place. The Kinect's pose in the
/// base frame and the webcam's in the flange frame are the calibrated ones when the cell file
/// names a calibration (cameras.<name>.calibration, written by `trackpick calibrate extrinsics |
/// hand-eye --out`), else the nominal mounting (in the simulation: the sim's true camera pose).
/// Every cell scenario takes them from CellBackend::T_base_kinect() / T_flange_webcam(), which
/// the sim backend fills from load_camera_extrinsics() once at construction.
#include <string>

#include "trackpick/common/pose.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::cell {

struct CameraExtrinsics {
  Pose T_base_kinect = Pose::Identity();    ///< Kinect optical frame in the base frame
  Pose T_flange_webcam = Pose::Identity();  ///< webcam optical frame in the flange frame
  std::string kinect_source = "nominal";    ///< the calibration file, or "nominal"
  std::string webcam_source = "nominal";
};

/// A calibrated mounting this far from the nominal one is refused as not sane (the cell file's
/// mounting is the drawing; a calibration corrects millimetres and a few degrees, not the setup).
inline constexpr double kMaxExtrinsicsOffsetM = 0.10;
inline constexpr double kMaxExtrinsicsOffsetRad = 10.0 * 3.14159265358979323846 / 180.0;

/// The mountings for `cell`: each camera's calibration file when given (validated by
/// perception::load_extrinsics_yaml, its parent frame must match the camera's mount, and it must
/// lie within kMaxExtrinsicsOffsetM / kMaxExtrinsicsOffsetRad of `nominal`), else `nominal`'s.
/// @throws Error naming the file and what is wrong.
CameraExtrinsics load_camera_extrinsics(const model::CellConfig& cell,
                                        const CameraExtrinsics& nominal);

}  // namespace trackpick::cell
