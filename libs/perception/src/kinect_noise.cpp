#include "trackpick/perception/kinect_noise.hpp"

namespace trackpick::perception {

void apply_kinect_noise(DepthImage& depth, const Intrinsics& K, const KinectNoiseModel& model,
                        std::uint64_t seed) {
  const std::vector<float> clean = depth.z_m;
  hal::apply_kinect_depth_model(model, K.fx, depth.width, depth.height, clean.data(),
                                depth.z_m.data(), seed);
}

}  // namespace trackpick::perception
