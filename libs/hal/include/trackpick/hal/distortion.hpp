#pragma once
/// @file Pixels <-> normalized ray coordinates with OpenCV's five-coefficient lens distortion
/// (Intrinsics::dist). With all coefficients zero these are exactly the pinhole formulas.
/// Real-time safe: no allocation, no exceptions.
#include <array>

#include "trackpick/hal/camera.hpp"

namespace trackpick::hal {

/// Distort normalized coordinates (x, y) = (X/Z, Y/Z): returns (x_d, y_d).
void distort_normalized(const std::array<double, 5>& dist, double x, double y, double& x_d,
                        double& y_d) noexcept;
/// Invert distort_normalized by fixed-point iteration (as OpenCV's undistortPoints, iterated to
/// convergence: |residual| < 1e-14 or 50 steps). Identity for zero coefficients.
void undistort_normalized(const std::array<double, 5>& dist, double x_d, double y_d, double& x,
                          double& y) noexcept;

/// Pixel (u, v) -> ray (x, y, 1) in the optical frame: x = X/Z, y = Y/Z, distortion undone.
void pixel_to_ray(const Intrinsics& K, double u, double v, double& x, double& y) noexcept;
/// Ray (x, y, 1) -> pixel, distortion applied (what cv::projectPoints computes).
void ray_to_pixel(const Intrinsics& K, double x, double y, double& u, double& v) noexcept;

}  // namespace trackpick::hal
