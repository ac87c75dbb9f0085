#pragma once
/// @file The cell's grasp check (thesis §3.3, Fig. 6.4): after a grasp, one wrist-webcam frame
/// is classified as correct / skewed clockwise / skewed counter-clockwise / no part, with a score
/// and its own calculation time. The model is loaded once; check() runs at camera rate in the
/// perception thread (it allocates: HOG buffers), never in the 1 kHz loop.
#include <memory>
#include <string>
#include <vector>

#include "trackpick/grasp/svm_model.hpp"
#include "trackpick/hal/camera.hpp"

namespace trackpick::grasp {

/// What the cell does with the grasp.
enum class GraspCheckResult : int {
  no_part = -1,    ///< nothing held: retry the pick
  correct = 1,     ///< place as taught
  skewed_cw = 2,   ///< part yawed clockwise in the image: correct (re-grasp or yaw fix)
  skewed_ccw = 3,  ///< counter-clockwise
};
/// "no_part", "correct", "skewed_cw", "skewed_ccw".
const char* to_string(GraspCheckResult r);

/// One check.
struct GraspCheck {
  GraspCheckResult result = GraspCheckResult::no_part;
  double score = 0;  ///< winner's mean one-vs-one decision value (> 0 confident, ~0 unsure)
  double calculation_ms = 0;  ///< resize + HOG + SVM wall time of this call [ms]
  std::string classifier;     ///< part type of the classifier used ("*" = pooled)
};

/// The verifier the cell holds. Thread-safe: check() is const.
class GraspVerifier {
 public:
  /// Loads MODEL (`trackpick train-verifier`); @throws Error naming the file when missing or
  /// corrupt.
  static GraspVerifier load(const std::string& model_path);
  explicit GraspVerifier(VerifierModel model);

  /// Classifies a webcam frame taken after a grasp of `part_type` (the type recognition found;
  /// empty or unknown to the model: the pooled classifier). @throws Error when the frame is not
  /// 640x480 RGB.
  /// `stable_pose`: the pose it was grasped in (the classifier of its pose class; -1: the type's
  /// first).
  GraspCheck check(const hal::RgbFrame& frame, const std::string& part_type,
                   int stable_pose = -1) const;
  /// Part types with their own classifier.
  std::vector<std::string> part_types() const;
  const VerifierModel& model() const { return model_; }

 private:
  VerifierModel model_;
};

}  // namespace trackpick::grasp
