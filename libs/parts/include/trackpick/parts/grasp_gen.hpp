#pragma once
/// @file Grasp generation for the 3-finger gripper (docs/parts.md): for each stable pose of a
/// part, candidate grasps from its mesh, centre of mass and the gripper's modes and opening range,
/// scored; then each pose's best candidates tried in a simulated grasp (close, lift, shake) by a
/// caller-supplied trial, and the first that holds kept for the operation database.
///
/// A candidate comes straight down onto the resting part (tool z down, tool x the closing
/// direction: finger A on +x, B and C on -x spread along +-y): a turn about the vertical, a grip
/// height of the pads' centre above the resting plane and a sideways offset of the grip line from
/// the centre of mass. Rejected when a finger finds nothing to hold in its strip, the width is
/// outside the gripper's range (with room to open around the part), the open fingers sweep
/// through the part on the way down or the closed finger links touch it, the pads would touch
/// the belt, or the contact faces do not oppose. No simulator here: parts stays below it.
#include <functional>
#include <string>
#include <vector>

#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/model/parts.hpp"

namespace trackpick::parts {

struct GraspGenOptions {
  model::GripperConfig gripper;     ///< pad size, mode spreads (the cell file's gripper:)
  model::GripperGeometry geometry;  ///< finger boxes; tcp = the arm's tool depth
  double approach_m = 0.06;         ///< straight descent onto the part [m]
  double force_n = 40.0;            ///< grip force [N] (Table 4-4: 15-60)
  double belt_clearance_m = 0.003;  ///< pads' lower end above the resting plane [m]
  double min_clearance_m = 0.005;   ///< open pads at least this far from the part, each side [m]
  double want_clearance_m = 0.015;  ///< open this far when the range allows [m]
  double min_contact_m = 0.003;     ///< contact height on each pad at least [m]
  double max_contact_angle_deg = 25.0;  ///< contact normal off the closing axis at most
  double yaw_step_deg = 15.0;           ///< turns about the vertical tried
  double sample_m = 0.002;              ///< surface sample spacing [m]
  int keep = 6;                         ///< best distinct candidates kept per pose
  /// The share of the cell's placements (0..1) where its arm reaches a grasp, with the first that
  /// fails in `why`: the cell's reach check (cell::GraspReachCheck), supplied by the caller since
  /// parts stays below the cell. Unset: every grasp counts as reached.
  std::function<double(const grasp::Grasp&, std::string* why)> reach;
  int reach_checks = 24;  ///< distinct candidates per pose checked for reach, best score first
  /// A candidate the arm misses somewhere is tried again with the approach this much shorter at a
  /// time (a lower pre-pick), while the open fingertips at the pre-pick stay `pre_pick_clearance_m`
  /// above the part's top (the line to the pre-pick comes in from the side) [m]
  double approach_step_m = 0.005;
  double min_approach_m = 0.03;
  double pre_pick_clearance_m = 0.005;
};

/// One scored candidate.
struct GraspCandidate {
  grasp::Grasp grasp;             ///< tool pose in the part frame, mode, opening, force, approach
  double score = 0.0;             ///< higher is better (docs/parts.md: the terms)
  double width_m = 0.0;           ///< across the contacts when closed
  double clearance_m = 0.0;       ///< open pads to the part, each side
  double com_offset_m = 0.0;      ///< centre of mass off the grip line, sideways
  double contact_height_m = 0.0;  ///< smallest of the three pads' contact heights
  double yaw_deg = 0.0;           ///< closing direction about the vertical, resting frame
  double height_m = 0.0;          ///< pads' centre above the resting plane
  double reach = 1.0;             ///< share of the cell's placements the arm reaches it in
  std::string reach_why;          ///< the first placement it does not reach, when < 1
};

/// The candidates of one stable pose, best first; empty with the reason when none is feasible.
struct PoseCandidates {
  int stable_pose = 0;
  std::vector<GraspCandidate> candidates;
  std::string why_none;  ///< the most frequent rejection (with its count), when none
  int tried = 0;         ///< candidates generated
};

/// @pre `mesh` is the part's closed mesh in the part frame [m] and `part` its mass properties and
/// stable poses (parts::import_part). Deterministic (when `options.reach` is). With a reach check,
/// the best-scored distinct candidates (at most `reach_checks`) are checked and kept in the order
/// of their reach first, their score second: a grasp the arm reaches wherever the part lies comes
/// before a better-scored one it misses somewhere; one it misses is first tried with shorter
/// approaches (approach_step_m) down to the part's top.
std::vector<PoseCandidates> generate_grasps(const model::PartType& part, const model::TriMesh& mesh,
                                            const GraspGenOptions& options = {});

/// What a simulated grasp made of a candidate.
struct TrialVerdict {
  bool held = false;
  std::string why;    ///< when not held: what happened
  std::string facts;  ///< e.g. "slip 0.4 mm, 1.1 deg through a 7 m/s^2 shake"
};
using GraspTrial = std::function<TrialVerdict(const grasp::Grasp&)>;

/// The grasp kept for one stable pose.
struct PoseGrasp {
  int stable_pose = 0;
  bool taught = false;  ///< a taught grasp exists: nothing generated (it wins)
  bool found = false;   ///< a candidate held in the trial
  GraspCandidate chosen;
  TrialVerdict verdict;  ///< of the chosen one, or of the last one tried
  int trials = 0;
  std::string why_none;  ///< when not found
};

/// Try each pose's candidates in score order (at most `max_trials`) and keep the first that holds;
/// a candidate with a 180 deg equivalent (symmetry_order 2) keeps it only when the turned grasp
/// holds as well. Poses with `taught(pose)` true are skipped.
std::vector<PoseGrasp> check_grasps(const std::vector<PoseCandidates>& candidates,
                                    const GraspTrial& trial, const std::function<bool(int)>& taught,
                                    int max_trials = 4);

/// "NAME: no feasible grasp in stable pose K (REASON); ..." for the poses without one, empty when
/// every pose has one (taught or generated).
std::string missing_grasps_report(const std::string& part, const std::vector<PoseGrasp>& grasps);

}  // namespace trackpick::parts
