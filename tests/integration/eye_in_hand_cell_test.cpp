// The eye-in-hand cell end to end on the simulated cell (issue #8, thesis §6.3): parts recognized
// at the light sensor are followed from overhead on the moving belt with the wrist webcam (at
// least three tracking updates each, the Hough belt edge for the gripper's yaw, the aim-off
// pose modification), grasped on the fly, checked and placed on their type's platform, without
// collision or safety stop. (The success rate against the belt speed is measured by the runs in
// the README.)
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "support/seed.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

TEST(EyeInHandCell, TracksPartsWithTheWristWebcamAndPlacesThemFromTheMovingBelt) {
  RunOptions o;
  o.scenario = Scenario::eye_in_hand;
  o.belt_speed_mps = 0.05;
  o.parts = 2;
  o.seed = trackpick::test::test_seed(1);
  o.out_dir =
      (std::filesystem::temp_directory_path() / ("tp_eih_" + std::to_string(::getpid()))).string();
  std::filesystem::remove_all(o.out_dir);
  o.report = false;
  RunArtifacts art;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, &art);
  EXPECT_EQ(static_cast<int>(s.parts.size()), o.parts);
  EXPECT_GE(s.parts_placed_correct, 1);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.strategy, "rendezvous");
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
    if (p.outcome != PartOutcome::placed_correct) continue;
    EXPECT_GE(p.webcam_updates, 3);     // "three times on tracking" before the grasp
    EXPECT_GT(p.grasp_travel_m, 0.01);  // grasped downstream of the light sensor
    EXPECT_LE(p.peak_tool_speed_mps,
              0.5 * 1.05);  // the tool limit (table 4-1), 5 % measurement slack
  }
  std::ifstream in(art.summary_json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["scenario"], "eye-in-hand");
  ASSERT_EQ(j["parts"].size(), s.parts.size());
  EXPECT_EQ(j["parts"][0]["webcam_updates"].get<int>(), s.parts[0].webcam_updates);
  std::filesystem::remove_all(o.out_dir);
}

}  // namespace
}  // namespace trackpick::cell
