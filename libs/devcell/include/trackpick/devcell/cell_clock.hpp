#pragma once
/// @file The cell's clock over real devices run in lockstep with the robot controller: cell time
/// is the robot's time of the newest state datagram; the drivers' stamps (the host's monotonic
/// clock: camera frames, light-barrier edges, conveyor replies) are mapped onto it by the recent
/// pairs (host time a state was read, its robot time). And the decorators that hand the cell
/// the devices with their stamps on that clock.
#include <array>
#include <cstdint>
#include <string>
#include <utility>

#include "trackpick/hal/camera.hpp"
#include "trackpick/hal/conveyor.hpp"
#include "trackpick/hal/device_decorator.hpp"

namespace trackpick::devcell {

class CellClock {
 public:
  /// Pairs kept (4 s at 1 kHz): a stamp older than that maps to the oldest pair's robot time.
  static constexpr std::size_t kCapacity = 4096;
  /// A state read at host time `host_ns` carried robot time `robot_ns` (both increasing).
  /// Real-time safe.
  void record(std::int64_t host_ns, std::int64_t robot_ns) noexcept;
  /// Robot time of the newest state [ns] (0 before the first).
  std::int64_t now_ns() const noexcept;
  /// The cell time of a host-clock stamp: the robot time of the newest state read at or before
  /// it (the oldest pair's for earlier stamps, 0 before the first). Real-time safe.
  std::int64_t to_cell_ns(std::int64_t host_ns) const noexcept;

 private:
  std::array<std::pair<std::int64_t, std::int64_t>, kCapacity> ring_{};
  std::size_t head_ = 0;  // next slot
  std::size_t count_ = 0;
};

/// A conveyor whose status and light-barrier edges are stamped in cell time. Lifecycle passed
/// on; the wrapped conveyor and the clock must outlive it.
class CellTimeConveyor final : public hal::Conveyor {
 public:
  CellTimeConveyor(hal::Conveyor& inner, const CellClock& clock);
  double max_speed_mps() const noexcept override { return inner_.max_speed_mps(); }
  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;

 private:
  hal::Result on_configure() override;
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  hal::Result on_reset_fault() override;
  hal::Conveyor& inner_;
  const CellClock& clock_;
};

/// A camera whose frames are stamped in cell time. The cell activates a camera when it wants a
/// frame and deactivates it after (camera_wait.hpp); a real camera streams on meanwhile (a
/// Kinect takes about a second to restart its streams, and a stopped replay would leave the
/// frames of the pause to be delivered as fresh ones): deactivate() leaves the wrapped camera
/// active. The owner deactivates the wrapped camera at the end.
template <class Camera, class Frame>
class CellTimeCamera final : public Camera {
 public:
  CellTimeCamera(Camera& inner, const CellClock& clock)
      : Camera(inner.name()), inner_(inner), clock_(clock) {
    hal::follow_state(*this, inner_);
  }
  hal::Intrinsics intrinsics() const noexcept override { return inner_.intrinsics(); }
  double rate_hz() const noexcept override { return inner_.rate_hz(); }
  hal::FrameResult grab(Frame& out) override {
    const hal::FrameResult r = inner_.grab(out);
    if (r == hal::FrameResult::kFault) {
      const std::string& why = inner_.fault_message();
      (void)this->set_fault(why.empty() ? "camera fault" : why.c_str());
    }
    if (r == hal::FrameResult::kNewFrame) out.stamp_ns = clock_.to_cell_ns(out.stamp_ns);
    return r;
  }

 private:
  hal::Result on_configure() override { return hal::pass_configure(inner_); }
  hal::Result on_activate() override { return hal::pass_activate(inner_); }
  hal::Result on_deactivate() override { return hal::Result::kOk; }  // streams on (above)
  hal::Result on_reset_fault() override { return hal::pass_reset_fault(inner_); }
  Camera& inner_;
  const CellClock& clock_;
};
using CellTimeRgbdCamera = CellTimeCamera<hal::RgbdCamera, hal::RgbdFrame>;
using CellTimeRgbCamera = CellTimeCamera<hal::RgbCamera, hal::RgbFrame>;

}  // namespace trackpick::devcell
