#pragma once
// fit_plane() on a PCL cloud (the recognizer's cloud, without a copy); private to perception
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "trackpick/perception/plane_fit.hpp"

namespace trackpick::perception {

PlaneFit fit_plane(const pcl::PointCloud<pcl::PointXYZ>& cloud, const PlaneFitParams& params);

}  // namespace trackpick::perception
