// Real simulated grasps for the grasp-verifier images: the held skew is what the fingers leave,
// measured, with the commanded sign; empty grasps hold nothing; shots are deterministic.
#include "trackpick/sim/grasp_scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

GraspShot held(const char* type, double skew_deg, std::uint64_t seed) {
  GraspShot s;
  s.part_type = type;
  s.kind = GraspShot::Kind::kHeld;
  s.yaw_misalignment_rad = skew_deg * kDeg;
  s.force = 0.6;
  s.seed = seed;
  return s;
}

TEST(GraspScene, ClosingAtAYawMisalignmentHoldsTheHexbarSkewedWithItsSignAndStraightOtherwise) {
  GraspScene scene(test::quiet_cell());
  hal::RgbImage img;
  const GraspTruth straight = scene.shoot(held("hexbar", 0.0, 11), img);
  EXPECT_TRUE(straight.held);
  EXPECT_LT(std::abs(straight.skew_rad), 2.0 * kDeg);
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 480);
  for (const double cmd : {15.0, -15.0}) {
    SCOPED_TRACE(cmd);
    const GraspTruth t = scene.shoot(held("hexbar", cmd, 12), img);
    EXPECT_TRUE(t.held);
    // the pads may straighten the bar a little, never flip or fully align it
    EXPECT_GT(t.skew_rad * std::copysign(1.0, cmd), 8.0 * kDeg);
    EXPECT_LT(t.skew_rad * std::copysign(1.0, cmd), 17.0 * kDeg);
    EXPECT_LT(t.tilt_rad, 5.0 * kDeg);
  }
}

TEST(GraspScene, AnEmptyGraspHoldsNothingAndUnknownTypesAreAnError) {
  GraspScene scene(test::quiet_cell());
  hal::RgbImage img;
  GraspShot s = held("bracket", 0.0, 3);
  s.kind = GraspShot::Kind::kEmptyGripper;
  EXPECT_FALSE(scene.shoot(s, img).held);
  EXPECT_TRUE(scene.yaw_symmetric("hub"));
  EXPECT_FALSE(scene.yaw_symmetric("bracket"));
  s.part_type = "no_such_part";
  EXPECT_THROW(scene.shoot(s, img), Error);
}

TEST(GraspScene, TheSameShotsGiveTheSameImagesInAFreshScene) {
  hal::RgbImage a, b;
  GraspTruth ta, tb;
  for (int k = 0; k < 2; ++k) {
    GraspScene scene(test::quiet_cell());
    hal::RgbImage& img = k == 0 ? a : b;
    GraspTruth& t = k == 0 ? ta : tb;
    (void)scene.shoot(held("bracket", 4.0, 5), img);
    GraspShot s = held("bracket", -9.0, 6);
    s.light = 0.8;
    t = scene.shoot(s, img);
  }
  EXPECT_EQ(a.data, b.data);
  EXPECT_EQ(ta.skew_rad, tb.skew_rad);
}

}  // namespace
}  // namespace trackpick::sim
