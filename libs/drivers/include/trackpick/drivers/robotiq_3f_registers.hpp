#pragma once
/// @file Robotiq 3-finger adaptive gripper register map (Modbus TCP), as pure functions over
/// byte buffers: no sockets, no allocation, no exceptions (fuzzable, real-time safe).
///
/// The gripper exposes 16 request bytes (written as 8 holding registers from address 0) and
/// 16 status bytes (read as 8 input registers from address 0). Each register carries two bytes,
/// the lower-numbered byte in its high half (Modbus big-endian).
///
/// Request bytes: 0 action request (bit 0 rACT activate, bits 1-2 rMOD mode, bit 3 rGTO go to,
/// bit 4 rATR automatic release), 1 gripper options (bit 2 rICF individual finger control,
/// bit 3 rICS individual scissor control), 2 reserved, 3-5 finger A (or all fingers) position,
/// speed, force request, 6-8 finger B, 9-11 finger C, 12-14 scissor axis, 15 reserved.
///
/// Status bytes: 0 gripper status (bit 0 gACT, bits 1-2 gMOD, bit 3 gGTO, bits 4-5 gIMC
/// initialization/mode status, bits 6-7 gSTA motion status), 1 object status (two bits per
/// finger A, B, C, scissor: gDTA, gDTB, gDTC, gDTS), 2 fault status (bits 0-3 gFLT),
/// 3-5 finger A position request echo, position, current, 6-8 finger B, 9-11 finger C,
/// 12-14 scissor axis, 15 reserved.
#include <array>
#include <cstdint>
#include <span>

#include "trackpick/drivers/register_bytes.hpp"
#include "trackpick/hal/gripper.hpp"

namespace trackpick::drivers::robotiq {

inline constexpr int kRequestBytes = 16;
inline constexpr int kStatusBytes = 16;
inline constexpr int kRegisters = 8;  ///< each way

/// gIMC: initialization and mode status.
enum class InitStatus : std::uint8_t {
  kReset = 0,         ///< gripper in reset (or automatic release)
  kActivating = 1,    ///< activation in progress
  kModeChanging = 2,  ///< mode change in progress
  kReady = 3,         ///< activation and mode change completed
};

/// gSTA: motion status (when gGTO = 1).
enum class MotionStatus : std::uint8_t {
  kMoving = 0,          ///< in motion toward the requested position
  kStoppedSome = 1,     ///< one or two fingers stopped before the request (contact)
  kStoppedAll = 2,      ///< all fingers stopped before the request (contact)
  kReachedRequest = 3,  ///< all fingers at the requested position
};

/// gDTx: per-finger object status.
enum class FingerStatus : std::uint8_t {
  kMoving = 0,          ///< moving (only meaningful while gGTO = 1)
  kContactOpening = 1,  ///< stopped on contact while opening
  kContactClosing = 2,  ///< stopped on contact while closing
  kAtRequest = 3,       ///< at the requested position
};

/// One finger's (or the scissor axis') status bytes.
struct FingerReading {
  FingerStatus object = FingerStatus::kMoving;
  std::uint8_t position_request_echo = 0;
  std::uint8_t position = 0;
  std::uint8_t current = 0;  ///< ~10 x current [mA] (device units)
};

/// The decoded status bytes, field for field.
struct Status {
  bool activated = false;  ///< gACT
  hal::GripperMode mode = hal::GripperMode::kBasic;
  bool go = false;  ///< gGTO
  InitStatus init = InitStatus::kReset;
  MotionStatus motion = MotionStatus::kMoving;
  std::uint8_t fault_code = 0;             ///< gFLT, 0 = none
  std::array<FingerReading, 4> fingers{};  ///< A, B, C, scissor
};

enum class [[nodiscard]] ParseResult : std::uint8_t{
    kOk,
    kWrongLength,      ///< not 16 bytes
    kReservedBitsSet,  ///< bits outside gFLT's nibble in the fault byte
};

/// Fixed text for a parse result (a literal).
const char* describe(ParseResult r) noexcept;

/// Decode 16 status bytes. `out` is untouched unless the result is kOk.
ParseResult parse_status(std::span<const std::uint8_t> bytes, Status& out) noexcept;

/// Encode a decoded status back into its 16 status bytes (the gripper's side: peers and the
/// plant server); parse_status() of the result gives `status` again.
void encode_status(const Status& status, std::span<std::uint8_t, kStatusBytes> out) noexcept;

/// Encode a HAL command as 16 request bytes (all fingers together, no automatic release).
/// Finger B/C/scissor request bytes stay zero (ignored by the gripper without rICF/rICS).
void encode_request(const hal::GripperCommand& command,
                    std::span<std::uint8_t, kRequestBytes> out) noexcept;

/// Decode request bytes back into a HAL command (for peers and tests). kWrongLength unless 16.
ParseResult parse_request(std::span<const std::uint8_t> bytes, hal::GripperCommand& out) noexcept;

/// Fault-code meaning (a literal; "undocumented fault code" for codes the map does not list).
const char* describe_fault(std::uint8_t fault_code) noexcept;
/// True for codes that stop the gripper until it is reset: 0x0A and up (mode-change
/// interference, automatic release, activation fault). 0x05-0x09 only delay an action.
bool fault_is_blocking(std::uint8_t fault_code) noexcept;

/// The HAL view of a decoded status: activated after activation (gIMC 2 or 3), moving while
/// gGTO = 1 and gSTA = 0, object detected when fingers stopped on contact (gSTA 1 or 2),
/// position = mean of fingers A, B, C (the scissor axis in scissor mode).
hal::GripperStatus to_hal(const Status& status) noexcept;

}  // namespace trackpick::drivers::robotiq
