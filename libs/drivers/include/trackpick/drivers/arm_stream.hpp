#pragma once
/// @file Arm streaming protocol over UDP (in the style of KUKA FRI / UR RTDE), as pure
/// functions over datagrams: no sockets, no allocation, no exceptions (fuzzable, RT safe).
///
/// The robot controller sends a state datagram every control cycle; the client answers each
/// with a command datagram. Both carry a sequence number; the command echoes the sequence of
/// the state it answers. The robot runs a watchdog on the commands: when none arrives for its
/// watchdog time it brings the arm to a controlled stop (bounded deceleration) and reports it
/// in the state flags until a kStop command acknowledges it.
///
/// All fields little-endian, doubles as IEEE 754 binary64.
///   state   (robot -> client): u32 magic 'TPAS', u16 version, u8 dof (1..7), u8 flags,
///           u8 supported command modes (bit per CommandMode), 3 bytes zero, u32 sequence,
///           i64 robot time [ns], then dof x f64 each: position [rad], velocity [rad/s],
///           torque [N m].
///   command (client -> robot): u32 magic 'TPAC', u16 version, u8 dof, u8 mode
///           (StreamMode), u32 sequence, u32 sequence of the answered state, then dof x f64
///           each: value (position [rad], velocity [rad/s] or torque [N m] by mode) and
///           velocity feed-forward [rad/s] (position mode; zero otherwise).
#include <array>
#include <cstdint>
#include <span>

namespace trackpick::drivers::arm_stream {

inline constexpr std::uint32_t kStateMagic = 0x53415054;    // "TPAS" little-endian
inline constexpr std::uint32_t kCommandMagic = 0x43415054;  // "TPAC" little-endian
inline constexpr std::uint16_t kVersion = 1;
inline constexpr int kMaxJoints = 7;
inline constexpr int kStateHeaderBytes = 24;
inline constexpr int kCommandHeaderBytes = 16;
inline constexpr int kMaxStateBytes = kStateHeaderBytes + 3 * 8 * kMaxJoints;
inline constexpr int kMaxCommandBytes = kCommandHeaderBytes + 2 * 8 * kMaxJoints;

constexpr int state_bytes(int dof) noexcept { return kStateHeaderBytes + 3 * 8 * dof; }
constexpr int command_bytes(int dof) noexcept { return kCommandHeaderBytes + 2 * 8 * dof; }

/// State flags.
enum StateFlag : std::uint8_t {
  kFlagCommandsAccepted = 0x01,  ///< the arm follows the client's commands
  kFlagWatchdogStop = 0x02,      ///< commands were missed: the arm stopped (latched)
  kFlagProtectiveStop = 0x04,    ///< the robot's own safety stopped the arm
};

/// Command modes on the wire.
enum class StreamMode : std::uint8_t { kStop = 0, kPosition = 1, kVelocity = 2, kTorque = 3 };
/// Bit of a mode in the state's supported-modes byte.
constexpr std::uint8_t mode_bit(StreamMode m) noexcept {
  return static_cast<std::uint8_t>(1u << static_cast<unsigned>(m));
}

struct State {
  int dof = 0;
  std::uint8_t flags = 0;
  std::uint8_t supported_modes = 0;
  std::uint32_t sequence = 0;
  std::int64_t robot_time_ns = 0;
  std::array<double, kMaxJoints> position{}, velocity{}, torque{};
};

struct Command {
  int dof = 0;
  StreamMode mode = StreamMode::kStop;
  std::uint32_t sequence = 0;
  std::uint32_t state_sequence = 0;
  std::array<double, kMaxJoints> value{}, velocity_ff{};
};

enum class [[nodiscard]] ParseResult : std::uint8_t{
    kOk,
    kTooShort,        ///< shorter than the header
    kBadMagic,        ///< not a datagram of this protocol (or the wrong direction)
    kBadVersion,      ///< another protocol version
    kBadDof,          ///< dof outside 1..7
    kLengthMismatch,  ///< length does not match the dof
    kBadMode,         ///< command mode not defined
    kNotFinite,       ///< a NaN or infinite joint value
};

/// Fixed text for a parse result (a literal).
const char* describe(ParseResult r) noexcept;

/// Encode into `out` (at least state_bytes(s.dof) long); returns the bytes written, 0 when
/// s.dof is outside 1..7 or `out` is too short.
int encode_state(const State& s, std::span<std::uint8_t> out) noexcept;
int encode_command(const Command& c, std::span<std::uint8_t> out) noexcept;
/// Decode one datagram. `out` is untouched unless the result is kOk.
ParseResult parse_state(std::span<const std::uint8_t> datagram, State& out) noexcept;
ParseResult parse_command(std::span<const std::uint8_t> datagram, Command& out) noexcept;

/// True when sequence `a` is newer than `b` (wrapping 32-bit serial arithmetic).
constexpr bool newer(std::uint32_t a, std::uint32_t b) noexcept {
  return static_cast<std::int32_t>(a - b) > 0;
}

}  // namespace trackpick::drivers::arm_stream
