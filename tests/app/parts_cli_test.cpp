// `trackpick parts add` end to end through the CLI: a generated non-convex mesh (a U-channel, in
// millimetres) goes into a copy of the data folder with its mass properties, stable poses and a
// collision model of several convex pieces, and its grasps generated and checked in the simulator;
// a part the gripper cannot hold (too large, or too heavy for the arm and the fingers) is refused
// with the reason and leaves the folder as it was.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "command.hpp"
#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"

namespace {

using namespace trackpick;
namespace fs = std::filesystem;

void run(std::vector<std::string> args) {
  CLI::App app;
  app::configure_app(app);
  args.insert(args.begin(), "trackpick");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  app.parse(static_cast<int>(argv.size()), argv.data());
}

model::TriMesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  model::PartType p;
  model::PartPiece b;
  b.size = (hi - lo) / 2;
  b.position = (hi + lo) / 2;
  p.pieces = {b};
  return model::part_mesh(p);
}

// a U-channel as one closed surface (mm): a 90 x 40 mm base, two 30 mm walls 8 mm thick; the
// outline in xz extruded along y
model::TriMesh channel_mm() {
  const std::vector<Eigen::Vector2f> o = {{0, 0},  {90, 0}, {90, 30}, {82, 30},
                                          {82, 8}, {8, 8},  {8, 30},  {0, 30}};
  const float w = 40;
  model::TriMesh m;
  const int n = static_cast<int>(o.size());
  for (const auto& p : o) m.vertices.emplace_back(p.x(), 0.0f, p.y());
  for (const auto& p : o) m.vertices.emplace_back(p.x(), w, p.y());
  for (int i = 0; i < n; ++i) {  // sides (outline counter-clockwise seen from -y)
    const int j = (i + 1) % n;
    m.triangles.emplace_back(i, n + j, j);
    m.triangles.emplace_back(i, n + i, n + j);
  }
  // the caps: the outline cut into three rectangles (base, two walls)
  const std::vector<std::array<int, 4>> quads = {{0, 1, 4, 5}, {5, 6, 7, 0}, {1, 2, 3, 4}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);  // y = 0, normal -y
    m.triangles.emplace_back(q[0], q[2], q[3]);
    m.triangles.emplace_back(n + q[0], n + q[2], n + q[1]);  // y = w, normal +y
    m.triangles.emplace_back(n + q[0], n + q[3], n + q[2]);
  }
  return m;
}

std::map<std::string, std::string> folder(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    out[e.path().filename().string()] =
        std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  return out;
}

class PartsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = trackpick::test::scratch_path("parts_cli").string();
    fs::remove_all(dir_);
    const std::string data = model::default_data_dir();
    fs::create_directories(dir_);
    fs::copy_file(data + "/cell.yaml", dir_ + "/cell.yaml");
    fs::copy_file(data + "/cell_tuning.yaml", dir_ + "/cell_tuning.yaml");  // named by cell.yaml
    fs::copy(data + "/robot", dir_ + "/robot", fs::copy_options::recursive);
    fs::copy(data + "/parts", dir_ + "/parts", fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

TEST_F(PartsCli, AddsANonConvexPartFromAMillimetreMesh) {
  // the channel's mesh, the split in the caps' rectangles welded on loading, in millimetres
  const std::string file = dir_ + "/u_channel.stl";
  model::write_stl(channel_mm(), file, "test channel [mm]");
  run({"parts", "add", file, "--units", "mm", "--density", "7850", "--data", dir_});
  const auto parts = model::load_parts(dir_ + "/parts");
  ASSERT_EQ(parts.size(), 4u);
  const model::PartType& p = parts.back();
  EXPECT_EQ(p.name, "u_channel");
  const double volume = (90 * 8 + 2 * 8 * 22) * 40 * 1e-9;  // m^3
  EXPECT_NEAR(p.mass_kg, 7850 * volume, 1e-4);
  EXPECT_NEAR(p.extent.x(), 0.090, 1e-6);
  EXPECT_NEAR(p.extent.z(), 0.030, 1e-6);
  // part frame: origin on the bottom face, in the middle of the footprint
  EXPECT_NEAR(p.com.x(), 0.0, 1e-6);
  EXPECT_GT(p.com.z(), 0.0);
  EXPECT_LT(p.com.z(), 0.015);  // the base is heavier than the walls' tops
  // a non-convex part: several convex pieces, none of them the whole hull
  EXPECT_GE(p.pieces.size(), 2u);
  EXPECT_TRUE(model::has_mesh_pieces(p));
  double sum = 0;
  for (const auto& s : p.stable_poses) sum += s.drop_probability;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_EQ(p.symmetry_order, 2);  // a half turn about the vertical through the COM
  EXPECT_TRUE(fs::exists(dir_ + "/parts/u_channel.stl"));
  // its grasps generated, one per stable pose, each held in the simulator
  const grasp::OperationDb db = grasp::OperationDb::load(dir_ + "/grasps.yaml");
  for (std::size_t k = 0; k < p.stable_poses.size(); ++k) {
    const grasp::Grasp* g = db.find("u_channel", static_cast<int>(k));
    ASSERT_NE(g, nullptr) << "stable pose " << k;
    EXPECT_TRUE(g->generated);
  }
  // `parts grasps` names the parts when the name is wrong
  try {
    run({"parts", "grasps", "u_chanel", "--data", dir_, "--dry-run"});
    FAIL() << "an unknown part was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("u_channel"), std::string::npos) << e.what();
  }
  // list and show read it back; adding the name again is refused
  run({"parts", "list", "--data", dir_});
  run({"parts", "show", "u_channel", "--data", dir_});
  EXPECT_THROW(run({"parts", "add", file, "--units", "mm", "--data", dir_}), Error);
}

TEST_F(PartsCli, RefusesAPartTheGripperCannotHoldAndLeavesTheFolderAsItWas) {
  const auto before = folder(dir_ + "/parts");
  const std::string file = dir_ + "/crate.stl";
  model::write_stl(box({0, 0, 0}, {200, 180, 170}), file, "test crate [mm]");
  try {
    run({"parts", "add", file, "--units", "mm", "--density", "300", "--data", dir_});
    FAIL() << "a 170 mm crate was added";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be handled"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("155 mm"), std::string::npos) << e.what();
  }
  // an open mesh is refused by name
  model::TriMesh open = box({0, 0, 0}, {60, 40, 20});
  open.triangles.pop_back();
  model::write_stl(open, dir_ + "/open.stl", "open [mm]");
  try {
    run({"parts", "add", dir_ + "/open.stl", "--units", "mm", "--data", dir_});
    FAIL() << "an open mesh was added";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("open mesh"), std::string::npos) << e.what();
  }
  // a part within the opening but heavier than the arm carries: refused naming the payload and
  // the fingers' friction hold, with the mass given
  model::write_stl(box({0, 0, 0}, {80, 60, 40}), dir_ + "/block.stl", "test block [mm]");
  try {
    run({"parts", "add", dir_ + "/block.stl", "--units", "mm", "--mass", "3.0", "--data", dir_});
    FAIL() << "a 3 kg block was added";
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("cannot be handled"), std::string::npos) << w;
    EXPECT_NE(w.find("mass 3.000 kg exceeds the arm's payload"), std::string::npos) << w;
    EXPECT_NE(w.find("more than the fingers hold by friction"), std::string::npos) << w;
  }
  EXPECT_EQ(folder(dir_ + "/parts"), before);
}

}  // namespace
