#pragma once
/// @file Active skills (thesis §4.3.4): services that run only when called, one at a time, on the
/// RT thread. A skill turns the state of this cycle into a joint or Cartesian reference; the core
/// then runs IK (for Cartesian references) and the joint controller.
///
/// Ownership and threads: the application configures a skill object (targets, limits) on its own
/// thread, then hands it to ControlCore::start(); from then until the core reports it finished,
/// only the RT thread touches it (except through the skill's own mailboxes, e.g. TrackTarget's
/// target mailbox). start() and update() run on the RT thread: noexcept, no allocation, no lock,
/// no I/O.
#include <cstdint>

#include "trackpick/control/types.hpp"

namespace trackpick::control {

class ArmKinematics;

/// Identifies a skill in logs and the robot state.
enum class SkillId : std::uint32_t {
  none = 0,
  hold = 1,
  stop = 2,
  joint_move = 3,
  cartesian_move = 4,
  track_target = 5,
  gripper = 6,
  hand_guide = 7,
};
/// Name of a skill id ("hold", "joint_move", ...).
const char* to_string(SkillId id) noexcept;

/// Result of a skill update.
enum class [[nodiscard]] SkillStatus : std::uint8_t{
    running,  ///< keep calling update()
    done,     ///< finished; the output of this cycle is its final reference
    failed,   ///< cannot continue (the core stops the arm and reports the skill's error)
};

/// Read-only view of the current cycle, filled by the core before update().
struct SkillContext {
  std::int64_t t_ns = 0;                     ///< cycle time [ns]
  double dt = 1e-3;                          ///< period [s]
  const JointSample* meas = nullptr;         ///< measured joints
  const JointReference* last_ref = nullptr;  ///< joint reference of the previous cycle
  const Pose* T_base_tool = nullptr;         ///< measured tool pose (FK of meas->q)
  const Jacobian* J = nullptr;               ///< tool Jacobian at meas->q
  const JointVector* gravity = nullptr;      ///< gravity torques at meas->q [N m]
  ArmKinematics* kinematics = nullptr;       ///< RT kinematics (FK/IK) for skills that need it
};

/// Output of a skill update: one reference, joint or Cartesian, plus extra feed-forward torque.
struct SkillOutput {
  bool cartesian = false;  ///< true: `cart` is used (IK follows), else `joint`
  JointReference joint;
  CartesianReference cart;
  JointVector tau_extra = JointVector::Zero();  ///< added feed-forward torque [N m]
  bool compliant = false;  ///< the skill expects the arm to be pushed off its reference (hand
                           ///< guiding): the following-error fault is not raised and the
                           ///< controller's integral is frozen (it would absorb the push)
  /// While compliant: joint stiffness per joint [N m/rad] of the torque-level PD the controller
  /// switches to (JointController::update_compliant); 0 keeps that joint as stiff as the core's
  /// gains make it.
  JointVector compliant_stiffness = JointVector::Zero();
};

/// An active skill. Implementations keep all their state preallocated.
class ActiveSkill {
 public:
  virtual ~ActiveSkill() = default;
  virtual SkillId id() const noexcept = 0;
  /// Application thread, inside ControlCore::start() before the skill is handed to the RT thread:
  /// `from` is the joint reference the skill will start from if the core still holds it when the
  /// RT thread takes the skill (nullptr when not known: a skill is moving the arm). A skill may
  /// plan here what its start() would otherwise compute on the RT thread, with `kin` (the
  /// application thread's kinematics); start() must then check that its context's reference is
  /// `from` and compute it itself otherwise.
  virtual void prepare(const JointReference* from, ArmKinematics& kin) noexcept {
    (void)from;
    (void)kin;
  }
  /// Called once on the RT thread when the skill becomes active; starts from the context's
  /// state (last reference) so that the motion continues without a jump. Returns false if the
  /// skill cannot start (bad target); the core then stays in hold and records the failure.
  virtual bool start(const SkillContext& ctx) noexcept = 0;
  /// One RT cycle.
  virtual SkillStatus update(const SkillContext& ctx, SkillOutput& out) noexcept = 0;
  /// Short static reason of the last failure (literal; "" when none).
  virtual const char* error() const noexcept { return ""; }
};

}  // namespace trackpick::control
