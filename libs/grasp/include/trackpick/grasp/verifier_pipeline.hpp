#pragma once
/// @file Dataset -> HOG features -> trained VerifierModel (`trackpick train-verifier`).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "trackpick/grasp/hog_features.hpp"
#include "trackpick/grasp/outline_angle.hpp"
#include "trackpick/grasp/svm_model.hpp"
#include "trackpick/grasp/svm_train.hpp"
#include "trackpick/grasp/verifier_dataset.hpp"

namespace trackpick::grasp {

/// The images one classifier is for: a part type in one stable-pose class (every pose of the
/// class looks the same in the hand); pose_class -1 when the dataset records no poses.
struct FeatureGroup {
  int type = 0;  ///< index into DatasetFeatures::types
  int pose_class = -1;
  std::vector<int> stable_poses;  ///< the poses of the class seen in the dataset, ascending
};

/// HOG of every dataset image, computed once and scaled (hog_scale_factor).
struct DatasetFeatures {
  FeatureMatrix X;                   ///< samples x 45,900, scaled
  std::vector<int> labels;           ///< libsvm label per sample (GraspLabel value)
  std::vector<int> type_of;          ///< index into `types` per sample
  std::vector<std::string> types;    ///< part types, first-appearance order
  std::vector<int> group_of;         ///< index into `groups` per sample
  std::vector<FeatureGroup> groups;  ///< (type, pose class), first-appearance order
  std::vector<int> stable_pose_of;   ///< stable pose per sample (-1: not recorded)
  std::vector<double> hog_ms;        ///< resize + HOG time per image [ms] (image decoding excluded)
  std::vector<double> hog_cpu_ms;    ///< the same as process CPU time [ms] (all threads of OpenCV)
  /// the part's outline histogram per sample, one per outline_variant() (all zero for a grey
  /// frame; empty for hand-built features)
  std::vector<std::array<OutlineHistogram, kOutlineVariants>> outlines;
  double scale = 1;
  HogLayout layout;
};

/// Process CPU time [ms] (CLOCK_PROCESS_CPUTIME_ID): the cost of a step on a shared machine.
double process_cpu_ms();

/// Loads every image (each must be a 640x480 webcam frame) and computes its HOG and outline
/// histograms.
/// `progress(done, total)` may be empty. Throws Error naming a bad image.
DatasetFeatures extract_features(const GraspDataset& dataset, const HogLayout& layout = {},
                                 const std::function<void(int, int)>& progress = {});

/// Builds group_of / groups from per-sample type indices, pose classes and stable poses.
void assign_groups(DatasetFeatures& f, const std::vector<int>& pose_class_of);

/// The groups of `f`: its own, or one per type when none were assigned (hand-built features).
struct Grouping {
  std::vector<int> group_of;
  std::vector<FeatureGroup> groups;
};
Grouping grouping(const DatasetFeatures& f);

/// The training images of group `g`'s classifier: the held images of its (type, pose class) and
/// every negative of its type (a negative holds nothing, whichever pose was tried), except
/// sample `without` (-1: none).
std::vector<int> group_subset(const DatasetFeatures& f, const Grouping& G, int g, int without = -1);

/// How train_verifier picks kernel and parameters.
struct TrainOptions {
  std::vector<SvmParams> grid = default_param_grid();
  int folds = 5;           ///< stratified k-fold cross-validation for model selection
  std::uint64_t seed = 1;  ///< fold assignment
  bool per_type = true;    ///< one classifier per part type (the cell knows the type)
  bool pooled = true;      ///< one classifier over all types ("*")
};

/// Per classifier: the cross-validation score of every candidate.
struct TrainReport {
  std::vector<ClassifierInfo> chosen;
  std::vector<std::vector<CvScore>> scores;
  double seconds = 0;
};

/// Selects parameters by cross-validation and trains the final classifiers on all samples.
/// `gram` = linear_gram(features.X).
VerifierModel train_verifier(const DatasetFeatures& features, const Eigen::MatrixXd& gram,
                             const TrainOptions& options, TrainReport* report = nullptr);

/// Trains one classifier with fixed parameters on `subset` and adds it to `model`
/// (`stable_poses`: the poses it knows, empty = any).
void add_classifier(VerifierModel& model, const DatasetFeatures& features,
                    const Eigen::MatrixXd& gram, const std::vector<int>& subset,
                    const std::string& part_type, const SvmParams& params, double cv_accuracy,
                    const std::vector<int>& stable_poses = {});

}  // namespace trackpick::grasp
