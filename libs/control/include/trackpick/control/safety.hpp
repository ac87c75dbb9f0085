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
  kPositionLimit = 1u << 0,    ///< a joint beyond its position limit (minus margin)
  kVelocityLimit = 1u << 1,    ///< a joint faster than its maximum velocity (plus tolerance)
  kTorqueLimit = 1u << 2,      ///< measured torque over the limit, or saturation held too long
  kFollowingError = 1u << 3,   ///< following error too large or motion against the command
  kWorkspace = 1u << 4,        ///< tool outside the workspace box
  kCollision = 1u << 5,        ///< arm closer to the fixed cell than the margin (now or on the
                               ///< stopping course)
  kSelfCollision = 1u << 6,    ///< two arm links closer than the margin
  kOverrun = 1u << 7,          ///< RT cycle overran its deadline too many times in a row
  kInvalidState = 1u << 8,     ///< NaN/inf in the measured state
  kIkFailure = 1u << 9,        ///< the Cartesian reference has no IK solution
  kDeviceFault = 1u << 10,     ///< a device read or write failed
  kStopRequest = 1u << 11,     ///< stop requested by the application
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
  int from = 0, to = 1;  ///< indices into ArmPoints
  double radius = 0;     ///< [m]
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
  JointVector q_lower = JointVector::Constant(-1e9), q_upper = JointVector::Constant(1e9);  ///< [rad]
  JointVector v_max = JointVector::Constant(1e9);    ///< [rad/s]
  JointVector tau_max = JointVector::Constant(1e9);  ///< [N m]
  double position_margin = 0;     ///< the limit is reached this far before the joint stop [rad]
  double velocity_tolerance = 0;  ///< fraction over v_max tolerated
  double torque_tolerance = 0;    ///< fraction over tau_max tolerated (measured torque)
  int saturation_max_cycles = 50; ///< consecutive cycles of clipped torque tolerated
  Eigen::Vector3d workspace_min = Eigen::Vector3d::Constant(-1e9);  ///< tool box, base frame [m]
  Eigen::Vector3d workspace_max = Eigen::Vector3d::Constant(1e9);
  double collision_margin = 0;    ///< clearance below which a collision is flagged [m]
  std::vector<ArmCapsule> capsules;
  std::vector<Obstacle> obstacles;
  std::vector<std::pair<int, int>> ignore_obstacle;  ///< (capsule, obstacle) pairs not checked
  std::vector<std::pair<int, int>> self_pairs;  ///< capsule pairs checked for self collision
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
};

/// What the last check found (the first violation of each kind names its joint or pair).
struct SafetyReport {
  std::uint32_t flags = 0;
  int joint = -1;          ///< joint of the first joint-space violation
  int capsule = -1;        ///< capsule of the first collision
  int other = -1;          ///< obstacle (kCollision) or capsule (kSelfCollision)
  bool predicted = false;  ///< the collision is on the stopping course, not yet present
  double value = 0;        ///< offending value (rad, rad/s, N m, m)
  double limit = 0;        ///< the limit it broke
  double min_clearance = 1e9;  ///< smallest clearance of all checked pairs [m]
};

/// The checks. check() is real-time safe (no allocation, no throw, no lock).
class SafetyMonitor {
 public:
  SafetyMonitor() = default;
  /// @throws ConfigError if the configuration is inconsistent.
  explicit SafetyMonitor(SafetyConfig config);
  /// Run every check on `in`. Flags are not latched here (the core latches them).
  SafetyReport check(const SafetyInput& in) noexcept;
  /// At a fault reset: a joint that the stop (or a push) left past its soft limit but inside the
  /// hard limit may stay there, and move back in, without a position fault; it faults again only
  /// if it goes further out than `q` (plus 0.5 deg). The allowance ends once the joint is back
  /// inside its soft limit. (Industrial practice: after a soft-limit overrun the arm may only be
  /// moved back into range.)
  void allow_overrun(const JointVector& q) noexcept;
  const SafetyConfig& config() const noexcept { return config_; }

 private:
  void check_geometry(const ArmPoints& pts, bool predicted, SafetyReport& r) const noexcept;
  SafetyConfig config_;
  std::vector<std::uint8_t> ignore_;  // capsules x obstacles
  int saturated_cycles_[kDof] = {};
  bool overrun_[2][kDof] = {};     // an allowance past the lower [0] / upper [1] soft limit
  double overrun_lo_[kDof] = {};  // the lowest position allowed while overrun_[0][i]
  double overrun_hi_[kDof] = {};  // the highest while overrun_[1][i]
};

}  // namespace trackpick::control
