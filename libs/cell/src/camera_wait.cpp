// One fresh frame from an on-demand camera (see camera_wait.hpp).
#include "trackpick/cell/camera_wait.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace trackpick::cell {
namespace {

template <class Camera, class Frame>
bool wait_fresh(CellBackend& backend, Camera& cam, Frame& out, double timeout_s) {
  if (!cam.active() && cam.activate() != hal::Result::kOk) return false;
  const double t_asked = backend.time_s();
  const double step = 1.0 / std::max(1.0, cam.rate_hz()) / 2;
  bool got = false;
  while (backend.time_s() - t_asked < timeout_s) {
    const hal::FrameResult r = cam.grab(out);
    if (r == hal::FrameResult::kNewFrame && static_cast<double>(out.stamp_ns) * 1e-9 >= t_asked) {
      got = true;
      break;
    }
    if (r == hal::FrameResult::kFault) {
      spdlog::warn("{} fault: {}", cam.name(), cam.fault_message());
      (void)cam.reset_fault();
      (void)cam.activate();
    }
    backend.advance(step);
  }
  (void)cam.deactivate();  // it looks only when asked (saves rendering in the sim, bandwidth live)
  return got;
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

bool FreshFrameWait::start(CellBackend& backend, hal::RgbdCamera& cam, double timeout_s) {
  got_ = false;
  if (!cam.active() && cam.activate() != hal::Result::kOk) return false;
  t_asked_ = backend.time_s();
  timeout_s_ = timeout_s;
  period_s_ = 1.0 / std::max(1.0, cam.rate_hz()) / 2;
  return true;
}

bool FreshFrameWait::poll(CellBackend& backend, hal::RgbdCamera& cam, hal::RgbdFrame& out) {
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
  (void)cam.deactivate();
  return true;
}

}  // namespace trackpick::cell
