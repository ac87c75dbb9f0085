#pragma once
/// @file Device lifecycle shared by every HAL device (after ros2_control's hardware
/// interface): unconfigured -> configure -> inactive -> activate -> active -> deactivate ->
/// inactive. A device fault moves the device to State::kFault and is reported through return
/// codes and fault_message(); it never throws or aborts on the cyclic path.
#include <cstdint>
#include <string>
#include <string_view>

namespace trackpick::hal {

/// Timestamp on the common clock [ns] (monotonic_ns() on hardware, simulated time in the sim).
using TimeNs = std::int64_t;

/// Lifecycle state of a device.
enum class State : std::uint8_t { kUnconfigured, kInactive, kActive, kFault };

/// Result of a lifecycle transition or of a cyclic read/write.
enum class [[nodiscard]] Result : std::uint8_t{
    kOk,            ///< done
    kInvalidState,  ///< the call is not allowed in the current state (nothing changed)
    kInvalidValue,  ///< a command value was out of range or not finite (nothing changed)
    kFault,         ///< the device reports a fault (see fault_message())
};

/// Name of a state / result for logs.
std::string_view to_string(State s) noexcept;
std::string_view to_string(Result r) noexcept;

/// Base of every device: lifecycle plus fault reporting.
class Device {
 public:
  explicit Device(std::string name) : name_(std::move(name)) {}
  virtual ~Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  /// Allocate buffers, check parameters. unconfigured -> inactive. Not real-time safe.
  Result configure();
  /// Start the device (motors enabled, streams started). inactive -> active.
  Result activate();
  /// Stop the device safely. active -> inactive.
  Result deactivate();
  /// Clear a latched fault when the cause is gone. fault -> inactive.
  Result reset_fault();

  State state() const noexcept { return state_; }
  bool active() const noexcept { return state_ == State::kActive; }
  const std::string& name() const noexcept { return name_; }
  /// Human-readable cause of the last fault (empty when none). Not real-time safe to copy.
  const std::string& fault_message() const noexcept { return fault_message_; }

 protected:
  /// Backends implement the transitions; returning kFault latches State::kFault.
  virtual Result on_configure() { return Result::kOk; }
  virtual Result on_activate() { return Result::kOk; }
  virtual Result on_deactivate() { return Result::kOk; }
  virtual Result on_reset_fault() { return Result::kOk; }
  /// Latch a fault (cyclic path: `message` must be a literal, no allocation beyond the
  /// preallocated message buffer). Returns Result::kFault for convenience.
  Result set_fault(const char* message) noexcept;

 private:
  std::string name_;
  std::string fault_message_;
  State state_ = State::kUnconfigured;
};

}  // namespace trackpick::hal
