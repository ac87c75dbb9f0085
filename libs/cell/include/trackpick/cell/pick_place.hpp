#pragma once
/// @file The pick-and-place sequence of thesis §5.4 on a CellBackend, with the via points of the
/// fixed environment (§2.3.1) from the `sequence:` section of data/cell.yaml:
///   1 pre-pick  (open to the taught opening in the grasp's mode; CartesianMove from the initial
///               point to the grasp moved back by the approach distance along the approach axis)
///   2 pick      (CartesianMove along the approach axis to the grasp, GripperAction close; "no
///               object" when the gripper closes on nothing)
///   3 post-pick (CartesianMove back along the approach axis); then the post-pick hook (grasp
///               check, issue #9) may turn the place pose about the tool axis or ask for a
///               re-grasp (the part is put back where it was picked, the gripper opens)
///   4 initial   (JointMove to the initial joint configuration)
///   5 pre-place (JointMove above the platform of the part's type)
///   6 place     (CartesianMove down, GripperAction open)
///   7 post-place (CartesianMove up), then back to the initial point (JointMove).
/// Every motion goes through the control core (OTG, IK, joint control, safety).
///
/// `sequence:` section of the cell file (SI units; angles in degrees):
/// ```
/// sequence:
///   initial_q_deg: [q1 .. qn]          # initial point (joint space), one value per arm joint
///   pre_place_height_m: 0.10           # pre-place / post-place above the place pose
///   release_clearance_m: 0.004         # part bottom above the platform top when released
///   speed_factor: 1.0                  # of the joint and tool limits, (0, 1]
///   place:                             # per part type: platform and spot on it
///     - {type: bracket, platform: platform_a, offset_xy: [0, 0], yaw_deg: 0}
/// ```
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/control/types.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/gripper_geometry.hpp"

namespace trackpick::cell {

/// Where a type is placed.
struct PlaceSpot {
  std::string type;      ///< part type name; "*": every type without a spot of its own
  std::string platform;  ///< platform name (cell config)
  Eigen::Vector2d offset_xy = Eigen::Vector2d::Zero();  ///< from the platform centre [m]
  double yaw_rad = 0;  ///< part yaw about the vertical on the platform
};

/// The via points and settings of the sequence.
struct SequenceConfig {
  control::JointVector initial_q = control::JointVector::Zero();  ///< initial point [rad]
  int initial_q_count = control::kMaxDof;  ///< values given in the file (the arm's joints)
  double pre_place_height_m = 0.10;
  double release_clearance_m = 0.004;
  double speed_factor = 1.0;
  double finger_clearance_m =
      0.003;  ///< open fingers to the conveyor rails on the approach (assumed)
  double part_clearance_m =
      0.008;  ///< a narrowed pre-grasp opening still clears the part by this a side (assumed)
  /// Next to a rail the grasp may move up to this far back along the approach axis, in 2 mm steps
  /// (assumed: the pads' lower ends over the 15 mm rail top for the parts lying on their side)...
  double max_grasp_raise_m = 0.012;
  /// ... while the pads keep at least this fraction of their length on the part (assumed).
  double min_pad_contact = 0.75;
  // skill bounds: generous bounds on motions of a few seconds (assumed)
  double motion_timeout_s = 15.0;  ///< a transfer move or line [s]
  double gripper_timeout_s = 4.0;  ///< a gripper action [s]
  /// A checked line keeps this far from the joint limits [deg] (the safety monitor faults 1 deg
  /// before them)
  double line_limit_margin_deg = 1.1;
  /// After a stop that left a joint out of range, it is moved back this far inside its soft limit
  /// [deg]
  double recovery_clearance_deg = 1.0;
  // the grasp candidates' grids
  double grasp_raise_step_m = 0.002;   ///< the raised grasps next to a rail, this far apart [m]
  double opening_step_m = 0.005;       ///< the narrowed openings next to a rail, this far apart [m]
  double finger_sweep_step_m = 0.005;  ///< a part carried past open fingers, checked this often [m]
  int rail_check_samples = 6;  ///< the approach checked against the rails at this many steps
                               ///< (the rails are 15 mm proud of the belt: the lower end matters)
  /// A joint move to pre-pick, or from post-pick straight to pre-place, is checked at this many
  /// points of its path (else the sequence takes the straight line, or the initial point between)
  int path_check_samples = 24;
  /// ... for the open fingers and the held part this far clear of the floor, the conveyor with
  /// its rails, the platforms and the part to pick [m]
  double path_clearance_m = 0.01;
  /// The tool-speed cap of the joint moves caps the joint velocities alone, keeping their
  /// acceleration and jerk (quicker), rather than slowing the whole motion in time
  bool cap_velocity_only = true;
  /// Pre-pick as a joint move when joint_path_clear() passes it (else the straight line)
  bool pre_pick_joint_move = true;
  /// The fingers open to the pre-pick opening during the move to pre-pick (the core's gripper
  /// channel beside the running motion), confirmed there, rather than before it
  bool open_while_moving = true;
  /// Post-pick straight to pre-place when joint_path_clear() passes it (else by the initial point)
  bool direct_to_pre_place = true;
  /// A part moving on the running belt is kept clear of the way back from pre-place to the
  /// initial point over this long after that move's planned start (the place between: down,
  /// open, up) [s]
  double moving_part_allowance_s = 3.0;
  /// A joint move to pre-pick ends this far inside every joint limit [deg] (the straight
  /// approach from there stays clear of them; else the line to pre-pick)
  double pre_pick_joint_margin_deg = 6.0;
  /// The part's yaw on the platform (free) chosen for the quickest transfer there and back to the
  /// initial point (the joint moves' rest-to-rest times; joint 7 unwound on the way there), rather
  /// than the first reachable one of the spot's yaw and its quarter turns
  bool quickest_place_yaw = false;
  /// At the place the fingers open only as far as clears the part by `part_clearance_m` a side
  /// (min_opening(); quicker), rather than to the grasp's taught opening
  bool narrow_place_open = false;
  /// The pre-grasp opening is the narrowest that clears the part by `part_clearance_m` a side
  /// (min_opening(); a shorter close), rather than the grasp's taught opening (the rails allowing)
  bool narrow_pre_grasp = false;
  std::vector<PlaceSpot> place;
  const PlaceSpot* spot(const std::string& type) const noexcept;
};

/// Read the `sequence:` section of a cell file (strict: unknown keys, missing fields, platform
/// names not in the cell's platforms are refused). @throws ConfigError naming file and field.
SequenceConfig load_sequence_config(const std::string& cell_yaml, const model::CellConfig& cell);

/// The gripper mode of a grasp mode (the operation DB's names for the Robotiq modes).
hal::GripperMode hal_mode(grasp::GraspMode m) noexcept;

/// The step a sequence reached (the last one started).
enum class PickStep {
  none,
  pre_pick,
  pick,
  post_pick,
  initial,
  pre_place,
  place,
  post_place,
  back_to_initial,
  done
};
const char* to_string(PickStep s) noexcept;

/// Why a sequence stopped early.
enum class PickFailure {
  none,
  no_grasp,        ///< the operation database has no grasp for the type / stable pose
  no_place,        ///< no place spot for the type
  unreachable,     ///< IK of a via point failed (or a target outside the joint limits)
  motion_failed,   ///< a motion skill failed or timed out
  safety_stop,     ///< the core went to fault (reason in `safety_flags`)
  no_object,       ///< the gripper closed on nothing
  object_lost,     ///< the object was no longer detected after the transfer
  gripper_failed,  ///< the gripper action failed or timed out
  regrasp,         ///< the grasp check found the part skewed: put back on the belt for a new grasp
};
const char* to_string(PickFailure f) noexcept;

/// What the post-pick hook (the grasp check, issue #9) is told: the grasp as planned.
struct PostPickContext {
  std::string type;
  int stable_pose = -1;
  Pose T_base_part = Pose::Identity();          ///< the part where it was picked (recognition)
  Pose T_base_tool_planned = Pose::Identity();  ///< the grasp as planned (tool frame, base)
  /// the taught grasp before any revision (== T_base_tool_planned when none was applied)
  Pose T_base_tool_taught = Pose::Identity();
};

/// What the post-pick hook saw and wants done before the transfer.
struct PostPickCheck {
  enum class Action { place, regrasp };
  Action action = Action::place;
  /// turn of the tool about its own z axis at pre-place and place [rad] (cancels a skew:
  /// -estimated skew); applied when both via points stay reachable, else the part is re-grasped
  double place_yaw_correction_rad = 0.0;
  std::string verdict;  ///< "" when no check ran: correct | skewed_cw | skewed_ccw | no_part | no
                        ///< webcam frame
  double skew_estimate_rad =
      std::numeric_limits<double>::quiet_NaN();  ///< + = clockwise in the image
  double calculation_ms = 0.0;  ///< the check's own time (classification + estimate)
  bool corrected =
      false;  ///< set by PickPlace: the yaw correction was applied, or the re-grasp begun
  double revision_yaw_rad = 0.0;  ///< the revision the grasp was made with (about the tool axis)
};

/// Called once the part is lifted (post-pick done, object detected), before the transfer; it
/// answers at once (no cell time passes in it).
using PostPickHook = std::function<PostPickCheck(const PostPickContext&)>;
/// The same check as a task of the cell runtime (it may let cell time pass: the grasp check's
/// settle and webcam frame, GraspChecker::check_task): made at that point, it has the result in
/// `check` once it finished. `check` outlives the task.
using PostPickTask =
    std::function<std::unique_ptr<CellTask>(const PostPickContext& context, PostPickCheck& check)>;
/// Fault injection for tests and evaluation: a yaw error [rad] of the tool about its axis at
/// closing for a grasp of `type` (a tracking/recognition yaw error: how real skew arises).
using GraspYawError = std::function<double(const std::string& type)>;
/// The grasp revised by past grasps of the same type and stable pose (the revision database,
/// thesis §6.3.2): given the taught grasp (context.T_base_tool_planned), the tool pose to grasp
/// with. The place plan stays the taught one (the revision makes the part sit as taught).
using GraspRevisionHook = std::function<Pose(const PostPickContext& context)>;

/// One pick's plan and progress, kept by the steps of run() / pick_task() (pick_place.cpp).
struct PickJob;

/// Result of one pick-and-place.
struct PickOutcome {
  bool success = false;
  PickStep reached = PickStep::none;
  PickFailure failure = PickFailure::none;
  std::string reason;            ///< readable detail (skill error, safety flags, ...)
  bool object_detected = false;  ///< gripper reported an object after closing
  std::uint32_t safety_flags = 0;
  int stable_pose = -1;                 ///< of the grasp used
  double pick_duration_s = 0;           ///< start to post-pick done (cell time)
  double place_duration_s = 0;          ///< post-pick done to post-place done
  double total_duration_s = 0;          ///< start to back at the initial point
  double peak_following_error_rad = 0;  ///< over every motion of the sequence
  double peak_tool_speed_mps = 0;       ///< measured, where the backend knows it (sim), else 0
  double wrist_rotation_rad = 0;        ///< rotation of the tool to the chosen grasp equivalent
  double injected_yaw_error_rad = 0;    ///< from the GraspYawError injection (0 without)
  double opening_m = 0;  ///< pre-grasp opening used (the taught one, or narrower by a rail)
  PostPickCheck check;   ///< the post-pick hook's result (verdict "" without a hook)
  Pose T_base_part_placed = Pose::Identity();  ///< where the part is meant to be released (base)
};

/// The sequence runner (application thread; allocates; not real-time).
class PickPlace {
 public:
  /// `db` and `backend` must outlive the runner. `stable_up_part`: per part type name, the up
  /// axis of each stable pose in the part frame (see part_stable_up()).
  PickPlace(CellBackend& backend, const grasp::OperationDb& db, SequenceConfig config,
            const model::CellConfig& cell,
            std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> stable_up_part);

  /// JointMove to the initial point. @return false (and `reason`) when that fails.
  bool go_initial(std::string* reason = nullptr);
  /// Straight line up by `dz_m` from where the tool is, orientation kept (after a safety stop:
  /// out of the belt rails or a part before any joint-space move). @return false (and `reason`).
  bool lift(double dz_m, std::string* reason = nullptr);
  /// After a safety stop: reset the core (repeatedly, until the cause is gone), lift the tool
  /// straight up by `lift_m`, then go to the initial point. @return false (and `reason`) when
  /// the fault does not clear or the arm cannot get home.
  bool recover_from_stop(double lift_m, std::string* reason = nullptr);
  /// The same as a task of the cell runtime (the resets 0.05 s apart, each motion a SkillRun):
  /// `out.success` once the arm is at the initial point with the core idle, else `out.reason`
  /// says why not. `out` must outlive the task.
  std::unique_ptr<CellTask> recover_task(double lift_m, PickOutcome& out);
  /// The whole sequence for a part of `type` at `T_base_part` (from recognition, or the true
  /// pose in tests), starting from wherever the arm is (normally the initial point).
  /// `stable_pose` >= 0 forces that stable pose, else it is chosen from the part's up axis.
  PickOutcome run(const std::string& type, const Pose& T_base_part, int stable_pose = -1);
  /// The same sequence as a task of the cell runtime: the grasp chosen and the place planned at
  /// once (`out` then says why there is none: the task ends at its first tick), then every
  /// motion and gripper action a SkillRun polled every control cycle. `out` as run() fills it
  /// (no peak tool speed: the backend measures it only in its blocking run); it must outlive
  /// the task.
  std::unique_ptr<CellTask> pick_task(const std::string& type, const Pose& T_base_part,
                                      int stable_pose, PickOutcome& out);

  /// Tool pose where a part of `type` is released for the grasp `choice` (base frame).
  /// `extra_yaw_rad` turns the placed part about the vertical through the spot (the cell tries
  /// several when the nominal one is out of reach: the part's yaw on the platform is free).
  Pose place_pose(const std::string& type, const grasp::GraspChoice& choice,
                  const Pose& T_base_part, double extra_yaw_rad = 0.0) const;
  const SequenceConfig& config() const noexcept { return config_; }
  /// The grasp check between post-pick and the transfer, as a task the sequence ticks (empty:
  /// none).
  void set_post_pick_task(PostPickTask hook) { post_pick_task_ = std::move(hook); }
  /// The same with a check that answers at once (empty: none).
  void set_post_pick_hook(PostPickHook hook);
  /// A part on the belt beside the one to pick (a detection of the last look, or a part the
  /// line knows, carried along the belt to now).
  struct BeltPart {
    std::string type;
    Pose T_base_part = Pose::Identity();               ///< now
    Eigen::Vector3d v_base = Eigen::Vector3d::Zero();  ///< its velocity [m/s] (a running belt)
  };
  /// The other parts on the belt for the next sequences: joint_path_clear() keeps the fingers
  /// and the held part clear of them too (a joint move straight over the belt can sweep through
  /// a part let pass downstream). Empty: none known.
  void set_belt_parts(std::vector<BeltPart> parts) { belt_parts_ = std::move(parts); }
  /// Yaw error injected at every grasp (empty: none).
  void set_grasp_yaw_error(GraspYawError error) { grasp_yaw_error_ = std::move(error); }
  /// Revision of every grasp of run() before it is made (empty: the taught grasp).
  void set_grasp_revision(GraspRevisionHook hook) { grasp_revision_ = std::move(hook); }

  // ---- the halves of run(), for scenarios that pick differently (the tracking cell picks from
  // the moving belt, then places as the static cell does)

  /// The grasp run() would use for a part of `type` at `T_base_part` from the current tool
  /// orientation (`stable_pose` as in run()). `choice.grasp` is null when there is none.
  /// Among the grasp's equivalents (symmetry), the one closest to the current wrist whose open
  /// fingers stay clear of the conveyor rails from pre-pick down to the grasp, at the taught
  /// opening or, next to a rail, a narrower one that still clears the part (`*opening_m`), then
  /// the same up to `config().max_grasp_raise_m` higher along the approach axis; when
  /// none is clear, the closest one at the taught opening with `*fingers_clear` false.
  grasp::GraspChoice select_grasp(const std::string& type, const Pose& T_base_part,
                                  int stable_pose = -1, bool* fingers_clear = nullptr,
                                  double* opening_m = nullptr) const;
  /// True when the fingers, open by `opening_m` in `choice`'s mode, stay
  /// `config().finger_clearance_m` clear of the conveyor rails along the straight approach from
  /// choice.T_pre to choice.T_tool.
  bool fingers_clear_of_rails(const grasp::GraspChoice& choice, double opening_m) const;
  /// The narrowest pre-grasp opening that clears the part of `type` at `T_base_part` by
  /// `config().part_clearance_m` a side along the closing axis of `choice` (the part's mesh
  /// where the pads and fingers pass). 0 when the type's mesh is unknown.
  double min_opening(const std::string& type, const grasp::GraspChoice& choice,
                     const Pose& T_base_part) const;
  /// The fraction of the pads' length along the approach axis that the part of `type` at
  /// `T_base_part` spans in `choice` (its mesh extent; 0 when the mesh is unknown).
  double pad_contact(const std::string& type, const grasp::GraspChoice& choice,
                     const Pose& T_base_part) const;
  /// How far above the pads' lower ends the top of the part of `type` at `T_base_part` sits in
  /// `choice` (along the approach axis, from its mesh): the tool must be this much higher than
  /// the grasp for the fingertips to be level with the part's top. 0 when the mesh is unknown.
  double part_top_above_fingertips(const std::string& type, const grasp::GraspChoice& choice,
                                   const Pose& T_base_part) const;
  /// Whether the part of `type` at `T_base_part`, carried along `dir` (base frame, unit) from up
  /// to `travel_m` behind that pose, passes the open fingers (the grasp's opening) of the hand
  /// waiting `hover_m` above the grasp `choice` without touching them (by `clearance_m`; the
  /// part's mesh vertices against the finger boxes, 5 mm steps). True when the mesh is unknown.
  bool part_passes_fingers(const std::string& type, const grasp::GraspChoice& choice,
                           const Pose& T_base_part, double hover_m, const Eigen::Vector3d& dir,
                           double travel_m, double clearance_m) const;
  /// What the path of a joint move is kept clear of (joint_path_clear()).
  struct PathCheck {
    hal::GripperMode mode = hal::GripperMode::kBasic;
    double opening_m =
        0;  ///< the fingers open this far (closed on a part: its opening as the envelope)
    std::string held;                     ///< type of the part in the hand ("": none)
    Pose T_tool_held = Pose::Identity();  ///< ... its pose in the tool frame
    std::string avoid;  ///< type of a part on the belt to keep clear of ("": none)
    Pose T_base_avoid = Pose::Identity();  ///< ... its pose (base frame)
    /// The move starts this long from now [s]: a moving belt part is where it is then ...
    double t_start_s = 0.0;
    /// ... and anywhere on its way over this long after each instant of the move [s]
    double t_spread_s = 0.0;
  };
  /// Whether a JointMove from rest at `q_from` to `q_to` keeps the fingers and the held part
  /// `config().path_clearance_m` clear of the cell's fixed obstacles (floor, the conveyor with
  /// its rails, the platforms: cell_obstacles()) and of the other parts on the belt
  /// (set_belt_parts(); the held part as its mesh's bounding box), and the fingers clear of the
  /// `avoid` part, at
  /// `config().path_check_samples` points of its path. The path is that of the move's
  /// time-synchronized jerk-limited plan at `config().speed_factor` (the tool-speed cap scales
  /// time only, so it keeps the path); meshes as part_mesh() (a type without one: not checked).
  /// A moving belt part (BeltPart::v_base) is checked where it is at each instant of the move
  /// (the planned path's time, from `what.t_start_s`, over `what.t_spread_s` on). `duration_s`
  /// (when given): the move's planned duration.
  bool joint_path_clear(const control::JointVector& q_from, const control::JointVector& q_to,
                        const PathCheck& what, double* duration_s = nullptr) const;
  /// The mesh vertices of `type` in its part frame (nullptr when the type's mesh is unknown).
  const std::vector<Eigen::Vector3d>* part_mesh(const std::string& type) const;
  /// Release and pre-release poses of a place, found before the pick.
  struct PlacePlan {
    Pose T_place = Pose::Identity();
    Pose T_pre_place = Pose::Identity();
  };
  /// Find a reachable place for `choice` (the part's yaw on the platform is free, several are
  /// tried). @return false with `out.failure` / `out.reason` set when there is no place spot or
  /// no reachable yaw.
  bool plan_place(const std::string& type, const grasp::GraspChoice& choice,
                  const Pose& T_base_part, PlacePlan& plan, PickOutcome& out);
  /// Steps 4-7 with the part in the hand (from wherever the arm is): initial point, pre-place,
  /// the hold check, place, open, post-place, back to the initial point. Fills `out` (reached,
  /// failure, place duration, peak tool speed); `out.success` on the way back done.
  bool place_held(const grasp::Grasp& grasp, const PlacePlan& plan, PickOutcome& out);
  /// The same steps as a task of the cell runtime: nothing blocks, each motion and gripper
  /// action is a SkillRun polled every control cycle. `out` as place_held fills it (no peak tool
  /// speed: the backend measures it only in its blocking run); `out.success` when done. `grasp`
  /// and `out` must outlive the task.
  /// `motion_timeout_s` > 0 bounds every motion instead of the sequence's own bound.
  /// `back_to_initial` false: the task ends after post-place, above the platform.
  std::unique_ptr<CellTask> place_task(const grasp::Grasp& grasp, const PlacePlan& plan,
                                       PickOutcome& out, double motion_timeout_s = 0.0,
                                       bool back_to_initial = true);
  /// Back to the initial point as a task (go_initial without blocking); `out` gets a failure.
  std::unique_ptr<CellTask> go_initial_task(PickOutcome& out);
  /// The grasp check (the post-pick check) of a part another scenario lifted (the eye-in-hand
  /// cell grasps on the moving belt), as a task of the cell runtime: `out.check` gets the
  /// verdict, and a place-yaw correction turns `plan` when both its via points stay reachable.
  /// No re-grasp (the part came off the moving belt): a part the check would put back is placed
  /// as it is held. None when no check is installed. `plan` and `out` must outlive the task.
  std::unique_ptr<CellTask> check_held_task(const PostPickContext& ctx, PlacePlan& plan,
                                            PickOutcome& out);
  /// The grasp `ctx.T_base_tool_planned` revised as run() revises it (the grasp-revision hook,
  /// the revision database); unchanged without a hook.
  Pose revised_grasp(const PostPickContext& ctx) const {
    return grasp_revision_ ? grasp_revision_(ctx) : ctx.T_base_tool_planned;
  }

 private:
  CellBackend& backend_;
  const grasp::OperationDb& db_;
  SequenceConfig config_;
  model::CellConfig cell_;
  model::GripperGeometry gripper_geometry_;     ///< the tool depth from the robot's T_flange_tool
  std::vector<model::OrientedBox> rails_base_;  ///< conveyor rails, base frame
  std::vector<model::OrientedBox> obstacles_base_;  ///< floor, conveyor, platforms (base frame)
  std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>>
      part_vertices_;  ///< mesh vertices, part frame
  std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> stable_up_;
  PostPickTask post_pick_task_;
  std::vector<BeltPart> belt_parts_;
  GraspYawError grasp_yaw_error_;
  GraspRevisionHook grasp_revision_;
  Pose with_yaw_error(const std::string& type, const Pose& T_base_part, int stable_pose,
                      PickOutcome& out) const;
  /// The grasp (revised) and the place of run(); nullptr with `out` saying why when none.
  std::shared_ptr<PickJob> prepare_pick(const std::string& type, const Pose& T_base_part_seen,
                                        int stable_pose, PickOutcome& out);
};

/// A JointMove as the sequence makes it: the robot's limits, the tool within the backend's speed
/// limit (CellBackend::tool_speed_limit()), capped as `config.cap_velocity_only` says; no target.
std::unique_ptr<control::JointMove> sequence_joint_move(const CellBackend& b,
                                                        const SequenceConfig& config);

/// IK for a via point: ArmKinematics::solve() from `prefer` and from tool-down postures around
/// the target (elbow up, wrist bent), keeping the solution closest to `prefer` whose joints stay
/// `margin_rad` inside their limits. @return false when none converged.
bool solve_via_point(control::ArmKinematics& kin, const robot::RobotModel& model,
                     const Pose& T_base_tool, const control::JointVector& prefer,
                     control::JointVector& q, double margin_rad = 0.035);

/// Up axes of the stable poses of every part type (from the parts' R_rest_part: the rest-frame
/// z axis expressed in the part frame).
std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> part_stable_up(
    const model::CellConfig& cell);

}  // namespace trackpick::cell
