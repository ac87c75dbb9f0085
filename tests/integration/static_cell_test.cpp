// The static cell end to end on the simulated cell (issue #7): parts of the three types in random
// order and yaw are recognized and placed on their platforms without collision or safety stop;
// an interrupted run leaves a valid summary; bad options are refused. (The 50-part benchmark run
// is `trackpick run --parts 50 --seed 1`; its figures are in the README.)
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "support/scratch.hpp"
#include "support/seed.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

std::filesystem::path out_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("tp_run_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

// issue #7's acceptance: 10 parts of the three types in random order and yaw -> >= 9 placed on the
// right platform, no collision, no safety stop
TEST(StaticCell, TenPartsOfThreeTypesArePlacedOnTheirPlatformsWithoutCollisionOrSafetyStop) {
  RunOptions o;
  o.parts = 10;
  o.seed = trackpick::test::test_seed(1);
  o.out_dir = out_dir("ten").string();
  o.report = true;
  RunArtifacts art;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, &art);
  std::set<std::string> types;
  for (const auto& p : s.parts) types.insert(p.true_type);
  EXPECT_EQ(types.size(), 3u) << "the feeder must bring all three types";
  EXPECT_EQ(static_cast<int>(s.parts.size()), 10);
  EXPECT_GE(s.parts_placed_correct, 9);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type);
    if (p.outcome != PartOutcome::placed_correct) continue;
    EXPECT_EQ(p.recognized_type, p.true_type);
    EXPECT_GT(p.cycle_s, 1.0);
  }
  // the summary on disk is the returned one, and the report exists
  std::ifstream in(art.summary_json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["parts_placed_correct"], s.parts_placed_correct);
  EXPECT_EQ(j["seed"], o.seed);
  EXPECT_TRUE(std::filesystem::exists(art.report_html));
  EXPECT_TRUE(std::filesystem::exists(art.control_log));
  std::filesystem::remove_all(o.out_dir);
}

// the line cell (data/line_cell.yaml): the platforms beside the belt, the belt restarted while the
// arm goes back; every part fed reaches the sensor and is placed on its platform, no part is
// touched, no collision, no safety stop, and the belt runs again before the arm is home (the cycle,
// sensor to restart, ends before the record: the placement looked up after the way back)
TEST(StaticCell, TheLineCellPlacesItsPartsBesideTheBeltWithoutCollision) {
  RunOptions o;
  o.parts = 4;
  o.seed = trackpick::test::test_seed(1);
  o.config = robot::data_path("line_cell.yaml");
  o.out_dir = out_dir("line").string();
  o.report = false;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {});
  EXPECT_FALSE(s.interrupted) << s.stop_reason;
  EXPECT_EQ(static_cast<int>(s.parts.size()), 4);
  EXPECT_EQ(s.parts_placed_correct, 4);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.part_contacts, 0);
  EXPECT_EQ(s.safety_stops, 0);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type);
    ASSERT_FALSE(p.states.empty());
    EXPECT_GT(p.cycle_s, 0.0);
    EXPECT_LT(p.arrival_s + p.cycle_s, p.states.back().t_s);  // restarted before the way back ended
  }
  std::filesystem::remove_all(o.out_dir);
}

// issue #24's acceptance 3: the static job with a 6-joint industrial arm from its URDF (the UR5e,
// data/robot/ur5e.urdf) in place of the 7-joint iCeiRA arm, on the same cell; and the same arm
// commanded in position (its drives' own servo closes the loop). 2 parts each (the 50-part figures
// are `trackpick run --robot data/robot/ur5e.urdf --parts 50 --seed 1`).
TEST(StaticCell, TheSixJointUr5eFromItsUrdfPlacesPartsInTorqueAndPositionMode) {
  for (const char* mode : {"torque", "position"}) {
    SCOPED_TRACE(mode);
    RunOptions o;
    o.parts = 2;
    o.seed = trackpick::test::test_seed(1);
    o.robot = robot::data_path("robot/ur5e.urdf");
    o.out_dir = trackpick::test::scratch_dir(std::string("ur5e_") + mode).string();
    o.report = false;
    o.record_rate_hz = 0;
    const std::string m = mode;
    const BackendFactory factory = [m](const model::CellConfig& cell,
                                       const BackendRequest& request) {
      model::CellConfig c = cell;
      c.robot_command_mode = m;
      return simcell::sim_backend_factory()(c, request);
    };
    const RunSummary s = run_cell(o, factory, nullptr, {});
    EXPECT_FALSE(s.interrupted) << s.stop_reason;
    EXPECT_EQ(static_cast<int>(s.parts.size()), 2);
    EXPECT_EQ(s.parts_placed_correct, 2);
    EXPECT_EQ(s.collisions, 0);
    EXPECT_EQ(s.safety_stops, 0);
    std::filesystem::remove_all(o.out_dir);
  }
}

TEST(StaticCell, AnInterruptedRunLeavesAValidSummaryOfWhatWasDone) {
  RunOptions o;
  o.parts = 50;
  o.seed = 1;
  o.out_dir = out_dir("interrupt").string();
  o.report = false;
  std::atomic<bool> stop{false};
  const RunSummary s =
      run_cell(o, simcell::sim_backend_factory(), &stop, [&](const RunSummary& sum) {
        if (!sum.parts.empty()) stop = true;  // Ctrl-C after the first part
      });
  EXPECT_TRUE(s.interrupted);
  EXPECT_GE(s.parts.size(), 1u);
  EXPECT_LT(static_cast<int>(s.parts.size()), 50);
  std::ifstream in(std::filesystem::path(o.out_dir) / "summary.json");
  const auto j = nlohmann::json::parse(in);  // valid JSON
  EXPECT_TRUE(j["interrupted"].get<bool>());
  EXPECT_EQ(j["parts"].size(), s.parts.size());
  std::filesystem::remove_all(o.out_dir);
}

// The re-grasp path of issue #9 in the cell: grasps closed turned by up to 12 deg (fault
// injection) and every skewed verdict re-grasped rather than turned out at the place pose
// (--max-yaw-correction-deg 0). A re-grasped part is put back on the stopped belt, looked at and
// grasped anew (each grasp checked again) until placed or out of grasp attempts, when it is let
// pass on the belt; its put-back breaks the light beam again, which must not register a new part.
// (Seed 3 re-grasps its second part, a bracket, twice; another seed may re-grasp none.)
TEST(StaticCell, ASkewedGraspIsPutBackAndGraspedAnew) {
  RunOptions o;
  o.parts = 3;
  o.seed = 3;
  o.grasp_yaw_error_deg = 12.0;
  o.max_yaw_correction_deg = 0.0;
  o.out_dir = out_dir("regrasp").string();
  o.report = false;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {});
  EXPECT_EQ(static_cast<int>(s.parts.size()), 3) << "one record per part fed: no phantom arrival";
  int regrasped = 0;
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.verification +
                 " / " + p.failure);
    if (p.grasp_attempts < 2 || p.verification.find("skewed") == std::string::npos) continue;
    ++regrasped;
    // every grasp was checked: one verdict per grasp
    int verdicts = 1;
    for (std::size_t k = p.verification.find(", "); k != std::string::npos;
         k = p.verification.find(", ", k + 2))
      ++verdicts;
    EXPECT_EQ(verdicts, p.grasp_attempts);
    if (p.outcome !=
        PartOutcome::placed_correct) {  // out of attempts: left on the belt, not dropped
      EXPECT_EQ(p.outcome, PartOutcome::passed);
      EXPECT_NE(p.failure.find("regrasp"), std::string::npos);
    }
  }
  EXPECT_GE(regrasped, 1) << "no part was re-grasped: the test does not exercise the path";
  EXPECT_GE(s.grasp_retries, regrasped);
  EXPECT_EQ(s.parts_dropped, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  std::filesystem::remove_all(o.out_dir);
}

TEST(StaticCell, BadOptionsAreRefusedWithAClearMessage) {
  RunOptions o;
  o.out_dir = out_dir("bad").string();
  o.scenario = Scenario::eye_in_hand;
  o.strategy = "chase";  // neither thesis nor rendezvous
  EXPECT_THROW(validate_run_options(o), Error);
  o.strategy = "thesis";  // both strategies run in both tracking scenarios
  EXPECT_NO_THROW(validate_run_options(o));
  o.strategy = "rendezvous";
  o.scenario = Scenario::static_fetch;
  o.parts = 0;
  EXPECT_THROW(validate_run_options(o), Error);
  o.parts = 3;
  o.max_yaw_correction_deg = -1.0;
  EXPECT_THROW(validate_run_options(o), Error);
  o.max_yaw_correction_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate_run_options(o), Error);
  o.max_yaw_correction_deg = 30.0;
  o.config = "/no/such/cell.yaml";
  try {
    validate_run_options(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/cell.yaml"), std::string::npos);
  }
  o.config.clear();
  // an output path that is a file
  const auto file =
      std::filesystem::temp_directory_path() / ("tp_run_file_" + std::to_string(::getpid()));
  std::ofstream(file) << "x";
  o.out_dir = file.string();
  try {
    validate_run_options(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a folder"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace trackpick::cell
