#pragma once
/// @file Whether the arm reaches a grasp where the static job picks (docs/parts.md, grasp
/// generation): the part resting in the grasp's stable pose where it stops at the light sensor
/// (optionally also up to 80 mm before it), across the belt within the feeder's lateral offset and
/// turned about the vertical over a full turn; at each such placement the equivalent tool pose the
/// cell would choose (the operation database's closest to the wrist at the initial point, the next
/// one where its open fingers come within the sequence's clearance of a rail), the straight line
/// from the initial point to the pre-pick and the approach down to the grasp, each followed as the
/// control core follows it (check_line: within the joint limits less the line margin, no IK jump,
/// no crawl past a singularity).
///
/// Planning only (allocates; no backend, no simulator): grasp generation calls it for each
/// candidate so that a grasp the arm cannot reach in some placements ranks below one it reaches
/// in all of them.
#include <string>

#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

/// Where parts lie when the static job picks them.
struct ReachPlacements {
  Eigen::Vector3d pick_point_base = Eigen::Vector3d::Zero();  ///< belt top at the pick point
  Eigen::Vector3d across_base = Eigen::Vector3d::UnitY();     ///< across the belt (unit)
  Eigen::Vector3d along_base = Eigen::Vector3d::UnitX();      ///< the belt's direction (unit)
  double lateral_m = 0.05;  ///< parts lie within +-this across the belt
  int lateral_steps = 3;    ///< placements across the belt, -lateral_m .. +lateral_m
  /// a part stops with its centre up to this far before the light sensor (its leading edge cuts
  /// the beam; the runs' parts stopped 10-80 mm before it)
  double upstream_m = 0.08;
  /// placements along the belt, the sensor .. upstream_m before it; 1: at the sensor only (the
  /// generated grasps chosen over 3 did worse in the 50-part static runs, docs/parts.md)
  int along_steps = 1;
  int yaw_steps = 12;  ///< turns about the vertical over a full turn
};

/// The placements of the static job on `cell`: the pick point (the belt's light sensor, as
/// run_static_config()) and the feeder's lateral offset, in the frame of the arm's base.
ReachPlacements static_placements(const model::CellConfig& cell, const Pose& T_world_base);

/// How many placements the arm reaches a grasp in.
struct GraspReach {
  int placements = 0;
  int reached = 0;
  std::string why;  ///< the first placement it does not reach: where and what fails
  double fraction() const noexcept {
    return placements > 0 ? static_cast<double>(reached) / placements : 1.0;
  }
};

/// The reach check of one cell: its arm, the sequence's initial point and margins, the rails.
class GraspReachCheck {
 public:
  GraspReachCheck(const robot::RobotModel& model, const SequenceConfig& sequence,
                  const model::CellConfig& cell, ReachPlacements placements);
  ~GraspReachCheck();
  GraspReachCheck(const GraspReachCheck&) = delete;
  GraspReachCheck& operator=(const GraspReachCheck&) = delete;

  /// @pre `g.stable_pose` is a stable pose of `part`.
  GraspReach check(const model::PartType& part, const grasp::Grasp& g);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::cell
