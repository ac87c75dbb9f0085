#include "trackpick/hal/belt_speed_profile.hpp"

#include <cmath>
#include <string>

#include "trackpick/common/error.hpp"

namespace trackpick::hal {

BeltSpeedProfile::BeltSpeedProfile(const BeltSpeedFaults& f) : faults_(f) {
  if (!(f.change >= 0.0 && f.change < 1.0))
    throw Error("belt speed faults: change " + std::to_string(f.change) + " outside [0, 1)");
  if (!(f.first_hold_s > 0) || !(f.min_hold_s > 0) || !(f.max_hold_s >= f.min_hold_s) ||
      !(f.max_ramp_s > 0))
    throw Error("belt speed faults: holds and ramps must be > 0 s and min_hold_s <= max_hold_s");
  rng_.seed(f.seed);
  restart();
}

void BeltSpeedProfile::restart() noexcept {
  t0_ = t1_ = 0;
  f0_ = f1_ = 1.0;
  hold_until_ = faults_.change > 0
                    ? std::uniform_real_distribution<double>(0.25, 1.0)(rng_) * faults_.first_hold_s
                    : 1e300;
}

void BeltSpeedProfile::next_segment() noexcept {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double x = faults_.change;
  const double from = f1_;
  // a new factor in [1 - x, 1 + x], at least 0.4 x away from the current one (it really changes)
  double to = from;
  for (int i = 0; i < 32 && std::abs(to - from) < 0.4 * x; ++i)
    to = 1.0 + x * (2.0 * u01(rng_) - 1.0);
  if (std::abs(to - from) < 0.4 * x) to = from > 1.0 ? 1.0 - x : 1.0 + x;
  const bool step = u01(rng_) < 0.5;
  const double ramp = step ? 0.0 : (0.25 + 0.75 * u01(rng_)) * faults_.max_ramp_s;
  t0_ = hold_until_;
  f0_ = from;
  t1_ = t0_ + ramp;
  f1_ = to;
  hold_until_ = t1_ + faults_.min_hold_s + (faults_.max_hold_s - faults_.min_hold_s) * u01(rng_);
}

double BeltSpeedProfile::factor(double t_s) noexcept {
  if (!(faults_.change > 0)) return 1.0;
  while (t_s >= hold_until_) next_segment();
  if (t_s >= t1_ || t1_ <= t0_) return t_s >= t0_ ? f1_ : f0_;
  if (t_s <= t0_) return f0_;
  return f0_ + (f1_ - f0_) * (t_s - t0_) / (t1_ - t0_);
}

}  // namespace trackpick::hal
