// Arm streaming protocol over UDP (libs/drivers, arm_stream.hpp): the datagram parsers the
// UdpJointGroup driver runs on every received state (parse_state), and the robot side's command
// parser (parse_command, used by the test peers). The first input byte picks the parser, the rest
// is one datagram. A datagram that parses must hold finite values only and encode back to the
// same bytes (the state's three reserved header bytes aside: they are not read).
#include <array>
#include <cmath>
#include <cstring>
#include <span>

#include "fuzz_support.hpp"
#include "trackpick/drivers/arm_stream.hpp"

namespace as = trackpick::drivers::arm_stream;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::span<const std::uint8_t> d(data + 1, size - 1);
  std::array<std::uint8_t, as::kMaxCommandBytes + as::kMaxStateBytes> back{};
  if (data[0] % 2 == 0) {
    as::State s;
    s.dof = -1;  // sentinel: untouched unless kOk
    const as::ParseResult r = as::parse_state(d, s);
    if (as::describe(r) == nullptr) trackpick::fuzz::finding("describe returned null");
    if (r != as::ParseResult::kOk) {
      if (s.dof != -1) trackpick::fuzz::finding("parse_state wrote its output on an error");
      return 0;
    }
    if (s.dof < 1 || s.dof > as::kMaxJoints) trackpick::fuzz::finding("dof out of 1..7 parsed");
    for (int j = 0; j < s.dof; ++j) {
      const auto i = static_cast<std::size_t>(j);
      if (!std::isfinite(s.position[i]) || !std::isfinite(s.velocity[i]) ||
          !std::isfinite(s.torque[i]))
        trackpick::fuzz::finding("a non-finite joint value parsed");
    }
    const int n = as::encode_state(s, back);
    std::array<std::uint8_t, as::kMaxStateBytes> in{};
    std::memcpy(in.data(), d.data(), d.size());
    in[9] = in[10] = in[11] = 0;  // reserved, written as zero
    if (n != static_cast<int>(d.size()) || std::memcmp(back.data(), in.data(), d.size()) != 0)
      trackpick::fuzz::finding("a parsed state does not encode back to its datagram");
  } else {
    as::Command c;
    c.dof = -1;
    const as::ParseResult r = as::parse_command(d, c);
    if (r != as::ParseResult::kOk) {
      if (c.dof != -1) trackpick::fuzz::finding("parse_command wrote its output on an error");
      return 0;
    }
    const int n = as::encode_command(c, back);
    if (n != static_cast<int>(d.size()) || std::memcmp(back.data(), d.data(), d.size()) != 0)
      trackpick::fuzz::finding("a parsed command does not encode back to its datagram");
  }
  return 0;
}
