#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

#include "trackpick/perception/stable_poses.hpp"

using namespace trackpick;
using namespace trackpick::perception;

TEST(StablePoses, BoxRestsOnItsSixFaces) {
  const auto poses = compute_stable_poses(make_box(0.08, 0.05, 0.03));
  ASSERT_EQ(poses.size(), 6u);
  double sum = 0;
  for (const auto& p : poses) {
    sum += p.probability;
    // the face lies on z = 0 and the part is above it
    const TriangleMesh m = transformed(make_box(0.08, 0.05, 0.03), p.T_plane_part);
    float zmin = 1;
    for (const auto& v : m.vertices) zmin = std::min(zmin, v.z());
    EXPECT_NEAR(zmin, 0.0f, 1e-6f);
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  // the largest faces (80×50) are the most likely and keep the COM lowest
  EXPECT_NEAR(poses[0].com_height_m, 0.015, 1e-9);
  EXPECT_NEAR(poses[1].com_height_m, 0.015, 1e-9);
  EXPECT_GT(poses[0].probability, poses[5].probability);
}

TEST(StablePoses, LBracketOnlyHasFacesUnderItsCom) {
  const auto poses = compute_stable_poses(make_l_bracket(0.09, 0.04, 0.06, 0.008));
  // hull faces: bottom, back (upright outer), two sides, top of upright, end of plate, slanted
  // face; the slanted hull face and the tip faces do not hold the COM
  EXPECT_GE(poses.size(), 3u);
  EXPECT_LE(poses.size(), 5u);
  for (const auto& p : poses) EXPECT_GT(p.com_height_m, 0.0);
}

TEST(StablePoses, CylinderRestsOnCapsAndSides) {
  const auto poses = compute_stable_poses(make_cylinder(0.025, 0.07, 24));
  EXPECT_EQ(poses.size(), 2u + 24u);  // two caps, 24 side facets
}

TEST(Symmetry, BoxHasFourCylinderIsContinuousBracketHasOne) {
  const Symmetry box = find_symmetries(make_box(0.08, 0.05, 0.03));
  EXPECT_EQ(box.discrete.size(), 4u);
  EXPECT_FALSE(box.continuous);
  const Symmetry cyl = find_symmetries(make_cylinder(0.025, 0.07, 48), 0.0015);
  EXPECT_TRUE(cyl.continuous);
  EXPECT_NEAR(std::abs(cyl.axis.z()), 1.0, 1e-6);
  bool flips_axis = false;  // besides the identity, a half turn that turns the axis over
  for (const auto& S : cyl.discrete)
    flips_axis = flips_axis || (S * cyl.axis).dot(cyl.axis) < -0.999;
  EXPECT_TRUE(flips_axis);
  const Symmetry l = find_symmetries(make_l_bracket(0.09, 0.04, 0.06, 0.008));
  EXPECT_EQ(l.discrete.size(),
            1u);  // a mirror plane, but no proper rotation maps the L onto itself
}

TEST(Symmetry, RotationErrorIsMinimumOverSymmetries) {
  const Symmetry box = find_symmetries(make_box(0.08, 0.05, 0.03));
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.5, 1).normalized()).toRotationMatrix();
  const Eigen::Matrix3d flipped =
      R * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT(symmetric_rotation_error(box, flipped, R), 1e-6);
  const Eigen::Matrix3d off =
      R * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(symmetric_rotation_error(box, off, R), 0.05, 1e-6);
}

TEST(Symmetry, HexagonalBarHasTwelveRotations) {
  // the shipped hex bar (data/parts): 6 turns about its axis times the half turn across it; a
  // square-ish near miss (36° or 72° about the axis) must not count
  const std::string path =
      std::string(std::getenv("TRACKPICK_DATA") ? std::getenv("TRACKPICK_DATA") : "data") +
      "/parts/hexbar.stl";
  const Symmetry hex = find_symmetries(load_mesh(path, MeshUnits::metres));
  EXPECT_FALSE(hex.continuous);
  ASSERT_EQ(hex.discrete.size(), 12u);
  for (const auto& S : hex.discrete) {
    const double deg = Eigen::AngleAxisd(S).angle() * 180.0 / std::numbers::pi;
    EXPECT_NEAR(std::remainder(deg, 60.0), 0.0, 1e-3) << deg;
  }
}
