// `trackpick line`: the coordinator and its robot processes over DDS on the loopback. Two robots
// share the parts of one belt, every part ends with one outcome in the line's record, none is
// picked twice; a robot killed mid-run has its parts taken downstream or recorded with that
// reason, and the line still completes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "peer_process.hpp"
#include "support/scratch.hpp"

namespace {

namespace fs = std::filesystem;

// a domain of its own: tests run side by side
int line_domain() { return 150 + static_cast<int>(::getpid() % 80); }

nlohmann::json run_line(const fs::path& out, const std::string& extra) {
  const int domain = line_domain();
  const std::string cmd = fmt::format(
      "timeout 900 {} line --robots 2 --belt-speed 0.1 --seed 3 --domain {} --out {} {} > {} "
      "2>&1",
      TRACKPICK_BIN, domain, out.string(), extra, (out.parent_path() / "line.log").string());
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << cmd << "\n" << std::ifstream(out.parent_path() / "line.log").rdbuf();
  std::ifstream in(out / "summary.json");
  EXPECT_TRUE(in.good()) << "no summary.json";
  return nlohmann::json::parse(in, nullptr, false);
}

void every_part_once(const nlohmann::json& j, int fed) {
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["parts_fed"], fed);
  EXPECT_EQ(j["parts"].size(), static_cast<std::size_t>(fed));
  EXPECT_EQ(j["parts_without_outcome"], 0);
  EXPECT_EQ(j["parts_picked_twice"], 0);
  EXPECT_TRUE(j["completed"].get<bool>()) << j["stop_reason"];
  int placed = 0;
  for (const auto& p : j["parts"]) {
    EXPECT_FALSE(p["outcome"].get<std::string>().empty());
    EXPECT_LE(p["placements"].get<int>(), 1);
    if (p["outcome"] == "placed_correct") {
      ++placed;
      EXPECT_GE(p["robot"].get<int>(), 0);
    } else {
      EXPECT_FALSE(p["reason"].get<std::string>().empty()) << p.dump();
    }
  }
  EXPECT_EQ(placed, j["parts_placed_correct"].get<int>());
}

TEST(LineRun, TwoRobotsShareTheBeltAndEveryPartHasOneOutcome) {
  const fs::path dir = trackpick::test::scratch_dir("line_run");
  const nlohmann::json j = run_line(dir / "out", "--parts 6 --spacing 0.3");
  every_part_once(j, 6);
  // 6 parts 0.3 m apart are more than one robot takes (about one in three): both work
  EXPECT_GE(j["parts_placed_correct"].get<int>(), 3);
  for (const auto& r : j["per_robot"]) {
    EXPECT_TRUE(r["alive"].get<bool>());
    EXPECT_GE(r["parts_placed_correct"].get<int>(), 1) << r.dump();
  }
  EXPECT_GE(j["assignment_latency_ms"]["n"].get<int>(), 6);
  EXPECT_GT(j["assignment_latency_ms"]["p99"].get<double>(), 0.0);
  for (int k = 0; k < 2; ++k)
    EXPECT_TRUE(fs::exists(dir / "out" / fmt::format("robot_{}", k) / "summary.json"));
}

TEST(LineRun, ARobotKilledMidRunHasItsPartsTakenDownstreamOrRecorded) {
  const fs::path dir = trackpick::test::scratch_dir("line_kill");
  const nlohmann::json j = run_line(dir / "out", "--parts 6 --spacing 0.3 --kill-robot 0@16");
  every_part_once(j, 6);
  const auto& r0 = j["per_robot"][0];
  EXPECT_FALSE(r0["alive"].get<bool>());
  EXPECT_EQ(r0["stop_reason"], "its process ended");
  EXPECT_GE(r0["stopped_at_s"].get<double>(), 16.0);
  EXPECT_TRUE(j["per_robot"][1]["alive"].get<bool>());
  // every part robot 0 neither placed nor lost reached robot 1's belt: the ones that came after
  // the kill through robot 0's stretch, relayed by the coordinator
  int kept_by_0 = 0, after_kill = 0;
  for (const auto& p : j["parts"]) {
    const std::string reason = p["reason"];
    if ((p["outcome"] == "placed_correct" && p["robot"] == 0) || p["outcome"] == "lost" ||
        reason.find("at robot 0") != std::string::npos)
      ++kept_by_0;
    if (p["entry_s"].get<double>() > r0["stopped_at_s"].get<double>()) {
      ++after_kill;
      EXPECT_NE(p["outcome"], "lost") << p.dump();
    }
  }
  EXPECT_GE(after_kill, 1);
  std::ifstream in(dir / "out" / "robot_1" / "line_member.json");
  const nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(m.is_discarded());
  EXPECT_EQ(m["parts_in"].get<int>(), 6 - kept_by_0);
}

// a plant's node (the Fast DDS peer, another vendor's DDS) pauses the whole line on
// rt/trackpick/command and resumes it: every robot holds (its heartbeat says so, the coordinator
// assigns it nothing), the parts passing meanwhile are recorded, and the line completes
TEST(LineRun, APlantsPauseOnTheCommandTopicHoldsEveryRobotUntilResumed) {
  const fs::path dir = trackpick::test::scratch_dir("line_pause");
  trackpick::test::PeerProcess peer({TRACKPICK_FASTDDS_PEER, std::to_string(line_domain())});
  peer.send("send-after-ms 5000 pause 0");    // the robots are at work by then
  peer.send("send-after-ms 12000 resume 0");  // and the line is far from its end
  const nlohmann::json j = run_line(dir / "out", "--parts 6 --spacing 0.3");
  every_part_once(j, 6);
  for (const auto& r : j["per_robot"]) {
    EXPECT_TRUE(r["alive"].get<bool>());
    EXPECT_EQ(r["pauses"].get<int>(), 1) << r.dump();
    EXPECT_GT(r["paused_s"].get<double>(), 0.5) << r.dump();
  }
  for (int k = 0; k < 2; ++k) {
    std::ifstream in(dir / "out" / fmt::format("robot_{}", k) / "log.txt");
    std::ostringstream log;
    log << in.rdbuf();
    EXPECT_NE(log.str().find("pause command"), std::string::npos) << k;
    EXPECT_NE(log.str().find("resume command"), std::string::npos) << k;
  }
}

}  // namespace
