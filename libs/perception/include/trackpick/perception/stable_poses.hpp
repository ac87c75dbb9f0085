#pragma once
/// @file Stable resting poses of a rigid part on a horizontal plane and the part's symmetries.
#include <vector>

#include "trackpick/perception/mesh.hpp"

namespace trackpick::perception {

/// One way the part can rest on a plane: a (merged, coplanar) convex-hull face under which the
/// centre of mass projects strictly inside.
struct StablePose {
  Eigen::Vector3d normal_part = Eigen::Vector3d::UnitZ();  ///< outward face normal, part frame
  /// Part pose in a plane frame (plane z = 0, z up): the face lies on z = 0, COM above the origin.
  Pose T_plane_part = Pose::Identity();
  double probability = 0;  ///< solid angle of the face seen from the COM, normalized over all poses
  double com_height_m = 0;  ///< COM height above the plane
};

/// Stable poses sorted by decreasing probability. Faces whose normals differ by < `merge_deg`
/// and whose planes differ by < 0.5 mm are merged. @throws Error for a degenerate mesh.
std::vector<StablePose> compute_stable_poses(const TriangleMesh& mesh, double merge_deg = 2.0);

/// Rotational symmetries of the part about its COM, found by testing candidate rotations (principal
/// axes permutations/flips, rotations about a degenerate principal axis) against the surface.
struct Symmetry {
  std::vector<Eigen::Matrix3d> discrete;  ///< includes the identity
  bool continuous = false;                ///< rotation about `axis` (through the COM) is free
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
};
/// @param tolerance_m max surface deviation for a rotation to count as a symmetry.
Symmetry find_symmetries(const TriangleMesh& mesh, double tolerance_m = 0.001);

/// Symmetry-aware rotation error [rad] between an estimated and a true part orientation.
double symmetric_rotation_error(const Symmetry& sym, const Eigen::Matrix3d& R_est,
                                const Eigen::Matrix3d& R_true);

}  // namespace trackpick::perception
