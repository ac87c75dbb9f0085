#pragma once
/// @file The simulated gripper's and conveyor rails' solid geometry, shared by the MJCF generator,
/// the gripper controller and the planners that must keep the open fingers clear of the fixed
/// cell (one description: the boxes the planner checks are the boxes MuJoCo collides).
///
/// Gripper frames: the palm frame is the tool frame moved back by `tcp` along the tool z axis
/// (same orientation). Finger A sits on +x and closes along -x; fingers B and C sit on -x, close
/// along +x and spread along +-y (B on +y). In scissor mode A stays open and B, C pinch along y.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::model {

/// Gripper dimensions [m] (Table 4-4 where it gives them; the rest assumed).
struct GripperGeometry {
  double half_open = 0.0775;  ///< Table 4-4: 155 mm maximum opening
  double pad_thickness = 0.008;
  double palm_depth = 0.09;       ///< flange to finger roots, assumed
  double tcp = 0.19;              ///< flange to pad centres (the robot's T_flange_tool sets it)
  double bc_travel_max = 0.0815;  ///< B/C travel until the pads meet the centre (scissor)
  double spread_max = 0.07;
  double link_half_thickness = 0.008;  ///< finger link box behind the pad, assumed
  double link_half_width = 0.014;
};

/// Joint positions of the five finger joints: closing travel of A, B, C and the B/C spread [m].
struct FingerJoints {
  double a = 0, b = 0, c = 0, spread_b = 0, spread_c = 0;
};

/// Where the gripper controller drives the fingers for `mode` and a commanded `opening_m`
/// (before anything stops them).
FingerJoints finger_targets(const GripperConfig& gc, const GripperGeometry& g,
                            hal::GripperMode mode, double opening_m);

/// An oriented box: centre pose and half extents.
struct OrientedBox {
  std::string name;
  Pose T = Pose::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

/// The finger boxes: a link and a pad for each of fingers A, B and C.
inline constexpr std::size_t kFingerBoxCount = 6;
using FingerBoxes = std::array<OrientedBox, kFingerBoxCount>;
/// The finger links and pads at joint positions `q`, in the TOOL frame (no heap allocation: the
/// names are short).
FingerBoxes finger_boxes(const GripperConfig& gc, const GripperGeometry& g, const FingerJoints& q);
/// The rails stand this far proud of the belt top [m] (assumed).
inline constexpr double kRailProudM = 0.015;
/// Height of the rails' top edge above the world floor [m].
inline double rail_top_height(const ConveyorConfig& cv) noexcept {
  return cv.top_height_m + kRailProudM;
}
/// The conveyor's side rails ("rail_near" at -y, "rail_far" at +y), world frame.
std::vector<OrientedBox> rail_boxes(const ConveyorConfig& cv);
/// True when the boxes come closer than `margin_m` (separating-axis test on the boxes grown by
/// the margin; exact for boxes, conservative by up to the margin at edges and corners).
bool boxes_overlap(const OrientedBox& a, const OrientedBox& b, double margin_m) noexcept;
/// True when the point `p` (the box's parent frame) lies inside the box grown by `margin_m` a side.
bool point_in_box(const OrientedBox& box, const Eigen::Vector3d& p, double margin_m) noexcept;

}  // namespace trackpick::model
