#pragma once
/// @file The Safety passive skill (thesis §4.3.4): joint position / velocity / torque limits,
/// following error, workspace box, collisions of the arm against the fixed cell and itself
/// (capsules and boxes), and the RT overrun watchdog. It reports faults as flag bits; the control
/// core reacts with a controlled stop, a hold, and a latched fault until an explicit reset.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "trackpick/control/geometry.hpp"
#include "trackpick/control/types.hpp"

namespace trackpick::control {

/// Safety fault bits (a fault word may hold several).
enum SafetyFlag : std::uint32_t {
  kPositionLimit = 1u << 0,   ///< a joint beyond its position limit (minus margin)
  kVelocityLimit = 1u << 1,   ///< a joint faster than its maximum velocity (plus tolerance)
  kTorqueLimit = 1u << 2,     ///< measured torque over the limit, or saturation held too long
  kFollowingError = 1u << 3,  ///< following error too large or motion against the command
  kWorkspace = 1u << 4,       ///< tool outside the workspace box
  kCollision = 1u << 5,       ///< arm closer to the fixed cell than the margin (now or on the
                              ///< stopping course)
  kSelfCollision = 1u << 6,   ///< two arm links closer than the margin
  kOverrun = 1u << 7,         ///< RT cycle overran its deadline too many times in a row
  kInvalidState = 1u << 8,    ///< NaN/inf in the measured state
  kIkFailure = 1u << 9,       ///< the Cartesian reference has no IK solution
  kDeviceFault = 1u << 10,    ///< a device read or write failed
  kStopRequest = 1u << 11,    ///< stop requested by the application
  kExternalStop = 1u << 12,   ///< the cell's safety stop input tripped (an e-stop chain, a light
                              ///< curtain, a door switch): raise_fault() from its monitor
};

/// Name of one flag bit ("position_limit", ...); "unknown" for other values.
const char* safety_flag_name(std::uint32_t bit) noexcept;
/// Comma-separated names of all bits in `flags` (allocates: not for the RT path).
std::string describe_safety_flags(std::uint32_t flags);

/// Points along the arm in the base frame: base origin, link frames 1..7 origins, tool origin.
inline constexpr int kArmPoints = kDof + 2;
using ArmPoints = std::array<Eigen::Vector3d, kArmPoints>;

/// A capsule of the arm model between two of the ArmPoints.
struct ArmCapsule {
  int from = 0, to = 1;     ///< indices into ArmPoints
  double radius = 0;        ///< [m]
  double end_fraction = 1;  ///< the capsule ends this fraction of the way to `to` (e.g. the
                            ///< gripper palm ends before the fingertips, which touch parts)
};

/// A named fixed obstacle of the cell (table, conveyor, platforms).
struct Obstacle {
  std::string name;
  Box box;
};

/// Safety settings. Joint limits come from the robot model; the rest from data/control/safety.yaml.
struct SafetyConfig {
  JointVector q_lower = JointVector::Constant(-1e9),
              q_upper = JointVector::Constant(1e9);  ///< [rad]
  JointVector v_max = JointVector::Constant(1e9);    ///< [rad/s]
  JointVector tau_max = JointVector::Constant(1e9);  ///< [N m]
  double position_margin = 0;  ///< the limit is reached this far before the joint stop [rad]
  /// The controlled stop's per-joint acceleration and jerk limits (the StopSkill's; the control
  /// core fills them from its stop skill). A joint moving toward a limit faults once the stop
  /// from its reference would end within position_margin of that limit. 0 = no braking check
  /// (position only).
  JointVector stop_acceleration = JointVector::Zero();  ///< [rad/s^2]
  JointVector stop_jerk = JointVector::Zero();          ///< [rad/s^3]
  /// How much later than the checked reference the stop may start [s]: the reference moves on at
  /// its velocity meanwhile (lockstep: 0 cycles late; threads: the passive tick's age plus the
  /// RT cycle that latches the fault)
  double stop_reaction_time = 0;
  double velocity_tolerance = 0;   ///< fraction over v_max tolerated
  double torque_tolerance = 0;     ///< fraction over tau_max tolerated (measured torque)
  int saturation_max_cycles = 50;  ///< consecutive cycles of clipped torque tolerated
  Eigen::Vector3d workspace_min = Eigen::Vector3d::Constant(-1e9);  ///< tool box, base frame [m]
  Eigen::Vector3d workspace_max = Eigen::Vector3d::Constant(1e9);
  double collision_margin = 0;  ///< clearance below which a collision is flagged [m]
  std::vector<ArmCapsule> capsules;
  std::vector<Obstacle> obstacles;
  std::vector<std::pair<int, int>> ignore_obstacle;  ///< (capsule, obstacle) pairs not checked
  std::vector<std::pair<int, int>> self_pairs;       ///< capsule pairs checked for self collision
                                                     ///< (links joined by a joint always touch, so
                                                     ///< the pairs are listed, not derived)

  /// Load the geometric part from YAML (see data/control/safety.yaml); joint limits are left as
  /// they are. @throws ConfigError naming file and field.
  static SafetyConfig load_file(const std::string& path);
  /// Check consistency (indices, radii, margins); @throws ConfigError naming `origin`.
  void validate(const std::string& origin) const;
};

/// Input of one safety check.
struct SafetyInput {
  JointSample meas;
  std::uint32_t saturated_mask = 0;  ///< joints whose torque the controller clipped this cycle
  ArmPoints points{};                ///< arm points at the measured configuration
  ArmPoints stop_points{};           ///< arm points where the arm would stop from here
  bool have_stop_points = false;
  JointReference ref;     ///< the reference the controlled stop would start from
  bool have_ref = false;  ///< else the braking check starts from `meas` (at a = 0)
};

/// Where one joint's controlled stop goes: the time-optimal jerk-limited profile from velocity
/// `v` and acceleration `a` to rest (v = a = 0) within |a| <= a_max, |j| <= j_max, as the OTG's
/// unsynchronized velocity interface plans it for StopSkill (which starts from an acceleration
/// clamped to the limit, as here). Displacements from the start [rad].
struct StopExtent {
  double max = 0;  ///< the farthest it gets in the + direction (>= 0)
  double min = 0;  ///< in the - direction (<= 0)
  double end = 0;  ///< where it comes to rest
};
/// Real-time safe. `a_max`, `j_max` > 0.
StopExtent stopping_extent(double v, double a, double a_max, double j_max) noexcept;

/// What the last check found (the first violation of each kind names its joint or pair).
struct SafetyReport {
  std::uint32_t flags = 0;
  int joint = -1;              ///< joint of the first joint-space violation
  int capsule = -1;            ///< capsule of the first collision
  int other = -1;              ///< obstacle (kCollision) or capsule (kSelfCollision)
  bool predicted = false;      ///< the collision (or the position limit: `value` is then where the
                               ///< stop would end) is on the stopping course, not yet present
  double value = 0;            ///< offending value (rad, rad/s, N m, m)
  double limit = 0;            ///< the limit it broke
  double min_clearance = 1e9;  ///< smallest clearance of all checked pairs [m]
  std::uint32_t recovery_mask = 0;  ///< joints under a reset's recovery allowance (allow_overrun)
};

/// After a reset left joints out of range (ControlCore::recovery_joints()): `q` with every joint
/// past its soft limit moved to `clearance` inside it, the others where they are - the first
/// motion of a recovery. @return false (target = q) when every joint is in range.
bool recovery_target(const SafetyConfig& config, const JointVector& q, double clearance,
                     JointVector& target) noexcept;

/// The checks. check() is real-time safe (no allocation, no throw, no lock).
class SafetyMonitor {
 public:
  SafetyMonitor() = default;
  /// @throws ConfigError if the configuration is inconsistent.
  explicit SafetyMonitor(SafetyConfig config);
  /// Run every check on `in`. Flags are not latched here (the core latches them).
  SafetyReport check(const SafetyInput& in) noexcept;
  /// At a fault reset (the recovery allowance): a joint that is past its soft limit - whatever
  /// put it there: a stop, a push, a start out of range, even past the hard limit - may stay
  /// there and move back in without a position fault; it faults again if it goes further out
  /// than `q` (plus 0.5 deg), or its stop would. The allowance ends once the joint is back inside
  /// its soft limit. (Industrial practice: after an overtravel the axis may only be jogged back
  /// into range.) Joints in range get none.
  void allow_overrun(const JointVector& q) noexcept;
  const SafetyConfig& config() const noexcept { return config_; }

 private:
  void check_geometry(const ArmPoints& pts, bool predicted, SafetyReport& r) const noexcept;
  SafetyConfig config_;
  std::vector<std::uint8_t> ignore_;  // capsules x obstacles
  int saturated_cycles_[kDof] = {};
  bool braking_ = false;          // stop_acceleration and stop_jerk set: the braking check runs
  bool overrun_[2][kDof] = {};    // an allowance past the lower [0] / upper [1] soft limit
  double overrun_lo_[kDof] = {};  // the lowest position allowed while overrun_[0][i]
  double overrun_hi_[kDof] = {};  // the highest while overrun_[1][i]
};

}  // namespace trackpick::control
