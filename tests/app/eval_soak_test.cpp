// `trackpick eval soak` as a tool (the long run itself is in docs/reliability.md): a one-part run
// of the continuous line writes a soak.json whose counts are the run's summary's and the files'
// as read back (every control-log record and recording message), its samples cover the run, and
// bad options are refused by name. About 15 s on the 2-core VM (one part, 14 s of cell time).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/record/mcap.hpp"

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

nlohmann::json load(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

std::string refusal(std::vector<std::string> args) {
  try {
    run(std::move(args));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(EvalSoak, OnePartWritesCountsThatMatchTheRunAndItsFiles) {
  const fs::path out = test::scratch_dir("eval_soak_one");
  app::exit_code() = 0;
  run({"eval", "soak", "--parts", "1", "--sample-s", "2", "--out", out.string()});
  EXPECT_EQ(app::exit_code(), 0);
  const nlohmann::json j = load(out / "soak.json");
  const nlohmann::json summary = load(out / "run" / "summary.json");
  EXPECT_TRUE(j.at("ok").get<bool>());
  EXPECT_TRUE(j.at("complete").get<bool>());
  const nlohmann::json& r = j.at("run");
  EXPECT_EQ(r.at("parts_served").get<std::size_t>(), summary.at("parts").size());
  // the run's part log: one line per part, the summary's record of it
  std::ifstream part_log(out / "run" / "parts.jsonl");
  std::size_t logged = 0;
  for (std::string line; std::getline(part_log, line); ++logged) {
    ASSERT_LT(logged, summary.at("parts").size());
    EXPECT_EQ(nlohmann::json::parse(line), summary.at("parts").at(logged));
  }
  EXPECT_EQ(logged, summary.at("parts").size());
  EXPECT_EQ(r.at("placed_correct").get<int>(), summary.at("parts_placed_correct").get<int>());
  EXPECT_EQ(r.at("missed").get<int>(), summary.at("parts_missed").get<int>());
  EXPECT_EQ(r.at("safety_stops").get<int>(), summary.at("safety_stops").get<int>());
  EXPECT_DOUBLE_EQ(r.at("sim_time_s").get<double>(), summary.at("sim_time_s").get<double>());

  // the control log: every record the writer counted is in the file, one per control cycle
  const nlohmann::json& log = j.at("control_log");
  const control::LogFileInfo info = control::read_log((out / "run" / "control.tplog").string());
  EXPECT_EQ(log.at("records_read").get<std::uint64_t>(), info.records);
  EXPECT_EQ(log.at("writer_written").get<std::uint64_t>(), info.records);
  EXPECT_EQ(log.at("dropped").get<std::uint64_t>(), 0u);
  EXPECT_NEAR(static_cast<double>(info.records), summary.at("sim_time_s").get<double>() * 1000.0,
              2.0);
  // the recording: as many messages as the session handed to the file, per channel summed
  const nlohmann::json& rec = j.at("recording");
  const record::McapFileInfo m = record::read_mcap((out / "run" / "run.mcap").string());
  EXPECT_GT(m.messages, 0u);
  EXPECT_EQ(rec.at("messages_read").get<std::uint64_t>(), m.messages);
  EXPECT_EQ(rec.at("writer_messages").get<std::uint64_t>(), m.messages);
  std::uint64_t per_channel = 0;
  for (const auto& [topic, c] : rec.at("channels").items())
    per_channel += c.at("messages").get<std::uint64_t>();
  EXPECT_EQ(per_channel, m.messages);

  // samples every 2 s of cell time and after the part: in time order, memory and files read
  const nlohmann::json& samples = j.at("samples");
  ASSERT_GE(samples.size(), 5u);
  double t = -1;
  for (const auto& x : samples) {
    EXPECT_GE(x.at("t_s").get<double>(), t);
    t = x.at("t_s").get<double>();
    EXPECT_GT(x.at("rss_kb").get<long>(), 0);
    EXPECT_GT(x.at("rss_anon_kb").get<long>(), 0);
    EXPECT_LE(x.at("rss_anon_kb").get<long>(), x.at("rss_kb").get<long>());
    EXPECT_GT(x.at("fds").get<int>(), 2);
    EXPECT_LE(x.at("trail_samples").get<std::size_t>(),
              j.at("queues").at("trail_capacity").get<std::size_t>());
  }
  EXPECT_EQ(samples.back().at("parts").get<std::size_t>(), summary.at("parts").size());
  EXPECT_LE(j.at("files").at("fds_end").get<int>(), j.at("files").at("fds_start").get<int>());
}

TEST(EvalSoak, BadOptionsAreRefusedByName) {
  const fs::path out = test::scratch_dir("eval_soak_bad");
  EXPECT_NE(
      refusal({"eval", "soak", "--record-rate", "0", "--out", out.string()}).find("--record-rate"),
      std::string::npos);
  EXPECT_NE(refusal({"eval", "soak", "--scenario", "static", "--out", out.string()})
                .find("--scenario static"),
            std::string::npos);
  EXPECT_NE(refusal({"eval", "soak", "--sample-s", "0", "--out", out.string()}).find("--sample-s"),
            std::string::npos);
  EXPECT_NE(refusal({"eval", "soak", "--spacing", "wide", "--out", out.string()}).find("--spacing"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(out / "soak.json"));
}
