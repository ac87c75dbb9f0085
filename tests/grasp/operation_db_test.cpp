// The operation database: the shipped grasps cover every stable pose of the three parts, files
// round-trip, bad files name the field, and among symmetric equivalents the one closest to the
// wrist is chosen.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "trackpick/common/error.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"

namespace trackpick::grasp {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("trackpick_opdb_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(OperationDb, ShippedGraspsCoverEveryStablePoseOfThePartsAndPointDown) {
  const std::string data = model::default_data_dir();
  const OperationDb db = OperationDb::load(data + "/grasps.yaml");
  const auto parts = model::load_parts(data + "/parts");
  std::size_t poses = 0;
  for (const auto& p : parts) {
    for (std::size_t k = 0; k < p.stable_poses.size(); ++k, ++poses) {
      const Grasp* g = db.find(p.name, static_cast<int>(k));
      ASSERT_NE(g, nullptr) << p.name << " pose " << k;
      // resting in that pose, the tool approaches straight down and its centre is 23 mm or more
      // above the resting plane (the pads stay off the belt)
      const Eigen::Quaterniond& R = p.stable_poses[k].R_rest_part;
      const Eigen::Vector3d z = R * g->T_part_tool.linear().col(2);
      EXPECT_LT((z - Eigen::Vector3d(0, 0, -1)).norm(), 1e-3) << p.name << " pose " << k;
      const double h = (R * g->T_part_tool.translation()).z() + p.stable_poses[k].origin_height_m;
      EXPECT_GE(h, 0.023 - 1e-4) << p.name << " pose " << k;
      EXPECT_GE(g->force_n, 15.0);
      EXPECT_LE(g->force_n, 60.0);
    }
  }
  EXPECT_EQ(db.grasps().size(), poses);
}

TEST(OperationDb, SaveLoadRoundTrips) {
  const OperationDb db = OperationDb::load(model::default_data_dir() + "/grasps.yaml");
  const std::string path = temp_path("roundtrip.yaml");
  db.save(path);
  const OperationDb back = OperationDb::load(path);
  ASSERT_EQ(back.grasps().size(), db.grasps().size());
  for (const Grasp& g : db.grasps()) {
    const Grasp* h = back.find(g.part, g.stable_pose);
    ASSERT_NE(h, nullptr);
    EXPECT_LT((h->T_part_tool.matrix() - g.T_part_tool.matrix()).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_EQ(h->mode, g.mode);
    EXPECT_EQ(h->symmetry_order, g.symmetry_order);
    EXPECT_NEAR(h->force_n, g.force_n, 1e-9);
  }
  std::filesystem::remove(path);
}

TEST(OperationDb, BadFilesNameTheFileAndField) {
  const std::string path = temp_path("bad.yaml");
  auto expect_error = [&](const std::string& text, const std::string& field) {
    std::ofstream(path) << text;
    try {
      (void)OperationDb::load(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path), std::string::npos) << m;
      EXPECT_NE(m.find(field), std::string::npos) << m;
    }
  };
  const std::string ok =
      "  - {part: hub, stable_pose: 0, position: [0, 0, 0.03], rpy_deg: [180, 0, 0], mode: pinch, "
      "opening_m: 0.1, ";
  expect_error("grasps:\n" + ok + "force_n: 70, approach_m: 0.06}\n", "force_n");
  expect_error("grasps:\n" + ok + "force_n: 40, approach_m: 0.06, colour: red}\n", "colour");
  expect_error(
      "grasps:\n  - {part: hub, stable_pose: 0, position: [0, 0], rpy_deg: [180, 0, 0], mode: "
      "pinch, opening_m: 0.1, force_n: 40, approach_m: 0.06}\n",
      "position");
  expect_error(
      "grasps:\n  - {part: hub, stable_pose: 0, position: [0, 0, 0.03], rpy_deg: [180, 0, 0], "
      "mode: squeeze, opening_m: 0.1, force_n: 40, approach_m: 0.06}\n",
      "mode");
  expect_error("grasps:\n" + ok + "force_n: 40, approach_m: 0.06}\n" + ok +
                   "force_n: 40, approach_m: 0.06}\n",
               "duplicate");
  std::filesystem::remove(path);
}

TEST(OperationDb, ChoosesTheEquivalentClosestToTheWrist) {
  Grasp g;
  g.part = "bar";
  g.T_part_tool.linear() =
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // tool down
  g.T_part_tool.translation() = Eigen::Vector3d(0, 0, 0.02);
  const Pose T_part = Pose::Identity();
  const Eigen::Matrix3d down = g.T_part_tool.linear();
  for (const double wrist_deg : {0.0, 30.0, 100.0, 170.0, -120.0}) {
    const Eigen::Matrix3d R_now =
        Eigen::AngleAxisd(wrist_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        down;
    // no symmetry: always the taught pose
    g.symmetry_order = 1;
    double rot = 0;
    Pose T = closest_equivalent(g, T_part, R_now, &rot);
    EXPECT_LT((T.linear() - down).norm(), 1e-9);
    // two-fold: within 90 deg of the wrist
    g.symmetry_order = 2;
    T = closest_equivalent(g, T_part, R_now, &rot);
    EXPECT_LE(rot, M_PI / 2 + 1e-9) << wrist_deg;
    EXPECT_LT((T.translation() - g.T_part_tool.translation()).norm(),
              1e-12);  // about the tool centre
    // six-fold: within 30 deg; continuous: the wrist itself
    g.symmetry_order = 6;
    (void)closest_equivalent(g, T_part, R_now, &rot);
    EXPECT_LE(rot, M_PI / 6 + 1e-9) << wrist_deg;
    g.symmetry_order = 0;
    T = closest_equivalent(g, T_part, R_now, &rot);
    EXPECT_LT(rot, 1e-9) << wrist_deg;
    EXPECT_LT((T.linear() - R_now).norm(), 1e-9);
  }
}

TEST(OperationDb, SelectsTheStablePoseFromThePartsUpAxis) {
  const std::string data = model::default_data_dir();
  const OperationDb db = OperationDb::load(data + "/grasps.yaml");
  const auto parts = model::load_parts(data + "/parts");
  for (const auto& p : parts) {
    std::vector<Eigen::Vector3d> ups;
    for (const auto& sp : p.stable_poses)
      ups.push_back(sp.R_rest_part.conjugate() * Eigen::Vector3d::UnitZ());
    for (std::size_t k = 0; k < p.stable_poses.size(); ++k) {
      Pose T = Pose::Identity();
      T.linear() =
          (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * p.stable_poses[k].R_rest_part)
              .toRotationMatrix();
      T.translation() = Eigen::Vector3d(-0.15, 0.42, 0.30 + p.stable_poses[k].origin_height_m);
      const GraspChoice c = db.select(
          p.name, T, ups, Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix());
      ASSERT_NE(c.grasp, nullptr);
      EXPECT_EQ(c.grasp->stable_pose, static_cast<int>(k)) << p.name;
      EXPECT_LT(c.stable_pose_error_rad, 1e-6);
      // pre-pick: straight above the grasp by the approach distance
      EXPECT_LT((c.T_pre.translation() - c.T_tool.translation() -
                 Eigen::Vector3d(0, 0, c.grasp->approach_m))
                    .norm(),
                1e-5);
    }
  }
  EXPECT_EQ(db.select("gear", Pose::Identity(), {}, Eigen::Matrix3d::Identity()).grasp, nullptr);
}

TEST(OperationDb, GeneratedGraspsReplaceTheirOwnAndNeverATaughtOne) {
  const std::string taught_text =
      "# my cell's grasps\n"
      "grasps:\n"
      "  - part: cover   # taught by hand: the rim\n"
      "    stable_pose: 0\n"
      "    position: [0, 0, 0.03]\n"
      "    rpy_deg: [180, 0, 0]\n"
      "    mode: pinch\n"
      "    opening_m: 0.1\n"
      "    force_n: 40\n"
      "    approach_m: 0.06\n"
      "  # the hub's grasp follows\n"
      "  - part: hub\n"
      "    stable_pose: 0\n"
      "    position: [0, 0, 0.033]\n"
      "    rpy_deg: [180, 0, 0]\n"
      "    mode: pinch\n"
      "    opening_m: 0.1\n"
      "    force_n: 40\n"
      "    approach_m: 0.06\n";
  Grasp g;
  g.part = "cover";
  g.T_part_tool.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  g.T_part_tool.translation() = Eigen::Vector3d(0.001, 0.0, 0.025);
  g.mode = GraspMode::wide;
  g.opening_m = 0.12;
  g.force_n = 40;
  g.symmetry_order = 2;
  std::vector<Grasp> gen;
  for (int k = 0; k < 3; ++k) {
    g.stable_pose = k;
    gen.push_back(g);
  }
  const std::string once = with_generated_grasps(taught_text, "grasps.yaml", "cover", gen);
  // the taught text, comments included, stays as it was; poses 1 and 2 are added, not pose 0
  EXPECT_EQ(once.rfind(taught_text, 0), 0u) << once;
  const OperationDb db = OperationDb::parse(once, "once");
  ASSERT_EQ(db.grasps().size(), 4u);
  EXPECT_FALSE(db.find("cover", 0)->generated);
  EXPECT_EQ(db.find("cover", 0)->mode, GraspMode::pinch);
  for (int k : {1, 2}) {
    const Grasp* x = db.find("cover", k);
    ASSERT_NE(x, nullptr);
    EXPECT_TRUE(x->generated);
    EXPECT_EQ(x->mode, GraspMode::wide);
    EXPECT_EQ(x->symmetry_order, 2);
    EXPECT_TRUE(x->T_part_tool.isApprox(g.T_part_tool, 1e-5));
  }
  // a re-run replaces the generated ones (fewer now), the rest untouched; other parts kept
  gen.resize(2);
  gen[1].opening_m = 0.10;
  const std::string twice = with_generated_grasps(once, "grasps.yaml", "cover", gen);
  EXPECT_EQ(twice.rfind(taught_text, 0), 0u);
  const OperationDb db2 = OperationDb::parse(twice, "twice");
  EXPECT_EQ(db2.grasps().size(), 3u);
  EXPECT_NEAR(db2.find("cover", 1)->opening_m, 0.10, 1e-9);
  EXPECT_EQ(db2.find("cover", 2), nullptr);
  EXPECT_NE(db2.find("hub", 0), nullptr);
  // into an empty file; a broken one is named
  EXPECT_EQ(OperationDb::parse(with_generated_grasps("", "new.yaml", "cover", gen), "new")
                .grasps()
                .size(),
            2u);
  try {
    (void)with_generated_grasps("grasps:\n  - part: cover\n    stable_pose: x\n", "mine.yaml",
                                "cover", gen);
    FAIL() << "a broken file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mine.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trackpick::grasp
