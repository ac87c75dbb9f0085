#pragma once
/// @file The fixed-size record the RT thread logs every cycle, and its self-describing layout.
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "trackpick/control/types.hpp"

namespace trackpick::control {

/// One cycle of the control core. Trivially copyable; written by the RT thread into a lock-free
/// ring and by the logger thread to disk. SI units.
struct LogRecord {
  std::int64_t t_ns = 0;           ///< cycle time since start [ns]
  std::uint64_t seq = 0;           ///< cycle sequence number
  double q[kDof] = {};             ///< measured positions [rad]
  double qd[kDof] = {};            ///< measured velocities [rad/s]
  double q_cmd[kDof] = {};         ///< commanded positions [rad]
  double qd_cmd[kDof] = {};        ///< commanded velocities [rad/s]
  double tau_cmd[kDof] = {};       ///< commanded torques [N m]
  double tau[kDof] = {};           ///< measured torques [N m]
  double tool_pose[7] = {};        ///< measured tool pose: x y z [m], quaternion w x y z
  double following_error = 0;      ///< largest |q_cmd - q| over the joints [rad]
  std::uint32_t skill_id = 0;      ///< SkillId of the active skill
  std::uint32_t skill_status = 0;  ///< SkillStatus of the active skill
  std::uint32_t safety_flags = 0;  ///< SafetyFlag bits latched so far
  std::uint32_t compute_ns = 0;    ///< compute time of the previous cycle [ns]
  std::int32_t jitter_ns = 0;      ///< wake-up jitter of this cycle [ns]
  std::uint32_t core_state = 0;    ///< CoreState of the control core
};
static_assert(std::is_trivially_copyable_v<LogRecord>);

/// Field type codes stored in the file header.
enum class FieldType : std::uint32_t { f64 = 1, i64 = 2, u64 = 3, u32 = 4, i32 = 5 };

/// Size in bytes of one element of a field type.
constexpr std::uint32_t field_type_size(FieldType t) noexcept {
  return (t == FieldType::u32 || t == FieldType::i32) ? 4u : 8u;
}

/// One field of the record layout as stored in the header.
struct FieldInfo {
  const char* name;
  FieldType type;
  std::uint32_t count;
  std::uint32_t offset;
};

/// The layout of LogRecord, in memory order (what the file header describes).
inline constexpr std::array<FieldInfo, 16> kLogFields{{
    {"t_ns", FieldType::i64, 1, offsetof(LogRecord, t_ns)},
    {"seq", FieldType::u64, 1, offsetof(LogRecord, seq)},
    {"q", FieldType::f64, kDof, offsetof(LogRecord, q)},
    {"qd", FieldType::f64, kDof, offsetof(LogRecord, qd)},
    {"q_cmd", FieldType::f64, kDof, offsetof(LogRecord, q_cmd)},
    {"qd_cmd", FieldType::f64, kDof, offsetof(LogRecord, qd_cmd)},
    {"tau_cmd", FieldType::f64, kDof, offsetof(LogRecord, tau_cmd)},
    {"tau", FieldType::f64, kDof, offsetof(LogRecord, tau)},
    {"tool_pose", FieldType::f64, 7, offsetof(LogRecord, tool_pose)},
    {"following_error", FieldType::f64, 1, offsetof(LogRecord, following_error)},
    {"skill_id", FieldType::u32, 1, offsetof(LogRecord, skill_id)},
    {"skill_status", FieldType::u32, 1, offsetof(LogRecord, skill_status)},
    {"safety_flags", FieldType::u32, 1, offsetof(LogRecord, safety_flags)},
    {"compute_ns", FieldType::u32, 1, offsetof(LogRecord, compute_ns)},
    {"jitter_ns", FieldType::i32, 1, offsetof(LogRecord, jitter_ns)},
    {"core_state", FieldType::u32, 1, offsetof(LogRecord, core_state)},
}};

}  // namespace trackpick::control
