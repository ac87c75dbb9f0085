#pragma once
/// @file A flow's hold at its between-parts point while the operator has the cell paused
/// (run_control.hpp): it begins when the control is paused there and ends when it is resumed,
/// counting the holds and the cell time they took into the run's summary.
#include "trackpick/cell/run_control.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/hal/conveyor.hpp"

namespace trackpick::cell {

class PauseHold {
 public:
  /// @return true while the flow must hold (the control is paused; nullptr: never). The control
  /// is told while the flow holds (RunControl::holding()).
  bool hold(const RunControl* control, double now_s, RunSummary& summary);
  /// The same, and the belt held meanwhile: stopped when it runs as the hold begins (a belt stop
  /// of the summary), started again when the hold ends.
  bool hold_belt(const RunControl* control, hal::Conveyor& conveyor, double now_s,
                 RunSummary& summary);
  /// The run ends: a hold still open ends now.
  void end(double now_s, RunSummary& summary) noexcept;
  bool holding() const noexcept { return holding_; }

 private:
  bool holding_ = false;
  bool belt_held_ = false;
  const RunControl* control_ = nullptr;  // the one held for
  double since_s_ = 0.0;
};

}  // namespace trackpick::cell
