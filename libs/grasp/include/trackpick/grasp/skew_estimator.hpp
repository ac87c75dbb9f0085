#pragma once
/// @file How far a held part is skewed: a linear ridge regression from the same HOG features the
/// verifier classifies (thesis §6.3.2 needs the angle to revise the grasp; the classifier only
/// gives its side). One regressor per part type and stable-pose class, trained on the held images
/// of a dataset against their measured skew (`skew_deg` of the manifest), the ridge weight chosen
/// by exact leave-one-out error (closed form of the hat matrix). Types without skewed images (the
/// hub: a solid of revolution about its grasp axis) get none. Beside it, each class gets the
/// outline estimator (outline_angle.hpp) when that one's leave-one-out error is the smaller; the
/// estimate then comes from the frame's outline, and the estimate's side and size decide the
/// grasp's label (label_of): the classifier says only whether a part is held.
///
/// File: line 1 "trackpick-skew 2", line 2 JSON header (feature size, scaling, per class: bias,
/// ridge weight, training count, LOO RMSE, the labels' skew ranges, the outline estimator's
/// variant, slope, bias and LOO figures; payload size and FNV-1a 64 checksum), then per class one
/// float32 little-endian weight row over the scaled HOG (`hog_scale_factor`) followed, when it has
/// an outline estimator, by its reference histogram (kOutlineBins float32). Files of format 1 (no
/// outline estimators, no skew ranges) load as before.
#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "trackpick/grasp/outline_angle.hpp"
#include "trackpick/grasp/verifier_pipeline.hpp"

namespace trackpick::grasp {

/// One type's regressor: skew_deg = w . x' + bias over the scaled HOG x'.
struct SkewRegressor {
  std::string part_type;
  std::vector<int> stable_poses;  ///< the stable-pose class it is for (empty: any pose)
  std::vector<float> w;
  double bias = 0;
  double lambda = 0;  ///< ridge weight chosen by leave-one-out
  int n_train = 0;
  double loo_rmse_deg = 0;     ///< leave-one-out RMS error of the chosen lambda [deg]
  double loo_max_deg = 0;      ///< leave-one-out largest |error| [deg]
  double range_deg = 0;        ///< largest |skew| seen in training [deg]
  double correct_max_deg = 2;  ///< largest |skew| of a correctly held training image [deg]
  double skewed_min_deg = 5;   ///< smallest |skew| of a skewed training image [deg]
  /// the class's outline estimator, when its leave-one-out error beat the HOG regression's
  std::optional<OutlineAngle> outline;

  /// The |skew| that separates correct from skewed: midway between the two training ranges.
  double label_threshold_deg() const { return 0.5 * (correct_max_deg + skewed_min_deg); }
};

/// The label of a held part skewed by `skew_deg` under `r`'s threshold: correct, cw (> 0), ccw.
GraspLabel label_of(double skew_deg, const SkewRegressor& r);

/// The skew estimators of a verifier.
class SkewEstimator {
 public:
  /// Trains one regressor per part type with skewed images. `gram` = linear_gram(features.X);
  /// `skew_deg` per sample (NaN for negatives). Lambda from `lambdas` by LOO RMSE.
  static SkewEstimator train(const DatasetFeatures& features, const Eigen::MatrixXd& gram,
                             const std::vector<double>& skew_deg,
                             const std::vector<double>& lambdas = {1e-5, 1e-4, 1e-3, 1e-2, 0.1,
                                                                   1.0});
  /// @throws Error naming the file when missing, truncated, corrupt or of another format.
  static SkewEstimator load(const std::string& path);
  /// @throws Error on I/O failure.
  void save(const std::string& path) const;

  /// The regressor of `part_type` in `stable_pose` (one listing the pose, else one without a pose
  /// list; pose -1: the type's first), nullptr when it has none.
  const SkewRegressor* find(const std::string& part_type, int stable_pose = -1) const;
  /// Estimated skew [deg] (+ = clockwise in the image) from a raw (unscaled) HOG descriptor.
  /// @throws Error when find(part_type, stable_pose) is null or hog has the wrong size.
  double estimate_deg(std::span<const float> hog, const std::string& part_type,
                      int stable_pose = -1) const;
  /// The outline estimator's estimate [deg] from an RGB frame; nullopt when the class has no
  /// outline estimator or the frame's outline does not match it (OutlineAngle::min_match).
  std::optional<double> outline_estimate_deg(const ImageView& frame, const std::string& part_type,
                                             int stable_pose = -1) const;
  /// The same from the frame as well: by the outline estimator where it gives one, else by the
  /// HOG regression.
  double estimate_deg(std::span<const float> hog, const ImageView& frame,
                      const std::string& part_type, int stable_pose = -1) const;
  const std::vector<SkewRegressor>& regressors() const { return regressors_; }
  double scale_factor() const { return scale_; }

 private:
  std::vector<SkewRegressor> regressors_;
  double scale_ = 1;
  std::size_t dim_ = 0;
};

/// The estimator file that belongs to verifier MODEL: "MODEL.skew".
std::string skew_estimator_path(const std::string& model_path);

}  // namespace trackpick::grasp
