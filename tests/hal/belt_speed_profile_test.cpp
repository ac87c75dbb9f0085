// The belt speed disturbance (hal/belt_speed_profile.hpp) and the conveyor's drive command with
// it: the factor stays within ±change, starts at 1 at every start, really changes during a track
// (steps and ramps), is the same for the same seed; the status keeps the set-point.
#include "trackpick/hal/belt_speed_profile.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "trackpick/common/error.hpp"
#include "trackpick/hal/conveyor.hpp"

namespace trackpick::hal {
namespace {

std::vector<double> sample(BeltSpeedProfile& p, double seconds) {
  std::vector<double> out;
  for (int i = 0; i <= static_cast<int>(seconds * 1000); ++i) out.push_back(p.factor(i * 1e-3));
  return out;
}

TEST(BeltSpeedProfile, StaysWithinTheBandAndChangesDuringEveryTrack) {
  for (const double x : {0.1, 0.3, 0.5}) {
    BeltSpeedFaults f;
    f.change = x;
    f.seed = 11;
    BeltSpeedProfile p(f);
    for (int track = 0; track < 20; ++track) {
      p.restart();
      const std::vector<double> v = sample(p, 3.0);  // a 3 s track at 1 kHz
      EXPECT_DOUBLE_EQ(v.front(), 1.0) << "the belt starts at its set-point";
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      EXPECT_GE(*lo, 1.0 - x - 1e-12);
      EXPECT_LE(*hi, 1.0 + x + 1e-12);
      EXPECT_GE(*hi - *lo, 0.4 * x) << "the speed changes during the track";
      // the first change comes within first_hold_s
      const auto first =
          std::find_if(v.begin(), v.end(), [](double y) { return std::abs(y - 1.0) > 1e-9; });
      ASSERT_NE(first, v.end());
      EXPECT_LE(static_cast<double>(first - v.begin()) * 1e-3, f.first_hold_s + f.max_ramp_s);
    }
  }
}

TEST(BeltSpeedProfile, HasStepsAndRampsAndIsDeterministicPerSeed) {
  BeltSpeedFaults f;
  f.change = 0.3;
  f.seed = 5;
  BeltSpeedProfile a(f), b(f);
  const std::vector<double> va = sample(a, 30.0), vb = sample(b, 30.0);
  EXPECT_EQ(va, vb);
  int steps = 0, ramp_ms = 0;
  for (std::size_t i = 1; i < va.size(); ++i) {
    const double d = std::abs(va[i] - va[i - 1]);
    if (d > 0.4 * f.change - 1e-9)
      ++steps;  // a jump of a whole change in 1 ms
    else if (d > 1e-12)
      ++ramp_ms;  // a ramp's millisecond
  }
  EXPECT_GE(steps, 3);
  EXPECT_GE(ramp_ms, 300);
  f.seed = 6;
  BeltSpeedProfile c(f);
  EXPECT_NE(sample(c, 30.0), va);
  f.change = 0.0;
  BeltSpeedProfile off(f);
  for (double y : sample(off, 5.0)) EXPECT_EQ(y, 1.0);
}

TEST(BeltSpeedProfile, OutOfRangeSettingsAreRefused) {
  BeltSpeedFaults f;
  f.change = 1.0;
  EXPECT_THROW(BeltSpeedProfile{f}, Error);
  f.change = 0.2;
  f.min_hold_s = 2.0;  // above max_hold_s
  EXPECT_THROW(BeltSpeedProfile{f}, Error);
}

class DriveConveyor final : public Conveyor {
 public:
  DriveConveyor() : Conveyor("drive") {}
  double max_speed_mps() const noexcept override { return 0.5; }
  Result read(TimeNs, double) noexcept override { return Result::kOk; }
  Result write(TimeNs t, double) noexcept override {
    drive = drive_speed_mps(t);
    return Result::kOk;
  }
  double drive = 0;
};

TEST(Conveyor, TheDriveFollowsTheFaultProfileWhileRunningOnly) {
  DriveConveyor c;
  BeltSpeedFaults f;
  f.change = 0.3;
  c.set_speed_faults(f);
  ASSERT_EQ(c.set_speed(0.4), Result::kOk);
  (void)c.write(0, 1e-3);
  EXPECT_EQ(c.drive, 0.0);  // stopped
  c.start();
  double lo = 1, hi = 0;
  for (int i = 0; i < 3000; ++i) {
    (void)c.write(static_cast<TimeNs>(i) * 1'000'000, 1e-3);
    if (i == 0) {
      EXPECT_DOUBLE_EQ(c.drive, 0.4);
    }
    EXPECT_LE(c.drive, 0.5);  // clamped to the conveyor's limit (0.4 x 1.3 = 0.52)
    lo = std::min(lo, c.drive), hi = std::max(hi, c.drive);
  }
  EXPECT_GE(lo, 0.4 * 0.7 - 1e-12);
  EXPECT_GT(hi - lo, 0.4 * 0.12 - 1e-12);
  EXPECT_GE(c.min_speed_factor(), 0.7 - 1e-12);
  EXPECT_LE(c.max_speed_factor(), 1.3 + 1e-12);
  // a stop and a start: the set-point again
  c.stop();
  (void)c.write(3'100'000'000, 1e-3);
  EXPECT_EQ(c.drive, 0.0);
  c.start();
  (void)c.write(3'200'000'000, 1e-3);
  EXPECT_DOUBLE_EQ(c.drive, 0.4);
}

}  // namespace
}  // namespace trackpick::hal
