#include "trackpick/common/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "support/alloc_guard.hpp"

TEST(SpscRing, FifoAndDropCount) {
  trackpick::SpscRing<int, 4> r;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(99));
  EXPECT_EQ(r.dropped(), 1u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.pop(v));
}

// the consumer-side high-water mark: the deepest the ring was when the consumer caught up with
// the producer (what a long run checks for growth), kept until a deeper one
TEST(SpscRing, HighWaterIsTheDeepestTheConsumerFoundIt) {
  trackpick::SpscRing<int, 8> r;
  int v = -1;
  EXPECT_EQ(r.high_water(), 0u);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(r.push(i));
  while (r.pop(v)) {
  }
  EXPECT_EQ(r.high_water(), 3u);
  ASSERT_TRUE(r.push(7));
  while (r.pop(v)) {
  }
  EXPECT_EQ(r.high_water(), 3u);  // a shallower one keeps the mark
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(8));
  while (r.pop(v)) {
  }
  EXPECT_EQ(r.high_water(), 8u);
}

TEST(SpscRing, TwoThreadsLoseNothingInOrder) {
  static trackpick::SpscRing<std::uint64_t, 1024> r;
  constexpr std::uint64_t n = 200000;
  std::thread producer([] {
    for (std::uint64_t i = 0; i < n;) {
      if (r.push(i)) ++i;
    }
  });
  std::uint64_t expect = 0, v = 0;
  while (expect < n) {
    if (r.pop(v)) {
      ASSERT_EQ(v, expect);
      ++expect;
    }
  }
  producer.join();
  EXPECT_EQ(expect, n);
}

TEST(SpscRing, PushPopAllocateNothing) {
  if (!trackpick::test::alloc_guard_available()) GTEST_SKIP();
  static trackpick::SpscRing<double, 64> r;
  trackpick::test::AllocGuard g;
  double v = 0;
  for (int i = 0; i < 1000; ++i) {
    (void)r.push(i);
    (void)r.pop(v);
  }
  EXPECT_EQ(g.count(), 0u);
}
