#pragma once
/// @file Wrist-webcam images of real simulated grasps (thesis §6.3.3, Fig. 2.4/7.9): the gantry
/// carrier (or the arm's gripper on it) closes the 3-finger gripper on a part lying on the belt,
/// lifts it, lets it settle, and the flange webcam renders what the fingers hold. The skew of a
/// held part is what the physics leaves after the gripper closed at a yaw misalignment (fingers B
/// and C stall independently, so a yawed part stays yawed), measured from the settled pose, not
/// assumed. Tools and dataset generation only (allocates, renders). No MuJoCo type leaks.
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/hal/camera.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::sim {

class World;
class HoldController;

/// A taught grasp the scene performs (an entry of the operation database, data/grasps.yaml): the
/// part lies in `stable_pose`, the tool comes straight down onto it.
struct SceneGrasp {
  std::string part_type;
  int stable_pose = 0;                  ///< index into the part's stable_poses
  Pose T_part_tool = Pose::Identity();  ///< tool at the grasp in the part frame (z = approach)
  hal::GripperMode mode = hal::GripperMode::kPinch;
  int symmetry_order = 1;  ///< equivalent tool yaws 360/N deg apart; 0: any yaw (round part)
};

/// What to do for one image.
struct GraspShot {
  enum class Kind : std::uint8_t {
    kHeld,          ///< close on the part with a yaw misalignment, lift, settle
    kEmptyGripper,  ///< fingers closed on nothing, no part in view
    kPartOnBelt,    ///< fingers closed beside the part (a missed grasp); the part lies in view
  };
  std::string part_type;
  int stable_pose = -1;  ///< the part's stable pose (a SceneGrasp of it); -1: the type's first
  int equivalent = 0;    ///< which equivalent tool yaw (k * 360/N deg about the approach axis)
  Kind kind = Kind::kHeld;
  double yaw_misalignment_rad = 0;  ///< gripper yaw error at closing, + = clockwise in the image
  double offset_x_m = 0;            ///< tool offset at closing along image x (tool x) [m]
  double offset_y_m = 0;            ///< along image y (tool y) [m]
  double belt_x_m = 0;              ///< where along the belt the grasp happens (background) [m]
  /// the part's yaw on the belt [rad] and its offset across the belt [m]; NaN: drawn from `seed`
  /// (uniform yaw, +-4 cm across)
  double part_yaw_rad = std::numeric_limits<double>::quiet_NaN();
  double lateral_m = std::numeric_limits<double>::quiet_NaN();
  /// lift after closing, where the webcam looks [m] (the cell looks at its post-pick pose: the
  /// grasp's approach distance up; clamped to 0.03..0.30)
  double lift_m = 0.12;
  double force = 0.6;      ///< grip force register share 0..1 (15..60 N)
  double light = 1;        ///< exposure gain applied to the rendered frame
  std::uint64_t seed = 0;  ///< part's yaw on the belt and other draws
};

/// What the physics made of a shot.
struct GraspTruth {
  bool held = false;      ///< part lifted with the gripper (kHeld only)
  double skew_rad = 0;    ///< held part yaw about the tool axis vs the taught grasp (+ = cw)
  double tilt_rad = 0;    ///< remaining rotation off the tool axis (tilt in the fingers)
  double offset_x_m = 0;  ///< held part offset vs the taught grasp, tool x [m]
  double offset_y_m = 0;  ///< tool y [m]
  double sim_time_s = 0;  ///< simulated time the shot took
};

/// The stable pose (index into the part's stable_poses) the scene grasps `part_type` in, -1 when it
/// has no taught grasp for it: the verifier trained on its images knows only grasps of that pose
/// (and of poses of the same class, which look the same in the hand).
int grasp_scene_stable_pose(const std::string& part_type) noexcept;

/// A simulated cell dedicated to grasp images (its own World; deterministic for the same
/// config and shots in the same order).
class GraspScene {
 public:
  /// `config`: the cell (its webcam pose and gripper are used); the carrier holds the gripper
  /// whatever `robot.file` says (the webcam sits on the palm, so the view is the arm's).
  /// `grasps`: the taught grasps (every one must come straight down onto the resting part); empty:
  /// one built-in grasp per type (bracket flat, hub upright, hexbar lying, pose 0).
  /// @throws Error when no GL context can be made or a grasp is not a top-down one.
  explicit GraspScene(const model::CellConfig& config, std::vector<SceneGrasp> grasps = {});
  ~GraspScene();
  GraspScene(const GraspScene&) = delete;
  GraspScene& operator=(const GraspScene&) = delete;

  /// Part types the scene has a taught grasp for (bracket, hub, hexbar).
  std::vector<std::string> part_types() const;
  /// Stable poses of `part_type` with a grasp, ascending.
  std::vector<int> stable_poses(const std::string& part_type) const;
  /// The class of a stable pose (poses equal up to the part's symmetry share one).
  int pose_class(const std::string& part_type, int stable_pose) const;
  /// Equivalent tool yaws of the grasp of (type, pose): its symmetry order, 1 for a round one.
  int equivalents(const std::string& part_type, int stable_pose) const;
  /// True when the part is a solid of revolution about the grasp axis (hub; symmetry order 0):
  /// its yaw in the fingers is unobservable and harmless. stable_pose -1: the type's first grasp.
  bool yaw_symmetric(const std::string& part_type, int stable_pose = -1) const;
  /// Runs the shot and renders the webcam (640x480 RGB) into `out`. @throws Error on an
  /// unknown part type.
  GraspTruth shoot(const GraspShot& shot, hal::RgbImage& out);
  /// Pose of the part in the tool frame of the taught grasp (tests).
  Pose taught_T_tool_part(const std::string& part_type, int stable_pose = -1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::sim
