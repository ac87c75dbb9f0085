#include "trackpick/control/cycle_stats.hpp"

#include <algorithm>

namespace trackpick::control {

CycleStats::CycleStats(std::size_t capacity)
    : compute_(std::max<std::size_t>(capacity, 1)), jitter_(compute_.size()) {}

void CycleStats::record(std::int64_t compute_ns, std::int64_t jitter_ns) noexcept {
  compute_[next_] = 1e-3f * static_cast<float>(compute_ns);
  jitter_[next_] = 1e-3f * static_cast<float>(jitter_ns);
  next_ = (next_ + 1 == compute_.size()) ? 0 : next_ + 1;
  ++cycles_;
  max_compute_ = std::max(max_compute_, compute_ns);
  max_jitter_ = std::max(max_jitter_, jitter_ns);
}

void CycleStats::record_overrun(std::uint64_t skipped_periods) noexcept {
  ++overruns_;
  skipped_ += skipped_periods;
}

void CycleStats::reset() noexcept {
  next_ = 0;
  cycles_ = overruns_ = skipped_ = 0;
  max_compute_ = max_jitter_ = 0;
}

Summary CycleStats::summary_of(const std::vector<float>& ring) const {
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(cycles_, ring.size()));
  std::vector<double> v(ring.begin(), ring.begin() + static_cast<std::ptrdiff_t>(n));
  return summarize(v);
}

Summary CycleStats::compute_us() const { return summary_of(compute_); }
Summary CycleStats::jitter_us() const { return summary_of(jitter_); }

}  // namespace trackpick::control
