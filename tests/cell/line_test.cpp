// The continuous line's pieces without a cell: the encoder trail that carries a part seen in a
// frame along the belt, and the scheduler's choice of the next part.
#include <gtest/gtest.h>

#include <cmath>

#include "trackpick/cell/encoder_trail.hpp"
#include "trackpick/cell/line_scheduler.hpp"

namespace tc = trackpick::cell;

TEST(EncoderTrail, InterpolatesBetweenSamplesAndCarriesOnAtTheEnds) {
  tc::EncoderTrail trail(8);
  EXPECT_EQ(trail.counts_at(1.0), 0.0);  // empty
  trail.add(0.0, 0);
  EXPECT_EQ(trail.counts_at(5.0), 0.0);  // one sample: it stays there
  trail.add(1.0, 1000);                  // 0.1 m/s at 10 000 counts/m
  trail.add(2.0, 1000);                  // the belt stood for a second
  trail.add(3.0, 3000);                  // then 0.2 m/s
  EXPECT_DOUBLE_EQ(trail.counts_at(0.5), 500.0);
  EXPECT_DOUBLE_EQ(trail.counts_at(1.5), 1000.0);
  EXPECT_DOUBLE_EQ(trail.counts_at(2.25), 1500.0);
  EXPECT_DOUBLE_EQ(trail.counts_at(3.5), 4000.0);   // after the newest: its rate carries on
  EXPECT_DOUBLE_EQ(trail.counts_at(-0.5), -500.0);  // before the oldest: its rate back
  EXPECT_NEAR(trail.travel_m(0.5, 2.5, 10000.0), 0.15, 1e-12);
  EXPECT_EQ(trail.travel_m(0.5, 2.5, 0.0), 0.0);  // the scale unknown
}

TEST(EncoderTrail, DropsTheOldestWhenFullAndIgnoresSamplesOutOfOrder) {
  tc::EncoderTrail trail(3);
  for (int i = 0; i <= 5; ++i) trail.add(i, 100 * i);
  EXPECT_EQ(trail.size(), 3u);
  trail.add(4.5, 0);  // older than the newest: ignored
  EXPECT_DOUBLE_EQ(trail.counts_at(4.5), 450.0);
  trail.add(5.0, 520);  // the same time: replaces it
  EXPECT_DOUBLE_EQ(trail.counts_at(5.0), 520.0);
  // only 3, 4, 5 are kept: before 3 the first interval's rate (100 counts/s) runs back
  EXPECT_DOUBLE_EQ(trail.counts_at(1.0), 100.0);
  trail.clear();
  EXPECT_TRUE(trail.empty());
}

TEST(LineScheduler, TakesTheReachablePartWhoseWindowEndsFirst) {
  // at 0.1 m/s with 2 s needed to reach a part: part 1 has 1 s left (too late), part 2 has 3 s,
  // part 3 has 5 s
  const std::vector<tc::QueuedPart> q = {{1, 0.20, 0.30}, {2, 0.00, 0.30}, {3, -0.20, 0.30}};
  const tc::LineChoice c = tc::choose_next_part(q, 0.1, 2.0);
  EXPECT_EQ(c.next, 2);
  ASSERT_EQ(c.too_late.size(), 1u);
  EXPECT_EQ(c.too_late[0], 1);
}

TEST(LineScheduler, AShorterWindowUpstreamGoesFirstAndTiesGoToTheLowerId) {
  // part 5 is farther upstream but its grasp leaves the reach sooner
  const std::vector<tc::QueuedPart> q = {{4, 0.10, 0.40}, {5, -0.05, 0.20}};
  EXPECT_EQ(tc::choose_next_part(q, 0.1, 0.5).next, 5);
  const std::vector<tc::QueuedPart> tie = {{7, 0.0, 0.3}, {6, 0.0, 0.3}};
  EXPECT_EQ(tc::choose_next_part(tie, 0.1, 0.5).next, 6);
}

TEST(LineScheduler, NothingToTakeWhenEveryWindowIsTooShortOrTheQueueIsEmpty) {
  EXPECT_EQ(tc::choose_next_part({}, 0.1, 1.0).next, -1);
  const std::vector<tc::QueuedPart> q = {{1, 0.29, 0.30}, {2, 0.35, 0.30}};
  const tc::LineChoice c = tc::choose_next_part(q, 0.1, 1.0);
  EXPECT_EQ(c.next, -1);
  EXPECT_EQ(c.too_late.size(), 2u);
  // a standing belt brings no part to its exit: every part can wait
  EXPECT_EQ(tc::choose_next_part(q, 0.0, 1.0).too_late.size(), 0u);
}
