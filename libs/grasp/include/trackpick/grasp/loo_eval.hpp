#pragma once
/// @file Leave-one-out evaluation of the grasp verifier as thesis §7.3.2 defines it, and the
/// statistics of tables 7-1, 7-2 and 7-3.
///
/// Interpretation of §7.3.2 (documented in the README):
/// - intra-class ("one of the poses tests the model trained by others ... record the rate of each
///   type"): per part type, leave one image out, train the multi-class model on the other images
///   of that type only, classify the left-out image; tallied per type.
/// - inter-class ("take one of the elements for testing, and others do the training ... also
///   leave-one-out"): leave one image out of the whole dataset, train one multi-class model on
///   all other images of every type (labels are poses only), classify; tallied per type of the
///   left-out image.
/// - single-class (table 7-1): per type and pose, a +1/-1 model "this pose vs everything else"
///   under intra-class leave-one-out; rate = share of correct +1/-1 decisions.
/// Statistics (§7.3.2): positives = the three poses, negatives = the negative class.
/// TP: pose image predicted as some pose; TN: negative predicted negative; FP: negative predicted
/// as a pose; FN: pose predicted negative; NS: TP whose pose is wrong (substitution).
/// The thesis's accuracy (TP+TN)/total counts substitutions as right; `strict_accuracy` does not.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "trackpick/common/stats.hpp"
#include "trackpick/grasp/svm_train.hpp"
#include "trackpick/grasp/verifier_pipeline.hpp"
#include "trackpick/grasp/verifier_types.hpp"

namespace trackpick::grasp {

/// One leave-one-out fold: the held-out sample and the samples trained on.
struct LooFold {
  int test = 0;
  std::vector<int> train;
};

/// Intra-class folds: for every sample, train = the other samples of its part type.
std::vector<LooFold> intra_class_folds(std::span<const int> type_of);
/// Intra-class folds with stable-pose classes: for every sample, train = the other samples its
/// classifier is trained on (group_subset: the held images of its type and pose class, every
/// negative of its type).
std::vector<LooFold> intra_class_folds(const DatasetFeatures& f, const Grouping& G);
/// Inter-class folds: for every sample, train = every other sample (all types).
std::vector<LooFold> inter_class_folds(std::size_t n);

/// Per-type statistics of tables 7-2 / 7-3.
struct PoseStats {
  int tp = 0, tn = 0, fp = 0, fn = 0, ns = 0, total = 0, exact = 0;
  void add(GraspLabel truth, GraspLabel predicted);
  double precision() const;           ///< TP / (TP + FP)
  double recall() const;              ///< TP / (TP + FN)
  double true_negative_rate() const;  ///< TN / (TN + FP)
  double substitution_rate() const;   ///< NS / TP
  double accuracy() const;            ///< (TP + TN) / (TP + TN + FP + FN), as the thesis
  double strict_accuracy() const;     ///< exact label right / total
};

/// Single-class (+1/-1) leave-one-out rate of one pose model.
struct BinaryRate {
  int right = 0, total = 0;
  double rate() const { return total ? double(right) / total : 0.0; }
};

/// Everything `trackpick eval verifier` reports.
struct VerifierEvaluation {
  SvmParams params;
  std::vector<std::string> types;
  std::vector<PoseStats> intra, inter;               ///< per type
  std::vector<std::string> groups;                   ///< "type poses a,b" per classifier group
  std::vector<PoseStats> intra_by_group;             ///< intra-class, per group
  std::vector<std::array<BinaryRate, 3>> single;     ///< per type: correct, cw, ccw models
  Summary hog_ms, predict_ms, total_ms;              ///< per image, wall clock
  Summary hog_cpu_ms, predict_cpu_ms, total_cpu_ms;  ///< per image, process CPU time
  double gram_s = 0, intra_s = 0, inter_s = 0, single_s = 0;
  /// Every wrong exact label (sample index, true label, predicted label) of each scheme
  struct Miss {
    int sample;
    GraspLabel truth, predicted;
  };
  std::vector<Miss> intra_misses, inter_misses;
  /// With the outline angle (LooOptions::skew_deg given): the classifier's held / not held, and
  /// for a held image of a class with an outline estimator, the label its leave-one-out skew
  /// estimate gives (label_of); per type, the misses, and per class the variant used and the
  /// estimate's leave-one-out RMS error [deg] (-1 / 0 where the class has none).
  bool with_angle = false;
  std::vector<PoseStats> intra_angle, inter_angle;
  std::vector<Miss> intra_angle_misses, inter_angle_misses;
  std::vector<int> angle_variant_by_group;
  std::vector<double> angle_rmse_by_group;
  std::vector<double> angle_estimate;  ///< per sample its leave-one-out estimate (NaN: none)
  int trainings = 0;
  bool synthetic = false;
  std::string generator;
};

/// Which parts of the evaluation run.
struct LooOptions {
  bool single_class = true;    ///< table 7-1 (three +1/-1 models per type)
  bool time_per_image = true;  ///< train the final per-type classifiers and time prediction
  /// per sample its measured skew (NaN for negatives); empty: no outline-angle tallies
  std::vector<double> skew_deg;
  /// per group of grouping(features) the outline variant to use (-1: none, the classifier's
  /// label stands); empty: per class the variant with the smaller leave-one-out error on the
  /// evaluated set itself (a selection on the test data: pass the variants of a model trained on
  /// another set to avoid it)
  std::vector<int> outline_variant_of_group;
};

/// Runs all leave-one-out evaluations with fixed `params`. `gram` = linear_gram(features.X).
/// `log` (may be empty) receives progress lines.
VerifierEvaluation evaluate_loo(const DatasetFeatures& features, const Eigen::MatrixXd& gram,
                                const SvmParams& params, const LooOptions& options = {},
                                const std::function<void(const std::string&)>& log = {});

/// The tables in the thesis's layout (7-1, 7-2, 7-3) and the timing lines.
std::string format_tables(const VerifierEvaluation& eval);
/// JSON: {"intra": {type: {TP, TN, FP, FN, NS, total, precision, ...}}, "inter": ...,
/// "single_class": ..., "time": ...}.
std::string evaluation_json(const VerifierEvaluation& eval);

}  // namespace trackpick::grasp
