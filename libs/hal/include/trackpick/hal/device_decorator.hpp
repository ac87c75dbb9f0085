#pragma once
/// @file The lifecycle of a decorator (a device wrapping another: fault injection, restamping):
/// it starts in the wrapped device's state, and its transitions pass on to the wrapped device
/// only where that one is not there yet (the wrapped device may be driven directly as well).
#include "trackpick/hal/device.hpp"

namespace trackpick::hal {

/// Bring decorator `self` to the state of `inner` (configure, then activate if inner is active).
template <class D>
void follow_state(D& self, const Device& inner) {
  if (inner.state() == State::kUnconfigured) return;
  (void)self.configure();
  if (inner.state() == State::kActive) (void)self.activate();
}

inline Result pass_configure(Device& inner) {
  return inner.state() == State::kUnconfigured ? inner.configure() : Result::kOk;
}
inline Result pass_activate(Device& inner) {
  return inner.state() == State::kActive ? Result::kOk : inner.activate();
}
inline Result pass_deactivate(Device& inner) {
  return inner.state() == State::kActive ? inner.deactivate() : Result::kOk;
}
inline Result pass_reset_fault(Device& inner) {
  return inner.state() == State::kFault ? inner.reset_fault() : Result::kOk;
}

}  // namespace trackpick::hal
