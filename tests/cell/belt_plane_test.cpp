// The Kinect pose levelled from the empty belt (eye to hand, issue #8 extrinsic fault): a
// synthetic depth frame of the belt plane seen through a Kinect pose tilted by a known error is
// corrected back onto the belt's top surface; what the plane cannot see (a shift along the
// surface, a turn about the vertical) is left as it is; too few belt points refuse.
#include <gtest/gtest.h>

#include <cmath>

#include "trackpick/cell/tracking_cell.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Scene {
  tracking::BeltFrame belt;
  Pose T_true = Pose::Identity();  // Kinect in base, true
  hal::RgbdFrame f;
  Scene() {
    belt.origin = Eigen::Vector3d(0.0, 0.4, 0.30);
    belt.surface_z = 0.30;
    belt.half_width = 0.15;
    belt.s_start = -0.4;
    belt.s_exit = 0.4;
    // 0.9 m above the belt, looking down (camera z = -base z), slightly pitched
    T_true.linear() = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(8 * kDeg, Eigen::Vector3d::UnitX()))
                          .toRotationMatrix();
    T_true.translation() = Eigen::Vector3d(0.0, 0.45, 1.20);
    f.intrinsics = {525.0, 525.0, 319.5, 239.5, 640, 480};
    f.depth.resize(640, 480);
    // depth of the belt plane z = surface_z along each pixel's ray
    const Eigen::Vector3d c = T_true.translation();
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const Eigen::Vector3d ray =
            T_true.linear() * Eigen::Vector3d((u - 319.5) / 525.0, (v - 239.5) / 525.0, 1.0);
        const double z = (belt.surface_z - c.z()) / ray.z();  // ray's camera z is 1: depth = scale
        f.depth.data[static_cast<std::size_t>(v) * 640 + u] = z > 0 ? static_cast<float>(z) : 0.f;
      }
  }
};

TEST(BeltPlaneCorrection, LevelsATiltedKinectPoseOntoTheBeltSurface) {
  const Scene sc;
  // the pose the cell uses: 1 deg off about an axis across the optical axis and 4 mm along it
  // (in the Kinect's frame, as the fault injection applies it)
  Pose E = Pose::Identity();
  E.linear() = Eigen::AngleAxisd(1.0 * kDeg, Eigen::Vector3d(0.6, 0.8, 0.0)).toRotationMatrix();
  E.translation() = Eigen::Vector3d(0.0, 0.0, 0.004);
  const Pose T_used = sc.T_true * E;
  Pose C;
  double tilt = 0, dz = 0;
  ASSERT_TRUE(belt_plane_correction(sc.f, T_used, sc.belt, cv::Rect(0, 0, 640, 480), C, tilt, dz));
  EXPECT_NEAR(tilt, 1.0, 0.02);
  // every belt point back on the surface within 0.3 mm, and where the true pose puts it within
  // 2 mm: what is left is what the plane cannot see (the error's turn about the vertical, 1 deg x
  // sin 8 deg of the pitched Kinect, and the 4 mm shift's part along the surface)
  double worst_z = 0, worst_xy = 0;
  for (int v = 40; v < 440; v += 40)
    for (int u = 40; u < 600; u += 40) {
      const double z = sc.f.depth.at(u, v);
      const Eigen::Vector3d pc((u - 319.5) * z / 525.0, (v - 239.5) * z / 525.0, z);
      const Eigen::Vector3d p_true = sc.T_true * pc, p = C * (T_used * pc);
      if (std::abs(sc.belt.lateral_of(p_true)) > sc.belt.half_width) continue;
      worst_z = std::max(worst_z, std::abs(p.z() - sc.belt.surface_z));
      worst_xy = std::max(worst_xy, (p - p_true).head<2>().norm());
    }
  EXPECT_LT(worst_z, 3e-4);
  EXPECT_LT(worst_xy, 2e-3);
  // uncorrected, the tilt moves them ~16 mm
  const Eigen::Vector3d pc(0, 0, sc.f.depth.at(320, 240));
  EXPECT_GT(((T_used * pc) - (sc.T_true * pc)).head<2>().norm(), 0.012);
}

TEST(BeltPlaneCorrection, TooFewBeltPointsRefuse) {
  Scene sc;
  Pose C = Pose::Identity();
  double tilt = 0, dz = 0;
  EXPECT_FALSE(belt_plane_correction(sc.f, sc.T_true, sc.belt, cv::Rect(0, 0, 8, 8), C, tilt, dz));
  std::fill(sc.f.depth.data.begin(), sc.f.depth.data.end(), 0.f);
  EXPECT_FALSE(
      belt_plane_correction(sc.f, sc.T_true, sc.belt, cv::Rect(0, 0, 640, 480), C, tilt, dz));
  EXPECT_TRUE(C.isApprox(Pose::Identity()));
}

}  // namespace
}  // namespace trackpick::cell
