#include "trackpick/drivers/kinect_depth.hpp"

#include <cmath>

namespace trackpick::drivers::kinect {

float raw_to_metres(std::uint16_t raw) noexcept {
  if (raw >= kNoDepth) return 0.f;
  const double inv = kRawScale * raw + kRawOffset;
  if (inv <= 0.0) return 0.f;
  const double z = 1.0 / inv;
  return (z >= kMinDepthM && z <= kMaxDepthM) ? static_cast<float>(z) : 0.f;
}

std::uint16_t metres_to_raw(float depth_m) noexcept {
  if (!std::isfinite(depth_m) || depth_m < kMinDepthM || depth_m > kMaxDepthM) return kNoDepth;
  const double raw = std::round((1.0 / depth_m - kRawOffset) / kRawScale);
  if (raw < 0.0 || raw >= kNoDepth) return kNoDepth;
  return static_cast<std::uint16_t>(raw);
}

double raw_step_m(double depth_m) noexcept { return -kRawScale * depth_m * depth_m; }

const char* describe(DepthResult r) noexcept {
  switch (r) {
    case DepthResult::kOk:
      return "ok";
    case DepthResult::kWrongSize:
      return "kinect: malformed depth frame (not 640 x 480)";
    case DepthResult::kValueAbove11Bits:
      return "kinect: malformed depth frame (values above 11 bits)";
  }
  return "kinect: malformed depth frame";
}

DepthResult convert_depth(std::span<const std::uint16_t> raw, std::span<float> out) noexcept {
  constexpr std::size_t n = static_cast<std::size_t>(kWidth) * kHeight;
  if (raw.size() != n || out.size() != n) return DepthResult::kWrongSize;
  for (std::size_t i = 0; i < n; ++i)
    if (raw[i] > kNoDepth) return DepthResult::kValueAbove11Bits;
  for (std::size_t i = 0; i < n; ++i) out[i] = raw_to_metres(raw[i]);
  return DepthResult::kOk;
}

}  // namespace trackpick::drivers::kinect
