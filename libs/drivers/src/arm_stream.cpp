#include "trackpick/drivers/arm_stream.hpp"

#include <bit>
#include <cmath>

namespace trackpick::drivers::arm_stream {

namespace {

void put_u(std::span<std::uint8_t> b, std::size_t at, std::uint64_t v, int n) noexcept {
  for (int i = 0; i < n; ++i)
    b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint64_t get_u(std::span<const std::uint8_t> b, std::size_t at, int n) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= static_cast<std::uint64_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
  return v;
}
void put_f(std::span<std::uint8_t> b, std::size_t at, double d) noexcept {
  put_u(b, at, std::bit_cast<std::uint64_t>(d), 8);
}
double get_f(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return std::bit_cast<double>(get_u(b, at, 8));
}

// common header checks: magic, version, dof, length
ParseResult check(std::span<const std::uint8_t> b, std::uint32_t magic, int header, int per_joint,
                  int& dof) noexcept {
  if (b.size() < static_cast<std::size_t>(header)) return ParseResult::kTooShort;
  if (get_u(b, 0, 4) != magic) return ParseResult::kBadMagic;
  if (get_u(b, 4, 2) != kVersion) return ParseResult::kBadVersion;
  dof = b[6];
  if (dof < 1 || dof > kMaxJoints) return ParseResult::kBadDof;
  if (b.size() != static_cast<std::size_t>(header + per_joint * dof))
    return ParseResult::kLengthMismatch;
  return ParseResult::kOk;
}

}  // namespace

const char* describe(ParseResult r) noexcept {
  switch (r) {
    case ParseResult::kOk:
      return "ok";
    case ParseResult::kTooShort:
      return "arm: malformed datagram (shorter than the header)";
    case ParseResult::kBadMagic:
      return "arm: malformed datagram (wrong magic)";
    case ParseResult::kBadVersion:
      return "arm: malformed datagram (unsupported protocol version)";
    case ParseResult::kBadDof:
      return "arm: malformed datagram (joint count outside 1..7)";
    case ParseResult::kLengthMismatch:
      return "arm: malformed datagram (length does not match the joint count)";
    case ParseResult::kBadMode:
      return "arm: malformed datagram (undefined command mode)";
    case ParseResult::kNotFinite:
      return "arm: malformed datagram (non-finite joint value)";
  }
  return "arm: malformed datagram";
}

int encode_state(const State& s, std::span<std::uint8_t> out) noexcept {
  if (s.dof < 1 || s.dof > kMaxJoints) return 0;
  const int n = state_bytes(s.dof);
  if (out.size() < static_cast<std::size_t>(n)) return 0;
  put_u(out, 0, kStateMagic, 4);
  put_u(out, 4, kVersion, 2);
  out[6] = static_cast<std::uint8_t>(s.dof);
  out[7] = s.flags;
  out[8] = s.supported_modes;
  out[9] = out[10] = out[11] = 0;
  put_u(out, 12, s.sequence, 4);
  put_u(out, 16, static_cast<std::uint64_t>(s.robot_time_ns), 8);
  for (int j = 0; j < s.dof; ++j) {
    const auto at = static_cast<std::size_t>(kStateHeaderBytes + 24 * j);
    const auto i = static_cast<std::size_t>(j);
    put_f(out, at, s.position[i]);
    put_f(out, at + 8, s.velocity[i]);
    put_f(out, at + 16, s.torque[i]);
  }
  return n;
}

ParseResult parse_state(std::span<const std::uint8_t> b, State& out) noexcept {
  int dof = 0;
  const ParseResult r = check(b, kStateMagic, kStateHeaderBytes, 24, dof);
  if (r != ParseResult::kOk) return r;
  State s;
  s.dof = dof;
  s.flags = b[7];
  s.supported_modes = b[8];
  s.sequence = static_cast<std::uint32_t>(get_u(b, 12, 4));
  s.robot_time_ns = static_cast<std::int64_t>(get_u(b, 16, 8));
  for (int j = 0; j < dof; ++j) {
    const auto at = static_cast<std::size_t>(kStateHeaderBytes + 24 * j);
    const auto i = static_cast<std::size_t>(j);
    s.position[i] = get_f(b, at);
    s.velocity[i] = get_f(b, at + 8);
    s.torque[i] = get_f(b, at + 16);
    if (!std::isfinite(s.position[i]) || !std::isfinite(s.velocity[i]) ||
        !std::isfinite(s.torque[i]))
      return ParseResult::kNotFinite;
  }
  out = s;
  return ParseResult::kOk;
}

int encode_command(const Command& c, std::span<std::uint8_t> out) noexcept {
  if (c.dof < 1 || c.dof > kMaxJoints) return 0;
  const int n = command_bytes(c.dof);
  if (out.size() < static_cast<std::size_t>(n)) return 0;
  put_u(out, 0, kCommandMagic, 4);
  put_u(out, 4, kVersion, 2);
  out[6] = static_cast<std::uint8_t>(c.dof);
  out[7] = static_cast<std::uint8_t>(c.mode);
  put_u(out, 8, c.sequence, 4);
  put_u(out, 12, c.state_sequence, 4);
  for (int j = 0; j < c.dof; ++j) {
    const auto at = static_cast<std::size_t>(kCommandHeaderBytes + 16 * j);
    const auto i = static_cast<std::size_t>(j);
    put_f(out, at, c.value[i]);
    put_f(out, at + 8, c.velocity_ff[i]);
  }
  return n;
}

ParseResult parse_command(std::span<const std::uint8_t> b, Command& out) noexcept {
  int dof = 0;
  const ParseResult r = check(b, kCommandMagic, kCommandHeaderBytes, 16, dof);
  if (r != ParseResult::kOk) return r;
  if (b[7] > static_cast<std::uint8_t>(StreamMode::kTorque)) return ParseResult::kBadMode;
  Command c;
  c.dof = dof;
  c.mode = static_cast<StreamMode>(b[7]);
  c.sequence = static_cast<std::uint32_t>(get_u(b, 8, 4));
  c.state_sequence = static_cast<std::uint32_t>(get_u(b, 12, 4));
  for (int j = 0; j < dof; ++j) {
    const auto at = static_cast<std::size_t>(kCommandHeaderBytes + 16 * j);
    const auto i = static_cast<std::size_t>(j);
    c.value[i] = get_f(b, at);
    c.velocity_ff[i] = get_f(b, at + 8);
    if (!std::isfinite(c.value[i]) || !std::isfinite(c.velocity_ff[i]))
      return ParseResult::kNotFinite;
  }
  out = c;
  return ParseResult::kOk;
}

}  // namespace trackpick::drivers::arm_stream
