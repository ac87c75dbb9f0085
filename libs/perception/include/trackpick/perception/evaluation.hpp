#pragma once
/// @file Recognition evaluation: type accuracy, symmetry-aware pose errors and latency.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "trackpick/common/stats.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/perception/scene_source.hpp"

namespace trackpick::perception {

/// Metrics of one group (all parts or one type).
struct RecognitionMetrics {
  std::size_t parts = 0, correct_type = 0, unknown = 0, wrong_type = 0, missed = 0,
              false_positives = 0;
  std::size_t stable_pose_correct = 0;
  double type_accuracy = 0;
  Summary translation_error_mm;  ///< COM position error of correctly typed parts
  Summary rotation_error_deg;    ///< minimum over the part's symmetries
};

/// One part not recognized right: its scene and true stable pose, what became of it and why (the
/// detection matched to it, and how many detections lie within the part's reach: more than one is
/// a part split into clusters).
struct RecognitionMiss {
  std::size_t scene = 0;
  std::string type;
  int stable_pose_id = -1;
  std::string outcome;   ///< "missed" | "unknown" | "wrong type" | "pose" (over 5 mm or 5°)
  std::string detected;  ///< the matched detection's type ("" when missed)
  double confidence = 0;
  int cluster_points = 0;
  int detections_near = 0;  ///< detections whose cluster centroid lies within the part's radius
  double translation_error_mm = 0, rotation_error_deg = 0;  ///< "pose" only
};

struct EvaluationReport {
  std::string source;
  std::size_t scenes = 0;
  RecognitionMetrics overall;
  std::map<std::string, RecognitionMetrics> per_type;
  Summary latency_ms;  ///< per frame, wall
  Summary
      cpu_ms;  ///< per frame, CPU time of the recognizing thread (what one free core would take)
  Summary segmentation_ms;  ///< per frame, wall: back-projection, belt plane and clusters
  std::vector<RecognitionMiss> misses;
  std::string json() const;  ///< the report as JSON text
};

/// Run `recognizer` on `scenes` scenes of `source`; a detection matches the true part whose COM is
/// nearest its cluster centroid in the belt plane (within 4 cm).
EvaluationReport evaluate_recognition(
    Recognizer& recognizer, SceneSource& source, std::size_t scenes,
    const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace trackpick::perception
