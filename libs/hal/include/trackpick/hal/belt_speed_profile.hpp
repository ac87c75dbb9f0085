#pragma once
/// @file A seeded belt-speed disturbance: the factor by which the belt's real speed departs from
/// its set-point while it runs (a drive that does not hold its speed under a changing load). It
/// starts at 1 when the belt starts, holds, then steps or ramps to a new factor within
/// [1 - change, 1 + change], holds again, and so on; each change is at least 40 % of `change`
/// away from the factor before it. Deterministic for a seed. factor() is real-time safe.
#include <cstdint>
#include <random>

namespace trackpick::hal {

/// What to inject.
struct BeltSpeedFaults {
  double change = 0.0;        ///< largest relative departure from the set-point, [0, 1)
  std::uint64_t seed = 1;     ///< seed of the profile
  double first_hold_s = 0.4;  ///< the set-point is held at most this long after a start [s]
  double min_hold_s = 0.3;    ///< each new factor is held between min_hold_s and max_hold_s [s]
  double max_hold_s = 1.0;
  double max_ramp_s = 0.8;  ///< a ramp lasts up to this long; half the changes are steps [s]
  bool any() const noexcept { return change > 0.0; }
};

/// The profile, queried with non-decreasing times since the belt (re)started.
class BeltSpeedProfile {
 public:
  BeltSpeedProfile() = default;
  /// @throws Error when a value is out of range (change outside [0, 1), holds or ramp <= 0, or
  /// min_hold_s > max_hold_s).
  explicit BeltSpeedProfile(const BeltSpeedFaults& faults);
  /// The belt starts (again): factor 1, a new hold. The random stream goes on (the next track
  /// sees other changes). RT safe.
  void restart() noexcept;
  /// Factor at `t_s` seconds since the last restart (t_s not below the previous call's). RT safe.
  double factor(double t_s) noexcept;
  const BeltSpeedFaults& faults() const noexcept { return faults_; }

 private:
  void next_segment() noexcept;
  BeltSpeedFaults faults_;
  std::mt19937_64 rng_{1};
  double t0_ = 0, f0_ = 1;     // ramp start
  double t1_ = 0, f1_ = 1;     // ramp end (t1_ == t0_: a step)
  double hold_until_ = 1e300;  // next change
};

}  // namespace trackpick::hal
