#include "trackpick/hal/gripper.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::hal {

double gripper_force_newton(std::uint8_t force) noexcept {
  return kGripperMinForceN + (kGripperMaxForceN - kGripperMinForceN) * force / 255.0;
}

double gripper_speed_mps(std::uint8_t speed) noexcept {
  constexpr double kMin = 0.022;  // assumed, Robotiq 3F manual
  constexpr double kMax = 0.110;
  return kMin + (kMax - kMin) * speed / 255.0;
}

double gripper_opening_m(std::uint8_t position) noexcept {
  return kGripperMaxWidthM * (1.0 - position / 255.0);
}

std::uint8_t gripper_position_for_opening(double opening_m) noexcept {
  if (!std::isfinite(opening_m)) return 0;
  const double p =
      255.0 * (1.0 - std::clamp(opening_m, 0.0, kGripperMaxWidthM) / kGripperMaxWidthM);
  return static_cast<std::uint8_t>(std::lround(p));
}

}  // namespace trackpick::hal
