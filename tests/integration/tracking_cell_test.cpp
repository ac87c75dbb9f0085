// The eye-to-hand cell end to end on the simulated cell (issue #8): parts recognized at the light
// sensor are tracked with the Kinect while the belt moves, grasped on the fly and placed on their
// type's platform, without collision, safety stop (a joint-limit, speed, workspace or collision
// violation stops the core) or a tool speed above the tool limit; bad options are refused. (The
// success rate against the belt speed is measured by the runs in the README.)
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "support/seed.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

std::filesystem::path out_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("tp_track_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

// `min_placed`: parts that must be placed of `parts` (the success rate itself is measured by the
// evaluation runs; here the safety properties hold for every part, placed or missed). A
// `velocity_ratio` cap > 0 must hold for every part: the peak measured tool speed while tracking
// within 2 % of cap x belt speed (the servo's following error at the cap: up to 1.3 % measured)
RunSummary run_and_check(const std::string& strategy, double belt_speed, int parts, int min_placed,
                         double velocity_ratio = 0, Scenario scenario = Scenario::eye_to_hand) {
  RunOptions o;
  o.scenario = scenario;
  o.strategy = strategy;
  o.belt_speed_mps = belt_speed;
  o.parts = parts;
  o.velocity_ratio = velocity_ratio;
  o.seed = trackpick::test::test_seed(1);
  o.out_dir = out_dir(strategy).string();
  o.report = false;
  RunArtifacts art;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, &art);
  EXPECT_EQ(static_cast<int>(s.parts.size()), parts);
  EXPECT_GE(s.parts_placed_correct, min_placed);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.strategy, strategy);
  EXPECT_DOUBLE_EQ(s.belt_speed_mps, belt_speed);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
    if (p.outcome != PartOutcome::placed_correct) continue;
    EXPECT_EQ(p.recognized_type, p.true_type);
    // grasped on the moving belt: downstream of the light sensor, with the tool moving
    EXPECT_GT(p.grasp_travel_m, 0.01);
    EXPECT_GT(p.peak_tool_speed_mps, 0.5 * belt_speed);
    EXPECT_LE(p.peak_tool_speed_mps,
              0.5 * 1.05);  // the tool limit (table 4-1), 5 % measurement slack
    // the belt stops once the held part is lifted 1 cm clear (TrackingCell::BeltStopOnLift): its
    // travel from the lift's start is that rise and the belt's stop, 0.2-0.25 s of belt speed
    // measured; running on through the whole lift, ~0.6 s
    EXPECT_GE(p.belt_travel_lifting_m, 0.0);
    EXPECT_LE(p.belt_travel_lifting_m, 0.35 * belt_speed);
  }
  if (velocity_ratio > 0)
    for (const auto& p : s.parts) {
      SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
      EXPECT_LE(p.peak_tool_speed_mps, 1.02 * velocity_ratio * belt_speed);
    }
  EXPECT_GT(s.velocity_ratio, 0.0);
  std::ifstream in(art.summary_json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["scenario"], scenario == Scenario::eye_to_hand ? "eye-to-hand" : "eye-in-hand");
  EXPECT_EQ(j["strategy"], strategy);
  EXPECT_DOUBLE_EQ(j["belt_speed_mps"].get<double>(), belt_speed);
  EXPECT_DOUBLE_EQ(j["velocity_ratio"].get<double>(), s.velocity_ratio);
  if (!s.parts.empty() && s.parts[0].belt_travel_lifting_m >= 0) {
    EXPECT_DOUBLE_EQ(j["parts"][0]["belt_travel_lifting_m"].get<double>(),
                     s.parts[0].belt_travel_lifting_m);
  }
  std::filesystem::remove_all(o.out_dir);
  return s;
}

TEST(TrackingCell, RendezvousGraspsAPartFromTheMovingBeltAndPlacesItOnItsPlatform) {
  run_and_check("rendezvous", 0.10, 2, 1);
}

// the thesis strategy at the thesis's working ratio: the cap holds as for the rendezvous (the
// close used to start with the arm at rest and catch the part up at the cap while the fingers
// closed: 1.44-1.56 measured on seed 1's first parts)
TEST(TrackingCell, ThesisStrategyGraspsFromTheMovingBeltWithinTheVelocityRatioCap) {
  run_and_check("thesis", 0.10, 2, 2, 1.4);
}

// eye in hand: the strike after the webcam updates (Fig. 7.8), the same cap
TEST(TrackingCell, ThesisStrategyEyeInHandStrikesAfterTheWebcamUpdatesWithinTheCap) {
  const RunSummary s = run_and_check("thesis", 0.05, 2, 2, 1.4, Scenario::eye_in_hand);
  for (const auto& p : s.parts)
    if (p.outcome == PartOutcome::placed_correct) {
      EXPECT_GE(p.webcam_updates, 3);
    }
}

// the continuous line: the belt never stops; every part fed has a record that ends in a final
// state (placed, or let pass with its reason); the placed ones were recognized and grasped on the
// moving belt and lifted with the belt running on
void check_continuous_line(Scenario scenario) {
  RunOptions o;
  o.scenario = scenario;
  o.continuous = true;
  o.belt_speed_mps = 0.10;
  o.spacing_min_m = o.spacing_max_m = 1.4;  // a little over one cycle of the arm apart
  o.parts = 3;
  o.velocity_ratio = 1.4;
  o.seed = trackpick::test::test_seed(1);
  o.out_dir = out_dir(scenario == Scenario::eye_to_hand ? "line_e2h" : "line_eih").string();
  o.report = false;
  o.record_rate_hz = 0;
  RunArtifacts art;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {}, &art);
  EXPECT_TRUE(s.continuous);
  EXPECT_EQ(s.belt_stops, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  EXPECT_GE(s.parts_placed_correct, 2);
  EXPECT_GT(s.parts_per_minute, 0.0);
  ASSERT_EQ(static_cast<int>(s.parts.size()), 3);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
    EXPECT_NE(p.outcome, PartOutcome::pending);
    ASSERT_FALSE(p.states.empty());
    EXPECT_EQ(p.states.front().state, PartState::arrived);
    const PartState last = p.states.back().state;
    EXPECT_TRUE(last == PartState::placed || last == PartState::missed ||
                last == PartState::passed || last == PartState::dropped);
    if (p.outcome != PartOutcome::placed_correct) {
      EXPECT_NE(p.cause, FailureCause::none);
      continue;
    }
    EXPECT_EQ(p.recognized_type, p.true_type);
    // lifted with the belt running on (the stop-at-sensor flow stops it 1 cm up, within 0.35 s)
    EXPECT_GT(p.belt_travel_lifting_m, 0.35 * o.belt_speed_mps);
    if (scenario == Scenario::eye_to_hand) {
      EXPECT_GT(p.grasp_travel_m, 0.05);  // taken well past the sensor, where it was looked at
    } else {
      EXPECT_GE(p.webcam_updates, 3);  // followed with the webcam on the moving belt
    }
  }
  std::ifstream in(art.summary_json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["belt_stops"], 0);
  EXPECT_TRUE(j["continuous"].get<bool>());
  EXPECT_DOUBLE_EQ(j["parts_per_minute"].get<double>(), s.parts_per_minute);
  std::filesystem::remove_all(o.out_dir);
}

TEST(TrackingCell, ContinuousLineEyeToHandNeverStopsTheBeltAndEndsEveryPartsRecord) {
  check_continuous_line(Scenario::eye_to_hand);
}

TEST(TrackingCell, ContinuousLineEyeInHandFollowsOnTheRunningBelt) {
  check_continuous_line(Scenario::eye_in_hand);
}

// the light sensor 0.15 m farther upstream than on the line cell: parts are seen before the arm
// can reach some of them (a bracket lying far across, a hexbar on the far side); the hand waits
// where each part's window begins, so none passes as out of reach
TEST(TrackingCell, AContinuousPartSeenUpstreamOfTheReachIsMetWhereItComesIntoReach) {
  const std::string data = trackpick::model::default_data_dir();
  ASSERT_EQ(setenv("TRACKPICK_DATA", data.c_str(), 1), 0);  // the copy's relative paths
  const std::filesystem::path dir = out_dir("upstream");
  std::filesystem::create_directories(dir);
  std::ifstream in(data + "/line_cell.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string sensor = "    x_m: -0.15 ";
  const std::size_t at = text.find(sensor);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, sensor.size(), "    x_m: -0.30 ");
  const std::filesystem::path cell = dir / "upstream_cell.yaml";
  std::ofstream(cell) << text;
  RunOptions o;
  o.config = cell.string();
  o.scenario = Scenario::eye_to_hand;
  o.continuous = true;
  o.belt_speed_mps = 0.10;
  o.spacing_min_m = o.spacing_max_m = 0.8;
  o.parts = 8;
  o.velocity_ratio = 1.4;
  o.seed = trackpick::test::test_seed(1);
  o.out_dir = (dir / "run").string();
  o.report = false;
  o.record_rate_hz = 0;
  const RunSummary s = run_cell(o, simcell::sim_backend_factory(), nullptr, {});
  EXPECT_EQ(s.belt_stops, 0);
  EXPECT_EQ(s.safety_stops, 0);
  EXPECT_EQ(s.parts_placed_wrong, 0);
  ASSERT_EQ(static_cast<int>(s.parts.size()), 8);
  for (const auto& p : s.parts) {
    SCOPED_TRACE("part " + std::to_string(p.index) + " " + p.true_type + ": " + p.failure);
    EXPECT_NE(p.cause, FailureCause::unreachable);
  }
  EXPECT_GE(s.parts_placed_correct, 6);
  std::filesystem::remove_all(dir);
}

TEST(TrackingCell, ContinuousAndFeederOptionsAreCheckedAndNamed) {
  RunOptions o;
  o.out_dir = out_dir("feed").string();
  o.scenario = Scenario::static_fetch;
  o.continuous = true;
  auto refused = [&](const std::string& word) {
    try {
      validate_run_options(o);
      ADD_FAILURE() << "accepted, expected a message with " << word;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  refused("--continuous");
  o.scenario = Scenario::eye_to_hand;
  EXPECT_NO_THROW(validate_run_options(o));
  parse_spacing("0.3:0.5", o);
  EXPECT_DOUBLE_EQ(o.spacing_min_m, 0.3);
  EXPECT_DOUBLE_EQ(o.spacing_max_m, 0.5);
  EXPECT_NO_THROW(validate_run_options(o));
  parse_spacing("0.4", o);
  EXPECT_DOUBLE_EQ(o.spacing_max_m, 0.4);
  o.rate_ppm = 10;
  refused("--rate");  // both
  o.rate_ppm = 0;
  parse_spacing("0.5:0.3", o);
  refused("--spacing");
  parse_spacing("0.01", o);
  refused("--spacing");
  for (const char* bad : {"", "abc", "0.3:", "0.3:x", "nan", "0.3m"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(parse_spacing(bad, o), Error);
  }
  o.spacing_min_m = o.spacing_max_m = 0;
  o.rate_ppm = 500;
  refused("--rate");
  std::filesystem::remove_all(o.out_dir);
}

TEST(TrackingCell, BadTrackingOptionsAreRefusedWithAClearMessage) {
  RunOptions o;
  o.out_dir = out_dir("bad").string();
  o.scenario = Scenario::eye_to_hand;
  EXPECT_NO_THROW(validate_run_options(o));
  o.strategy = "fastest";
  try {
    validate_run_options(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fastest"), std::string::npos) << e.what();
  }
  o.strategy = "thesis";
  o.belt_speed_mps = 0.9;
  try {
    validate_run_options(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--belt-speed"), std::string::npos) << e.what();
  }
  o.belt_speed_mps = 0.1;
  EXPECT_NO_THROW(validate_run_options(o));
  o.scenario = Scenario::eye_in_hand;
  EXPECT_NO_THROW(validate_run_options(o));  // the thesis strategy in both modes
  o.strategy = "rendezvous";
  EXPECT_NO_THROW(validate_run_options(o));
  std::filesystem::remove_all(o.out_dir);
}

}  // namespace
}  // namespace trackpick::cell
