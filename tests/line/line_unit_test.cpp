// The line's pieces without processes: the coordinator's choice of robot, the infeed, and a
// section's hand-over of a part to the next section between two simulated worlds (its pose on
// the belt kept, its time one lag later, the downstream world waiting for the upstream's flow).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "trackpick/common/error.hpp"
#include "trackpick/line/assign.hpp"
#include "trackpick/line/coordinator.hpp"
#include "trackpick/line/section_link.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace {

using namespace trackpick;
using namespace trackpick::line;

std::vector<RobotView> three_robots() {
  std::vector<RobotView> r(3);
  for (int k = 0; k < 3; ++k) {
    r[static_cast<std::size_t>(k)].window_start_m = 1.2 * k - 0.1;
    r[static_cast<std::size_t>(k)].window_end_m = 1.2 * k + 0.4;
  }
  return r;
}

TEST(LineAssign, AFreeUpstreamRobotTakesThePart) {
  const auto r = three_robots();
  double start = 0;
  // the part at -0.4 on the line at t = 10 s, 0.1 m/s: robot 0's window opens 3 s later
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 0, &start), 0);
  EXPECT_NEAR(start, 13.0, 1e-9);
}

TEST(LineAssign, ABusyRobotPassesThePartToTheNextOneThatCanTakeItInTime) {
  auto r = three_robots();
  r[0].free_at_s = 16.5;  // free only 3.5 s after the window opened: 1.5 s left, reach 3 s
  double start = 0;
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 0, &start), 1);
  EXPECT_NEAR(start, 25.0, 1e-9);  // robot 1's window opens 12 s later
  r[0].free_at_s = 14.0;           // 4 s left: robot 0 still makes it
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 0), 0);
}

TEST(LineAssign, StoppedRobotsAndRobotsUpstreamOfFirstAreNeverChosen) {
  auto r = three_robots();
  r[1].alive = false;
  r[0].free_at_s = 100;
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 0), 2);
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 2), 2);
  r[2].alive = false;
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 1), -1);
}

TEST(LineAssign, WhenNoRobotCanMakeItTheSoonestStillGetsIt) {
  auto r = three_robots();
  for (auto& v : r) v.free_at_s = 1000;
  r[2].free_at_s = 900;
  EXPECT_EQ(choose_robot(r, -0.4, 0.0, 10.0, 0.1, 3.0, 0), 2);
}

TEST(LineInfeed, TheSameSeedFeedsTheSamePartsAtTheSpacingInShuffledRounds) {
  InfeedConfig f;
  f.parts = 30;
  f.seed = 5;
  f.types = {{"bracket", 3}, {"hub", 2}, {"hexbar", 6}};
  f.spacing_min_m = 0.3;
  f.spacing_max_m = 0.5;
  LineGeometry g;
  const auto a = make_infeed(f, g), b = make_infeed(f, g);
  ASSERT_EQ(a.size(), 30u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].type, b[i].type);
    EXPECT_EQ(a[i].t_s, b[i].t_s);
    EXPECT_EQ(a[i].part, static_cast<int>(i) + 1);
    EXPECT_FALSE(a[i].has_pose);
    EXPECT_LE(std::abs(a[i].lateral_m), f.lateral_offset_m);
    if (i > 0) {
      const double d = (a[i].t_s - a[i - 1].t_s) * g.belt_speed_mps;
      EXPECT_GE(d, 0.3 - 1e-9);
      EXPECT_LE(d, 0.5 + 1e-9);
    }
  }
  for (std::size_t round = 0; round < 10; ++round) {  // each type once per round of three
    std::set<std::string> seen;
    for (std::size_t i = 0; i < 3; ++i) seen.insert(a[3 * round + i].type);
    EXPECT_EQ(seen.size(), 3u);
  }
  EXPECT_NEAR(a[0].t_s + g.lag_s(), f.first_entry_s, 1e-9);
  f.types.clear();
  EXPECT_THROW(make_infeed(f, g), Error);
}

// two sections' worlds (no cameras, no arm: a held gantry carrier), the belt running
struct Section {
  explicit Section(const model::CellConfig& c) : world(c, std::nullopt, false), hold(world) {
    world.set_belt_speed(0.1);
  }
  void step(SectionLink& link) {
    link.before_step(world);
    hold.apply();
    world.step();
  }
  sim::World world;
  sim::HoldController hold;
};

model::CellConfig line_cell() {
  model::CellConfig c = model::load_cell_config(model::default_data_dir() + "/line_cell.yaml");
  c.spawner.enabled = false;
  c.conveyor.start_running = true;
  return c;
}

TEST(SectionLink, APartHandedOnKeepsItsPoseOnTheBeltAndComesInOneLagLater) {
  const model::CellConfig c = line_cell();
  LineGeometry g;  // pitch 1.2 m, entry -0.42, exit 0.45, 0.1 m/s: lag 3.3 s
  std::vector<dds::SectionFlow> flows0;
  std::atomic<bool> ended{false};
  SectionLink link0(
      0, g, [&](const dds::SectionFlow& f) { flows0.push_back(f); }, &ended);
  SectionLink link1(1, g, nullptr, &ended);
  dds::SectionFlow infeed;
  infeed.section = -1;
  infeed.progress_s = SectionLink::kDone;
  dds::LinePart p;
  p.part = 7;
  p.type = "hub";
  p.lateral_m = 0.03;
  p.yaw_rad = 0.5;
  p.stable_pose = 0;
  p.t_s = 0.5 - g.lag_s();  // enters section 0 at 0.5 s
  infeed.exits.push_back(p);
  link0.on_flow(infeed);

  Section s0(c);
  std::optional<dds::LinePart> out;
  while (!out && s0.world.time_s() < 15.0) {
    s0.step(link0);
    for (const auto& f : flows0)
      if (!f.exits.empty()) out = f.exits.front();
  }
  ASSERT_TRUE(out) << "the part never reached section 0's exit";
  EXPECT_EQ(link0.parts_in(), 1);
  EXPECT_EQ(link0.parts_out(), 1);
  EXPECT_EQ(out->part, 7);
  EXPECT_EQ(out->type, "hub");
  EXPECT_TRUE(out->has_pose);
  // 0.87 m at 0.1 m/s after 0.5 s (the part takes a moment to reach the belt's speed)
  EXPECT_NEAR(out->t_s, 0.5 + g.length_m() / 0.1, 0.6);
  EXPECT_NEAR(out->T_belt_part.translation().y(), 0.03, 0.01);
  // section 0's world no longer has it on its belt
  for (const auto& ps : s0.world.parts()) EXPECT_NE(ps.phase, sim::PartPhase::kOnBelt);

  for (const auto& f : flows0) link1.on_flow(f);
  dds::SectionFlow done;
  done.section = 0;
  done.progress_s = SectionLink::kDone;
  link1.on_flow(done);
  Section s1(c);
  const double t_in = out->t_s + g.lag_s();
  while (s1.world.time_s() < t_in + 0.002) s1.step(link1);
  EXPECT_EQ(link1.parts_in(), 1);
  int slot = -1;
  for (std::size_t i = 0; i < s1.world.parts().size(); ++i)
    if (s1.world.parts()[i].phase == sim::PartPhase::kOnBelt) slot = static_cast<int>(i);
  ASSERT_GE(slot, 0);
  EXPECT_EQ(link1.feed_number(slot, s1.world.time_s()), 7);
  EXPECT_EQ(link1.feed_number(slot, t_in - 1.0), -1);  // not yet in this world then
  const Pose T = s1.world.T_world_belt().inverse() *
                 s1.world.parts()[static_cast<std::size_t>(slot)].T_world_part;
  EXPECT_NEAR(T.translation().x(), g.entry_x_m + out->T_belt_part.translation().x(), 0.003);
  EXPECT_NEAR(T.translation().y(), out->T_belt_part.translation().y(), 0.002);
  const Eigen::Matrix3d dR = T.rotation().transpose() * out->T_belt_part.rotation();
  EXPECT_LT(Eigen::AngleAxisd(dR).angle(), 0.02);
}

TEST(SectionLink, AWorldWaitsForItsUpstreamProgressUntilTheLineEnds) {
  const model::CellConfig c = line_cell();
  LineGeometry g;
  g.belt_speed_mps = 0.25;  // lag 1.32 s
  std::atomic<bool> ended{false};
  SectionLink link(1, g, nullptr, &ended);
  dds::SectionFlow up;
  up.section = 0;
  up.progress_s = 0.2;  // section 0 is at 0.2 s: this one may go to 1.52 s
  link.on_flow(up);
  Section s(c);
  while (s.world.time_s() < 0.2 + g.lag_s() - 0.01) s.step(link);
  EXPECT_LT(link.wait_wall_s(), 0.05);
  std::thread release([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ended.store(true);
  });
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) s.step(link);  // past 1.52 s: waits for section 0 or the end
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  release.join();
  EXPECT_GE(waited, 0.25);
  EXPECT_GE(link.wait_wall_s(), 0.25);
}

}  // namespace
