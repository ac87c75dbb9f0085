#include "trackpick/control/geometry.hpp"

#include <gtest/gtest.h>

#include <random>

#include "support/alloc_guard.hpp"
#include "support/seed.hpp"

namespace tc = trackpick::control;
using Eigen::Vector3d;

namespace {

// brute force: dense sampling of both segments
double sampled_segment_distance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                                const Vector3d& q1) {
  double best = 1e9;
  const int n = 400;
  for (int i = 0; i <= n; ++i) {
    const Vector3d p = p0 + (p1 - p0) * (double(i) / n);
    // distance from p to segment q is exact in closed form
    const Vector3d d = q1 - q0;
    const double t =
        d.squaredNorm() > 0 ? std::clamp((p - q0).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (q0 + t * d)).norm());
  }
  return best;
}

tc::Box rotated_box(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1), h(0.05, 0.5);
  tc::Box b;
  b.T_base_box =
      trackpick::make_pose(Vector3d(u(rng), u(rng), u(rng)), Vector3d(u(rng), u(rng), u(rng)) * 2);
  b.half = Vector3d(h(rng), h(rng), h(rng));
  return b;
}

}  // namespace

TEST(Geometry, SegmentSegmentKnownCases) {
  // parallel segments 1 m apart
  EXPECT_NEAR(tc::segment_segment_distance({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}), 1.0, 1e-12);
  // crossing at right angles, 0.5 apart in z
  EXPECT_NEAR(tc::segment_segment_distance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0.5}, {0, 1, 0.5}), 0.5,
              1e-12);
  // end-to-end
  EXPECT_NEAR(tc::segment_segment_distance({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}), 1.0, 1e-12);
  // points
  EXPECT_NEAR(tc::segment_segment_distance({0, 0, 0}, {0, 0, 0}, {0, 3, 4}, {0, 3, 4}), 5.0, 1e-12);
}

TEST(Geometry, SegmentSegmentMatchesBruteForce) {
  std::mt19937_64 rng(trackpick::test::test_seed(11));
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::uint64_t k = 0; k < trackpick::test::test_scale(300); ++k) {
    const Vector3d p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng));
    const Vector3d q0(u(rng), u(rng), u(rng)), q1(u(rng), u(rng), u(rng));
    const double exact = tc::segment_segment_distance(p0, p1, q0, q1);
    const double sampled = sampled_segment_distance(p0, p1, q0, q1);
    // sampling only overestimates, by at most half a sample step times the slope (<= 1)
    EXPECT_LE(exact, sampled + 1e-12);
    EXPECT_GE(exact, sampled - (p1 - p0).norm() / 400.0 - 1e-12);
  }
}

TEST(Geometry, PointAndSegmentToBox) {
  tc::Box b;
  b.half = Vector3d(1, 2, 3);
  EXPECT_EQ(tc::point_box_distance({0.5, 0.5, 0.5}, b), 0.0);
  EXPECT_NEAR(tc::point_box_distance({2, 0, 0}, b), 1.0, 1e-12);
  EXPECT_NEAR(tc::point_box_distance({2, 3, 3}, b), std::sqrt(2.0), 1e-12);
  // segment through the box
  EXPECT_NEAR(tc::segment_box_distance({-5, 0, 0}, {5, 0, 0}, b), 0.0, 1e-9);
  // segment passing above the top face at 0.5
  EXPECT_NEAR(tc::segment_box_distance({-5, 0, 3.5}, {5, 0, 3.5}, b), 0.5, 1e-9);
  // rotated box: 90 deg about z swaps x and y extents
  b.T_base_box = trackpick::make_pose(Vector3d::Zero(), Vector3d(0, 0, M_PI / 2));
  EXPECT_NEAR(tc::point_box_distance({3, 0, 0}, b), 1.0, 1e-12);
}

TEST(Geometry, SegmentBoxMatchesBruteForce) {
  std::mt19937_64 rng(trackpick::test::test_seed(12));
  std::uniform_real_distribution<double> u(-2, 2);
  for (std::uint64_t k = 0; k < trackpick::test::test_scale(300); ++k) {
    const tc::Box b = rotated_box(rng);
    const Vector3d a(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    double sampled = 1e9;
    for (int i = 0; i <= 2000; ++i)
      sampled = std::min(sampled, tc::point_box_distance(a + (c - a) * (i / 2000.0), b));
    const double exact = tc::segment_box_distance(a, c, b);
    EXPECT_LE(exact, sampled + 1e-9);
    EXPECT_GE(exact, sampled - (c - a).norm() / 2000.0 - 1e-9);
  }
}

TEST(Geometry, QueriesAllocateNothing) {
  tc::Box b;
  b.half = Vector3d(0.3, 0.3, 0.3);
  const tc::Capsule c1{{0, 0, 1}, {1, 0, 1}, 0.1}, c2{{0, 1, 0}, {0, 1, 1}, 0.05};
  double sum = 0;
  trackpick::test::AllocGuard guard;
  for (int i = 0; i < 10000; ++i) {
    sum += tc::capsule_capsule_clearance(c1, c2) + tc::capsule_box_clearance(c1, b);
  }
  if (trackpick::test::alloc_guard_available()) {
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_GT(sum, 0);
}
