#include "trackpick/drivers/conveyor_registers.hpp"

#include <cmath>

namespace trackpick::drivers::conveyor {

namespace {
std::uint16_t word(std::span<const std::uint8_t> b, std::size_t i) noexcept {
  return static_cast<std::uint16_t>((b[2 * i] << 8) | b[2 * i + 1]);
}
void put(std::span<std::uint8_t> b, std::size_t i, std::uint16_t w) noexcept {
  b[2 * i] = static_cast<std::uint8_t>(w >> 8);
  b[2 * i + 1] = static_cast<std::uint8_t>(w & 0xFF);
}
}  // namespace

const char* describe(ParseResult r) noexcept {
  switch (r) {
    case ParseResult::kOk:
      return "ok";
    case ParseResult::kWrongLength:
      return "conveyor: malformed reply (wrong register count)";
    case ParseResult::kReservedBitsSet:
      return "conveyor: malformed reply (undefined status bits set)";
  }
  return "conveyor: malformed reply";
}

void encode_request(const Request& r, std::span<std::uint8_t, kRequestBytes> out) noexcept {
  put(out, 0, static_cast<std::uint16_t>((r.run ? 0x1 : 0) | (r.fault_reset ? 0x2 : 0)));
  put(out, 1, r.speed_mmps);
}

ParseResult parse_request(std::span<const std::uint8_t> b, Request& out) noexcept {
  if (b.size() != static_cast<std::size_t>(kRequestBytes)) return ParseResult::kWrongLength;
  const std::uint16_t control = word(b, 0);
  if ((control & ~0x3u) != 0) return ParseResult::kReservedBitsSet;
  out.run = (control & 0x1) != 0;
  out.fault_reset = (control & 0x2) != 0;
  out.speed_mmps = word(b, 1);
  return ParseResult::kOk;
}

void encode_reply(const Reply& r, std::span<std::uint8_t, kReplyBytes> out) noexcept {
  put(out, 0,
      static_cast<std::uint16_t>((r.running ? 0x1 : 0) | (r.drive_fault ? 0x2 : 0) |
                                 (r.beam_blocked ? 0x4 : 0)));
  put(out, 1, r.speed_mmps);
  put(out, 2, static_cast<std::uint16_t>(r.encoder_counts >> 16));
  put(out, 3, static_cast<std::uint16_t>(r.encoder_counts & 0xFFFF));
  put(out, 4, r.edge_count);
}

ParseResult parse_reply(std::span<const std::uint8_t> b, Reply& out) noexcept {
  if (b.size() != static_cast<std::size_t>(kReplyBytes)) return ParseResult::kWrongLength;
  const std::uint16_t status = word(b, 0);
  if ((status & ~0x7u) != 0) return ParseResult::kReservedBitsSet;
  out.running = (status & 0x1) != 0;
  out.drive_fault = (status & 0x2) != 0;
  out.beam_blocked = (status & 0x4) != 0;
  out.speed_mmps = word(b, 1);
  out.encoder_counts = (static_cast<std::uint32_t>(word(b, 2)) << 16) | word(b, 3);
  out.edge_count = word(b, 4);
  return ParseResult::kOk;
}

std::uint16_t speed_register(double speed_mps) noexcept {
  if (!(speed_mps > 0.0)) return 0;  // also NaN
  const double mm = std::round(speed_mps * 1000.0);
  return mm >= 65535.0 ? std::uint16_t{65535} : static_cast<std::uint16_t>(mm);
}

}  // namespace trackpick::drivers::conveyor
