// Pixels become rays through the lens model: back_project with distortion coefficients puts
// every pixel on the ray hal::pixel_to_ray gives (which tests/hal checks against OpenCV), and
// with zero coefficients it is the pinhole back-projection, value for value.
#include <gtest/gtest.h>

#include <cmath>

#include "trackpick/hal/distortion.hpp"
#include "trackpick/perception/camera.hpp"

namespace trackpick::perception {
namespace {

DepthImage plane(int w, int h, float z) {
  DepthImage d;
  d.resize(w, h);
  for (float& v : d.z_m) v = z;
  return d;
}

TEST(DistortionRays, BackProjectFollowsTheLens) {
  Intrinsics K{300.0, 301.0, 79.5, 59.5, 160, 120};
  K.dist = {-0.25, 0.06, 0.001, -0.0007, -0.01};
  const DepthImage d = plane(160, 120, 0.8f);
  const auto pts = back_project(d, K, 1);
  ASSERT_EQ(pts.size(), 160u * 120u);
  double worst_px = 0.0, worst_shift = 0.0;
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      const Eigen::Vector3f& p =
          pts[static_cast<std::size_t>(v) * 160 + static_cast<std::size_t>(u)];
      ASSERT_FLOAT_EQ(p.z(), 0.8f);
      double pu = 0, pv = 0;  // re-project through the lens: back to the same pixel
      hal::ray_to_pixel(K, p.x() / p.z(), p.y() / p.z(), pu, pv);
      worst_px = std::max({worst_px, std::abs(pu - u), std::abs(pv - v)});
      worst_shift = std::max(worst_shift, std::abs(p.x() / p.z() - (u - K.cx) / K.fx) * K.fx);
    }
  EXPECT_LT(worst_px, 1e-4);    // float points: sub-micro-pixel
  EXPECT_GT(worst_shift, 1.0);  // and the lens moved the corner rays by pixels
}

TEST(DistortionRays, ZeroCoefficientsKeepThePinholeValues) {
  const Intrinsics K{300.0, 301.0, 79.5, 59.5, 160, 120};
  const DepthImage d = plane(160, 120, 1.25f);
  const auto pts = back_project(d, K, 3);
  const float ifx = static_cast<float>(1.0 / K.fx), ify = static_cast<float>(1.0 / K.fy);
  std::size_t i = 0;
  for (int v = 0; v < 120; v += 3)
    for (int u = 0; u < 160; u += 3, ++i) {
      ASSERT_LT(i, pts.size());
      EXPECT_EQ(pts[i].x(), (static_cast<float>(u) - static_cast<float>(K.cx)) * 1.25f * ifx);
      EXPECT_EQ(pts[i].y(), (static_cast<float>(v) - static_cast<float>(K.cy)) * 1.25f * ify);
    }
  EXPECT_EQ(i, pts.size());
}

TEST(DistortionRays, CameraFileKeepsTheCoefficients) {
  CameraFile c;
  c.intrinsics = Intrinsics{612.5, 609.25, 322.75, 236.5, 640, 480};
  c.intrinsics.dist = {-0.281, 0.0731, 0.00113, -0.00052, -0.0094};
  const std::string path = ::testing::TempDir() + "distortion_camera.yaml";
  save_camera_file(path, c);
  const CameraFile back = load_camera_file(path);
  EXPECT_EQ(back.intrinsics, c.intrinsics);
  c.intrinsics.dist = {};
  save_camera_file(path, c);  // no coefficients: no key, and zeros read back
  EXPECT_FALSE(load_camera_file(path).intrinsics.distorted());
}

}  // namespace
}  // namespace trackpick::perception
