#pragma once
/// @file The operation database (thesis §5.4): for each part type and stable pose one taught
/// grasp bound to the part's frame, so that it follows the recognition result: the tool pose in
/// the part frame, the gripper mode, opening, force and the approach distance. Where the part's
/// symmetry (with the gripper's) makes several tool poses equivalent, select() returns the one
/// closest to the current wrist orientation (no wrist flips).
///
/// Tool frame (libs/robot tool, sim gripper): z = approach axis (from the palm toward the
/// object), the fingers of basic/pinch/wide close along x (finger A on +x), scissor along y.
///
/// File format (data/grasps.yaml), all lengths in metres, angles in degrees:
/// ```
/// grasps:
///   - part: hub              # part type name (data/parts/parts.yaml)
///     stable_pose: 0         # index into the part's stable_poses in parts.yaml
///     position: [0, 0, 0.033]  # tool centre in the part frame [m]
///     rpy_deg: [180, 0, 0]   # tool orientation, part frame (roll-pitch-yaw, XYZ fixed axes)
///     mode: pinch            # basic | pinch | wide | scissor
///     opening_m: 0.070       # pre-grasp opening (before pre-pick) [m], 0.02-0.155
///     force_n: 30            # grip force [N], 15-60 (table 4-4)
///     approach_m: 0.10       # pre-pick / post-pick distance along the approach axis [m]
///     symmetry_order: 0      # equivalent tool poses: rotations by 360/N deg about the tool
///                            # approach axis through the tool centre (1: none, 0: any angle)
///     source: generated      # optional: written by `trackpick parts grasps` (default: taught)
/// ```
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"

namespace trackpick {
class ConfigNode;
}

namespace trackpick::grasp {

/// Gripper mode of a taught grasp (the Robotiq modes, thesis Fig. 4.9).
enum class GraspMode { basic, pinch, wide, scissor };
const char* to_string(GraspMode m) noexcept;

/// One taught grasp of a part type in one stable pose.
struct Grasp {
  std::string part;                     ///< part type name
  int stable_pose = 0;                  ///< stable pose index (parts.yaml order)
  Pose T_part_tool = Pose::Identity();  ///< tool pose at the grasp, part frame
  GraspMode mode = GraspMode::basic;
  double opening_m = 0.155;  ///< opening before the approach [m]
  double force_n = 30.0;     ///< grip force [N] (15-60, table 4-4)
  double approach_m = 0.10;  ///< pre-pick distance along the approach axis [m]
  int symmetry_order = 1;    ///< see the file comment (0 = continuous)
  /// Written by the grasp generator (`source: generated`, `trackpick parts grasps`), not taught:
  /// a re-run replaces it, while a taught grasp of the same stable pose always wins.
  bool generated = false;
};

/// What select() returns: the grasp and the tool poses it implies, in the frame of T_part.
struct GraspChoice {
  const Grasp* grasp = nullptr;
  Pose T_tool = Pose::Identity();    ///< tool pose at the grasp (the chosen equivalent)
  Pose T_pre = Pose::Identity();     ///< pre-pick: T_tool moved back by approach_m along tool z
  double wrist_rotation_rad = 0;     ///< rotation from the current tool orientation to T_tool
  double stable_pose_error_rad = 0;  ///< angle between the part's up axis and the grasp's pose
};

/// The database. Loading and saving are not real-time (application thread).
class OperationDb {
 public:
  /// Add or replace the grasp of (part, stable_pose). @throws Error on a value out of range.
  void set(const Grasp& g);
  /// nullptr when none.
  const Grasp* find(const std::string& part, int stable_pose) const noexcept;
  const std::vector<Grasp>& grasps() const noexcept { return grasps_; }
  bool empty() const noexcept { return grasps_.empty(); }

  /// The grasp for a part of `type` resting at `T_part` (any frame; typically base), chosen by
  /// the stable pose whose up axis matches the part's (the up axis of each stable pose is read
  /// from `stable_up_part`: one unit vector per stable pose, in the part frame, pointing away
  /// from the resting plane). Among the equivalent tool poses of that grasp, the one whose
  /// orientation is closest to `R_tool_now` (same frame as T_part).
  /// @return grasp == nullptr when the type has no grasp.
  GraspChoice select(const std::string& type, const Pose& T_part,
                     const std::vector<Eigen::Vector3d>& stable_up_part,
                     const Eigen::Matrix3d& R_tool_now) const;
  /// The grasp of (type, stable_pose) at `T_part`, equivalent closest to `R_tool_now`.
  GraspChoice select(const std::string& type, int stable_pose, const Pose& T_part,
                     const Eigen::Matrix3d& R_tool_now) const;
  /// Every equivalent tool pose of `choice` (symmetry_order of them; 12,
  /// 30 deg apart, for a continuous symmetry), the closest to `R_tool_now` first, then by
  /// increasing wrist rotation. For a caller that must reject some (e.g. fingers into a rail).
  static std::vector<GraspChoice> equivalents(const GraspChoice& choice,
                                              const Eigen::Matrix3d& R_tool_now);

  /// @throws ConfigError naming the file, the entry index and field on bad content.
  static OperationDb load(const std::string& path);
  /// The same from the file's text; `origin` names it in errors.
  static OperationDb parse(const std::string& text, const std::string& origin);
  /// @throws Error naming the file on I/O failure.
  void save(const std::string& path) const;

 private:
  static OperationDb from_root(const ConfigNode& root);
  std::vector<Grasp> grasps_;
};

/// One grasp as a list entry of the file ("  - part: ..." lines, `source: generated` when it is).
/// `comment` (one line, may be empty) follows the part name.
std::string grasp_yaml_entry(const Grasp& g, const std::string& comment = {});

/// The text of a grasps file with the generated grasps of `part` replaced by `generated`: every
/// other entry (the taught ones of `part` included) and every comment kept as it was. An entry of
/// `generated` whose stable pose has a taught grasp is left out (the taught one wins). Empty
/// `file_text`: a new file. @throws Error naming `what` when the text is not a grasps file
/// the loader accepts before or after.
std::string with_generated_grasps(const std::string& file_text, const std::string& what,
                                  const std::string& part, const std::vector<Grasp>& generated);

/// The equivalent tool pose of `g` at `T_part` whose orientation is closest to `R_tool_now`.
Pose closest_equivalent(const Grasp& g, const Pose& T_part, const Eigen::Matrix3d& R_tool_now,
                        double* rotation_rad = nullptr);

}  // namespace trackpick::grasp
