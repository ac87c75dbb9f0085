#include "trackpick/devcell/cell_clock.hpp"

#include <string>

namespace trackpick::devcell {

using hal::Result;

void CellClock::record(std::int64_t host_ns, std::int64_t robot_ns) noexcept {
  ring_[head_] = {host_ns, robot_ns};
  head_ = (head_ + 1) % kCapacity;
  if (count_ < kCapacity) ++count_;
}

std::int64_t CellClock::now_ns() const noexcept {
  return count_ == 0 ? 0 : ring_[(head_ + kCapacity - 1) % kCapacity].second;
}

std::int64_t CellClock::to_cell_ns(std::int64_t host_ns) const noexcept {
  if (count_ == 0) return 0;
  // binary search over the ring in age order (index 0 = oldest)
  const std::size_t oldest = (head_ + kCapacity - count_) % kCapacity;
  const auto at = [&](std::size_t k) -> const std::pair<std::int64_t, std::int64_t>& {
    return ring_[(oldest + k) % kCapacity];
  };
  if (host_ns < at(0).first) return at(0).second;
  std::size_t lo = 0, hi = count_;  // the answer is the last k with at(k).first <= host_ns
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (at(mid).first <= host_ns)
      lo = mid;
    else
      hi = mid;
  }
  return at(lo).second;
}

// ---- conveyor

CellTimeConveyor::CellTimeConveyor(hal::Conveyor& inner, const CellClock& clock)
    : hal::Conveyor(inner.name()), inner_(inner), clock_(clock) {
  status_ = inner_.status();
  hal::follow_state(*this, inner_);
}
Result CellTimeConveyor::on_configure() { return hal::pass_configure(inner_); }
Result CellTimeConveyor::on_activate() { return hal::pass_activate(inner_); }
Result CellTimeConveyor::on_deactivate() { return hal::pass_deactivate(inner_); }
Result CellTimeConveyor::on_reset_fault() { return hal::pass_reset_fault(inner_); }

Result CellTimeConveyor::write(hal::TimeNs time_ns, double period_s) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  const double v = drive_speed_mps(time_ns);
  if (v > 0.0) {
    (void)inner_.set_speed(v);
    inner_.start();
  } else {
    inner_.stop();
  }
  return inner_.write(time_ns, period_s);
}

Result CellTimeConveyor::read(hal::TimeNs time_ns, double period_s) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  const Result r = inner_.read(time_ns, period_s);
  hal::LightEdge e;
  while (inner_.pop_edge(e)) {
    e.stamp_ns = clock_.to_cell_ns(e.stamp_ns);
    push_edge(e);
  }
  if (r == Result::kFault) {
    const std::string& why = inner_.fault_message();
    return set_fault(why.empty() ? "conveyor fault" : why.c_str());
  }
  if (r != Result::kOk) return r;
  status_ = inner_.status();
  status_.stamp_ns = clock_.to_cell_ns(status_.stamp_ns);
  status_.running = run_request_;  // the cell's request and set-point
  status_.speed_setpoint_mps = run_request_ ? speed_request_mps_ : 0.0;
  return r;
}

}  // namespace trackpick::devcell
