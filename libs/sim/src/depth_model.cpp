// The sim's Kinect: the one sensor model (hal/kinect_depth_model) with the camera's config.
#include "trackpick/sim/depth_model.hpp"

#include "trackpick/hal/kinect_depth_model.hpp"

namespace trackpick::sim {
namespace {
hal::KinectDepthModel model_of(const model::CameraConfig& cam) noexcept {
  hal::KinectDepthModel m;
  m.min_range_m = cam.min_range_m;
  m.max_range_m = cam.max_range_m;
  m.depth_noise = cam.depth_noise;
  m.noise_at_1m_m = cam.noise_at_1m_m;
  m.disparity_step_px = cam.disparity_step_px;
  m.baseline_m = cam.baseline_m;
  m.max_incidence_deg = cam.max_incidence_deg;
  return m;
}
}  // namespace

double kinect_sigma_m(const model::CameraConfig& cam, double z_m) noexcept {
  return hal::kinect_sigma_m(model_of(cam), z_m);
}

void apply_kinect_model(const model::CameraConfig& cam, const hal::Intrinsics& K,
                        const hal::DepthImage& raw, hal::DepthImage& out, std::uint64_t seed) {
  if (out.width != raw.width || out.height != raw.height) out.resize(raw.width, raw.height);
  hal::apply_kinect_depth_model(model_of(cam), K.fx, raw.width, raw.height, raw.data.data(),
                                out.data.data(), seed);
}

}  // namespace trackpick::sim
