// The Kinect snapshot folder: what the cells write for an unknown look and `recognize --snapshot`
// replays. A written snapshot reads back exactly (depth in whole millimetres); a folder with a
// missing or inconsistent file is refused with an error naming it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/perception/snapshot.hpp"

namespace trackpick::perception {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const char* name) {
  const fs::path d = trackpick::test::scratch_path(std::string("snapshot_") + name);
  fs::remove_all(d);
  return d;
}

Snapshot sample() {
  Snapshot s;
  s.frame.intrinsics = kKinectV1Intrinsics;
  const Intrinsics& K = s.frame.intrinsics;
  s.frame.depth.resize(K.width, K.height);
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u)
      s.frame.depth.at(u, v) =
          (u + v) % 7 == 0 ? 0.0f : 0.001f * static_cast<float>(700 + (u * 3 + v) % 900);
  s.frame.rgb.width = K.width;
  s.frame.rgb.height = K.height;
  s.frame.rgb.rgb.resize(static_cast<std::size_t>(K.width) * K.height * 3);
  for (std::size_t i = 0; i < s.frame.rgb.rgb.size(); ++i)
    s.frame.rgb.rgb[i] = static_cast<std::uint8_t>(i * 31 % 251);
  s.frame.T_base_camera = Pose::Identity();
  s.frame.T_base_camera.translation() = Eigen::Vector3d(0.4, -0.9, 0.8);
  s.frame.T_base_camera.linear() = rotation_from_vector(Eigen::Vector3d(-2.0, 0.3, 0.1));
  s.has_working_area = true;
  s.area_min = Eigen::Vector3d(0.2, -0.3, -0.1);
  s.area_max = Eigen::Vector3d(0.9, 0.3, 0.3);
  PlacedPart p;
  p.type = "bracket";
  p.stable_pose_id = 3;
  p.T_base_part = Pose::Identity();
  p.T_base_part.translation() = Eigen::Vector3d(0.55, 0.02, 0.041);
  p.T_base_part.linear() = rotation_from_vector(Eigen::Vector3d(0.0, 0.0, 1.2));
  s.truth.push_back(p);
  return s;
}

TEST(Snapshot, ReadsBackWhatWasWritten) {
  const fs::path d = fresh_dir("roundtrip");
  const Snapshot s = sample();
  write_snapshot(d.string(), s);
  for (const auto& e : fs::directory_iterator(d))  // no temporary left behind
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  const Snapshot r = read_snapshot(d.string());
  ASSERT_EQ(r.frame.depth.width, s.frame.depth.width);
  ASSERT_EQ(r.frame.depth.height, s.frame.depth.height);
  for (std::size_t i = 0; i < s.frame.depth.z_m.size(); ++i)
    ASSERT_NEAR(r.frame.depth.z_m[i], s.frame.depth.z_m[i], 1e-6) << "pixel " << i;
  EXPECT_EQ(r.frame.rgb.rgb, s.frame.rgb.rgb);
  EXPECT_DOUBLE_EQ(r.frame.intrinsics.fx, s.frame.intrinsics.fx);
  EXPECT_DOUBLE_EQ(r.frame.intrinsics.cy, s.frame.intrinsics.cy);
  EXPECT_LT((r.frame.T_base_camera.matrix() - s.frame.T_base_camera.matrix()).norm(), 1e-9);
  EXPECT_TRUE(r.has_working_area);
  EXPECT_LT((r.area_min - s.area_min).norm(), 1e-12);
  EXPECT_LT((r.area_max - s.area_max).norm(), 1e-12);
  ASSERT_EQ(r.truth.size(), 1u);
  EXPECT_EQ(r.truth[0].type, "bracket");
  EXPECT_EQ(r.truth[0].stable_pose_id, 3);
  EXPECT_LT((r.truth[0].T_base_part.matrix() - s.truth[0].T_base_part.matrix()).norm(), 1e-5);
  fs::remove_all(d);
}

TEST(Snapshot, AFolderWithAMissingOrInconsistentFileIsRefusedByName) {
  const fs::path d = fresh_dir("bad");
  EXPECT_THROW(read_snapshot(d.string()), Error);  // no such folder
  Snapshot s = sample();
  s.truth.clear();
  write_snapshot(d.string(), s);
  EXPECT_FALSE(fs::exists(d / "truth.txt"));
  EXPECT_NO_THROW(read_snapshot(d.string()));
  auto message = [&] {
    try {
      (void)read_snapshot(d.string());
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::ofstream(d / "truth.txt") << "hexbar 0 0.5 0.0\n";  // a short line
  EXPECT_NE(message().find("truth.txt line 1"), std::string::npos) << message();
  fs::remove(d / "truth.txt");
  {  // a depth image of another size than the camera's
    Snapshot small = s;
    small.frame.depth.resize(320, 240);
    write_snapshot((d / "small").string(), small);
    fs::copy_file(d / "camera.yaml", d / "small" / "camera.yaml",
                  fs::copy_options::overwrite_existing);
    try {
      (void)read_snapshot((d / "small").string());
      ADD_FAILURE() << "a 320x240 depth image with 640x480 intrinsics was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("320x240"), std::string::npos) << e.what();
    }
  }
  fs::remove(d / "camera.yaml");
  EXPECT_NE(message().find("no camera.yaml"), std::string::npos) << message();
  fs::remove_all(d);
}

}  // namespace
}  // namespace trackpick::perception
