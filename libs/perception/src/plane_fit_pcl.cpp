// Plane fit: PCL RANSAC (perpendicular plane) on a subsample, least-squares refit on all inliers.
#include "plane_fit_pcl.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace trackpick::perception {

PlaneFit fit_plane(const pcl::PointCloud<pcl::PointXYZ>& cloud, const PlaneFitParams& params) {
  PlaneFit fit;
  fit.normal = params.expected_normal.normalized();
  if (cloud.empty()) return fit;
  pcl::PointCloud<pcl::PointXYZ>::Ptr sub(new pcl::PointCloud<pcl::PointXYZ>);
  const std::size_t step =
      std::max<std::size_t>(1, cloud.size() / std::max<std::size_t>(1, params.max_sample));
  for (std::size_t i = 0; i < cloud.size(); i += step) sub->push_back(cloud[i]);
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  seg.setAxis(params.expected_normal.cast<float>());
  seg.setEpsAngle(params.max_angle_rad);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(params.threshold_m);
  seg.setMaxIterations(params.max_iterations);
  seg.setInputCloud(sub);
  pcl::PointIndices inl;
  pcl::ModelCoefficients coef;
  seg.segment(inl, coef);
  if (coef.values.size() != 4 || !(static_cast<double>(inl.indices.size()) >
                                   params.min_inlier_share * static_cast<double>(sub->size())))
    return fit;
  Eigen::Vector3d n(coef.values[0], coef.values[1], coef.values[2]);
  double d = coef.values[3];
  const double len = n.norm();
  n /= len;
  d /= len;
  if (n.dot(params.expected_normal) < 0) {
    n = -n;
    d = -d;
  }
  // least-squares refit on the inliers of the whole cloud
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  int cnt = 0;
  for (const auto& p : cloud) {
    const Eigen::Vector3d q = p.getVector3fMap().cast<double>();
    if (std::abs(n.dot(q) + d) < params.threshold_m) {
      c += q;
      C += q * q.transpose();
      ++cnt;
    }
  }
  if (cnt > 10) {
    c /= cnt;
    C = C / cnt - c * c.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    Eigen::Vector3d n2 = es.eigenvectors().col(0);
    if (n2.dot(n) < 0) n2 = -n2;
    n = n2;
    d = -n.dot(c);
  }
  fit.found = true;
  fit.normal = n;
  fit.d = d;
  fit.inliers = cnt;
  return fit;
}

PlaneFit fit_plane(const std::vector<Eigen::Vector3d>& points, const PlaneFitParams& params) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve(points.size());
  for (const auto& p : points)
    cloud.push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                  static_cast<float>(p.z())));
  return fit_plane(cloud, params);
}

}  // namespace trackpick::perception
