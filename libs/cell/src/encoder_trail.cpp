#include "trackpick/cell/encoder_trail.hpp"

#include <algorithm>

namespace trackpick::cell {

EncoderTrail::EncoderTrail(std::size_t capacity) : ring_(std::max<std::size_t>(capacity, 2)) {}

void EncoderTrail::add(double t, std::int64_t counts) {
  if (size_ > 0) {
    const Sample& last = at(size_ - 1);
    if (t < last.t) return;
    if (t == last.t) {
      ring_[(head_ + ring_.size() - 1) % ring_.size()].counts = counts;
      return;
    }
  }
  ring_[head_] = {t, counts};
  head_ = (head_ + 1) % ring_.size();
  size_ = std::min(size_ + 1, ring_.size());
}

double EncoderTrail::counts_at(double t) const noexcept {
  if (size_ == 0) return 0.0;
  if (size_ == 1) return static_cast<double>(at(0).counts);
  auto rate = [](const Sample& a, const Sample& b) {
    return static_cast<double>(b.counts - a.counts) / (b.t - a.t);
  };
  if (t <= at(0).t) return static_cast<double>(at(0).counts) + rate(at(0), at(1)) * (t - at(0).t);
  const Sample& last = at(size_ - 1);
  if (t >= last.t)
    return static_cast<double>(last.counts) + rate(at(size_ - 2), last) * (t - last.t);
  // the first sample after t (times increase along the ring)
  std::size_t lo = 0, hi = size_ - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (at(mid).t <= t ? lo : hi) = mid;
  }
  const Sample &a = at(lo), &b = at(hi);
  return static_cast<double>(a.counts) + rate(a, b) * (t - a.t);
}

double EncoderTrail::travel_m(double t0, double t1, double counts_per_metre) const noexcept {
  if (!(counts_per_metre > 0) || size_ == 0) return 0.0;
  return (counts_at(t1) - counts_at(t0)) / counts_per_metre;
}

}  // namespace trackpick::cell
