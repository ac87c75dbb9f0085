#pragma once
/// @file Fault injection for fake and simulated backends (after ros2_control mock_components):
/// dropped frames/samples, delivery latency, and a fault raised at a given time. Seeded.
#include <cstdint>
#include <random>

#include "trackpick/hal/device.hpp"

namespace trackpick::hal {

/// What to inject. All off by default.
struct FaultPlan {
  double drop_probability = 0.0;  ///< probability a frame/sample is lost, [0, 1]
  TimeNs latency_ns = 0;          ///< delivery delay after capture [ns]
  TimeNs fault_at_ns = -1;        ///< raise a device fault at this time (-1 = never)
  std::uint64_t seed = 1;         ///< seed of the drop decisions
};

/// Decides, deterministically for a seed, which samples are dropped and when faults fire.
class FaultInjector {
 public:
  FaultInjector() = default;
  explicit FaultInjector(const FaultPlan& plan) { set_plan(plan); }
  void set_plan(const FaultPlan& plan) {
    plan_ = plan;
    rng_.seed(plan.seed);
  }
  const FaultPlan& plan() const noexcept { return plan_; }
  /// True when the next sample is to be dropped (advances the random stream). RT safe.
  bool drop() noexcept {
    if (plan_.drop_probability <= 0.0) return false;
    return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < plan_.drop_probability;
  }
  /// True once time_ns has reached the planned fault time. RT safe.
  bool fault_due(TimeNs time_ns) const noexcept {
    return plan_.fault_at_ns >= 0 && time_ns >= plan_.fault_at_ns;
  }
  /// True when a sample captured at capture_ns may be delivered at now_ns.
  bool deliverable(TimeNs capture_ns, TimeNs now_ns) const noexcept {
    return now_ns - capture_ns >= plan_.latency_ns;
  }

 private:
  FaultPlan plan_;
  std::mt19937_64 rng_{1};
};

}  // namespace trackpick::hal
