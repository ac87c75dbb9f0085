#pragma once
/// @file The planners of the tracking tasks as plain functions: how far along the belt a grasp
/// stays reachable, and the arm's configuration over a part whose track along the belt stays
/// inside the joint limits. They read the robot model and its kinematics only (no device, no
/// simulator), so each is tested on its own.
#include <string>

#include "trackpick/common/pose.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/types.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

class PickPlace;

/// `T` moved by `d` (base frame).
Pose translated(const Pose& T, const Eigen::Vector3d& d);

/// The IK chain of a track: from the solution `q` at the hover pose over the grasp G0, the hover,
/// grasp and lift poses stepped along the belt (each solve warm-started from the last, as the RT
/// IK follows the track). Records how far the chain stays inside the joint limits without jumps,
/// and over the first `span_m` the smallest clearance of joints 1-6 from the band next to their
/// limits where the IK's limit avoidance acts (negative inside it: there the per-cycle IK drifts
/// in the null space), and of joint 2 from its singular 0.
struct TrackChain {
  control::JointVector q = control::JointVector::Zero();  ///< at the hover pose over G0
  double reach_m = -1;              ///< chain inside the limits up to this belt travel from G0 [m]
  double limit_clearance = 1e9;     ///< min over the span, joints 1-6: to the avoidance band [rad]
  double shoulder_clearance = 1e9;  ///< min over the span of |q2| [rad]
  /// max over the span and the joints of |dq/ds| / v_max [s/m]: × the tool's speed along the belt
  /// = the share of a joint's speed limit the track takes (large near a singularity: joint 2
  /// through 0 with joint 3 at 90 deg turns joints 1 and 3 at several rad/s)
  double joint_rate = 0;
  double t_move = 0;  ///< rest-to-rest joint move to q [s]
};

/// Walk the chain of `c.q` (set by the caller) along `dir` from G0 at the three `heights` over it
/// (hover, grasp, lift) up to `max_travel_m` in steps of `step_m`; the clearances over the first
/// `span_m`.
void walk_track(control::ArmKinematics& kin, const robot::RobotModel& model, const Pose& G0,
                const Eigen::Vector3d& dir, const double (&heights)[3], double max_travel_m,
                double step_m, double span_m, TrackChain& c);

/// What the hover choice is asked for.
struct HoverRequest {
  Pose G_meet = Pose::Identity();  ///< the grasp where the arm waits over the part's path
  Eigen::Vector3d belt_dir = Eigen::Vector3d::UnitX();
  double heights[3] = {0.06, 0.0, 0.06};  ///< hover, grasp and lift over G_meet [m]
  double travel_m = 0;             ///< the part's way from G_meet to the end of its window [m]
  double step_m = 0.01;            ///< resolution along the belt [m]
  double span_m = 0.35;            ///< the clearances are checked over this travel [m]
  double tool_speed_mps = 0.1;     ///< the tool's speed while tracking
  double joint_speed_share = 0.4;  ///< of the joints' speed limits the track may take at it
  bool verbose = false;            ///< log each candidate
};

/// The hover configuration chosen, with its chain.
struct HoverChoice {
  bool found = false;
  bool clear = false;  ///< clear of the limit bands and within the joint speed share
  TrackChain chain;
};

/// Of the hover pose's IK solutions (from `q_now` and the tool-down seeds), the quickest to reach
/// whose track along the belt keeps every joint out of the IK's limit-avoidance band and within
/// the joint speed share, else the one with the most margin; when none holds along the whole
/// track, the one reaching farthest (at least two steps; the window then ends there).
HoverChoice choose_hover(control::ArmKinematics& kin, const robot::RobotModel& model,
                         const HoverRequest& r, const control::JointVector& q_now);

/// The stretch of belt [s_enter, s_exit] over which a grasp keeps its hover, grasp and lift
/// poses reachable; empty (s_exit < s_enter) when none is.
struct ReachWindow {
  double s_enter = 0;
  double s_exit = -1;
  double length_m() const noexcept { return s_exit - s_enter; }
};

/// The first stretch of belt from `s0` on (up to `s_max`, in steps of `step_m`) over which a
/// grasp `T_grasp` (its part now at `s0`, moving along `dir`) keeps its hover (`hover_m` above),
/// grasp and lift (`lift_m` above) poses reachable, each IK warm-started from the last one
/// (`prefer` first): where the part is seen may lie upstream of the arm's reach, the window then
/// begins farther on.
ReachWindow reachable_window(control::ArmKinematics& kin, const robot::RobotModel& model,
                             const Pose& T_grasp, const Eigen::Vector3d& dir, double s0,
                             double s_max, double step_m, double hover_m, double lift_m,
                             control::JointVector prefer);

/// Whether the open fingers of the hand `h_m` above the grasp `choice` keep `clearance_m` from
/// the part of `type` at `T_base_part` while it comes `travel_m` along `dir` (base frame, unit)
/// to under the hand (PickPlace::part_passes_fingers), or ride that much above its top. The one
/// test of every height the hand waits, follows or descends at over a part.
bool fingers_clear_at(const PickPlace& pick_place, const std::string& type,
                      const grasp::GraspChoice& choice, const Pose& T_base_part, double h_m,
                      const Eigen::Vector3d& dir, double travel_m, double clearance_m);
/// Whether the open fingers of the hand `h_m` above the grasp `choice` (of the part of `type`
/// at `T_base_part`) keep `clearance_m` from the part wherever the hand is between `d` aside
/// (its horizontal part, from the grasp) and over the grasp: the follower's axes join the
/// target each at its own time, so the hand moves anywhere in the rectangle of d's components
/// along and across the belt (`belt_dir`), not on the straight line (a finger met a bracket's leg
/// in stable pose 4 9 mm across, 3 mm along from the grasp, 36 mm above it, off the line from
/// 13 mm across, 14 mm along). fingers_clear_at along the belt at 5 shifts across, 0 to d's.
bool fingers_clear_aside(const PickPlace& pick_place, const Eigen::Vector3d& belt_dir,
                         const std::string& type, const grasp::GraspChoice& choice,
                         const Pose& T_base_part, double h_m, Eigen::Vector3d d,
                         double clearance_m);

}  // namespace trackpick::cell
