#include <gtest/gtest.h>

#include <set>

#include "trackpick/common/seed.hpp"

namespace trackpick {
namespace {

TEST(Seed, Splitmix64GivesThePublishedSequence) {
  // splitmix64 from state 0: the reference implementation's first two outputs
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(splitmix64(0x9E3779B97F4A7C15ull), 0x6E789E6AA1B965F4ull);
  static_assert(splitmix64(1) != splitmix64(2));
}

TEST(Seed, StreamsOfOneSeedAreTheGeneratorsSuccessiveOutputsAndDistinct) {
  EXPECT_EQ(stream_seed(42, 0), splitmix64(42));
  EXPECT_EQ(stream_seed(42, 1), splitmix64(42 + 0x9E3779B97F4A7C15ull));
  std::set<std::uint64_t> seen;
  for (std::uint64_t seed = 0; seed < 50; ++seed)
    for (std::uint64_t salt = 0; salt < 50; ++salt)
      seen.insert(stream_seed(seed * 0x100000001B3ull, salt));
  EXPECT_EQ(seen.size(), 2500u);
}

}  // namespace
}  // namespace trackpick
