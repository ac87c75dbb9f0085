// One fresh frame from an on-demand camera (see camera_wait.hpp).
#include "trackpick/cell/camera_wait.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace trackpick::cell {
namespace {

// the wait run to its end, the backend advanced between the polls
template <class Camera, class Frame>
bool wait_fresh(CellBackend& backend, Camera& cam, Frame& out, double timeout_s) {
  FreshFrameWait wait;
  if (!wait.start(backend, cam, timeout_s)) return false;
  while (!wait.poll(backend, cam, out)) backend.advance(wait.period_s());
  return wait.got();
}

}  // namespace

bool wait_for_fresh_frame(CellBackend& backend, hal::RgbdCamera& camera, hal::RgbdFrame& out,
                          double timeout_s) {
  return wait_fresh(backend, camera, out, timeout_s);
}

bool wait_for_fresh_frame(CellBackend& backend, hal::RgbCamera& camera, hal::RgbFrame& out,
                          double timeout_s) {
  return wait_fresh(backend, camera, out, timeout_s);
}

template <class Camera>
bool FreshFrameWait::start_on(CellBackend& backend, Camera& cam, double timeout_s) {
  got_ = false;
  if (!cam.active() && cam.activate() != hal::Result::kOk) return false;
  t_asked_ = backend.time_s();
  timeout_s_ = timeout_s;
  period_s_ = 1.0 / std::max(1.0, cam.rate_hz()) / 2;
  return true;
}

template <class Camera, class Frame>
bool FreshFrameWait::poll_on(CellBackend& backend, Camera& cam, Frame& out) {
  if (backend.time_s() - t_asked_ < timeout_s_) {
    const hal::FrameResult r = cam.grab(out);
    if (r == hal::FrameResult::kNewFrame && static_cast<double>(out.stamp_ns) * 1e-9 >= t_asked_) {
      got_ = true;
    } else {
      if (r == hal::FrameResult::kFault) {
        spdlog::warn("{} fault: {}", cam.name(), cam.fault_message());
        (void)cam.reset_fault();
        (void)cam.activate();
      }
      return false;
    }
  }
  (void)cam.deactivate();  // it looks only when asked (saves rendering in the sim, bandwidth live)
  return true;
}

bool FreshFrameWait::start(CellBackend& backend, hal::RgbdCamera& cam, double timeout_s) {
  return start_on(backend, cam, timeout_s);
}
bool FreshFrameWait::start(CellBackend& backend, hal::RgbCamera& cam, double timeout_s) {
  return start_on(backend, cam, timeout_s);
}
bool FreshFrameWait::poll(CellBackend& backend, hal::RgbdCamera& cam, hal::RgbdFrame& out) {
  return poll_on(backend, cam, out);
}
bool FreshFrameWait::poll(CellBackend& backend, hal::RgbCamera& cam, hal::RgbFrame& out) {
  return poll_on(backend, cam, out);
}

}  // namespace trackpick::cell
