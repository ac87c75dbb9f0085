#include "trackpick/model/parts.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::model {
namespace {

TEST(Parts, DesignsMatchThesisMassAndSizeRanges) {
  const auto parts = design_parts();
  ASSERT_EQ(parts.size(), 3u);
  for (const auto& p : parts) {
    SCOPED_TRACE(p.name);
    EXPECT_GE(p.mass_kg, 0.225);  // §4.1
    EXPECT_LE(p.mass_kg, 0.350);
    EXPECT_GE(p.extent.minCoeff(), 0.020);  // Table 4-4
    EXPECT_LE(p.extent.maxCoeff(), 0.155);
    EXPECT_FALSE(p.stable_poses.empty());
  }
}

TEST(Parts, StablePosesRestOnThePlaneWithTheComInside) {
  for (const auto& p : design_parts()) {
    const TriMesh mesh = part_mesh(p);
    for (const auto& s : p.stable_poses) {
      SCOPED_TRACE(p.name);
      double zmin = 1e9;
      for (const auto& v : mesh.vertices)
        zmin = std::min(zmin, (s.R_rest_part * v.cast<double>()).z() + s.origin_height_m);
      EXPECT_NEAR(zmin, 0.0, 1e-6);  // touches the plane, never below it
      EXPECT_NEAR((s.R_rest_part * p.com).z() + s.origin_height_m, s.com_height_m, 1e-6);
      EXPECT_GE(s.stability_margin_m, 0.002);
    }
  }
  // known counts: hexbar 6 sides + 2 ends (2 classes), hub upright + inverted
  const auto parts = design_parts();
  EXPECT_EQ(parts[2].stable_poses.size(), 8u);
  EXPECT_EQ(parts[2].stable_poses.back().pose_class, 1);
  EXPECT_EQ(parts[1].stable_poses.size(), 2u);
}

TEST(Parts, WriteAndLoadRoundTrip) {
  const auto dir = trackpick::test::scratch_path("parts_test").string();
  const auto parts = design_parts();
  write_parts(parts, dir);
  const auto loaded = load_parts(dir);
  ASSERT_EQ(loaded.size(), parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    EXPECT_EQ(loaded[i].name, parts[i].name);
    EXPECT_NEAR(loaded[i].mass_kg, parts[i].mass_kg, 1e-5);
    EXPECT_EQ(loaded[i].stable_poses.size(), parts[i].stable_poses.size());
    const TriMesh m = read_stl(dir + "/" + loaded[i].mesh_file);
    EXPECT_EQ(m.triangles.size(), part_mesh(parts[i]).triangles.size());
  }
}

TEST(Parts, CommittedDataMatchesTheGenerator) {
  // the built-in parts in data/parts must be what the generator makes (re-run `trackpick sim
  // parts` after changing it); the folder may hold the user's parts besides
  const auto loaded = load_parts(default_data_dir() + "/parts");
  for (const auto& p : design_parts()) {
    const PartType* l = nullptr;
    for (const auto& q : loaded)
      if (q.name == p.name) l = &q;
    ASSERT_NE(l, nullptr) << p.name;
    EXPECT_NEAR(l->mass_kg, p.mass_kg, 1e-5) << p.name;
    ASSERT_EQ(l->stable_poses.size(), p.stable_poses.size()) << p.name;
    for (std::size_t k = 0; k < p.stable_poses.size(); ++k) {
      EXPECT_NEAR(l->stable_poses[k].origin_height_m, p.stable_poses[k].origin_height_m, 1e-6);
      EXPECT_NEAR(l->stable_poses[k].drop_probability, p.stable_poses[k].drop_probability, 1e-4);
    }
  }
}

TEST(Parts, LoaderRejectsOutOfRangeMassNamingTheField) {
  // the loader checks physical sanity only (what the gripper holds is handling_problems')
  const auto dir = trackpick::test::scratch_path("parts_bad").string();
  write_parts(design_parts(), dir);
  std::ifstream in(dir + "/parts.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto pos = text.find("mass_kg: ");
  text.replace(pos, 16, "mass_kg: 90.0000");
  std::ofstream(dir + "/parts.yaml") << text;
  try {
    load_parts(dir);
    FAIL() << "accepted a 90 kg part";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("parts[0].mass_kg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("50"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trackpick::model
