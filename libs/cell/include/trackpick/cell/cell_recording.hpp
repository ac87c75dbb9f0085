#pragma once
/// @file What the cell publishes into the run's recording and live view
/// (record/run_recording.hpp) beside the control data and the truth: every recognition of a
/// Kinect frame, the parts the eye-to-hand tracking locates in its frames, the wrist webcam's
/// tracking looks (eye in hand), the grasp verifier's verdicts
/// and every part's state changes with the parts in flight. Each call does nothing when the
/// backend records nothing, and none throws (a recording never stops the run).
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/part_registry.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/wrist_part_sensor.hpp"
#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/model_db.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/tracking/detection.hpp"
#include "trackpick/tracking/interception.hpp"

namespace trackpick::cell {

/// The recognition `result` of Kinect `frame` (part `part`'s look `look`; `chosen` the
/// detection the cell picks, one of result.detections, or nullptr): every detection with its
/// model's box and its cluster's box in the image (from result.clusters_base when the recognizer
/// kept them).
void record_recognition(CellBackend& backend, const perception::RgbdFrame& frame,
                        const perception::RecognitionResult& result, const perception::ModelDb& db,
                        int part, int look, const perception::Detection* chosen);

/// One eye-in-hand look of the webcam frame captured at `stamp_ns` at the part it tracks: the
/// search region [px] (x, y, width, height) and what it found.
void record_sighting(CellBackend& backend, hal::TimeNs stamp_ns, int roi_x, int roi_y, int roi_w,
                     int roi_h, const WristSighting& seen);

/// The parts the eye-to-hand tracking located in the Kinect frame captured at `stamp_ns`.
void record_localizations(CellBackend& backend, hal::TimeNs stamp_ns,
                          const std::vector<tracking::Detection>& located);

/// An interception's periods into the recording (/tracking/interception and the 3-D view's
/// /tracking/scene): the filter's estimate of the part, the tool's target and the predicted
/// rendezvous, at most every `min_interval_s` and at every change of phase.
class InterceptionTrace {
 public:
  static constexpr double min_interval_s = 0.02;
  /// Part `part`'s interception at cell time `t_s` [s].
  void record(CellBackend& backend, double t_s, int part, const tracking::PartEstimate& est,
              const tracking::MotionTarget& target);

 private:
  double last_t_s_ = 0;
  tracking::InterceptPhase last_phase_ = tracking::InterceptPhase::kFollow;
  bool any_ = false;
};

/// The grasp verifier's verdict on the grasp of `ctx` (when a check ran).
void record_grasp_verdict(CellBackend& backend, const PostPickContext& ctx,
                          const PostPickCheck& check);

/// An observer for PartRegistry::set_observer that publishes each change on /parts/state (an
/// empty one when the backend records nothing).
PartRegistry::Observer part_state_recorder(CellBackend& backend);

}  // namespace trackpick::cell
