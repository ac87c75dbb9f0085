#pragma once
/// @file Plane fit of a point cloud about an expected normal: RANSAC (PCL's perpendicular-plane
/// model) on a subsample, then a least-squares refit (the smallest principal axis) on the points of
/// the whole cloud within the inlier band. The recognizer's belt plane (§5.4) and the tracking
/// cell's belt levelling of the Kinect pose. Not real-time (allocates).
#include <cstddef>
#include <numbers>
#include <vector>

#include <Eigen/Core>

namespace trackpick::perception {

/// Settings of fit_plane(); distances in metres.
struct PlaneFitParams {
  Eigen::Vector3d expected_normal =
      Eigen::Vector3d::UnitZ();  ///< the plane's normal is within max_angle_rad of it
  double max_angle_rad = 20.0 * std::numbers::pi / 180.0;
  double threshold_m = 0.006;  ///< inlier band: |distance to the plane| below it
  int max_iterations = 200;    ///< RANSAC iterations
  std::size_t max_sample =
      4000;  ///< RANSAC on every k-th point so that at most about this many remain
  double min_inlier_share =
      0.2;  ///< found only with more than this share of the subsample inside the band
};

/// A fitted plane n·p + d = 0.
struct PlaneFit {
  bool found = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, on the side of the expected normal
  double d = 0;                                       ///< [m]
  int inliers = 0;  ///< points of the whole cloud inside the band of the RANSAC plane (the refit's)
};

/// Fit a plane to `points` (any frame). Not found (normal = the expected one normalized, d = 0)
/// when the cloud is empty or the RANSAC plane has too few inliers; when 10 or fewer points of
/// the whole cloud are inside its band, the RANSAC plane is kept without the refit.
PlaneFit fit_plane(const std::vector<Eigen::Vector3d>& points, const PlaneFitParams& params = {});

}  // namespace trackpick::perception
