#pragma once
/// @file Camera fault decorators: any RgbdCamera (Kinect) or RgbCamera (webcam) wrapped so that a
/// seeded fraction of its frames is lost and the rest arrive a fixed latency after their capture
/// time, with their capture timestamp unchanged (a consumer that compensates latency from the
/// frame's stamp can do so). Used to qualify a cell (`trackpick run --faults ...`): the wrapped
/// device is the one the cell sees. Not for the 1 kHz loop (grab() copies frames); grab() does not
/// allocate once the delay line's slots hold a frame of the device's size.
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "trackpick/hal/camera.hpp"

namespace trackpick::hal {

/// What a camera decorator injects. All off by default.
struct CameraFaults {
  double drop_fraction = 0.0;  ///< probability that a frame is lost, [0, 1); independent per frame
  TimeNs latency_ns = 0;       ///< a frame is delivered no earlier than stamp + latency [ns], >= 0
  std::uint64_t seed = 1;      ///< seed of the drop decisions (the same seed drops the same frames)
  /// The camera stops delivering in [stop_from_ns, stop_until_ns) (frames taken from the wrapped
  /// camera then and frames in flight are lost; grab() returns kNoNewFrame); off when < 0.
  TimeNs stop_from_ns = -1;
  TimeNs stop_until_ns = -1;
  bool stopped(TimeNs t) const noexcept {
    return stop_from_ns >= 0 && t >= stop_from_ns && t < stop_until_ns;
  }
  bool any() const noexcept { return drop_fraction > 0.0 || latency_ns > 0 || stop_from_ns >= 0; }
};

/// Counters of a camera decorator.
struct CameraFaultCounters {
  std::uint64_t received = 0;   ///< frames taken from the wrapped camera
  std::uint64_t dropped = 0;    ///< of those, lost by the drop decision
  std::uint64_t delivered = 0;  ///< frames handed out by grab()
  std::uint64_t skipped = 0;    ///< due frames superseded by a newer due frame before a grab(), or
                                ///< pushed out of a full delay line
  std::uint64_t stopped = 0;    ///< frames lost while the camera was stopped (stop window)
};

/// The clock the decorator compares capture stamps against [ns], on the frames' clock (cell time).
using CameraClock = std::function<TimeNs()>;

namespace detail {

/// The delay line shared by both decorators: frames in a ring of preallocated slots, in capture
/// order, each handed out once stamp + latency has passed.
template <class Frame>
class FrameDelayLine {
 public:
  void reset(const CameraFaults& f, double rate_hz);
  /// Take a frame just grabbed into scratch(): dropped (seeded) or queued.
  void push_scratch(CameraFaultCounters& c);
  /// Swap the newest due frame into `out` (older due frames are skipped). False when none is due.
  bool pop_due(TimeNs now_ns, Frame& out, CameraFaultCounters& c);
  void clear() noexcept { count_ = 0; }
  std::size_t size() const noexcept { return count_; }
  Frame& scratch() noexcept { return scratch_; }
  std::size_t capacity() const noexcept { return slots_.size(); }

 private:
  CameraFaults faults_;
  std::mt19937_64 rng_{1};
  std::vector<Frame> slots_;
  Frame scratch_;
  std::size_t head_ = 0, count_ = 0;
};

}  // namespace detail

/// A camera (Base = RgbdCamera or RgbCamera, Frame its frame) whose frames are dropped and
/// delayed as `faults` says. The wrapped camera must outlive it; its lifecycle follows the
/// decorator's (configure/activate/deactivate/reset_fault are passed on; the decorator starts in
/// the wrapped camera's state; frames in flight are lost on deactivate).
template <class Base, class Frame>
class FaultyCamera final : public Base {
 public:
  /// @throws Error when a fault value is out of range or `now` is empty.
  FaultyCamera(Base& inner, const CameraFaults& faults, CameraClock now);
  Intrinsics intrinsics() const noexcept override { return inner_.intrinsics(); }
  double rate_hz() const noexcept override { return inner_.rate_hz(); }
  /// Poll the wrapped camera (every new frame is dropped or queued), then hand out the newest
  /// queued frame whose stamp + latency has passed (capture stamp and sequence unchanged). A
  /// fault of the wrapped camera is latched as the decorator's.
  FrameResult grab(Frame& out) override;
  const CameraFaults& faults() const noexcept { return faults_; }
  const CameraFaultCounters& counters() const noexcept { return counters_; }
  Base& inner() noexcept { return inner_; }

 private:
  Result on_configure() override;
  Result on_activate() override;
  Result on_deactivate() override;
  Result on_reset_fault() override;
  Base& inner_;
  CameraFaults faults_;
  CameraClock now_;
  detail::FrameDelayLine<Frame> line_;
  CameraFaultCounters counters_;
};

/// The Kinect (RGB-D) and the wrist webcam (RGB) decorators.
using FaultyRgbdCamera = FaultyCamera<RgbdCamera, RgbdFrame>;
using FaultyRgbCamera = FaultyCamera<RgbCamera, RgbFrame>;
extern template class FaultyCamera<RgbdCamera, RgbdFrame>;
extern template class FaultyCamera<RgbCamera, RgbFrame>;

}  // namespace trackpick::hal
