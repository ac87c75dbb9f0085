#pragma once
/// @file What an operator changes while a run goes on: pause and resume, and the tool-speed cap of
/// the arm's transfers. Written from any thread (a DDS listener, a console), read by the cell's
/// thread at its decision points; nothing here touches the 1 kHz path.
///
/// A pause holds the cell between parts, never in the middle of one: the part in hand is
/// finished (placed, or given up as it would be), then the cell takes no new part until it is
/// resumed. Static fetching and the stop-at-the-sensor flow hold the belt meanwhile (nothing is
/// lost); the continuous line's belt is the line's and keeps running, so the parts whose window
/// passes while the cell holds are missed with the cause `paused`.
#include <atomic>
#include <cmath>
#include <string>

namespace trackpick::cell {

class RunControl {
 public:
  /// `paused`: the run begins held (`trackpick run --paused`) until resume().
  explicit RunControl(bool paused = false) noexcept : paused_(paused) {}

  void pause() noexcept { paused_.store(true); }
  void resume() noexcept { paused_.store(false); }
  bool paused() const noexcept { return paused_.load(); }
  /// Whether the cell holds for the pause now (it has finished the part in hand); written by the
  /// cell's thread (PauseHold), read by anyone, e.g. a heartbeat saying "pausing" until then.
  bool holding() const noexcept { return holding_.load(); }
  void set_holding(bool h) const noexcept { holding_.store(h); }

  /// The tool-speed cap of the arm's transfers from the next motion the cell plans on [m/s]
  /// (0: the arm's own, `max_tool_speed`; a value above the arm's own is held to it).
  /// @return false, changing nothing, for a negative or non-finite value.
  bool set_tool_speed(double v_mps) noexcept {
    if (!(v_mps >= 0.0) || !std::isfinite(v_mps)) return false;
    tool_speed_.store(v_mps);
    return true;
  }
  double tool_speed() const noexcept { return tool_speed_.load(); }

 private:
  std::atomic<bool> paused_;
  std::atomic<double> tool_speed_{0.0};
  mutable std::atomic<bool> holding_{false};  // the cell's answer, not a command
};

/// Why an operator's speed command of `v_mps` is refused for an arm whose own tool speed is
/// `arm_mps` (0: not known), "" when it is taken: the one rule of the cell's and the line's
/// command topics — a speed from 0 (the arm's own) up to the arm's own.
std::string speed_refusal(double v_mps, double arm_mps);

/// The effective cap: the arm's own `arm_mps`, lowered by the control's speed (nullptr: none).
inline double capped_tool_speed(double arm_mps, const RunControl* control) noexcept {
  const double v = control ? control->tool_speed() : 0.0;
  return v > 0.0 && (v < arm_mps || !(arm_mps > 0.0)) ? v : arm_mps;
}

}  // namespace trackpick::cell
