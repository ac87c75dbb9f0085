// The data folder is found without a compiled-in path: TRACKPICK_DATA first, else
// share/trackpick/data above the executable (the build tree links it to the repository's data/,
// an install prefix holds a copy).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "trackpick/common/error.hpp"
#include "trackpick/common/install_dirs.hpp"
#include "trackpick/robot/data_path.hpp"

namespace {

namespace fs = std::filesystem;

// TRACKPICK_DATA set (or unset) for one test, restored after it
class DataEnv {
 public:
  explicit DataEnv(const char* value) {
    if (const char* old = std::getenv("TRACKPICK_DATA")) saved_ = old, had_ = true;
    if (value)
      ::setenv("TRACKPICK_DATA", value, 1);
    else
      ::unsetenv("TRACKPICK_DATA");
  }
  ~DataEnv() {
    if (had_)
      ::setenv("TRACKPICK_DATA", saved_.c_str(), 1);
    else
      ::unsetenv("TRACKPICK_DATA");
  }

 private:
  std::string saved_;
  bool had_ = false;
};

TEST(DataPath, TheShareFolderIsFoundAboveTheExecutable) {
  const std::string exe = trackpick::executable_dir();
  ASSERT_FALSE(exe.empty());
  const std::string data = trackpick::find_share_dir("data");
  ASSERT_FALSE(data.empty()) << "no share/trackpick/data above " << exe;
  EXPECT_TRUE(fs::exists(fs::path(data) / "cell.yaml"));
  EXPECT_EQ(fs::path(data).filename(), "data");
  EXPECT_EQ(fs::path(data).parent_path().filename(), "trackpick");
  // it lies above the executable's folder
  const std::string share_root = fs::path(data).parent_path().parent_path().parent_path().string();
  EXPECT_EQ(exe.rfind(share_root, 0), 0u) << share_root << " is not above " << exe;
  EXPECT_TRUE(trackpick::find_share_dir("no-such-folder").empty());
  const std::string report = trackpick::find_share_dir("report");
  ASSERT_FALSE(report.empty());
  EXPECT_TRUE(fs::exists(fs::path(report) / "plots.py"));
}

TEST(DataPath, WithoutTheEnvironmentTheShareFolderServes) {
  const DataEnv env(nullptr);
  const std::string robot = trackpick::robot::default_robot_path();
  EXPECT_TRUE(fs::exists(robot));
  EXPECT_EQ(robot.rfind(trackpick::find_share_dir("data"), 0), 0u) << robot;
}

TEST(DataPath, TheEnvironmentComesFirst) {
  const fs::path dir =
      fs::temp_directory_path() / ("trackpick_data_env_" + std::to_string(::getpid()));
  fs::create_directories(dir / "robot");
  {
    std::FILE* f = std::fopen((dir / "robot" / "x.yaml").c_str(), "w");
    std::fclose(f);
  }
  const DataEnv env(dir.c_str());
  EXPECT_EQ(trackpick::robot::data_path("robot/x.yaml"), (dir / "robot" / "x.yaml").string());
  // a file missing there is looked up in the share folder, and the error names both places
  EXPECT_TRUE(fs::exists(trackpick::robot::data_path("cell.yaml")));
  try {
    (void)trackpick::robot::data_path("robot/none.yaml");
    ADD_FAILURE() << "no error for a missing data file";
  } catch (const trackpick::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("robot/none.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find(dir.string()), std::string::npos) << what;
    EXPECT_NE(what.find("share/trackpick/data"), std::string::npos) << what;
  }
  fs::remove_all(dir);
}

}  // namespace
