#pragma once
/// @file One fresh frame from a camera that looks only when asked (the static cell's Kinect, the
/// wrist webcam after a grasp): activate it, grab until a frame stamped at or after the call
/// arrives (older frames are skipped), reset a fault and re-activate, advance the backend's clock
/// between tries (half a frame period), and deactivate it again whatever the outcome. Application
/// thread (logs a fault), never the 1 kHz loop.
#include "trackpick/cell/backend.hpp"
#include "trackpick/hal/camera.hpp"

namespace trackpick::cell {

/// The Kinect's frame into `out`. @return false when none came within `timeout_s` (backend time)
/// or the camera does not activate.
bool wait_for_fresh_frame(CellBackend& backend, hal::RgbdCamera& camera, hal::RgbdFrame& out,
                          double timeout_s);
/// The same for an RGB camera (the webcam).
bool wait_for_fresh_frame(CellBackend& backend, hal::RgbCamera& camera, hal::RgbFrame& out,
                          double timeout_s);

}  // namespace trackpick::cell
