#pragma once
/// @file The line's recovery after a safety stop, as a task of the cell runtime (it never lets
/// time pass itself):
///
///     stop_belt ─► stopping ─► resetting ─► open_hand ─► opening ─► recovery ─► done
///
/// The belt is stopped; a controlled stop the core is in is waited out (at most 200 waits of
/// 5 ms); the stop's fault bits are noted (before a reset clears them); the core is reset until it
/// is idle (at most 20 resets, 0.05 s apart); the hand opens to the grasp's opening when the core
/// is idle (the part it held is let go where it is: it is missed and rides on when the belt
/// restarts); then the static cell's recovery: the stop counted in the summary
/// (count_safety_stop), the core reset, the tool lifted, the arm back at the initial point
/// (PickPlace::recover_task). Built for only the last stage (`faults` given) it is the static
/// cell's recovery alone.
#include <cstdint>
#include <memory>
#include <optional>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/track_support.hpp"
#include "trackpick/grasp/operation_db.hpp"

namespace trackpick::cell {

/// A safety stop counted in `summary` and logged with its fault bits.
void count_safety_stop(RunSummary& summary, std::uint32_t faults);

class StopRecovery final : public CellTask {
 public:
  /// The whole recovery of a stop while the arm tracked or placed a part grasped with `hand`
  /// (its opening and mode; copied): the tool lifted `lift_m` before the way home. The
  /// references must outlive the task.
  StopRecovery(CellBackend& backend, PickPlace& pick_place, double lift_m, RunSummary& summary,
               const grasp::Grasp& hand, double gripper_timeout_s);
  /// Only the static cell's recovery of a stop whose fault bits `faults` the caller read.
  StopRecovery(CellBackend& backend, PickPlace& pick_place, double lift_m, RunSummary& summary,
               std::uint32_t faults);

  /// The recovery's own outcome (success: the core idle, the arm at the initial point), valid
  /// once finished.
  const PickOutcome& outcome() const noexcept { return out_; }

 private:
  enum class S : std::uint8_t {
    stop_belt,
    stopping,
    resetting,
    open_hand,
    opening,
    recovery,
    recovering
  };
  Step step() override;

  CellBackend& backend_;
  PickPlace& pick_place_;
  double lift_m_;
  RunSummary& summary_;
  std::optional<grasp::Grasp> hand_;
  double gripper_timeout_s_ = 0;
  S s_ = S::stop_belt;
  int waits_ = 0;
  std::uint32_t faults_ = 0;
  HandOpening open_;
  std::unique_ptr<CellTask> recovery_;
  PickOutcome out_;
};

}  // namespace trackpick::cell
