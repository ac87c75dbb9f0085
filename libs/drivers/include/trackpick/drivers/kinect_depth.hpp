#pragma once
/// @file Kinect v1 raw depth (11-bit disparity values, one uint16 per pixel, 2047 = no data) <->
/// depth along the optical axis [m], as pure functions (fuzzable, no allocation).
/// The relation is the widely used fit z = 1 / (a raw + b) with a = -0.0030711016,
/// b = 3.3309495161 (OpenKinect community calibration of the Kinect v1 depth camera).
#include <cstdint>
#include <span>

namespace trackpick::drivers::kinect {

inline constexpr int kWidth = 640;
inline constexpr int kHeight = 480;
inline constexpr std::uint16_t kNoDepth = 2047;
inline constexpr double kRawScale = -0.0030711016;
inline constexpr double kRawOffset = 3.3309495161;
/// Depths outside this range map to "no data" (the sensor's working range).
inline constexpr double kMinDepthM = 0.4;
inline constexpr double kMaxDepthM = 8.0;

/// Raw value -> depth [m]; 0 for kNoDepth or a value outside the working range.
float raw_to_metres(std::uint16_t raw) noexcept;
/// Depth [m] -> nearest raw value; kNoDepth for 0, non-finite or out-of-range depths.
std::uint16_t metres_to_raw(float depth_m) noexcept;
/// Depth step of one raw unit at `depth_m` [m] (the quantization).
double raw_step_m(double depth_m) noexcept;

enum class [[nodiscard]] DepthResult : std::uint8_t{
    kOk,
    kWrongSize,         ///< the buffers are not 640 x 480
    kValueAbove11Bits,  ///< a raw value above 2047: not an 11-bit depth frame
};
const char* describe(DepthResult r) noexcept;

/// Convert a raw frame. `out` is fully written when the result is kOk.
DepthResult convert_depth(std::span<const std::uint16_t> raw, std::span<float> out) noexcept;

}  // namespace trackpick::drivers::kinect
