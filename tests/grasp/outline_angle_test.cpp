// The outline estimator on drawn frames: a coloured plate turned by a known angle on a grey
// background, partly hidden by a dark finger that does not turn with it.
#include "trackpick/grasp/outline_angle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "support/seed.hpp"
#include "trackpick/common/error.hpp"

namespace tg = trackpick::grasp;

namespace {

constexpr double kDeg = M_PI / 180;

// 640 x 480 RGB: grey belt with noise, an orange 220 x 130 px plate centred at (320 + dx, 300 +
// dy) turned by `turn_deg` (x right, y down: clockwise on the screen), and, when `finger`, a dark
// vertical bar over the plate's middle that stays where it is
tg::Image8 frame(double turn_deg, double dx, double dy, bool finger, std::uint64_t seed) {
  tg::Image8 img(tg::kWebcamWidth, tg::kWebcamHeight, 3);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  const double c = std::cos(turn_deg * kDeg), s = std::sin(turn_deg * kDeg);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      // the share of the pixel the plate covers (4 x 4 samples: a camera's or renderer's
      // anti-aliased edge), each sample in the plate's own frame (the inverse turn)
      int in = 0;
      for (int k = 0; k < 16; ++k) {
        const double u = x + (k % 4 + 0.5) / 4 - 0.5 - 320 - dx,
                     v = y + (k / 4 + 0.5) / 4 - 0.5 - 300 - dy;
        const double pu = c * u + s * v, pv = -s * u + c * v;
        in += std::abs(pu) <= 110 && std::abs(pv) <= 65;
      }
      const double w = in / 16.0;
      double r = 92 + w * (225 - 92), g = 94 + w * (95 - 94), b = 97 + w * (40 - 97);
      if (finger && x >= 300 && x < 334 && y >= 230) r = 22, g = 22, b = 26;
      std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(y) * img.width + x) * 3];
      const double n = noise(rng);
      p[0] = static_cast<std::uint8_t>(std::clamp(r + n, 0.0, 255.0));
      p[1] = static_cast<std::uint8_t>(std::clamp(g + n, 0.0, 255.0));
      p[2] = static_cast<std::uint8_t>(std::clamp(b + n, 0.0, 255.0));
    }
  return img;
}

tg::OutlineHistogram hist(double turn_deg, double dx, double dy, bool finger, std::uint64_t seed,
                          int variant = 0) {
  return tg::outline_histogram(frame(turn_deg, dx, dy, finger, seed).view(),
                               tg::outline_variant(variant));
}

TEST(OutlineAngle, TheTurnOfAPlateIsItsAngleInTheImage) {
  const std::uint64_t seed = trackpick::test::test_seed(3);
  const tg::OutlineHistogram ref = hist(0, 0, 0, false, seed);
  double sum = 0;
  for (const float v : ref) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-5);
  for (const double a : {-20.0, -9.5, -4.0, -2.0, 2.5, 5.0, 12.25, 24.0}) {
    const double t = tg::outline_turn_deg(hist(a, 7, -5, false, seed + 1), ref);
    EXPECT_NEAR(t, a, 0.35) << "turned " << a << " deg";
  }
  // within a degree or two of the pixel grid an edge's staircase steps are longer than the
  // structure tensor's window: the turn comes out short, but on the right side
  for (const double a : {-1.0, 1.0}) {
    const double t = tg::outline_turn_deg(hist(a, 7, -5, false, seed + 1), ref);
    EXPECT_NEAR(t, a, 0.8) << "turned " << a << " deg";
    EXPECT_GT(t * a, 0.0) << "turned " << a << " deg";
  }
}

TEST(OutlineAngle, AFingerOverThePlateIsLeftOutOfTheOutline) {
  // the finger's edges stay upright whatever the plate's turn: taken in, they pull the turn
  // toward zero; variant 0 leaves the edges next to dark pixels out
  const std::uint64_t seed = trackpick::test::test_seed(5);
  const tg::OutlineHistogram ref = hist(0, 0, 0, true, seed);
  for (const double a : {-12.0, -6.0, 6.0, 12.0}) {
    const double t = tg::outline_turn_deg(hist(a, -4, 3, true, seed + 2), ref);
    EXPECT_NEAR(t, a, 0.6) << "turned " << a << " deg";
  }
}

TEST(OutlineAngle, AFrameWithoutAPartGivesNoTurn) {
  tg::Image8 grey(tg::kWebcamWidth, tg::kWebcamHeight, 3);
  std::fill(grey.pixels.begin(), grey.pixels.end(), std::uint8_t{90});
  const tg::OutlineHistogram h = tg::outline_histogram(grey.view(), tg::outline_variant(0));
  for (const float v : h) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(tg::outline_turn_deg(h, hist(0, 0, 0, false, 1)), 0.0);
  tg::Image8 one(tg::kWebcamWidth, tg::kWebcamHeight, 1);
  EXPECT_THROW((void)tg::outline_histogram(one.view(), tg::outline_variant(0)), trackpick::Error);
  EXPECT_THROW((void)tg::outline_variant(2), trackpick::Error);
}

TEST(OutlineAngle, FittedOnAFewDozenImagesItEstimatesHeldOutSkews) {
  // the measured skew of a "held part" is 0.8 x its image turn + 0.4 deg (perspective and a
  // mounting offset, made up): the fit finds the slope from the images and their skews alone
  // (the bias also takes up the short turns of the images within a degree of the grid)
  const std::uint64_t seed = trackpick::test::test_seed(9);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> off(-6, 6), small(-2, 2), big(5, 22);
  std::vector<tg::OutlineHistogram> h;
  std::vector<double> skew;
  std::vector<char> correct;
  for (int i = 0; i < 36; ++i) {
    const int kind = i % 3;  // correct, cw, ccw
    const double sk = kind == 0 ? small(rng) : (kind == 1 ? 1 : -1) * big(rng);
    h.push_back(hist((sk - 0.4) / 0.8, off(rng), off(rng), true, seed + 10 + i));
    skew.push_back(sk);
    correct.push_back(kind == 0);
  }
  const std::unique_ptr<bool[]> ref(new bool[correct.size()]);
  for (std::size_t i = 0; i < correct.size(); ++i) ref[i] = correct[i] != 0;
  const std::span<const bool> refs(ref.get(), correct.size());
  const tg::OutlineAngle fit = tg::fit_outline_angle(h, skew, refs, 0);
  EXPECT_NEAR(fit.slope, 0.8, 0.05);
  EXPECT_EQ(fit.n_train, 36);
  const tg::OutlineLoo loo = tg::outline_angle_loo(h, skew, refs, 0);
  ASSERT_EQ(loo.estimate_deg.size(), skew.size());
  ASSERT_EQ(loo.match.size(), skew.size());
  double worst = 0, least_match = 1;
  for (std::size_t i = 0; i < skew.size(); ++i) {
    worst = std::max(worst, std::abs(loo.estimate_deg[i] - skew[i]));
    least_match = std::min(least_match, loo.match[i]);
  }
  std::printf("leave-one-out worst error %.2f deg over %zu images, least match %.3f\n", worst,
              skew.size(), least_match);
  EXPECT_LT(worst, 0.8);
  // a fresh image, with the least match training sets
  tg::OutlineAngle gated = fit;
  gated.min_match = least_match - tg::kOutlineMatchMargin;
  EXPECT_NEAR(gated.estimate_deg(hist((-9.0 - 0.4) / 0.8, 2, -3, true, seed + 99)), -9.0, 0.6);
  // a frame whose outline is not the plate's (a disc: edges of every orientation) matches the
  // reference far less than any training frame and gets no estimate
  tg::Image8 disc = frame(0, 0, 0, false, seed + 7);
  for (int y = 0; y < disc.height; ++y)
    for (int x = 0; x < disc.width; ++x) {
      std::uint8_t* p = &disc.pixels[(static_cast<std::size_t>(y) * disc.width + x) * 3];
      const bool in = std::hypot(x - 320.0, y - 300.0) <= 90;
      p[0] = in ? 225 : 92;
      p[1] = in ? 95 : 94;
      p[2] = in ? 40 : 97;
    }
  const tg::OutlineHistogram dh = tg::outline_histogram(disc.view(), tg::outline_variant(0));
  double match = 1;
  (void)tg::outline_turn_deg(dh, fit.reference, 30, &match);
  EXPECT_LT(match, gated.min_match);
  EXPECT_TRUE(std::isnan(gated.estimate_deg(dh)));
  EXPECT_FALSE(std::isnan(fit.estimate_deg(dh)));  // min_match 0: any outline gets one

  // refused: lists of different lengths, no reference image, turns that do not vary
  EXPECT_THROW((void)tg::fit_outline_angle(h, std::span(skew).first(3), refs, 0), trackpick::Error);
  const std::unique_ptr<bool[]> none(new bool[correct.size()]());
  EXPECT_THROW((void)tg::fit_outline_angle(h, skew, std::span<const bool>(none.get(), 36), 0),
               trackpick::Error);
  std::vector<tg::OutlineHistogram> same(36, h[0]);
  EXPECT_THROW((void)tg::fit_outline_angle(same, skew, refs, 0), trackpick::Error);
}

}  // namespace
