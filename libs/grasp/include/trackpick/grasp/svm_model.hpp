#pragma once
/// @file The trained grasp verifier: one multi-class LibSVM classifier per part type plus one
/// pooled over all types (thesis §7.3.2: correct / clockwise / counter-clockwise + negative),
/// its file format and classification of a 640x480 webcam frame.
///
/// File (one file; RBF classifiers add a libsvm sidecar next to it):
///   line 1  "trackpick-verifier 1"
///   line 2  JSON header: HOG layout, accepted frame size, feature scaling, classifiers,
///           payload size and FNV-1a 64 checksum
///   rest    float32 little-endian payload: the linear classifiers' weight rows
/// A linear classifier stores one weight vector per one-vs-one pair (w = sum a_i y_i x_i) and
/// its bias; an RBF classifier is kept in libsvm's own model format ("MODEL.<i>.libsvm").
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "trackpick/grasp/hog_features.hpp"
#include "trackpick/grasp/svm_train.hpp"
#include "trackpick/grasp/verifier_types.hpp"

namespace trackpick::grasp {

/// Feature scaling applied to a raw HOG descriptor before the SVM: x' = factor * x.
/// Data-independent (factor = 1/sqrt(blocks), so |x'| <= 1 after OpenCV's L2-Hys block
/// normalisation): no statistic of any image enters it, so leave-one-out folds stay leak-free.
double hog_scale_factor(const HogLayout& layout);

/// Writes `solution` (support vectors = rows of X) in libsvm's own model format; returns the
/// file size [bytes]. Used for RBF classifiers, and for a linear one to compare sizes.
std::size_t write_libsvm_model(const std::string& path, const SvmSolution& solution,
                               const FeatureMatrix& X, const SvmParams& params);

/// Result of classifying one frame.
struct VerifierVerdict {
  GraspLabel label = GraspLabel::negative;
  double score = 0;               ///< mean one-vs-one decision value of the winner (> 0: confident)
  std::string classifier;         ///< part type of the classifier used ("*" = pooled)
  std::vector<int> stable_poses;  ///< the poses of the classifier used (empty: any)
  double hog_ms = 0;              ///< resize + HOG time [ms]
  double predict_ms = 0;          ///< SVM time [ms]
};

/// What one classifier of the file was trained with.
struct ClassifierInfo {
  std::string part_type;  ///< "*" = pooled over all part types
  /// the stable poses (parts.yaml indices) whose grasps it knows, one pose class; empty: any pose
  std::vector<int> stable_poses;
  SvmParams params;
  double cv_accuracy = 0;  ///< model-selection cross-validation accuracy
  int n_train = 0;
  int n_sv = 0;
  std::vector<int> labels;
};

/// A loaded or freshly trained verifier. classify() is const and may run concurrently.
class VerifierModel {
 public:
  VerifierModel();
  ~VerifierModel();
  VerifierModel(VerifierModel&&) noexcept;
  VerifierModel& operator=(VerifierModel&&) noexcept;

  /// Loads MODEL; throws Error naming the file when missing, truncated, corrupt or of another
  /// format.
  static VerifierModel load(const std::string& path);
  /// Writes MODEL (and sidecars for RBF classifiers). Throws Error on I/O failure.
  void save(const std::string& path) const;

  /// Adds a linear classifier (collapsed weights, rows over scaled features).
  void add_linear(const ClassifierInfo& info, const LinearOvo& weights);
  /// Adds a kernel (RBF) classifier from a solution whose support vectors are rows of X (scaled).
  void add_kernel(const ClassifierInfo& info, const SvmSolution& solution, const FeatureMatrix& X);

  const HogLayout& hog_layout() const;
  double scale_factor() const;
  std::vector<ClassifierInfo> classifiers() const;

  /// True when a classifier of `part_type` knows grasps of `stable_pose` (one listing it, or one
  /// of the type without a pose list).
  bool knows(const std::string& part_type, int stable_pose) const;
  /// Classifies a 640x480 webcam frame with the classifier of `part_type` and `stable_pose` (the
  /// one listing the pose; pose -1 or no listing: the type's classifier without a pose list; type
  /// empty: the pooled one). Throws Error on a frame of another size or an unknown type / pose.
  VerifierVerdict classify(const ImageView& frame, const std::string& part_type = {},
                           int stable_pose = -1) const;
  /// Classifies a raw (unscaled) HOG descriptor.
  VerifierVerdict classify_hog(std::span<const float> hog, const std::string& part_type = {},
                               int stable_pose = -1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::grasp
