#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "sim_test_util.hpp"
#include "support/seed.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {
namespace {

void run(World& w, HoldController& hold, double seconds) {
  const auto n = static_cast<int>(seconds / w.timestep_s() + 0.5);
  for (int i = 0; i < n; ++i) {
    hold.apply();
    w.step();
  }
}

TEST(Conveyor, EveryPartRidesAtTheCommandedSpeedAndEncoderMatchesItsTravel) {
  const model::CellConfig cfg = test::quiet_cell();
  for (const double v : {0.1, 0.3}) {
    World w(cfg, std::nullopt, false);
    HoldController hold(w);
    w.set_belt_speed(v);
    std::vector<int> slots;
    for (int t = 0; t < 3; ++t)
      slots.push_back(w.spawn_part(t, -0.40 + 0.13 * t, 0.04 * (t - 1), 0.4 * t, 0));
    run(w, hold, 0.3);  // settle: parts reach belt speed within ~0.1 s
    std::vector<double> x0;
    for (int s : slots)
      x0.push_back(w.parts()[static_cast<std::size_t>(s)].T_world_part.translation().x());
    const auto c0 = w.encoder_counts();
    const double T = 0.8;
    run(w, hold, T);
    const double enc_m =
        static_cast<double>(w.encoder_counts() - c0) / cfg.conveyor.encoder_counts_per_metre;
    for (std::size_t k = 0; k < slots.size(); ++k) {
      const auto& p = w.parts()[static_cast<std::size_t>(slots[k])];
      SCOPED_TRACE(w.part_types()[static_cast<std::size_t>(p.type)].name + " at " +
                   std::to_string(v) + " m/s");
      ASSERT_EQ(p.phase, PartPhase::kOnBelt);
      const double travel = p.T_world_part.translation().x() - x0[k];
      EXPECT_NEAR(travel / T, v, 0.02 * v);  // commanded speed +-2 %
      EXPECT_NEAR(p.velocity.x(), v, 0.02 * v);
      EXPECT_NEAR(std::abs(p.velocity.y()), 0.0, 0.01 * v);
      EXPECT_NEAR(enc_m, travel, 0.005 * travel);  // encoder within 0.5 % of the part's travel
    }
    EXPECT_NEAR(w.belt_speed(), v, 1e-3 * v);
    EXPECT_EQ(w.counters().warnings, 0);
  }
}

TEST(Conveyor, LightSensorFiresOncePerPartAndMissedPartsAreCounted) {
  model::CellConfig cfg = test::quiet_cell();
  World w(cfg, std::nullopt, false);
  HoldController hold(w);
  const double v = 0.25;
  w.set_belt_speed(v);
  std::mt19937_64 rng(trackpick::test::test_seed(11));
  const int n_parts = 6;
  std::vector<double> spawn_t;
  std::vector<std::int64_t> rising, falling;
  for (int i = 0; i < n_parts; ++i) {
    const int type = i % 3;
    const int poses =
        static_cast<int>(w.part_types()[static_cast<std::size_t>(type)].stable_poses.size());
    const int pose = std::uniform_int_distribution<int>(0, poses - 1)(rng);
    const double yaw = std::uniform_real_distribution<double>(-3.14, 3.14)(rng);
    const double lat = std::uniform_real_distribution<double>(-0.05, 0.05)(rng);
    ASSERT_GE(w.spawn_part(type, cfg.spawner.entry_x_m, lat, yaw, pose), 0);
    spawn_t.push_back(w.time_s());
    run(w, hold, 1.2);
    std::int64_t st[16];
    bool bl[16];
    for (int k = w.pop_light_edges(st, bl, 16), j = 0; j < k; ++j)
      (bl[j] ? rising : falling).push_back(st[j]);
  }
  run(w, hold, 6.0);
  std::int64_t st[16];
  bool bl[16];
  for (int k = w.pop_light_edges(st, bl, 16), j = 0; j < k; ++j)
    (bl[j] ? rising : falling).push_back(st[j]);
  ASSERT_EQ(rising.size(), static_cast<std::size_t>(n_parts));
  ASSERT_EQ(falling.size(), static_cast<std::size_t>(n_parts));
  const double path = cfg.conveyor.light_sensor_x_m - cfg.spawner.entry_x_m;  // origin to beam [m]
  for (int i = 0; i < n_parts; ++i) {
    const double t_edge = static_cast<double>(rising[static_cast<std::size_t>(i)]) * 1e-9;
    EXPECT_GT(t_edge, spawn_t[static_cast<std::size_t>(i)] + (path - 0.06) / v)
        << i;  // the leading edge is at most 60 mm ahead
    EXPECT_LT(t_edge, spawn_t[static_cast<std::size_t>(i)] + (path + 0.06) / v + 0.1) << i;
    EXPECT_LT(rising[static_cast<std::size_t>(i)], falling[static_cast<std::size_t>(i)]);
  }
  EXPECT_EQ(w.counters().light_edges, n_parts);
  // all parts rode off the end onto the floor
  EXPECT_EQ(w.counters().missed, n_parts);
  for (const auto& p : w.parts())
    EXPECT_TRUE(p.phase == PartPhase::kMissed || p.phase == PartPhase::kParked);
}

TEST(Conveyor, SpawnerIsSeededAndFeedsAllTypes) {
  model::CellConfig cfg = model::load_cell_config(model::default_data_dir() + "/cell.yaml");
  cfg.spawner.interval_min_s = cfg.spawner.interval_max_s = 0.8;
  cfg.conveyor.initial_speed_mps = 0.4;
  auto run_hash = [&](std::uint64_t seed, std::vector<int>* types) {
    cfg.seed = seed;
    World w(cfg, std::nullopt, false);
    HoldController hold(w);
    for (int i = 0; i < 60; ++i) {
      run(w, hold, 0.1);
      for (const auto& p : w.parts())
        if (p.phase == PartPhase::kOnBelt && types) types->push_back(p.type);
    }
    EXPECT_GE(w.counters().spawned, 7);
    return w.state_hash();
  };
  std::vector<int> types;
  const auto h1 = run_hash(5, &types);
  EXPECT_EQ(h1, run_hash(5, nullptr));
  EXPECT_NE(h1, run_hash(6, nullptr));
  std::set<int> distinct(types.begin(), types.end());
  EXPECT_EQ(distinct.size(), 3u);
}

TEST(Conveyor, FeederStopsAtTheLimitAndNeverDropsAPartOnAnotherWhileTheBeltStands) {
  model::CellConfig cfg = test::quiet_cell();
  cfg.spawner.enabled = true;
  cfg.spawner.first_at_s = 0.1;
  cfg.spawner.interval_min_s = cfg.spawner.interval_max_s =
      0.5;  // faster than parts clear the entry
  cfg.spawner.max_parts = 4;
  World w(cfg, std::nullopt, false);
  HoldController hold(w);
  w.set_belt_speed(0.0);
  run(w, hold, 3.0);
  // the belt stands: the first part blocks the entry, nothing else may be fed
  EXPECT_EQ(w.counters().spawned, 1);
  w.set_belt_speed(0.2);
  run(w, hold, 6.0);
  EXPECT_EQ(w.counters().spawned, 4);  // the limit holds
  // parts on the belt keep at least the clearance between feeds (they ride at the same speed)
  std::vector<double> xs;
  for (const auto& p : w.parts())
    if (p.phase == PartPhase::kOnBelt) xs.push_back(p.T_world_part.translation().x());
  std::sort(xs.begin(), xs.end());
  for (std::size_t k = 1; k < xs.size(); ++k)
    EXPECT_GT(xs[k] - xs[k - 1], cfg.spawner.entry_clearance_m - 0.02);
}

TEST(Conveyor, PlacedPartsAreRecordedWithTheirPlatformAndTakenAway) {
  model::CellConfig cfg = test::quiet_cell();
  cfg.spawner.clear_platforms_after_s = 1.0;
  World w(cfg, std::nullopt, false);
  HoldController hold(w);
  const int s = w.spawn_part(1, 0.0, 0.0, 0.0, 0);
  ASSERT_GE(s, 0);
  Pose T = Pose::Identity();
  T.translation() = cfg.platforms[1].center + Eigen::Vector3d(0, 0, 0.08);
  T.linear() = w.parts()[static_cast<std::size_t>(s)].T_world_part.linear();
  w.place_part(s, T);
  run(w, hold, 0.8);
  ASSERT_EQ(w.placements().size(), 1u);
  EXPECT_EQ(w.placements()[0].platform, 1);
  EXPECT_EQ(w.placements()[0].type, 1);
  EXPECT_EQ(w.parts()[static_cast<std::size_t>(s)].phase, PartPhase::kOnPlatform);
  EXPECT_EQ(w.parts()[static_cast<std::size_t>(s)].platform, 1);
  run(w, hold, 1.5);
  EXPECT_EQ(w.parts()[static_cast<std::size_t>(s)].phase, PartPhase::kParked);  // taken away
  EXPECT_EQ(w.placements().size(), 1u);                                         // still recorded
  EXPECT_EQ(w.counters().placed, 1);
}

}  // namespace
}  // namespace trackpick::sim

namespace trackpick::sim {
namespace {

// the feeder drops parts at the entry while the belt stands for a pick: every type in every
// stable pose, at the extreme lateral offsets and two yaws, must stay where it was dropped.
// (With a 10 mm thin belt slab the hub's flange disk, dropped 4 cm from the belt end, was shot
// off the entry end at 1.7 m/s: a box-cylinder contact artefact near the slab's end face.)
TEST(Conveyor, PartsDroppedAtTheEntryOfTheStoppedBeltStayOnIt) {
  const model::CellConfig cfg = test::quiet_cell();
  World w(cfg, std::nullopt, false);
  HoldController hold(w);
  w.set_belt_speed(0.0);
  const double x = cfg.spawner.entry_x_m;
  for (int t = 0; t < static_cast<int>(w.part_types().size()); ++t) {
    const int poses =
        static_cast<int>(w.part_types()[static_cast<std::size_t>(t)].stable_poses.size());
    for (int pose = 0; pose < poses; ++pose)
      for (const double lateral : {-cfg.spawner.lateral_offset_m, cfg.spawner.lateral_offset_m})
        for (const double yaw : {0.0, 1.6}) {
          const int slot = w.spawn_part(t, x, lateral, yaw, pose);
          ASSERT_GE(slot, 0);
          run(w, hold, 0.002);  // the part state follows the physics from the next step
          const Eigen::Vector3d p0 =
              w.parts()[static_cast<std::size_t>(slot)].T_world_part.translation();
          run(w, hold, 1.0);
          const auto& p = w.parts()[static_cast<std::size_t>(slot)];
          SCOPED_TRACE(w.part_types()[static_cast<std::size_t>(t)].name + " pose " +
                       std::to_string(pose) + " lateral " + std::to_string(lateral) + " yaw " +
                       std::to_string(yaw));
          EXPECT_EQ(p.phase, PartPhase::kOnBelt);
          EXPECT_LT((p.T_world_part.translation() - p0).head<2>().norm(), 0.01);
          // off to the floor, far away: the pool takes it back as a missed part
          Pose away = Pose::Identity();
          away.translation() = Eigen::Vector3d(3.0 + 0.3 * slot, 3.0, 0.05);
          w.place_part(slot, away);
        }
  }
}

}  // namespace
}  // namespace trackpick::sim
