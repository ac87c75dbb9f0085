#pragma once
/// @file Kinect v1 depth sensor model applied to an ideal rendered depth image (K. Khoshelham,
/// S. O. Elberink, Sensors 12(2), 2012): the sensor measures disparity d = f b / z; Gaussian
/// disparity noise gives an axial sigma growing with z^2 (sigma_z = noise_at_1m * z^2), the
/// disparity is quantized (1/8 px steps), pixels outside [min, max] range or on grazing
/// surfaces / depth edges return 0 (invalid).
#include <cstdint>

#include "trackpick/hal/camera.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::sim {

/// Apply the model to `raw` (metric depth along the optical axis, 0 = nothing) into `out`
/// (same size; resized if needed). Deterministic for a `seed`. No allocation once `out` is sized.
void apply_kinect_model(const model::CameraConfig& cam, const hal::Intrinsics& K,
                        const hal::DepthImage& raw, hal::DepthImage& out, std::uint64_t seed);

/// Axial standard deviation of the model at depth z [m] (before quantization).
double kinect_sigma_m(const model::CameraConfig& cam, double z_m) noexcept;

}  // namespace trackpick::sim
