#pragma once
/// @file A camera seen through a tap: the cell grabs from it as from the camera it wraps (same
/// frames, same results, same lifecycle), and every new frame the cell takes is also handed to a
/// callback (the recording: record/run_recording.hpp). The tap never grabs on its own, so the
/// camera is asked for exactly the frames the cell asks for (a simulated camera renders on
/// grab). Not for the 1 kHz loop: the callback copies the frame.
#include <functional>
#include <utility>

#include "trackpick/hal/camera.hpp"

namespace trackpick::record {

/// Base = hal::RgbdCamera or hal::RgbCamera, Frame its frame. The wrapped camera must outlive
/// the tap; the tap starts in its state and passes configure/activate/deactivate/reset_fault on.
template <class Base, class Frame>
class CameraTap final : public Base {
 public:
  using OnFrame = std::function<void(const Frame&)>;
  CameraTap(Base& inner, OnFrame on_frame)
      : Base(inner.name()), inner_(inner), on_frame_(std::move(on_frame)) {
    if (inner_.state() == hal::State::kUnconfigured) return;
    (void)this->configure();
    if (inner_.state() == hal::State::kActive) (void)this->activate();
  }
  hal::Intrinsics intrinsics() const noexcept override { return inner_.intrinsics(); }
  double rate_hz() const noexcept override { return inner_.rate_hz(); }
  /// The wrapped camera's grab; a new frame also goes to the callback. A fault of the wrapped
  /// camera is latched as the tap's (with its message).
  hal::FrameResult grab(Frame& out) override {
    if (this->state() == hal::State::kFault) return hal::FrameResult::kFault;
    if (!this->active()) return hal::FrameResult::kInvalidState;
    const hal::FrameResult r = inner_.grab(out);
    if (r == hal::FrameResult::kNewFrame && on_frame_) on_frame_(out);
    if (r == hal::FrameResult::kFault) {
      const std::string& why = inner_.fault_message();
      (void)this->set_fault(why.empty() ? "camera fault" : why.c_str());
    }
    return r;
  }
  Base& inner() noexcept { return inner_; }

 private:
  hal::Result on_configure() override {
    return inner_.state() == hal::State::kUnconfigured ? inner_.configure() : hal::Result::kOk;
  }
  hal::Result on_activate() override {
    return inner_.state() == hal::State::kActive ? hal::Result::kOk : inner_.activate();
  }
  hal::Result on_deactivate() override {
    return inner_.state() == hal::State::kActive ? inner_.deactivate() : hal::Result::kOk;
  }
  hal::Result on_reset_fault() override {
    return inner_.state() == hal::State::kFault ? inner_.reset_fault() : hal::Result::kOk;
  }
  Base& inner_;
  OnFrame on_frame_;
};

using RgbdCameraTap = CameraTap<hal::RgbdCamera, hal::RgbdFrame>;
using RgbCameraTap = CameraTap<hal::RgbCamera, hal::RgbFrame>;

}  // namespace trackpick::record
