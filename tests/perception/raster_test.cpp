#include <gtest/gtest.h>

#include <cmath>

#include "trackpick/perception/depth_renderer.hpp"
#include "trackpick/perception/kinect_noise.hpp"

using namespace trackpick;
using namespace trackpick::perception;

namespace {
// distance of a point to the surface of an axis-aligned box centred at the origin
double box_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& half) {
  const Eigen::Vector3d q = p.cwiseAbs() - half;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return std::abs(outside + inside);
}
}  // namespace

TEST(Raster, PlaneDepthIsExact) {
  const TriangleMesh plane =
      transformed(make_box(2.0, 2.0, 0.02), Pose(Eigen::Translation3d(0, 0, -0.01)));
  RasterDepthRenderer r;
  DepthImage d;
  const Intrinsics K = kKinectV1Intrinsics;
  const Pose T_world_camera = look_at({0, 0, 1.2}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  r.render({{&plane, Pose::Identity()}}, K, T_world_camera, d);
  int valid = 0;
  for (float z : d.z_m) {
    if (z > 0) {
      ++valid;
      EXPECT_NEAR(z, 1.2f, 1e-5f);
    }
  }
  EXPECT_EQ(valid, K.width * K.height);
}

TEST(Raster, BackProjectedViewMatchesTheMesh) {
  const TriangleMesh box = make_box(0.08, 0.05, 0.03);
  const Pose T_world_box = Pose(Eigen::Translation3d(0.02, -0.01, 0.015)) *
                           Pose(Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized()));
  const Pose T_world_camera = look_at({0.3, -0.4, 0.8}, {0, 0, 0}, Eigen::Vector3d::UnitZ());
  RasterDepthRenderer r;
  DepthImage d;
  const Intrinsics K = kKinectV1Intrinsics;
  std::vector<std::uint16_t> ids;
  r.render({{&box, T_world_box}}, K, T_world_camera, d, &ids);
  const auto pts = back_project(d, K);
  ASSERT_GT(pts.size(), 1500u);
  const Pose T_box_camera = T_world_box.inverse() * T_world_camera;
  const Eigen::Vector3d half(0.04, 0.025, 0.015);
  double worst = 0;
  for (const auto& p : pts)
    worst = std::max(worst, box_distance(T_box_camera * p.cast<double>(), half));
  EXPECT_LT(worst, 2e-5);  // exact up to float rounding
  std::size_t hit = 0;
  for (auto id : ids) hit += id == 1;
  EXPECT_EQ(hit, pts.size());

  // with the Kinect noise model the error is of the noise's size: σ_z(0.9 m) ≈ 1.2 mm +
  // quantization
  DepthImage noisy = d;
  apply_kinect_noise(noisy, K, KinectNoiseModel{}, 42);
  const auto np = back_project(noisy, K);
  ASSERT_GT(np.size(), pts.size() / 2);
  std::vector<double> err;
  for (const auto& p : np) err.push_back(box_distance(T_box_camera * p.cast<double>(), half));
  std::sort(err.begin(), err.end());
  const double med = err[err.size() / 2];
  EXPECT_GT(med, 2e-4);  // really noisy
  EXPECT_LT(med, 2.5e-3);
  EXPECT_LT(err[err.size() * 95 / 100], 6e-3);
}

TEST(Raster, NearerSurfaceWins) {
  const TriangleMesh a = make_box(0.1, 0.1, 0.1);
  RasterDepthRenderer r;
  DepthImage d;
  const Intrinsics K = kKinectV1Intrinsics;
  const Pose T_world_camera = look_at({0, 0, 1.0}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  std::vector<std::uint16_t> ids;
  r.render({{&a, Pose(Eigen::Translation3d(0, 0, 0))}, {&a, Pose(Eigen::Translation3d(0, 0, 0.3))}},
           K, T_world_camera, d, &ids);
  EXPECT_NEAR(d.at(320, 240), 1.0f - 0.35f, 1e-5f);
  EXPECT_EQ(ids[240 * 640 + 320], 2);
}
