#include "trackpick/drivers/robotiq_3f_registers.hpp"

#include <algorithm>

namespace trackpick::drivers::robotiq {

const char* describe(ParseResult r) noexcept {
  switch (r) {
    case ParseResult::kOk:
      return "ok";
    case ParseResult::kWrongLength:
      return "gripper: malformed status (not 16 bytes)";
    case ParseResult::kReservedBitsSet:
      return "gripper: malformed status (reserved bits set in the fault byte)";
  }
  return "gripper: malformed status";
}

ParseResult parse_status(std::span<const std::uint8_t> b, Status& out) noexcept {
  if (b.size() != static_cast<std::size_t>(kStatusBytes)) return ParseResult::kWrongLength;
  if ((b[2] & 0xF0) != 0) return ParseResult::kReservedBitsSet;
  Status s;
  s.activated = (b[0] & 0x01) != 0;
  s.mode = static_cast<hal::GripperMode>((b[0] >> 1) & 0x03);
  s.go = (b[0] & 0x08) != 0;
  s.init = static_cast<InitStatus>((b[0] >> 4) & 0x03);
  s.motion = static_cast<MotionStatus>((b[0] >> 6) & 0x03);
  s.fault_code = b[2] & 0x0F;
  for (int f = 0; f < 4; ++f) {
    FingerReading& r = s.fingers[static_cast<std::size_t>(f)];
    r.object = static_cast<FingerStatus>((b[1] >> (2 * f)) & 0x03);
    const auto base = static_cast<std::size_t>(3 + 3 * f);
    r.position_request_echo = b[base];
    r.position = b[base + 1];
    r.current = b[base + 2];
  }
  out = s;
  return ParseResult::kOk;
}

void encode_status(const Status& s, std::span<std::uint8_t, kStatusBytes> out) noexcept {
  std::fill(out.begin(), out.end(), std::uint8_t{0});
  out[0] = static_cast<std::uint8_t>(
      (s.activated ? 0x01 : 0x00) | ((static_cast<unsigned>(s.mode) & 0x03) << 1) |
      (s.go ? 0x08 : 0x00) | ((static_cast<unsigned>(s.init) & 0x03) << 4) |
      ((static_cast<unsigned>(s.motion) & 0x03) << 6));
  out[2] = s.fault_code & 0x0F;
  for (int f = 0; f < 4; ++f) {
    const FingerReading& r = s.fingers[static_cast<std::size_t>(f)];
    out[1] =
        static_cast<std::uint8_t>(out[1] | ((static_cast<unsigned>(r.object) & 0x03) << (2 * f)));
    const auto base = static_cast<std::size_t>(3 + 3 * f);
    out[base] = r.position_request_echo;
    out[base + 1] = r.position;
    out[base + 2] = r.current;
  }
}

void encode_request(const hal::GripperCommand& c,
                    std::span<std::uint8_t, kRequestBytes> out) noexcept {
  std::fill(out.begin(), out.end(), std::uint8_t{0});
  out[0] = static_cast<std::uint8_t>((c.activate ? 0x01 : 0x00) |
                                     ((static_cast<unsigned>(c.mode) & 0x03) << 1) |
                                     (c.go ? 0x08 : 0x00));
  out[3] = c.position;
  out[4] = c.speed;
  out[5] = c.force;
}

ParseResult parse_request(std::span<const std::uint8_t> b, hal::GripperCommand& out) noexcept {
  if (b.size() != static_cast<std::size_t>(kRequestBytes)) return ParseResult::kWrongLength;
  out.activate = (b[0] & 0x01) != 0;
  out.mode = static_cast<hal::GripperMode>((b[0] >> 1) & 0x03);
  out.go = (b[0] & 0x08) != 0;
  out.position = b[3];
  out.speed = b[4];
  out.force = b[5];
  return ParseResult::kOk;
}

const char* describe_fault(std::uint8_t code) noexcept {
  switch (code) {
    case 0x00:
      return "gripper: no fault";
    case 0x05:
      return "gripper fault 0x05: action delayed, activation must complete first";
    case 0x06:
      return "gripper fault 0x06: action delayed, mode change must complete first";
    case 0x07:
      return "gripper fault 0x07: the activation bit must be set before an action";
    case 0x09:
      return "gripper fault 0x09: communication chip not ready";
    case 0x0A:
      return "gripper fault 0x0A: mode change fault, interference on the scissor axis";
    case 0x0B:
      return "gripper fault 0x0B: automatic release in progress";
    case 0x0D:
      return "gripper fault 0x0D: activation fault";
    case 0x0E:
      return "gripper fault 0x0E: mode change fault, scissor interference for more than 20 s";
    case 0x0F:
      return "gripper fault 0x0F: automatic release completed, reset needed";
    default:
      return "gripper: undocumented fault code";
  }
}

bool fault_is_blocking(std::uint8_t code) noexcept { return code >= 0x0A; }

hal::GripperStatus to_hal(const Status& s) noexcept {
  hal::GripperStatus h;
  h.activated =
      s.activated && (s.init == InitStatus::kReady || s.init == InitStatus::kModeChanging);
  h.mode_changing = s.init == InitStatus::kModeChanging;
  h.mode = s.mode;
  h.moving = s.go && s.motion == MotionStatus::kMoving;
  h.object_detected =
      s.motion == MotionStatus::kStoppedSome || s.motion == MotionStatus::kStoppedAll;
  h.fault = fault_is_blocking(s.fault_code);
  if (s.mode == hal::GripperMode::kScissor) {
    h.position = s.fingers[3].position;
  } else {
    const int sum = s.fingers[0].position + s.fingers[1].position + s.fingers[2].position;
    h.position = static_cast<std::uint8_t>((sum + 1) / 3);
  }
  h.opening_m = hal::gripper_opening_m(h.position);
  return h;
}

}  // namespace trackpick::drivers::robotiq
