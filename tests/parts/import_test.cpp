// A user's part from its mesh: the convex decomposition of a non-convex part, and the part in the
// simulator (mesh collision pieces, the solid's inertia) resting in each of its stable poses.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/parts/import.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::parts {
namespace {

namespace fs = std::filesystem;

// a U-channel (m): 90 x 40 mm base 8 mm thick, two walls 30 mm high; outline in xz along y
model::TriMesh channel() {
  const std::vector<Eigen::Vector2f> o = {{0, 0},  {90, 0}, {90, 30}, {82, 30},
                                          {82, 8}, {8, 8},  {8, 30},  {0, 30}};
  const float w = 40;
  model::TriMesh m;
  const int n = static_cast<int>(o.size());
  for (const auto& p : o) m.vertices.emplace_back(p.x() * 1e-3f, 0.0f, p.y() * 1e-3f);
  for (const auto& p : o) m.vertices.emplace_back(p.x() * 1e-3f, w * 1e-3f, p.y() * 1e-3f);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.emplace_back(i, n + j, j);
    m.triangles.emplace_back(i, n + i, n + j);
  }
  const int quads[3][4] = {{0, 1, 4, 5}, {5, 6, 7, 0}, {1, 2, 3, 4}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
    m.triangles.emplace_back(n + q[0], n + q[2], n + q[1]);
    m.triangles.emplace_back(n + q[0], n + q[3], n + q[2]);
  }
  return m;
}

TEST(Decompose, AConvexPartIsItsHullAndAChannelSplitsIntoPiecesThatCoverIt) {
  model::PartType box;
  model::PartPiece b;
  b.size = {0.03, 0.02, 0.01};
  box.pieces = {b};
  const Decomposition one = decompose(model::part_mesh(box), "box");
  EXPECT_EQ(one.method, "convex hull");
  ASSERT_EQ(one.pieces.size(), 1u);
  EXPECT_NEAR(one.pieces_volume_m3, 0.06 * 0.04 * 0.02, 1e-9);

  const Decomposition u = decompose(channel(), "channel");
  EXPECT_EQ(u.method, "HACD");
  EXPECT_GE(u.pieces.size(), 2u);
  // the hull fills the channel's trough (about 1.9 x its volume); the pieces do not
  EXPECT_GT(u.hull_volume_m3, 1.5 * u.mesh_volume_m3);
  EXPECT_LT(u.pieces_volume_m3, 1.15 * u.mesh_volume_m3);
  EXPECT_GT(u.pieces_volume_m3, 0.95 * u.mesh_volume_m3);
  EXPECT_LT(u.max_uncovered_m, 0.0005);
}

TEST(ImportedPart, RestsInTheSimulatorInEachOfItsStablePoses) {
  const std::string dir = trackpick::test::scratch_path("import_sim").string();
  fs::remove_all(dir);
  fs::copy(model::default_data_dir(), dir,
           fs::copy_options::recursive | fs::copy_options::copy_symlinks);
  ImportOptions o;
  ImportedPart imp = import_mesh(channel(), "u_channel", "channel", o);
  model::add_part(dir + "/parts", imp.part, imp.mesh);

  model::CellConfig cfg = model::load_cell_config(dir + "/cell.yaml", dir);
  cfg.spawner.enabled = false;
  cfg.conveyor.start_running = false;
  cfg.spawner.types = {"u_channel"};
  cfg.spawner.pool_per_type = 8;  // one for each stable pose
  sim::World w(cfg, std::nullopt, false);
  sim::HoldController hold(w);
  const int type = w.part_type_index("u_channel");
  ASSERT_GE(type, 0);
  const auto& poses = w.part_types()[static_cast<std::size_t>(type)].stable_poses;
  ASSERT_EQ(poses.size(), imp.part.stable_poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    SCOPED_TRACE("stable pose " + std::to_string(k));
    const int slot = w.spawn_part(type, -0.45 + 0.15 * static_cast<double>(k % 6), 0.0, 0.3,
                                  static_cast<int>(k));
    ASSERT_GE(slot, 0);
    for (int i = 0; i < 1500; ++i) {
      hold.apply();
      w.step();
    }
    const auto& s = w.parts()[static_cast<std::size_t>(slot)];
    ASSERT_EQ(s.phase, sim::PartPhase::kOnBelt);
    // still resting as dropped: the part's up axis where the pose puts it, at its height
    const Eigen::Vector3d up_part = poses[k].R_rest_part.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_world = s.T_world_part.linear() * up_part;
    EXPECT_GT(up_world.z(), std::cos(3.0 * M_PI / 180.0));
    const double belt_top = cfg.conveyor.top_height_m;
    EXPECT_NEAR(s.T_world_part.translation().z() - belt_top, poses[k].origin_height_m, 0.002);
    EXPECT_LT(s.velocity.norm(), 0.01);
  }
  EXPECT_EQ(w.counters().warnings, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace trackpick::parts
