// The encoder belt-speed window of the tracking cells: the speed over the window at its middle
// time, nothing before the samples span half the window, old samples dropped as the window slides.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "trackpick/cell/encoder_speed.hpp"

namespace trackpick::cell {
namespace {

constexpr double kCountsPerMetre = 10000.0;

std::int64_t counts_at(double s_m) {
  return static_cast<std::int64_t>(std::llround(s_m * kCountsPerMetre));
}

TEST(EncoderSpeed, ASteadyBeltGivesItsSpeedOnceHalfTheWindowIsCovered) {
  EncoderSpeed enc(0.1);
  double t_mid = -1, v = -1;
  const double step = 0.005, v_belt = 0.08;
  int first = -1;
  for (int k = 0; k <= 40; ++k) {
    const double t = k * step;
    if (!enc.add(t, counts_at(v_belt * t), kCountsPerMetre, t_mid, v)) {
      EXPECT_LT(t, 0.05 - 1e-12);
      EXPECT_EQ(v, -1);  // outputs untouched
      continue;
    }
    if (first < 0) first = k;
    EXPECT_NEAR(v, v_belt,
                1.0 / kCountsPerMetre / 0.05);  // one count of quantization over half the window
    EXPECT_LE(t - t_mid,
              0.5 * (0.1 + step) + 1e-9);  // the window slid: it spans at most a window and a step
    EXPECT_GT(t_mid, 0.0 - 1e-12);
  }
  EXPECT_EQ(first, 10);  // 0.05 s: half the window
}

TEST(EncoderSpeed, ASpeedChangeIsSeenWithinTheWindowAndAnUnknownScaleGivesNothing) {
  EncoderSpeed enc(0.1);
  double t_mid = 0, v = 0;
  double s = 0;
  for (int k = 0; k <= 100; ++k) {
    const double t = k * 0.005;
    s += (t <= 0.25 ? 0.05 : 0.10) * 0.005;
    (void)enc.add(t, counts_at(s), kCountsPerMetre, t_mid, v);
  }
  EXPECT_NEAR(v, 0.10, 0.002);  // 0.25 s after the change: only the new speed in the window
  EncoderSpeed unscaled(0.1);
  for (int k = 0; k <= 40; ++k) EXPECT_FALSE(unscaled.add(k * 0.005, 8 * k, 0.0, t_mid, v));
}

}  // namespace
}  // namespace trackpick::cell
