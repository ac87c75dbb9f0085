// The tracking cell under the faults of issue #8 (`--faults drop=0.3,latency=0.1,belt=0.3,
// extrinsic=0.005/1`): a short eye-to-hand run keeps every part clear of a limit violation (the
// core's safety stop: joint limits, speeds, workspace, collisions) and of the belt (no collision
// episode), whatever it grasps; the summary records the faults as applied (frames dropped, belt
// factors, the extrinsic error of the Kinect pose used). The success rate under faults is measured
// by `trackpick eval tracking --faults` (README).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "support/scratch.hpp"
#include "support/seed.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

TEST(FaultsCell, EyeToHandUnderAllFaultsNeverViolatesALimitNorTouchesTheBelt) {
  RunOptions o;
  o.scenario = Scenario::eye_to_hand;
  o.strategy = "rendezvous";
  o.belt_speed_mps = 0.10;
  o.parts = 2;
  o.seed = trackpick::test::test_seed(1);
  o.faults = "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1";
  o.out_dir = (std::filesystem::temp_directory_path() / ("tp_faults_" + std::to_string(::getpid())))
                  .string();
  o.report = false;
  RunArtifacts art;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, &art);
  EXPECT_EQ(static_cast<int>(s.parts.size()), o.parts);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
    if (p.peak_tool_speed_mps >= 0) {
      EXPECT_LE(p.peak_tool_speed_mps,
                0.5 * 1.05);  // the tool limit (table 4-1), 5 % measurement slack
    }
  }
  // the faults as applied
  const FaultRecord& f = s.faults;
  EXPECT_EQ(f.spec, "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1");
  EXPECT_EQ(f.seed, o.seed);
  ASSERT_GT(f.kinect_frames, 100u);
  EXPECT_NEAR(static_cast<double>(f.kinect_dropped) / static_cast<double>(f.kinect_frames), 0.3,
              0.1);
  EXPECT_GE(f.belt_factor_min, 0.7 - 1e-9);
  EXPECT_LE(f.belt_factor_max, 1.3 + 1e-9);
  EXPECT_GT(f.belt_factor_max - f.belt_factor_min, 0.1)
      << "the belt speed changed during the tracks";
  EXPECT_NEAR(f.extrinsic_applied_mm, 5.0, 1e-6);
  EXPECT_NEAR(f.extrinsic_applied_deg, 1.0, 1e-6);
  std::ifstream in(art.summary_json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["faults"]["spec"], f.spec);
  EXPECT_DOUBLE_EQ(j["faults"]["latency_s"].get<double>(), 0.1);
  std::filesystem::remove_all(o.out_dir);
}

TEST(FaultsCell, EyeInHandUnderAllFaultsGraspsAfterThreeFusedWebcamUpdates) {
  RunOptions o;
  o.scenario = Scenario::eye_in_hand;
  o.belt_speed_mps = 0.05;
  o.velocity_ratio = 1.4;  // issue #8's acceptance setting
  o.parts = 2;
  o.seed = trackpick::test::test_seed(1);
  o.faults = "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1";
  o.out_dir =
      (std::filesystem::temp_directory_path() / ("tp_faults_eih_" + std::to_string(::getpid())))
          .string();
  o.report = false;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, nullptr);
  EXPECT_EQ(static_cast<int>(s.parts.size()), o.parts);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  EXPECT_GE(s.parts_placed_correct, 1);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
    // a webcam frame the filter's gate refused is no tracking update (seed 1 part 8 went down on
    // two)
    if (p.outcome == PartOutcome::placed_correct) {
      EXPECT_GE(p.webcam_updates, 3);
    }
  }
  EXPECT_NEAR(s.faults.extrinsic_applied_deg, 1.0, 1e-6);
  std::filesystem::remove_all(o.out_dir);
}

TEST(FaultsCell, BadFaultSpecsAreRefusedBeforeTheRun) {
  RunOptions o;
  o.out_dir =
      (std::filesystem::temp_directory_path() / ("tp_faults_bad_" + std::to_string(::getpid())))
          .string();
  o.scenario = Scenario::eye_to_hand;
  o.faults = "drop=0.3,latency=2";
  try {
    validate_run_options(o);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("latency"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[0, 0.5] s"), std::string::npos) << e.what();
  }
  o.faults = "none";
  EXPECT_NO_THROW(validate_run_options(o));
  std::filesystem::remove_all(o.out_dir);
}

// A timed device fault (issue #29): the safety stop input trips while part 1 is tracked (its
// track runs from about 6.4 s to 8.7 s at seed 1). Part 1 ends with a recorded cause, the cell
// resets the core and recovers, part 2 is handled; no part is missing from the record.
TEST(FaultsCell, ASafetyStopMidTrackEndsThePartAndTheCellGoesOn) {
  RunOptions o;
  o.scenario = Scenario::eye_to_hand;
  o.parts = 2;
  o.seed = 1;  // the fault time is taken from this seed's timeline
  o.faults = "safety_stop=7.5";
  o.out_dir = trackpick::test::scratch_dir("faults_safety_stop").string();
  o.report = false;
  o.record_rate_hz = 0;
  RunArtifacts art;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, &art);
  EXPECT_FALSE(s.interrupted) << s.stop_reason;
  ASSERT_EQ(static_cast<int>(s.parts.size()), 2);
  EXPECT_EQ(s.parts_fed, 2) << "every part fed has its record";
  EXPECT_GE(s.safety_stops, 1);
  EXPECT_EQ(s.collisions, 0);
  const PartRecord& p1 = s.parts[0];
  EXPECT_NE(p1.outcome, PartOutcome::placed_correct) << "the stop hit part 1";
  EXPECT_NE(p1.outcome, PartOutcome::pending);
  EXPECT_EQ(p1.cause, FailureCause::safety_stop) << p1.failure;
  const PartRecord& p2 = s.parts[1];
  EXPECT_EQ(p2.outcome, PartOutcome::placed_correct) << "the cell recovered: " << p2.failure;
  EXPECT_EQ(s.faults.spec, "safety_stop=7.5");
  std::ifstream in(art.summary_json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["parts"].size(), 2u);
  EXPECT_EQ(j["faults"]["spec"], "safety_stop=7.5");
  std::filesystem::remove_all(o.out_dir);
}

// A gripper fault code just before part 1's grasp closes (seed 1: the track runs 6.4-8.7 s, the
// close at about 8.1 s): part 1 ends as a gripper failure (not a grasp of nothing), the cell resets
// and re-activates the gripper, and part 2 is placed.
TEST(FaultsCell, AGripperFaultCodeFailsOnePartAndTheGripperIsResetForTheNext) {
  RunOptions o;
  o.scenario = Scenario::eye_to_hand;
  o.parts = 2;
  o.seed = 1;
  o.faults = "gripper_fault=7.5";
  o.out_dir = trackpick::test::scratch_dir("faults_gripper_fault").string();
  o.report = false;
  o.record_rate_hz = 0;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, nullptr);
  EXPECT_FALSE(s.interrupted) << s.stop_reason;
  ASSERT_EQ(static_cast<int>(s.parts.size()), 2);
  EXPECT_EQ(s.parts_fed, 2);
  EXPECT_EQ(s.parts[0].cause, FailureCause::gripper_failed) << s.parts[0].failure;
  EXPECT_NE(s.parts[0].outcome, PartOutcome::pending);
  EXPECT_EQ(s.parts[1].outcome, PartOutcome::placed_correct)
      << "the gripper works again: " << s.parts[1].failure;
  std::filesystem::remove_all(o.out_dir);
}

}  // namespace
}  // namespace trackpick::cell
