#pragma once
/// @file The Kinect v1 depth sensor model on perception's depth images: the one model of the
/// sensor (hal/kinect_depth_model.hpp, Khoshelham & Elberink 2012), shared with the simulated cell.
#include <cstdint>

#include "trackpick/hal/kinect_depth_model.hpp"
#include "trackpick/perception/camera.hpp"

namespace trackpick::perception {

using KinectNoiseModel = hal::KinectDepthModel;

/// Apply the model in place for a camera with intrinsics `K` (deterministic for `seed`).
void apply_kinect_noise(DepthImage& depth, const Intrinsics& K, const KinectNoiseModel& model,
                        std::uint64_t seed);

}  // namespace trackpick::perception
