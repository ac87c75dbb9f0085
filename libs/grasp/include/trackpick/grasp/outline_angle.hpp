#pragma once
/// @file How far a held part is turned, from its outline in the wrist-webcam frame.
///
/// The webcam looks along the tool axis (docs/verifier.md), so a part turned in the fingers by s
/// about that axis shows its outline turned by about s in the image. The outline is the boundary
/// of the part's pixels (the parts are coloured, the belt, rails and fingers grey: saturation and
/// brightness separate them); the orientations of its edges, weighted by their strength, form a
/// histogram over 0..180 deg. Turning the part shifts the histogram circularly, so the turn of an
/// image against a reference (the mean histogram of the correctly held training images of the
/// same part type and stable-pose class) is the shift with the highest circular correlation,
/// refined to a fraction of a bin. A linear fit of the measured skews of the training images on
/// their turns (slope and bias; the perspective and the part's shape make the slope differ from
/// 1) gives the estimate in degrees. It learns two numbers and one histogram per class, so it
/// holds with a few dozen images, where a regression on 45,900 HOG values does not.
///
/// The fingers hide parts of the outline and stay where they are when the part turns: their
/// edges pull the turn toward zero. The first way of taking the outline leaves out every edge
/// next to a dark (finger) pixel and keeps the largest part region only (another part seen on the
/// belt or a platform is not the held one); the second takes every part pixel and every edge (for
/// a class whose own shaded faces are as dark as the fingers). Training keeps, per class, the
/// way with the smaller leave-one-out error.
#include <array>
#include <limits>
#include <span>
#include <vector>

#include "trackpick/grasp/verifier_types.hpp"

namespace trackpick::grasp {

/// Histogram bins over 0..180 deg (0.5 deg each).
inline constexpr int kOutlineBins = 360;
using OutlineHistogram = std::array<float, kOutlineBins>;

/// How the part's outline is taken from a frame.
struct OutlineSettings {
  int min_saturation = 80;  ///< a part pixel: HSV saturation (0-255) above this ...
  int min_value = 60;       ///< ... and value above this
  int finger_value = 35;  ///< edges within 4 px of a pixel darker than this are left out (0: none)
  bool largest_only = true;  ///< only the largest connected part region
};
/// The ways of taking the outline training chooses from (see the file comment).
inline constexpr int kOutlineVariants = 2;
OutlineSettings outline_variant(int variant);

/// The normalized (sum 1), smoothed edge-orientation histogram of the part's outline in an RGB
/// frame; all zero when the frame shows no part pixel. @throws Error unless `rgb` has 3 channels.
OutlineHistogram outline_histogram(const ImageView& rgb, const OutlineSettings& settings);

/// The turn [deg] of `h` against `reference`: the circular shift within +-range_deg with the
/// highest correlation, refined by a parabola through its neighbours. 0 for an empty histogram.
/// `match` (may be null) receives the cosine similarity of the two at that shift (1: the same
/// outline turned; 0 for an empty histogram).
double outline_turn_deg(const OutlineHistogram& h, const OutlineHistogram& reference,
                        double range_deg = 30, double* match = nullptr);

/// How much less than the least match among its training images a frame may match a class's
/// reference and still get an estimate (OutlineAngle::min_match).
inline constexpr double kOutlineMatchMargin = 0.02;

/// One class's fitted estimator: skew = slope * turn(h, reference) + bias.
struct OutlineAngle {
  int variant = 0;  ///< outline_variant() it was fitted with
  OutlineHistogram reference{};
  double slope = 1, bias = 0;
  int n_train = 0;
  double loo_rmse_deg = 0;  ///< leave-one-out RMS error on its training images [deg]
  double loo_max_deg = 0;   ///< leave-one-out largest |error| [deg]
  /// the least match (outline_turn_deg) a frame needs for an estimate: the least leave-one-out
  /// match among the training images less kOutlineMatchMargin. A frame below it does not look
  /// like the class's training frames (e.g. the leaning bracket, whose held pose tilts with its
  /// skew, misread at matches of 0.64-0.89) and gets none: the classifier's label stands.
  double min_match = 0;

  /// NaN when the frame's outline matches the reference less than min_match.
  double estimate_deg(const OutlineHistogram& h) const {
    double match = 0;
    const double t = outline_turn_deg(h, reference, 30, &match);
    return match >= min_match ? slope * t + bias : std::numeric_limits<double>::quiet_NaN();
  }
};

/// Fits one class on its held images: `h` their histograms (of the fit's variant), `skew_deg`
/// their measured skews, `reference` which of them make the reference (the correctly held ones).
/// Sample `without` (-1: none) is left out of both the reference and the fit. The result's LOO
/// figures are not filled (outline_angle_loo). @throws Error when the spans differ in length, no
/// reference image or fewer than 3 images are left, or the turns do not vary.
OutlineAngle fit_outline_angle(std::span<const OutlineHistogram> h,
                               std::span<const double> skew_deg, std::span<const bool> reference,
                               int variant, int without = -1);

/// Each sample's estimate by the fit without it (exact leave-one-out), not gated by a least match,
/// and its match to that fit's reference; same inputs.
struct OutlineLoo {
  std::vector<double> estimate_deg, match;
};
OutlineLoo outline_angle_loo(std::span<const OutlineHistogram> h, std::span<const double> skew_deg,
                             std::span<const bool> reference, int variant);

}  // namespace trackpick::grasp
