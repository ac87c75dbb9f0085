// The cell's clock over real devices: host stamps map to the robot time of the newest state
// read at or before them; the device decorators restamp frames and light-barrier edges.
#include "trackpick/devcell/cell_clock.hpp"

#include <gtest/gtest.h>

#include <random>

#include "support/seed.hpp"

namespace trackpick::devcell {
namespace {

TEST(CellClock, AStampMapsToTheNewestStateReadAtOrBeforeIt) {
  std::mt19937_64 rng(test::test_seed(24));
  std::uniform_int_distribution<std::int64_t> gap(1, 5'000'000);  // host gaps up to 5 ms
  CellClock clock;
  EXPECT_EQ(clock.to_cell_ns(123), 0);
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  std::int64_t host = 1'000'000'000, robot = 0;
  for (int k = 0; k < 3000; ++k) {  // fewer than the capacity: every pair kept
    host += gap(rng);
    robot += 1'000'000;
    clock.record(host, robot);
    pairs.emplace_back(host, robot);
  }
  EXPECT_EQ(clock.now_ns(), robot);
  std::uniform_int_distribution<std::size_t> pick(0, pairs.size() - 2);
  for (int k = 0; k < 2000; ++k) {
    const std::size_t i = pick(rng);
    const std::int64_t between = pairs[i].first + (pairs[i + 1].first - pairs[i].first) / 2;
    EXPECT_EQ(clock.to_cell_ns(pairs[i].first), pairs[i].second);
    if (between > pairs[i].first) {
      EXPECT_EQ(clock.to_cell_ns(between), pairs[i].second);
    }
  }
  EXPECT_EQ(clock.to_cell_ns(pairs.front().first - 1), pairs.front().second);
  EXPECT_EQ(clock.to_cell_ns(host + 1'000'000'000), robot);
}

TEST(CellClock, OnlyTheNewestPairsAreKept) {
  CellClock clock;
  const auto n = static_cast<std::int64_t>(CellClock::kCapacity);
  for (std::int64_t k = 1; k <= 2 * n; ++k) clock.record(10 * k, 1000 * k);
  // older than the oldest kept pair (k = n + 1): that pair's robot time
  EXPECT_EQ(clock.to_cell_ns(10), 1000 * (n + 1));
  EXPECT_EQ(clock.to_cell_ns(10 * (n + 7) + 5), 1000 * (n + 7));
  EXPECT_EQ(clock.now_ns(), 1000 * 2 * n);
}

}  // namespace
}  // namespace trackpick::devcell
