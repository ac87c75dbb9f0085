#include "trackpick/cell/pause_hold.hpp"

#include <spdlog/spdlog.h>

namespace trackpick::cell {

bool PauseHold::hold(const RunControl* control, double now_s, RunSummary& summary) {
  const bool paused = control && control->paused();
  if (paused && !holding_) {
    holding_ = true;
    control_ = control;
    control->set_holding(true);
    since_s_ = now_s;
    ++summary.pauses;
    spdlog::info("paused at {:.2f} s: the cell holds between parts", now_s);
  } else if (!paused && holding_) {
    holding_ = false;
    if (control_) control_->set_holding(false);
    summary.paused_s += now_s - since_s_;
    spdlog::info("resumed at {:.2f} s after {:.2f} s", now_s, now_s - since_s_);
  }
  return paused;
}

bool PauseHold::hold_belt(const RunControl* control, hal::Conveyor& conveyor, double now_s,
                          RunSummary& summary) {
  if (hold(control, now_s, summary)) {
    if (conveyor.status().running) {
      conveyor.stop();
      ++summary.belt_stops;
      belt_held_ = true;
    }
    return true;
  }
  if (belt_held_) conveyor.start();
  belt_held_ = false;
  return false;
}

void PauseHold::end(double now_s, RunSummary& summary) noexcept {
  if (holding_) summary.paused_s += now_s - since_s_;
  if (holding_ && control_) control_->set_holding(false);
  holding_ = false;
}

}  // namespace trackpick::cell
