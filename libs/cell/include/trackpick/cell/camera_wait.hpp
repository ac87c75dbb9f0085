#pragma once
/// @file One fresh frame from a camera that looks only when asked (the static cell's Kinect, the
/// wrist webcam after a grasp): activate it, grab until a frame stamped at or after the call
/// arrives (older frames are skipped), reset a fault and re-activate, wait half a frame period
/// between tries, and deactivate it again whatever the outcome. Blocking (it advances the
/// backend's clock itself: for callers outside the cell runtime, e.g. the calibration session)
/// or as FreshFrameWait for a task. Application thread (logs a fault), never the 1 kHz loop.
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

/// The wait above without blocking, for a task (the blocking one is this wait with the backend
/// advanced by period_s() between polls): start(), then poll() at once and again after each wait
/// it asks for, until it says the wait is over.
class FreshFrameWait {
 public:
  /// Activate the camera and note the time. False (the wait over, no frame) when it does not
  /// activate.
  bool start(CellBackend& backend, hal::RgbdCamera& camera, double timeout_s);
  bool start(CellBackend& backend, hal::RgbCamera& camera, double timeout_s);
  /// One try: true once the wait is over (got() says whether `out` holds the fresh frame; the
  /// camera is then deactivated), else wait period_s() before the next try.
  bool poll(CellBackend& backend, hal::RgbdCamera& camera, hal::RgbdFrame& out);
  bool poll(CellBackend& backend, hal::RgbCamera& camera, hal::RgbFrame& out);
  bool got() const noexcept { return got_; }
  double period_s() const noexcept { return period_s_; }

 private:
  template <class Camera>
  bool start_on(CellBackend& backend, Camera& camera, double timeout_s);
  template <class Camera, class Frame>
  bool poll_on(CellBackend& backend, Camera& camera, Frame& out);
  double t_asked_ = 0, timeout_s_ = 0, period_s_ = 0.01;
  bool got_ = false;
};

}  // namespace trackpick::cell
