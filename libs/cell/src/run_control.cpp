#include "trackpick/cell/run_control.hpp"

#include <fmt/format.h>

namespace trackpick::cell {

std::string speed_refusal(double v_mps, double arm_mps) {
  if (!std::isfinite(v_mps) || v_mps < 0.0)
    return fmt::format("{} m/s is not a tool speed (0: the arm's own)", v_mps);
  if (arm_mps > 0.0 && v_mps > arm_mps)
    return fmt::format("{} m/s out of 0..{} m/s (0: the arm's own)", v_mps, arm_mps);
  return "";
}

}  // namespace trackpick::cell
