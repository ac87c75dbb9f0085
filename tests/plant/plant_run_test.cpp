// The job through the real drivers against the plant server: `trackpick plant` and
// `trackpick run --config data/plant_cell.yaml` (under libfreenect's replay library) as two
// processes. The plant's truth says where the parts went; killing the plant mid-run must end
// the client's run with the device fault named, without hanging.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/scratch.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/model/cell_config.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const char* kCell = "data/plant_cell.yaml";
const char* kKinectDir = "/tmp/trackpick-plant/kinect";

// a child process with stdout and stderr in a file; killed by the destructor if still running
class Child {
 public:
  Child(const std::vector<std::string>& argv, const fs::path& log, bool replay) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      if (replay) {  // what the `fakenect` wrapper script sets
        ::setenv("FAKENECT_PATH", kKinectDir, 1);
        ::setenv("LD_LIBRARY_PATH", TRACKPICK_FAKENECT_LIBDIR, 1);
      }
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      (void)wait(60);
    }
  }
  // the exit status, or -1 when it did not end within `timeout_s`
  int wait(double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (pid_ > 0) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (Clock::now() > end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return -1;
  }
  void signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }

 private:
  pid_t pid_ = -1;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

bool wait_for_text(const fs::path& log, const std::string& text, double timeout_s) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Clock::now() < end) {
    if (slurp(log).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

nlohmann::json truth_of(const fs::path& dir) {
  const std::string t = slurp(dir / "truth.json");
  return t.empty() ? nlohmann::json() : nlohmann::json::parse(t);
}

Child start_plant(const fs::path& dir, int parts) {
  return Child(
      {
          TRACKPICK_BIN,
          "plant",
          "--config",
          kCell,
          "--seed",
          "1",
          "--parts",
          std::to_string(parts),
          "--out",
          (dir / "plant").string(),
          "--kinect-dir",
          kKinectDir,
      },
      dir / "plant.log", false);
}

Child start_run(const fs::path& dir, int parts) {
  return Child({TRACKPICK_BIN, "run", "--config", kCell, "--scenario", "static", "--parts",
                std::to_string(parts), "--seed", "1", "--out", (dir / "run").string()},
               dir / "run.log", true);
}

TEST(PlantRun, TheStaticJobThroughTheDriversPlacesThePartsOnTheirPlatforms) {
  const fs::path dir = trackpick::test::scratch_dir("plant_static");
  Child plant = start_plant(dir, 2);
  ASSERT_TRUE(wait_for_text(dir / "plant.log", "READY", 120)) << slurp(dir / "plant.log");
  Child run = start_run(dir, 2);
  const int status = run.wait(780);
  plant.signal(SIGTERM);
  ASSERT_EQ(plant.wait(60), 0) << slurp(dir / "plant.log");
  ASSERT_EQ(status, 0) << slurp(dir / "run.log");

  // the plant's truth: every part placed lies on the platform the sequence names for its type
  const trackpick::model::CellConfig cell = trackpick::model::load_cell_config(kCell);
  const trackpick::cell::SequenceConfig seq = trackpick::cell::load_sequence_config(kCell, cell);
  const nlohmann::json truth = truth_of(dir / "plant");
  ASSERT_TRUE(truth.contains("placements")) << slurp(dir / "plant.log");
  EXPECT_GE(truth["placements"].size(), 1u) << slurp(dir / "run.log");
  for (const auto& p : truth["placements"]) {
    const trackpick::cell::PlaceSpot* spot = seq.spot(p["type"].get<std::string>());
    ASSERT_NE(spot, nullptr) << p.dump();
    EXPECT_EQ(p["platform"].get<std::string>(), spot->platform) << p.dump();
  }
  EXPECT_EQ(truth["watchdog_stops"].get<int>(), 0);
  EXPECT_GT(truth["commands"].get<long>(), 1000) << "the arm followed the client's commands";
  EXPECT_GT(truth["kinect_frames"].get<long>(), 0);
  EXPECT_GT(truth["webcam_frames"].get<long>(), 0);
  // the client's own account: as many parts placed as the plant saw placed
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
  EXPECT_EQ(summary["parts_placed_correct"].get<int>(),
            static_cast<int>(truth["placements"].size()))
      << summary.dump();
}

TEST(PlantRun, ThePlantKilledMidRunEndsTheRunWithTheDeviceFaultNamed) {
  const fs::path dir = trackpick::test::scratch_dir("plant_killed");
  Child plant = start_plant(dir, 5);
  ASSERT_TRUE(wait_for_text(dir / "plant.log", "READY", 120)) << slurp(dir / "plant.log");
  Child run = start_run(dir, 5);
  // killed once the arm follows the client's commands and a few seconds of the job passed
  const auto end = Clock::now() + std::chrono::minutes(10);
  bool running = false;
  while (!running && Clock::now() < end) {
    const nlohmann::json t = truth_of(dir / "plant");
    running = t.contains("commands") && t["commands"].get<long>() > 5000;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_TRUE(running) << slurp(dir / "plant.log") << slurp(dir / "run.log");
  plant.signal(SIGKILL);
  const int status = run.wait(120);
  ASSERT_NE(status, -1) << "the run hangs after the plant died:\n" << slurp(dir / "run.log");
  EXPECT_NE(status, 0);
  const std::string log = slurp(dir / "run.log");
  EXPECT_NE(log.find("real devices: "), std::string::npos) << log;
  EXPECT_NE(log.find(" fault: "), std::string::npos) << log;
}

}  // namespace
