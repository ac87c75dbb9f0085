#include "trackpick/hal/camera_faults.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "trackpick/common/error.hpp"

namespace trackpick::hal {

namespace {

constexpr std::size_t kMaxSlots = 64;  // 2 s of 30 Hz frames in flight at most

void check(const CameraFaults& f, const CameraClock& now, const std::string& camera) {
  if (!(f.drop_fraction >= 0.0 && f.drop_fraction < 1.0))
    throw Error("camera faults of " + camera + ": drop fraction " +
                std::to_string(f.drop_fraction) + " outside [0, 1)");
  if (f.latency_ns < 0) throw Error("camera faults of " + camera + ": latency must be >= 0 ns");
  if (!now) throw Error("camera faults of " + camera + ": no clock");
  if (f.stop_from_ns >= 0 && !(f.stop_until_ns > f.stop_from_ns))
    throw Error("camera faults of " + camera + ": the stop window ends before it begins");
}

}  // namespace

namespace detail {

template <class Frame>
void FrameDelayLine<Frame>::reset(const CameraFaults& f, double rate_hz) {
  faults_ = f;
  rng_.seed(f.seed);
  const double rate = std::max(1.0, std::isfinite(rate_hz) ? rate_hz : 30.0);
  const auto in_flight =
      static_cast<std::size_t>(std::ceil(static_cast<double>(f.latency_ns) * 1e-9 * rate));
  slots_.resize(std::min(kMaxSlots, in_flight + 2));
  head_ = count_ = 0;
}

template <class Frame>
void FrameDelayLine<Frame>::push_scratch(CameraFaultCounters& c) {
  ++c.received;
  if (faults_.drop_fraction > 0.0 &&
      std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < faults_.drop_fraction) {
    ++c.dropped;
    return;
  }
  if (count_ == slots_.size()) {  // full: the oldest queued frame is lost
    head_ = (head_ + 1) % slots_.size();
    --count_;
    ++c.skipped;
  }
  // swap, not copy: the slot's old buffers become the next scratch (no allocation once sized)
  std::swap(slots_[(head_ + count_) % slots_.size()], scratch_);
  ++count_;
}

template <class Frame>
bool FrameDelayLine<Frame>::pop_due(TimeNs now_ns, Frame& out, CameraFaultCounters& c) {
  // frames are queued in capture order: the due ones are a prefix
  std::size_t due = 0;
  while (due < count_ &&
         now_ns - slots_[(head_ + due) % slots_.size()].stamp_ns >= faults_.latency_ns)
    ++due;
  if (due == 0) return false;
  c.skipped += due - 1;
  const std::size_t newest = (head_ + due - 1) % slots_.size();
  std::swap(out, slots_[newest]);
  head_ = (head_ + due) % slots_.size();
  count_ -= due;
  ++c.delivered;
  return true;
}

template class FrameDelayLine<RgbdFrame>;
template class FrameDelayLine<RgbFrame>;

}  // namespace detail

template <class Base, class Frame>
FaultyCamera<Base, Frame>::FaultyCamera(Base& inner, const CameraFaults& faults, CameraClock now)
    : Base(inner.name() + "+faults"), inner_(inner), faults_(faults), now_(std::move(now)) {
  check(faults_, now_, inner.name());
  line_.reset(faults_, inner_.rate_hz());
  // start in the wrapped device's state
  if (inner_.state() == State::kUnconfigured) return;
  (void)this->configure();
  if (inner_.state() == State::kActive) (void)this->activate();
}

template <class Base, class Frame>
Result FaultyCamera<Base, Frame>::on_configure() {
  return inner_.state() == State::kUnconfigured ? inner_.configure() : Result::kOk;
}

template <class Base, class Frame>
Result FaultyCamera<Base, Frame>::on_activate() {
  line_.clear();
  return inner_.state() == State::kActive ? Result::kOk : inner_.activate();
}

template <class Base, class Frame>
Result FaultyCamera<Base, Frame>::on_deactivate() {
  line_.clear();  // frames in flight are lost with the stream
  return inner_.state() == State::kActive ? inner_.deactivate() : Result::kOk;
}

template <class Base, class Frame>
Result FaultyCamera<Base, Frame>::on_reset_fault() {
  return inner_.state() == State::kFault ? inner_.reset_fault() : Result::kOk;
}

template <class Base, class Frame>
FrameResult FaultyCamera<Base, Frame>::grab(Frame& out) {
  if (this->state() == State::kFault) return FrameResult::kFault;
  if (!this->active()) return FrameResult::kInvalidState;
  // everything new from the wrapped camera (it hands out one frame per call, the newest)
  const TimeNs now = now_();
  const bool stopped = faults_.stopped(now);
  for (std::size_t i = 0; i < line_.capacity() + 1; ++i) {
    const FrameResult r = inner_.grab(line_.scratch());
    if (r == FrameResult::kNewFrame) {
      // taken while the stream was down (also one polled just after the window): lost
      if (stopped || faults_.stopped(line_.scratch().stamp_ns))
        ++counters_.stopped;
      else
        line_.push_scratch(counters_);
      continue;
    }
    if (r == FrameResult::kFault) {
      line_.clear();
      const std::string& why = inner_.fault_message();
      (void)this->set_fault(why.empty() ? "wrapped camera fault" : why.c_str());
      return FrameResult::kFault;
    }
    if (r == FrameResult::kInvalidState) return r;
    break;
  }
  if (stopped) {
    counters_.stopped += line_.size();  // the frames in flight are lost with the stream
    line_.clear();
    return FrameResult::kNoNewFrame;
  }
  return line_.pop_due(now, out, counters_) ? FrameResult::kNewFrame : FrameResult::kNoNewFrame;
}

template class FaultyCamera<RgbdCamera, RgbdFrame>;
template class FaultyCamera<RgbCamera, RgbFrame>;

}  // namespace trackpick::hal
