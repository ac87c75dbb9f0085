#pragma once
/// @file Closed-form distance queries between capsules, spheres and oriented boxes: the simple
/// collision geometry of the safety skill. All queries are real-time safe (no allocation).
#include <Eigen/Core>

#include "trackpick/common/pose.hpp"

namespace trackpick::control {

/// A capsule: the points within `radius` [m] of the segment a-b (base frame).
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0;
};

/// An oriented box: centre pose in the base frame and half extents [m].
struct Box {
  Pose T_base_box = Pose::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

/// Distance between segments p0-p1 and q0-q1 [m]; handles degenerate (point) segments.
double segment_segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) noexcept;
/// Distance from a point to a box [m]; 0 inside.
double point_box_distance(const Eigen::Vector3d& p, const Box& box) noexcept;
/// Distance from segment a-b to a box [m]; 0 when they intersect. Exact to 1e-9 m (the
/// distance along the segment is convex: golden-section search on the segment parameter).
double segment_box_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Box& box) noexcept;
/// Clearance between two capsules [m] (negative when they overlap).
double capsule_capsule_clearance(const Capsule& c1, const Capsule& c2) noexcept;
/// Clearance between a capsule and a box [m] (negative when the capsule axis is within radius).
double capsule_box_clearance(const Capsule& c, const Box& box) noexcept;

}  // namespace trackpick::control
