// `trackpick line`: the coordinator and its robot processes over DDS on the loopback. Two robots
// share the parts of one belt, every part ends with one outcome in the line's record, none is
// picked twice; a robot killed mid-run has its parts taken downstream or recorded with that
// reason, and the line still completes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>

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

// a plant's node (the Fast DDS peer, another vendor's DDS) watches the robots' heartbeats on
// rt/trackpick/line/status, pauses the whole line on rt/trackpick/command once both run, and
// resumes it 5 s of their cell time after both hold (each says "pausing" while it finishes the
// part in hand, then "paused"; the coordinator assigns it nothing meanwhile): the parts passing
// meanwhile are recorded, the line completes
TEST(LineRun, APlantsPauseOnTheCommandTopicHoldsEveryRobotUntilResumed) {
  const fs::path dir = trackpick::test::scratch_dir("line_pause");
  trackpick::test::PeerProcess peer({TRACKPICK_FASTDDS_PEER, std::to_string(line_domain())});
  nlohmann::json j;
  std::thread line([&] { j = run_line(dir / "out", "--parts 6 --spacing 0.3"); });
  std::map<int, std::string> state;
  std::map<int, double> t;
  // the heartbeats until `done` holds for both robots, sending `command` (if any) every 100 ms
  // meanwhile (a command is a state: repeating it changes nothing); false after 300 s
  auto until = [&](const std::function<bool(int)>& done, const std::string& command) {
    for (int tick = 0; tick < 3000; ++tick) {
      for (std::string l = peer.wait_line("STATUS", 0.1); !l.empty();
           l = peer.wait_line("STATUS", 0.001)) {
        std::istringstream in(l.substr(7));
        int k = -1;
        std::string st;
        double ts = 0;
        in >> k >> st >> ts;
        state[k] = st;
        t[k] = ts;
      }
      if (state.count(0) && state.count(1) && done(0) && done(1)) return true;
      if (!command.empty()) peer.send("send " + command);
    }
    return false;
  };
  const bool running = until([&](int k) { return state[k] == "running"; }, "");
  const bool paused = running && until([&](int k) { return state[k] == "paused"; }, "pause 0");
  const double t_paused = std::max(t[0], t[1]);
  const bool held = paused && until([&](int k) { return t[k] >= t_paused + 5.0; }, "");
  const bool resumed = held && until([&](int k) { return state[k] == "running"; }, "resume 0");
  line.join();
  ASSERT_TRUE(running) << "the robots' heartbeats did not say running";
  ASSERT_TRUE(paused) << "the robots did not say paused";
  ASSERT_TRUE(held);
  ASSERT_TRUE(resumed) << "the robots did not run again";
  every_part_once(j, 6);
  for (const auto& r : j["per_robot"]) {
    EXPECT_TRUE(r["alive"].get<bool>());
    EXPECT_EQ(r["pauses"].get<int>(), 1) << r.dump();
    EXPECT_GT(r["paused_s"].get<double>(), 4.0) << r.dump();  // the 5 s after both held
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
