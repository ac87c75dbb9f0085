#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "trackpick/cell/run_summary.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::cell {
namespace {

std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("tp_cell_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

RunSummary example() {
  RunSummary s;
  s.scenario = Scenario::static_fetch;
  s.seed = 42;
  s.parts_requested = 4;
  s.parts_fed = 4;
  s.parts_picked = 3;
  s.collisions = 0;
  const PartOutcome outcomes[] = {PartOutcome::placed_correct, PartOutcome::placed_correct,
                                  PartOutcome::passed, PartOutcome::dropped};
  for (int i = 0; i < 4; ++i) {
    PartRecord p;
    p.index = i + 1;
    p.true_type = i % 2 ? "hub" : "bracket";
    p.recognized_type = p.true_type;
    p.outcome = outcomes[i];
    p.cycle_s = 10.0 + i;
    p.translation_error_mm = i == 2 ? -1.0 : 1.5;
    if (i == 2) record_failure(s, p, FailureCause::not_recognized, "unknown or low confidence");
    if (i == 3) record_failure(s, p, FailureCause::object_lost, "");
    s.parts.push_back(p);
  }
  return s;
}

TEST(RunSummary, CountsFollowThePartRecords) {
  RunSummary s = example();
  finalize_counts(s);
  EXPECT_EQ(s.parts_placed_correct, 2);
  EXPECT_EQ(s.parts_missed, 1);  // the part let pass
  EXPECT_EQ(s.parts_dropped, 1);
  EXPECT_DOUBLE_EQ(s.mean_cycle_s, 10.5);  // mean over the parts placed correctly only
}

TEST(RunSummary, JsonHasTheDocumentedKeysAndValues) {
  RunSummary s = example();
  finalize_counts(s);
  const auto j = nlohmann::json::parse(summary_json(s));
  for (const char* key :
       {"scenario", "seed", "parts_fed", "parts_picked", "parts_placed_correct", "parts_missed",
        "grasp_retries", "safety_stops", "collisions", "mean_cycle_s", "failures"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["scenario"], "static");
  EXPECT_EQ(j["seed"], 42);
  EXPECT_EQ(j["parts_placed_correct"], 2);
  // failures counted by cause, the detail kept on the part
  EXPECT_EQ(j["failures"].size(), 2u);
  EXPECT_EQ(j["failures"]["not_recognized"], 1);
  EXPECT_EQ(j["failures"]["object_lost"], 1);
  EXPECT_EQ(j["parts"][2]["cause"], "not_recognized");
  EXPECT_EQ(j["parts"][2]["failure"], "unknown or low confidence");
  EXPECT_EQ(j["parts"][3]["failure"], "object_lost");  // no detail: the cause's name
  EXPECT_TRUE(j["parts"][0]["cause"].is_null());
  ASSERT_EQ(j["parts"].size(), 4u);
  EXPECT_EQ(j["parts"][3]["outcome"], "dropped");
  EXPECT_TRUE(j["parts"][2]["translation_error_mm"].is_null());  // unknown, not a fake 0
}

TEST(RunSummary, EveryFailureCauseHasItsOwnName) {
  std::set<std::string> names;
  for (int c = 0; c <= static_cast<int>(FailureCause::paused); ++c) {
    const std::string n = to_string(static_cast<FailureCause>(c));
    EXPECT_NE(n, "?") << c;
    EXPECT_TRUE(names.insert(n).second) << n;
  }
  EXPECT_TRUE(is_missed(FailureCause::window_too_short));
  EXPECT_TRUE(is_missed(FailureCause::passed_exit));
  EXPECT_FALSE(is_missed(FailureCause::not_recognized));
}

TEST(RunSummary, WriteReplacesTheFileWholeAndNamesAnUnwritablePath) {
  const auto dir = temp_dir("summary");
  const auto path = dir / "summary.json";
  RunSummary s = example();
  write_summary(path, s);
  s.parts_fed = 7;
  write_summary(path, s);
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["parts_fed"], 7);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);  // no temporary left behind
  try {
    write_summary(dir / "no_such_dir" / "summary.json", s);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_dir"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(RunSummary, ThePartLogHasOneLinePerPartEqualToTheSummarysRecordAndNamesAnUnwritablePath) {
  const auto dir = temp_dir("part_log");
  const auto path = dir / "parts.jsonl";
  RunSummary s = example();
  s.scenario = Scenario::eye_in_hand;  // the tracking and eye-in-hand fields too
  s.parts[1].states = {{PartState::arrived, 1.0}, {PartState::track, 2.5}};
  {
    PartLog log(path);
    for (const PartRecord& p : s.parts) log.append(p, s.scenario);
    EXPECT_EQ(log.lines(), s.parts.size());
    // each line is on disk once appended (a run that ends anyhow keeps it)
    std::ifstream now(path);
    std::size_t lines = 0;
    for (std::string line; std::getline(now, line);) ++lines;
    EXPECT_EQ(lines, s.parts.size());
  }
  const auto summary = nlohmann::json::parse(summary_json(s));
  std::ifstream in(path);
  std::size_t k = 0;
  for (std::string line; std::getline(in, line); ++k) {
    ASSERT_LT(k, summary["parts"].size());
    EXPECT_EQ(nlohmann::json::parse(line), summary["parts"][k]) << "line " << k + 1;
  }
  EXPECT_EQ(k, s.parts.size());
  EXPECT_EQ(summary["parts"][1]["states"][1]["state"], "track");
  try {
    PartLog bad(dir / "no_such_dir" / "parts.jsonl");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_dir"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(RunSummary, ScenarioNamesRoundTripAndUnknownOnesAreRefused) {
  for (auto sc : {Scenario::static_fetch, Scenario::eye_to_hand, Scenario::eye_in_hand})
    EXPECT_EQ(parse_scenario(to_string(sc)), sc);
  try {
    (void)parse_scenario("dynamic");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dynamic"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("eye-to-hand"),
              std::string::npos);  // lists the valid ones
  }
}

}  // namespace
}  // namespace trackpick::cell

// issue #25: a recognition that found a symmetric equivalent of the part is not reported off by
// where the equivalent's origin went
TEST(RunSummaryTest, TranslationErrorIsTheMinimumOverSymmetricEquivalents) {
  using trackpick::Pose;
  trackpick::perception::Symmetry sym;
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  sym.discrete = {Eigen::Matrix3d::Identity(), flip};
  const Eigen::Vector3d com(0.05, 0.01, 0.0);  // origin 5 cm off the centre of mass
  Pose T_true = Pose::Identity();
  T_true.translation() = Eigen::Vector3d(0.4, -0.2, 0.1);
  T_true.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  // the symmetric equivalent: rotated by `flip` about the COM, 0.3 mm off
  Pose about_com = Pose::Identity();
  about_com.linear() = flip;
  about_com.translation() = com - flip * com;
  Pose T_est = T_true * about_com;
  T_est.translation() += Eigen::Vector3d(0.0003, 0, 0);
  const double plain = (T_est.translation() - T_true.translation()).norm();
  EXPECT_GT(plain, 0.09);  // the origins are ~10 cm apart
  EXPECT_NEAR(trackpick::cell::symmetric_translation_error(sym, com, T_est, T_true), 0.0003, 1e-9);
  // without the symmetry it is the plain distance
  EXPECT_NEAR(trackpick::cell::symmetric_translation_error({}, com, T_est, T_true), plain, 1e-12);
  // a continuous symmetry about z through the COM: any angle is an equivalent
  trackpick::perception::Symmetry round;
  round.continuous = true;
  round.axis = Eigen::Vector3d::UnitZ();
  for (double angle : {0.7, 2.0, -1.1}) {
    Pose turn = Pose::Identity();
    turn.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    turn.translation() = com - turn.linear() * com;
    Pose est = T_true * turn;
    est.translation() += T_true.linear() * Eigen::Vector3d(0, 0, 0.002);  // 2 mm along the axis
    EXPECT_NEAR(trackpick::cell::symmetric_translation_error(round, com, est, T_true), 0.002, 1e-9);
    // the point of the true part the estimate stands for: the turned origin (the report's
    // tracked point)
    const Eigen::Vector3d b = trackpick::cell::symmetric_equivalent_origin(round, com, est, T_true);
    EXPECT_NEAR((b - turn.translation()).norm(), 0.0, 1e-9) << angle;
  }
  // the flipped equivalent's origin, in the true part's frame: com + flip (0 - com)
  const Eigen::Vector3d b = trackpick::cell::symmetric_equivalent_origin(sym, com, T_est, T_true);
  EXPECT_NEAR((b - (com - flip * com)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(trackpick::cell::symmetric_equivalent_origin({}, com, T_est, T_true).norm(), 0.0,
              1e-12);  // no symmetry: the part's own origin
}
