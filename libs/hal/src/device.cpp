#include "trackpick/hal/device.hpp"

#include <cstring>

namespace trackpick::hal {

std::string_view to_string(State s) noexcept {
  switch (s) {
    case State::kUnconfigured:
      return "unconfigured";
    case State::kInactive:
      return "inactive";
    case State::kActive:
      return "active";
    case State::kFault:
      return "fault";
  }
  return "?";
}

std::string_view to_string(Result r) noexcept {
  switch (r) {
    case Result::kOk:
      return "ok";
    case Result::kInvalidState:
      return "invalid state";
    case Result::kInvalidValue:
      return "invalid value";
    case Result::kFault:
      return "fault";
  }
  return "?";
}

Result Device::configure() {
  if (state_ != State::kUnconfigured) return Result::kInvalidState;
  fault_message_.reserve(256);
  const Result r = on_configure();
  if (r == Result::kOk)
    state_ = State::kInactive;
  else if (r == Result::kFault)
    state_ = State::kFault;
  return r;
}

Result Device::activate() {
  if (state_ != State::kInactive) return Result::kInvalidState;
  const Result r = on_activate();
  if (r == Result::kOk)
    state_ = State::kActive;
  else if (r == Result::kFault)
    state_ = State::kFault;
  return r;
}

Result Device::deactivate() {
  if (state_ != State::kActive) return Result::kInvalidState;
  const Result r = on_deactivate();
  if (r == Result::kOk)
    state_ = State::kInactive;
  else if (r == Result::kFault)
    state_ = State::kFault;
  return r;
}

Result Device::reset_fault() {
  if (state_ != State::kFault) return Result::kInvalidState;
  const Result r = on_reset_fault();
  if (r == Result::kOk) {
    state_ = State::kInactive;
    fault_message_.clear();
  }
  return r;
}

Result Device::set_fault(const char* message) noexcept {
  state_ = State::kFault;
  // the buffer was reserved in configure(): assigning a short literal does not allocate
  const std::size_t n = std::strlen(message);
  fault_message_.assign(message, n < fault_message_.capacity() ? n : fault_message_.capacity());
  return Result::kFault;
}

}  // namespace trackpick::hal
