// Lens distortion in hal::Intrinsics against OpenCV's reference implementation: our
// ray -> pixel equals cv::projectPoints, our pixel -> ray equals cv::undistortPoints, and the two
// invert each other; zero coefficients are exactly the pinhole formulas.
#include "trackpick/hal/distortion.hpp"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <vector>

namespace trackpick::hal {
namespace {

Intrinsics webcam_like() {
  Intrinsics K{612.5, 609.25, 322.75, 236.5, 640, 480};
  K.dist = {-0.281, 0.0731, 0.00113, -0.00052, -0.0094};  // a typical wide webcam lens
  return K;
}

cv::Mat camera_matrix(const Intrinsics& K) {
  return (cv::Mat_<double>(3, 3) << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
}

// Points across the field of view (normalized coordinates up to ~0.55, the image corners).
std::vector<cv::Point3d> rays() {
  std::vector<cv::Point3d> p;
  for (double x = -0.5; x <= 0.5001; x += 0.1)
    for (double y = -0.38; y <= 0.3801; y += 0.095) p.emplace_back(x, y, 1.0);
  return p;
}

TEST(Distortion, RayToPixelMatchesOpenCvProjectPoints) {
  const Intrinsics K = webcam_like();
  const std::vector<cv::Point3d> pts = rays();
  std::vector<cv::Point2d> px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(K),
                    std::vector<double>(K.dist.begin(), K.dist.end()), px);
  double worst_shift = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    double u = 0, v = 0;
    ray_to_pixel(K, pts[i].x, pts[i].y, u, v);
    EXPECT_NEAR(u, px[i].x, 1e-9) << i;
    EXPECT_NEAR(v, px[i].y, 1e-9) << i;
    worst_shift = std::max(worst_shift, std::abs(u - (K.fx * pts[i].x + K.cx)));
  }
  EXPECT_GT(worst_shift, 10.0);  // the lens really distorts: tens of pixels at the corners
}

TEST(Distortion, PixelToRayMatchesOpenCvUndistortPointsAndRoundTrips) {
  const Intrinsics K = webcam_like();
  std::vector<cv::Point2d> px;
  for (const cv::Point3d& p : rays()) {
    double u = 0, v = 0;
    ray_to_pixel(K, p.x, p.y, u, v);
    px.emplace_back(u, v);
  }
  std::vector<cv::Point2d> cv_rays;
  cv::undistortPoints(
      px, cv_rays, camera_matrix(K), std::vector<double>(K.dist.begin(), K.dist.end()),
      cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  const std::vector<cv::Point3d> truth = rays();
  for (std::size_t i = 0; i < px.size(); ++i) {
    double x = 0, y = 0;
    pixel_to_ray(K, px[i].x, px[i].y, x, y);
    EXPECT_NEAR(x, truth[i].x, 1e-10) << i;  // round trip
    EXPECT_NEAR(y, truth[i].y, 1e-10) << i;
    EXPECT_NEAR(x, cv_rays[i].x, 1e-9) << i;  // OpenCV agrees
    EXPECT_NEAR(y, cv_rays[i].y, 1e-9) << i;
  }
}

TEST(Distortion, ZeroCoefficientsAreExactlyThePinhole) {
  const Intrinsics K{525.0, 525.0, 319.5, 239.5, 640, 480};
  EXPECT_FALSE(K.distorted());
  for (double u : {0.0, 13.25, 319.5, 639.0})
    for (double v : {0.0, 101.75, 479.0}) {
      double x = 0, y = 0;
      pixel_to_ray(K, u, v, x, y);
      EXPECT_EQ(x, (u - K.cx) / K.fx);  // bit for bit
      EXPECT_EQ(y, (v - K.cy) / K.fy);
      double u2 = 0, v2 = 0;
      ray_to_pixel(K, x, y, u2, v2);
      EXPECT_EQ(u2, K.fx * x + K.cx);
      EXPECT_EQ(v2, K.fy * y + K.cy);
    }
  Intrinsics D = K;
  D.dist[3] = 1e-6;
  EXPECT_TRUE(D.distorted());
  EXPECT_FALSE(D == K);
}

}  // namespace
}  // namespace trackpick::hal
