#pragma once
// The operator's pause as a test scripts it on the fake backend: paused the moment the first part
// of the registry is finished, resumed `hold_s` later; notes whether the belt ran meanwhile (after
// a grace of 2 s for the flow to reach its hold).
#include "fake_backend.hpp"
#include "trackpick/cell/part_registry.hpp"
#include "trackpick/cell/run_control.hpp"

namespace trackpick::cell::test {

struct PauseAfterFirstPart {
  explicit PauseAfterFirstPart(double hold_s = 5.0) : hold(hold_s) {}
  // call once per control cycle with the cell's registry (nullptr before the cell exists)
  void cycle(FakeBackend& b, const PartRegistry* parts) {
    if (control.paused() && b.time_s() > t_pause + 2.0 && b.conveyor().status().running)
      ran_while_held = true;
    if (t_pause < 0 && parts && !parts->parts().empty() && parts->parts().front().finished()) {
      control.pause();
      t_pause = b.time_s();
      t_resume = t_pause + hold;
    }
    if (t_resume > 0 && b.time_s() >= t_resume && control.paused()) control.resume();
  }
  RunControl control;
  double hold;
  double t_pause = -1, t_resume = -1;
  bool ran_while_held = false;
};

}  // namespace trackpick::cell::test
