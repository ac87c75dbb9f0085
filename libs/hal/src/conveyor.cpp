#include "trackpick/hal/conveyor.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::hal {

Result Conveyor::set_speed(double speed_mps) noexcept {
  if (!std::isfinite(speed_mps) || speed_mps < 0.0 || speed_mps > max_speed_mps())
    return Result::kInvalidValue;
  speed_request_mps_ = speed_mps;
  return Result::kOk;
}

void Conveyor::set_speed_faults(const BeltSpeedFaults& faults) {
  profile_ = BeltSpeedProfile(faults);
  profiled_ = faults.any();
  was_running_ = false;
}

double Conveyor::drive_speed_mps(TimeNs time_ns) noexcept {
  if (!run_request_) {
    was_running_ = false;
    return 0.0;
  }
  if (!was_running_) {
    was_running_ = true;
    started_ns_ = time_ns;
    profile_.restart();
  }
  if (!profiled_) return speed_request_mps_;
  factor_ = profile_.factor(1e-9 * static_cast<double>(time_ns - started_ns_));
  if (speed_request_mps_ > 0) {
    min_factor_ = std::min(min_factor_, factor_);
    max_factor_ = std::max(max_factor_, factor_);
  }
  return std::clamp(speed_request_mps_ * factor_, 0.0, max_speed_mps());
}

bool Conveyor::pop_edge(LightEdge& out) noexcept {
  if (count_ == 0) return false;
  out = edges_[static_cast<std::size_t>(head_)];
  head_ = (head_ + 1) % kEdgeCapacity;
  --count_;
  return true;
}

void Conveyor::push_edge(const LightEdge& e) noexcept {
  if (count_ == kEdgeCapacity) {
    head_ = (head_ + 1) % kEdgeCapacity;  // drop the oldest
    --count_;
    ++dropped_edges_;
  }
  edges_[static_cast<std::size_t>((head_ + count_) % kEdgeCapacity)] = e;
  ++count_;
}

}  // namespace trackpick::hal
