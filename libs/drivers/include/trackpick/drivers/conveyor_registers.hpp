#pragma once
/// @file Conveyor PLC / drive register map (Modbus TCP), as pure functions over the wire bytes
/// of the register data: no sockets, no allocation, no exceptions (fuzzable, real-time safe).
///
/// Holding registers, written by the driver (function 16) from address 0:
///   0 control word: bit 0 run, bit 1 fault reset (acts while set); other bits zero
///   1 speed set-point [mm/s]
/// Input registers, read by the driver (function 4) from address 0:
///   0 status word: bit 0 running, bit 1 drive fault, bit 2 light barrier blocked; others zero
///   1 actual belt speed [mm/s]
///   2-3 encoder counter [counts], 32 bits unsigned, high word first, wraps
///   4 light-barrier edge counter, 16 bits, wraps; +1 on every change of the beam
#include <cstdint>
#include <span>

namespace trackpick::drivers::conveyor {

inline constexpr int kRequestRegisters = 2;
inline constexpr int kReplyRegisters = 5;
inline constexpr int kRequestBytes = 2 * kRequestRegisters;
inline constexpr int kReplyBytes = 2 * kReplyRegisters;

struct Request {
  bool run = false;
  bool fault_reset = false;
  std::uint16_t speed_mmps = 0;
};

struct Reply {
  bool running = false;
  bool drive_fault = false;
  bool beam_blocked = false;
  std::uint16_t speed_mmps = 0;
  std::uint32_t encoder_counts = 0;
  std::uint16_t edge_count = 0;
};

enum class [[nodiscard]] ParseResult : std::uint8_t{
    kOk,
    kWrongLength,      ///< not the map's byte count
    kReservedBitsSet,  ///< a control or status bit the map does not define is set
};

/// Fixed text for a parse result (a literal).
const char* describe(ParseResult r) noexcept;

void encode_request(const Request& request, std::span<std::uint8_t, kRequestBytes> out) noexcept;
ParseResult parse_request(std::span<const std::uint8_t> bytes, Request& out) noexcept;
void encode_reply(const Reply& reply, std::span<std::uint8_t, kReplyBytes> out) noexcept;
/// `out` is untouched unless the result is kOk.
ParseResult parse_reply(std::span<const std::uint8_t> bytes, Reply& out) noexcept;

/// Signed travel between two readings of a wrapping 32-bit counter (|travel| < 2^31 counts).
constexpr std::int64_t counter_delta(std::uint32_t previous, std::uint32_t now) noexcept {
  return static_cast<std::int32_t>(now - previous);
}
/// Speed [m/s] -> set-point register [mm/s], rounded and clamped to 0..65535 (NaN -> 0).
std::uint16_t speed_register(double speed_mps) noexcept;

}  // namespace trackpick::drivers::conveyor
