#pragma once
/// @file Global descriptors and roll histograms of a point cloud with normals (PCL inside).
#include <vector>

#include <Eigen/Core>

#include "trackpick/perception/model_db.hpp"

namespace trackpick::perception {

/// A downsampled cloud with normals oriented towards the camera (camera frame).
struct OrientedCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
};

/// Voxel-downsample `points` and estimate normals (radius search) facing the camera origin.
OrientedCloud prepare_cloud(const std::vector<Eigen::Vector3f>& points, double voxel_m,
                            double normal_radius_m);

/// Descriptors of a cloud (VFH/ESF: one; CVFH/OUR-CVFH: one per smooth region), normalized to
/// sum 1.
std::vector<std::vector<float>> compute_descriptors(const OrientedCloud& cloud, DescriptorType type,
                                                    double normal_radius_m);

/// Number of bins of each half of the roll histogram.
inline constexpr int kRollBins = 72;
/// The view frame of a cloud: origin at its centroid, z along the ray from the camera, x along the
/// camera x axis projected orthogonal to z.
Pose view_frame(const Eigen::Vector3f& centroid_camera);
/// Roll signature about the view axis, 2 × kRollBins: the normals' in-plane angle (weighted by
/// their in-plane length, CRH-like) and the points' angle about the centroid (weighted by radius).
std::vector<float> roll_histogram(const OrientedCloud& cloud,
                                  const Eigen::Vector3f& centroid_camera);
/// Best roll angles [rad] (scene = Rz(roll) * model in view frames) by circular cross-correlation,
/// up to `count` local maxima, best first.
std::vector<double> best_rolls(const std::vector<float>& scene, const std::vector<float>& model,
                               int count);

}  // namespace trackpick::perception
