#pragma once
/// @file How far a held part is skewed: a linear ridge regression from the same HOG features the
/// verifier classifies (thesis §6.3.2 needs the angle to revise the grasp; the classifier only
/// gives its side). One regressor per part type and stable-pose class, trained on the held images
/// of a dataset against their measured skew (`skew_deg` of the manifest), the ridge weight chosen
/// by exact leave-one-out error (closed form of the hat matrix). Types without skewed images (the
/// hub: a solid of revolution about its grasp axis) get none.
///
/// File: line 1 "trackpick-skew 1", line 2 JSON header (feature size, scaling, per type: bias,
/// ridge weight, training count, LOO RMSE; payload size and FNV-1a 64 checksum), then one float32
/// little-endian weight row per type over the scaled HOG (`hog_scale_factor`).
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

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
  double loo_rmse_deg = 0;  ///< leave-one-out RMS error of the chosen lambda [deg]
  double loo_max_deg = 0;   ///< leave-one-out largest |error| [deg]
  double range_deg = 0;     ///< largest |skew| seen in training [deg]
};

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
