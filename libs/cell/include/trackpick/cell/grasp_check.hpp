#pragma once
/// @file The cell's grasp check after every grasp (thesis §3.3, §6.3.2, issue #9): once the part
/// is lifted (PickPlace's post-pick hook) the wrist webcam is activated for one fresh frame, the
/// verifier classifies it (correct / skewed_cw / skewed_ccw / no_part) and, for a skewed part,
/// the skew estimator gives the angle. A skew is cancelled by turning the tool about its axis at
/// the place pose by -skew (PickPlace falls back to a re-grasp when that pose is out of reach, or
/// when no angle is known); every skew is recorded as a revision of the grasp in the revision
/// database (libs/tracking, per type x stable pose). A missing webcam frame is a verdict ("no
/// webcam frame"): the part is placed unverified. Application thread (allocates, I/O).
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/camera_wait.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/grasp/grasp_check.hpp"
#include "trackpick/grasp/hog_features.hpp"
#include "trackpick/grasp/skew_estimator.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/tracking/revision_db.hpp"

namespace trackpick::cell {

/// Settings of the check (values without a source are assumed; reason given).
struct GraspCheckConfig {
  double frame_timeout_s = 1.0;  ///< no fresh webcam frame this long → "no webcam frame"
  double settle_s = 0.2;         ///< wait after post-pick before looking (the part stops swinging)
  /// skewed estimates beyond this are not trusted for a yaw fix: re-grasp instead (the
  /// estimator's training range is 25 deg)
  double max_yaw_correction_deg = 30.0;
  std::string revision_db_path;  ///< "" → revisions kept in memory only
  std::string frame_dir;  ///< "" → webcam frames not saved; else DIR/grasp_NNN_<verdict>.png
  /// a grasp whose (type, stable pose) the model has no classifier for is not looked at (verdict
  /// "not verified", placed as planned); this list restricts it further (per part type, the
  /// stable poses to look at; empty: every pose the model knows)
  std::vector<std::pair<std::string, std::vector<int>>> verified_poses;
  /// revise later grasps of a (type, stable pose) by the average of its recorded revisions
  bool apply_revisions = true;
};

/// The post-pick check (install with `pick_place.set_post_pick_task(...)` calling check_task(), as
/// install_grasp_check does).
class GraspChecker {
 public:
  /// `backend` must outlive the checker. The webcam is deactivated here and activated only for
  /// each look. `skew`: the estimator (nullopt → a skewed part is always re-grasped).
  GraspChecker(CellBackend& backend, grasp::GraspVerifier verifier,
               std::optional<grasp::SkewEstimator> skew, GraspCheckConfig config);

  /// The check of one grasp as a task of the cell runtime (it never lets time pass itself):
  ///
  ///     begin ─► settle ─► frame ─► classify ─► done
  ///
  /// begin: a grasp the verifier never saw ends at once ("not verified"); settle: the part stops
  /// swinging (settle_s); frame: a fresh webcam frame (FreshFrameWait, frame_timeout_s; none: "no
  /// webcam frame", the part is placed unverified); classify: the verdict, the skew and the action,
  /// the revision recorded. `check` holds the result once the task finished; the checker must
  /// outlive the task. PickPlace's post-pick stage runs it (set_post_pick_task).
  std::unique_ptr<CellTask> check_task(const PostPickContext& context, PostPickCheck& check);
  /// The same run to its end on the calling thread, the backend's time advanced here: for callers
  /// outside the cell runtime (tests, a hook set with set_post_pick_hook).
  PostPickCheck operator()(const PostPickContext& context);

  /// PickPlace's grasp-revision hook: the taught grasp (context.T_base_tool_planned) revised by
  /// the average of the revisions recorded for (type, stable pose) (thesis §6.3.2, the equation
  /// after 6-8); unchanged while none is recorded or apply_revisions is off.
  Pose revise(const PostPickContext& context) const;
  const tracking::RevisionDb& revisions() const noexcept { return revisions_; }
  tracking::RevisionDb& revisions() noexcept { return revisions_; }

 private:
  class CheckTask;  // check_task()
  /// The check's start: false when the grasp is not looked at (`c` then holds the verdict).
  bool begin_check(const PostPickContext& context, PostPickCheck& c);
  /// The fresh frame in frame_ classified into `c`.
  void classify(const PostPickContext& context, PostPickCheck& c);
  /// records the grasp that would have held the part straight (the grasp made turned by the
  /// residual skew), relative to the taught one
  void record_revision(const PostPickContext& context, double residual_skew_rad);
  CellBackend& backend_;
  grasp::GraspVerifier verifier_;
  std::optional<grasp::SkewEstimator> skew_;
  grasp::HogExtractor hog_;
  GraspCheckConfig config_;
  tracking::RevisionDb revisions_;
  hal::RgbFrame frame_;
  std::vector<float> descriptor_;
  int looks_ = 0;
};

/// The shipped verifier and, when present next to it, its skew estimator (`MODEL.skew`).
/// @throws Error naming the file when the model is missing or corrupt (or the estimator corrupt).
GraspChecker make_grasp_checker(CellBackend& backend, GraspCheckConfig config,
                                const std::string& model_path = "");

struct RunOptions;
/// `trackpick run`'s wiring: the checker of `config` (the tuning file's) and `options` (nullptr
/// when verify_grasps is off) installed as `pick_place`'s post-pick hook, revisions in
/// OUT/revisions.json, and the `grasp_yaw_error_deg` injection (seeded by the run's seed).
std::unique_ptr<GraspChecker> install_grasp_check(CellBackend& backend,
                                                  const model::CellConfig& cell,
                                                  PickPlace& pick_place, const RunOptions& options,
                                                  GraspCheckConfig config = {});

/// Adds one finished pick's check to the part's record and the run's counters
/// (`verified_correct`, `verified_skewed`, `corrected`, failures "no webcam frame").
void record_grasp_check(const PickOutcome& outcome, PartRecord& record, RunSummary& summary);

}  // namespace trackpick::cell
