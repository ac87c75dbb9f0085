#pragma once
/// @file The belt speed from the conveyor encoder over a sliding time window, as the tracking
/// cells feed it to their part filters (one estimate per application cycle).
#include <cstdint>
#include <deque>
#include <utility>

namespace trackpick::cell {

/// The belt speed from encoder counts over a sliding window: the count difference between the
/// oldest and the newest sample over their time difference, dated at the middle of the two. The
/// oldest sample is dropped once the next one is a whole window old (two are always kept).
class EncoderSpeed {
 public:
  /// `window_s` [s]: the span the speed is taken over.
  explicit EncoderSpeed(double window_s) noexcept : window_s_(window_s) {}

  /// Add the encoder `counts` at time `t` [s] (non-decreasing). @return true, with the speed
  /// `v_mps` [m/s] at time `t_mid` [s], once the samples span at least half the window and the
  /// encoder scale `counts_per_metre` is known (> 0); false (outputs untouched) before.
  bool add(double t, std::int64_t counts, double counts_per_metre, double& t_mid, double& v_mps) {
    samples_.emplace_back(t, counts);
    while (samples_.size() > 2 && t - samples_[1].first >= window_s_) samples_.pop_front();
    if (!(counts_per_metre > 0 && t - samples_.front().first >= 0.5 * window_s_)) return false;
    const auto& [t0, c0] = samples_.front();
    const auto& [t1, c1] = samples_.back();
    v_mps = static_cast<double>(c1 - c0) / counts_per_metre / (t1 - t0);
    t_mid = 0.5 * (t1 + t0);
    return true;
  }

 private:
  double window_s_;
  std::deque<std::pair<double, std::int64_t>> samples_;  // (t, counts) over the window
};

}  // namespace trackpick::cell
