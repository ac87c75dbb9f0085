#include "trackpick/model/cell_config.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <regex>

#include "trackpick/common/error.hpp"

namespace trackpick::model {
namespace {

std::string cell_text() {
  std::ifstream in(default_data_dir() + "/cell.yaml");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// load the default cell with one textual substitution; returns the error message ("" = loaded)
std::string load_with(const std::string& from, const std::string& to) {
  std::string text = cell_text();
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  text.replace(pos, from.size(), to);
  // one file per test and process: ctest runs the tests of this file in parallel processes
  const std::string name = std::string("trackpick_cell_test_") +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                           std::to_string(::getpid()) + ".yaml";
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  try {
    load_cell_config(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(CellConfig, DefaultCellLoads) {
  const CellConfig c = load_cell_config(default_data_dir() + "/cell.yaml");
  EXPECT_DOUBLE_EQ(c.conveyor.length_m, 1.0);
  EXPECT_DOUBLE_EQ(c.gripper.pad_friction, 0.4);
  EXPECT_EQ(c.platforms.size(), 2u);
  EXPECT_EQ(c.spawner.types.size(), 3u);
  EXPECT_TRUE(c.camera("kinect").depth);
  EXPECT_EQ(c.camera("webcam").mount, "flange");
  EXPECT_FALSE(c.camera("kinect").floor_texture);  // the plain floor: raster time (README, #4)
  EXPECT_TRUE(c.camera("webcam").floor_texture);   // the grasp verifier's images keep the checker
}

TEST(CellConfig, OutOfRangeValueNamesKeyAndRange) {
  const auto e = load_with("max_speed_mps: 0.5", "max_speed_mps: 0.9");
  EXPECT_NE(e.find("conveyor.max_speed_mps"), std::string::npos) << e;
  EXPECT_NE(e.find("[0.01, 0.5]"), std::string::npos) << e;
}

TEST(CellConfig, UnknownKeyIsRefused) {
  const auto e = load_with("  width_m: 0.30", "  width_m: 0.30\n  colour: blue");
  EXPECT_NE(e.find("colour"), std::string::npos) << e;
}

TEST(CellConfig, MissingFieldIsNamed) {
  const auto e = load_with("  width_m: 0.30                 # assumed\n", "");
  EXPECT_NE(e.find("conveyor.width_m"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST(CellConfig, NonNumberAndNanAreRefused) {
  EXPECT_NE(load_with("pad_friction: 0.4", "pad_friction: rubber").find("gripper.pad_friction"),
            std::string::npos);
  EXPECT_NE(load_with("pad_friction: 0.4", "pad_friction: .nan").find("gripper.pad_friction"),
            std::string::npos);
}

TEST(CellConfig, CrossFieldAndCountChecks) {
  EXPECT_NE(load_with("entry_x_m: -0.42", "entry_x_m: -0.10").find("spawner.entry_x_m"),
            std::string::npos);
  EXPECT_NE(load_with("mount: flange", "mount: world").find("cameras.webcam.mount"),
            std::string::npos);
  const auto e = load_with(
      "  - name: platform_b\n    center: [0.45, -0.25, 0.25]\n    size_xy: [0.25, 0.25]\n", "");
  EXPECT_NE(e.find("two place platforms"), std::string::npos) << e;
  EXPECT_NE(load_with("x_m: -0.15", "x_m: -0.65").find("conveyor.light_sensor.x_m"),
            std::string::npos);
}

}  // namespace
}  // namespace trackpick::model
