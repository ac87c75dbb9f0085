#pragma once
/// @file Conversion of a device frame (hal::RgbdFrame from the Kinect or the simulated cell) into
/// the frame the recognizer consumes, with the camera's extrinsics attached.
#include "trackpick/hal/camera.hpp"
#include "trackpick/perception/camera.hpp"

namespace trackpick::perception {

/// Copy `in` into `out` (buffers reused once sized), attaching `T_base_kinect` (the Kinect optical
/// frame in the robot base frame, from the extrinsics calibration). Stamp in seconds.
void from_hal(const hal::RgbdFrame& in, const Pose& T_base_kinect, RgbdFrame& out);
/// Same, returning a new frame.
RgbdFrame from_hal(const hal::RgbdFrame& in, const Pose& T_base_kinect);

}  // namespace trackpick::perception
