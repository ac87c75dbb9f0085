// Cartesian adapter: straight lines, fixed-axis rotation, limits on the norms, final pose.
#include "trackpick/motion/cartesian_otg.hpp"

#include <gtest/gtest.h>

#include <random>

#include "support/alloc_guard.hpp"
#include "support/seed.hpp"

namespace trackpick::motion {
namespace {

TEST(CartesianOtg, StraightLineWithFixedAxisRotation) {
  std::mt19937_64 rng(trackpick::test::test_seed(53));
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  CartesianLimits lim;  // assumed limits for the test (0.25 m/s etc., see the header)
  for (int k = 0; k < 20; ++k) {
    CartesianOtg otg(0.001, lim);
    const Pose start = make_pose({U(rng), U(rng), U(rng)}, {U(rng), U(rng), U(rng)});
    const Eigen::Vector3d axis = Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized();
    const Pose target =
        make_pose(start.translation() + 0.3 * Eigen::Vector3d(U(rng), U(rng), U(rng)),
                  rotation_vector(rotation_from_vector(0.8 * U(rng) * axis) * start.linear()));
    otg.reset(start);
    otg.set_target(target);
    const Eigen::Vector3d d = target.translation() - start.translation();
    Result r = Result::Working;
    double max_dev = 0.0, max_v = 0.0, max_w = 0.0, max_axis_dev = 0.0;
    int cycles = 0;
    std::size_t allocs = 0;
    while (r == Result::Working) {
      trackpick::test::AllocGuard g;
      r = otg.update();
      allocs += g.count();
      ASSERT_FALSE(is_error(r)) << to_string(r);
      const Eigen::Vector3d e = otg.pose().translation() - start.translation();
      const double lam = d.norm() > 0 ? e.dot(d) / d.squaredNorm() : 0.0;
      max_dev = std::max(max_dev, (e - lam * d).norm());
      max_v = std::max(max_v, otg.twist().head<3>().norm());
      max_w = std::max(max_w, otg.twist().tail<3>().norm());
      // the relative rotation stays about the start-to-target axis
      const Eigen::Vector3d rr = rotation_vector(otg.pose().linear() * start.linear().transpose());
      const Eigen::Vector3d rt = rotation_vector(target.linear() * start.linear().transpose());
      if (rt.norm() > 1e-9 && rr.norm() > 1e-9)
        max_axis_dev = std::max(max_axis_dev, (rr - rr.dot(rt) / rt.squaredNorm() * rt).norm());
      ASSERT_LT(++cycles, 100000);
    }
    EXPECT_EQ(r, Result::Finished);
    EXPECT_LE(max_dev, 1e-9);
    EXPECT_LE(max_axis_dev, 1e-9);
    EXPECT_LE(max_v, lim.max_linear_velocity * (1 + 1e-9));
    EXPECT_LE(max_w, lim.max_angular_velocity * (1 + 1e-9));
    EXPECT_LE((otg.pose().translation() - target.translation()).norm(), 1e-8);
    EXPECT_LE(rotation_vector(otg.pose().linear() * target.linear().transpose()).norm(), 1e-8);
    if (trackpick::test::alloc_guard_available()) {
      EXPECT_EQ(allocs, 0u);
    }
  }
}

TEST(CartesianOtg, TargetChangeMidMotionStaysSmooth) {
  CartesianOtg otg(0.001, CartesianLimits{});
  otg.reset(Pose::Identity());
  otg.set_target(make_pose({0.2, 0.0, 0.0}, {0.0, 0.0, 0.3}));
  Vector6d prev_acc = Vector6d::Zero();
  Result r = Result::Working;
  for (int c = 0; c < 20000 && (c <= 400 || r == Result::Working); ++c) {
    if (c == 400) otg.set_target(make_pose({0.1, 0.15, 0.05}, {0.2, 0.0, 0.0}));
    r = otg.update();
    ASSERT_FALSE(is_error(r));
    // jerk-limited: acceleration changes at most jmax * dt per cycle (per axis, scaled limits)
    EXPECT_LE((otg.acceleration() - prev_acc).cwiseAbs().maxCoeff(), 40.0 * 0.001 * (1 + 1e-9));
    prev_acc = otg.acceleration();
  }
  EXPECT_EQ(r, Result::Finished);
  EXPECT_LE((otg.pose().translation() - Eigen::Vector3d(0.1, 0.15, 0.05)).norm(), 1e-8);
}

}  // namespace
}  // namespace trackpick::motion
