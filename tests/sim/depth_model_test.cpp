#include "trackpick/sim/depth_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace trackpick::sim {
namespace {

struct Fixture {
  model::CameraConfig cam;
  hal::Intrinsics K;
  Fixture() {
    cam.depth = true;
    K.width = 640;
    K.height = 480;
    K.fx = K.fy = 240.0 / std::tan(21.5 * M_PI / 180.0);
    K.cx = 319.5;
    K.cy = 239.5;
  }
  hal::DepthImage plane(double z) const {
    hal::DepthImage d;
    d.resize(K.width, K.height);
    std::fill(d.data.begin(), d.data.end(), static_cast<float>(z));
    return d;
  }
};

TEST(KinectModel, AxialNoiseGrowsWithTheSquareOfDepth) {
  Fixture f;
  f.cam.disparity_step_px = 0.0;  // noise alone
  for (double z : {0.8, 1.0, 2.0}) {
    hal::DepthImage out;
    apply_kinect_model(f.cam, f.K, f.plane(z), out, 7);
    double s = 0, s2 = 0;
    for (float v : out.data) {
      s += v - z;
      s2 += (v - z) * (v - z);
    }
    const double n = static_cast<double>(out.data.size());
    const double sigma = std::sqrt(s2 / n - (s / n) * (s / n));
    EXPECT_NEAR(sigma, 0.0015 * z * z, 0.05 * 0.0015 * z * z) << "z = " << z;
    EXPECT_NEAR(s / n, 0.0, 2e-4);
  }
}

TEST(KinectModel, DisparityIsQuantized) {
  Fixture f;
  f.cam.depth_noise = false;
  hal::DepthImage out;
  apply_kinect_model(f.cam, f.K, f.plane(1.2345), out, 1);
  const double fb = f.K.fx * f.cam.baseline_m;
  const double d = fb / out.data[1000];
  EXPECT_NEAR(d / 0.125, std::round(d / 0.125), 1e-3);  // an integer number of 1/8 px steps
  EXPECT_NEAR(out.data[1000], 1.2345, 0.5 * 1.2345 * 1.2345 / fb * 0.125 + 1e-6);
  // with noise the values still take only the quantized levels
  f.cam.depth_noise = true;
  apply_kinect_model(f.cam, f.K, f.plane(1.0), out, 2);
  std::set<float> levels(out.data.begin(), out.data.end());
  EXPECT_LT(levels.size(), 20u);
}

TEST(KinectModel, OutOfRangeGrazingAndEdgesAreInvalid) {
  Fixture f;
  hal::DepthImage out;
  apply_kinect_model(f.cam, f.K, f.plane(4.5), out, 3);
  for (float v : out.data) ASSERT_EQ(v, 0.f);
  apply_kinect_model(f.cam, f.K, f.plane(0.3), out, 3);
  for (float v : out.data) ASSERT_EQ(v, 0.f);
  // a plane tilted 85 deg from the view direction: depth changes ~z tan(85)/f per pixel
  hal::DepthImage tilted = f.plane(1.0);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      tilted.data[static_cast<std::size_t>(v) * 640 + u] =
          static_cast<float>(1.0 + u * std::tan(85 * M_PI / 180) / f.K.fx);
  apply_kinect_model(f.cam, f.K, tilted, out, 3);
  EXPECT_EQ(out.at(5, 100), 0.f);  // z = 1.09 m: incidence ~84 deg
  // a step edge: the pixels at the jump drop out, the flat parts stay
  hal::DepthImage step = f.plane(1.0);
  for (int v = 0; v < 480; ++v)
    for (int u = 320; u < 640; ++u) step.data[static_cast<std::size_t>(v) * 640 + u] = 1.5f;
  apply_kinect_model(f.cam, f.K, step, out, 3);
  EXPECT_EQ(out.at(319, 200), 0.f);
  EXPECT_EQ(out.at(320, 200), 0.f);
  EXPECT_GT(out.at(300, 200), 0.9f);
  EXPECT_GT(out.at(340, 200), 1.4f);
}

TEST(KinectModel, DeterministicForASeed) {
  Fixture f;
  hal::DepthImage a, b, c;
  apply_kinect_model(f.cam, f.K, f.plane(1.1), a, 99);
  apply_kinect_model(f.cam, f.K, f.plane(1.1), b, 99);
  apply_kinect_model(f.cam, f.K, f.plane(1.1), c, 100);
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);
}

}  // namespace
}  // namespace trackpick::sim
