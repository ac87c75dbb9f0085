#pragma once
/// @file Kinect v1 depth sensor model applied to an ideal depth image (K. Khoshelham,
/// S. O. Elberink, Sensors 12(2), 2012): the sensor measures disparity d = f b / z; Gaussian
/// disparity noise gives an axial sigma growing with z^2 (sigma_z = noise_at_1m * z^2), the
/// disparity is quantized (1/8 px steps), pixels outside [min, max] range or on grazing
/// surfaces / depth edges return 0 (invalid). The one model of the sensor: the simulated cell
/// (libs/sim) and the synthetic perception scenes (libs/perception) both apply it.
#include <cstdint>

namespace trackpick::hal {

/// Parameters (defaults: Kinect v1, see the sources cited per field).
struct KinectDepthModel {
  double min_range_m = 0.5;  ///< Kinect v1 valid range (sensor specification)
  double max_range_m = 4.0;
  bool depth_noise = true;
  double noise_at_1m_m = 0.0015;  ///< axial sigma at 1 m (Khoshelham & Elberink 2012)
  double disparity_step_px =
      0.125;                  ///< 1/8 px disparity quantization (Khoshelham & Elberink 2012 §2)
  double baseline_m = 0.075;  ///< IR projector-camera baseline (Khoshelham & Elberink 2012: 7.5 cm)
  double max_incidence_deg = 78.0;  ///< grazing surfaces beyond this return no depth (assumed)
};

/// Apply the model to `raw` (w x h metric depth along the optical axis, row-major, 0 = nothing)
/// into `out` (w x h, may not alias `raw`), for a camera of focal length `fx_px`. Deterministic
/// for a `seed`; no allocation once the first call has built the static quantile table and, per
/// thread, the disparity-to-depth table (rebuilt only when a call needs a larger one).
void apply_kinect_depth_model(const KinectDepthModel& model, double fx_px, int w, int h,
                              const float* raw, float* out, std::uint64_t seed);

/// Axial standard deviation of the model at depth z [m] (before quantization).
double kinect_sigma_m(const KinectDepthModel& model, double z_m) noexcept;

}  // namespace trackpick::hal
