// The plane fit the recognizer and the tracking cell's Kinect levelling share: a tilted plane
// with depth-like noise and clutter above it is found within 0.1 deg and 0.5 mm; a plane steeper
// than allowed, too few inliers and an empty cloud are not found.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "trackpick/perception/plane_fit.hpp"

namespace trackpick::perception {
namespace {

constexpr double kDeg = M_PI / 180.0;

// points of the plane through (0, 0, z0) with normal n over a 0.6 m square, Gaussian noise along
// the normal, and `clutter` points up to 10 cm above it
std::vector<Eigen::Vector3d> plane_points(const Eigen::Vector3d& n, double z0, double sigma,
                                          int clutter, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3), up(0.01, 0.1);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 6000; ++i) {
    const double x = u(rng), y = u(rng);
    const double z = z0 - (n.x() * x + n.y() * y) / n.z();
    pts.emplace_back(Eigen::Vector3d(x, y, z) + noise(rng) * n);
  }
  for (int i = 0; i < clutter; ++i) {
    const double x = u(rng), y = u(rng);
    pts.emplace_back(Eigen::Vector3d(x, y, z0 - (n.x() * x + n.y() * y) / n.z()) + up(rng) * n);
  }
  return pts;
}

TEST(PlaneFit, FindsATiltedNoisyPlaneUnderClutter) {
  const Eigen::Vector3d n =
      (Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d(0.6, 0.8, 0)) * Eigen::Vector3d::UnitZ())
          .normalized();
  PlaneFitParams p;
  p.threshold_m = 0.004;
  const PlaneFit f = fit_plane(plane_points(n, 0.3, 0.0015, 2000, 1), p);
  ASSERT_TRUE(f.found);
  EXPECT_LT(std::acos(std::min(1.0, f.normal.dot(n))), 0.1 * kDeg);
  EXPECT_NEAR(f.normal.norm(), 1.0, 1e-12);
  EXPECT_NEAR(-f.d / f.normal.z(), 0.3, 5e-4);  // the height over the origin
  EXPECT_GT(f.inliers, 5000);                   // the plane's points (2.7 sigma), not the clutter
  EXPECT_LT(f.inliers, 6300);
}

TEST(PlaneFit, AnExpectedNormalAwayFromThePlaneOrTooFewPointsFindNothing) {
  const Eigen::Vector3d n =
      (Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitZ())
          .normalized();
  PlaneFitParams p;
  p.max_angle_rad = 10 * kDeg;
  const PlaneFit steep = fit_plane(plane_points(n, 0.0, 0.001, 0, 2), p);
  EXPECT_FALSE(steep.found);
  EXPECT_TRUE(steep.normal.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(fit_plane({}, p).found);
  // scattered points: no plane holds a fifth of them
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<Eigen::Vector3d> scatter;
  for (int i = 0; i < 3000; ++i) scatter.emplace_back(u(rng), u(rng), u(rng));
  EXPECT_FALSE(fit_plane(scatter, p).found);
}

}  // namespace
}  // namespace trackpick::perception
