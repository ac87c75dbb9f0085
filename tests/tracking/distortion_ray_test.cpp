// The webcam's pixel -> belt-plane intersection goes through the lens model: a belt point seen
// through a distorting lens is found again exactly; ignoring the lens misses it.
#include <gtest/gtest.h>

#include "trackpick/hal/distortion.hpp"
#include "trackpick/tracking/webcam_tracker.hpp"

namespace trackpick::tracking {
namespace {

TEST(DistortionRay, RayMatchesTheHalLensModel) {
  CameraIntrinsics K;
  K.fx = 610, K.fy = 612, K.cx = 321, K.cy = 238, K.width = 640, K.height = 480;
  K.dist = {-0.29, 0.08, 0.0012, -0.0004, -0.012};
  const hal::Intrinsics H{K.fx, K.fy, K.cx, K.cy, K.width, K.height, K.dist};
  for (double u : {5.0, 200.5, 321.0, 633.0})
    for (double v : {3.0, 238.0, 470.25}) {
      double x = 0, y = 0;
      hal::pixel_to_ray(H, u, v, x, y);
      const Eigen::Vector3d r = K.ray(u, v);
      EXPECT_EQ(r.x(), x);
      EXPECT_EQ(r.y(), y);
      EXPECT_EQ(r.z(), 1.0);
    }
}

TEST(DistortionRay, BeltPointThroughTheLensIsFoundAgain) {
  CameraIntrinsics K;
  K.fx = 610, K.fy = 612, K.cx = 321, K.cy = 238, K.width = 640, K.height = 480;
  K.dist = {-0.29, 0.08, 0.0012, -0.0004, -0.012};
  const hal::Intrinsics H{K.fx, K.fy, K.cx, K.cy, K.width, K.height, K.dist};
  // camera 0.4 m above the belt plane z = 0, looking straight down (camera z = -base z)
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(0.1, -0.05, 0.4);
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d belt_point(0.22, 0.06, 0.0);  // off-centre: strong distortion
  const Eigen::Vector3d pc = T.inverse() * belt_point;
  double u = 0, v = 0;
  hal::ray_to_pixel(H, pc.x() / pc.z(), pc.y() / pc.z(), u, v);
  Eigen::Vector3d hit;
  ASSERT_TRUE(intersect_plane(K, T, u, v, 0.0, hit));
  EXPECT_LT((hit - belt_point).norm(), 1e-9);
  CameraIntrinsics pinhole = K;
  pinhole.dist = {};
  ASSERT_TRUE(intersect_plane(pinhole, T, u, v, 0.0, hit));
  EXPECT_GT((hit - belt_point).norm(), 0.005);  // the lens is worth millimetres here
}

}  // namespace
}  // namespace trackpick::tracking
