// Cloud preparation (voxel grid, normals) and global descriptors (PCL VFH, CVFH, OUR-CVFH, ESF).
#include <pcl/features/cvfh.h>
#include <pcl/features/esf.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/our_cvfh.h>
#include <pcl/features/vfh.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <cstdlib>
#include <numbers>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/descriptors.hpp"

namespace trackpick::perception {

DescriptorType parse_descriptor(const std::string& text) {
  if (text == "vfh") return DescriptorType::vfh;
  if (text == "cvfh") return DescriptorType::cvfh;
  if (text == "our-cvfh") return DescriptorType::our_cvfh;
  if (text == "esf") return DescriptorType::esf;
  throw Error("descriptor: '" + text + "' is not one of vfh, cvfh, our-cvfh, esf");
}

const char* descriptor_name(DescriptorType d) {
  switch (d) {
    case DescriptorType::vfh:
      return "vfh";
    case DescriptorType::cvfh:
      return "cvfh";
    case DescriptorType::our_cvfh:
      return "our-cvfh";
    case DescriptorType::esf:
      return "esf";
  }
  return "?";
}

OrientedCloud prepare_cloud(const std::vector<Eigen::Vector3f>& points, double voxel_m,
                            double normal_radius_m) {
  OrientedCloud out;
  if (points.empty()) return out;
  pcl::PointCloud<pcl::PointXYZ>::Ptr in(new pcl::PointCloud<pcl::PointXYZ>);
  in->reserve(points.size());
  for (const auto& p : points) in->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::PointCloud<pcl::PointXYZ>::Ptr ds(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::VoxelGrid<pcl::PointXYZ> vg;
  vg.setInputCloud(in);
  vg.setLeafSize(static_cast<float>(voxel_m), static_cast<float>(voxel_m),
                 static_cast<float>(voxel_m));
  vg.filter(*ds);
  if (ds->size() < 3) return out;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setSearchMethod(tree);
  ne.setInputCloud(ds);
  ne.setRadiusSearch(normal_radius_m);
  ne.setViewPoint(0, 0, 0);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  for (std::size_t i = 0; i < ds->size(); ++i) {
    const auto& n = normals[i];
    if (!std::isfinite(n.normal_x)) continue;
    out.points.emplace_back((*ds)[i].x, (*ds)[i].y, (*ds)[i].z);
    out.normals.emplace_back(n.normal_x, n.normal_y, n.normal_z);
  }
  return out;
}

namespace {
template <typename Sig, int N>
std::vector<float> normalized(const Sig& s) {
  std::vector<float> v(s.histogram, s.histogram + N);
  double sum = 0;
  for (float x : v) sum += x;
  if (sum > 0) {
    for (float& x : v) x = static_cast<float>(x / sum);
  }
  return v;
}
// CVFH and OUR-CVFH share their smooth-region settings (assumed: one normal radius, 5°)
template <typename Estimator>
void clustered_vfh(Estimator& est, const pcl::PointCloud<pcl::PointXYZ>::Ptr& pts,
                   const pcl::PointCloud<pcl::Normal>::Ptr& nrm,
                   const pcl::search::KdTree<pcl::PointXYZ>::Ptr& tree, double normal_radius_m,
                   std::vector<std::vector<float>>& out) {
  est.setInputCloud(pts);
  est.setInputNormals(nrm);
  est.setSearchMethod(tree);
  est.setViewPoint(0, 0, 0);
  est.setClusterTolerance(static_cast<float>(normal_radius_m));
  est.setEPSAngleThreshold(static_cast<float>(5.0 * std::numbers::pi / 180.0));
  est.setCurvatureThreshold(1.0f);
  est.setNormalizeBins(false);
  pcl::PointCloud<pcl::VFHSignature308> sig;
  est.compute(sig);
  for (const auto& s : sig) out.push_back(normalized<pcl::VFHSignature308, 308>(s));
}
}  // namespace

std::vector<std::vector<float>> compute_descriptors(const OrientedCloud& cloud, DescriptorType type,
                                                    double normal_radius_m) {
  std::vector<std::vector<float>> out;
  if (cloud.points.size() < 10) return out;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pts(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr nrm(new pcl::PointCloud<pcl::Normal>);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    pts->push_back(pcl::PointXYZ(cloud.points[i].x(), cloud.points[i].y(), cloud.points[i].z()));
    pcl::Normal n;
    n.normal_x = cloud.normals[i].x();
    n.normal_y = cloud.normals[i].y();
    n.normal_z = cloud.normals[i].z();
    n.curvature = 0;
    nrm->push_back(n);
  }
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  switch (type) {
    case DescriptorType::vfh: {
      pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> est;
      est.setInputCloud(pts);
      est.setInputNormals(nrm);
      est.setSearchMethod(tree);
      est.setViewPoint(0, 0, 0);
      pcl::PointCloud<pcl::VFHSignature308> sig;
      est.compute(sig);
      for (const auto& s : sig) out.push_back(normalized<pcl::VFHSignature308, 308>(s));
      break;
    }
    case DescriptorType::cvfh: {
      pcl::CVFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> est;
      clustered_vfh(est, pts, nrm, tree, normal_radius_m, out);
      break;
    }
    case DescriptorType::our_cvfh: {
      pcl::OURCVFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> est;
      est.setAxisRatio(0.8f);
      clustered_vfh(est, pts, nrm, tree, normal_radius_m, out);
      break;
    }
    case DescriptorType::esf: {
      std::srand(12345);  // ESF samples point triples with rand(): fix it for reproducible DBs
      pcl::ESFEstimation<pcl::PointXYZ, pcl::ESFSignature640> est;
      est.setInputCloud(pts);
      pcl::PointCloud<pcl::ESFSignature640> sig;
      est.compute(sig);
      for (const auto& s : sig) out.push_back(normalized<pcl::ESFSignature640, 640>(s));
      break;
    }
  }
  for (auto it = out.begin(); it != out.end();) {  // drop empty / non-finite signatures
    bool ok = false;
    for (float x : *it) {
      if (!std::isfinite(x)) {
        ok = false;
        break;
      }
      ok = ok || x > 0;
    }
    it = ok ? it + 1 : out.erase(it);
  }
  return out;
}

Pose view_frame(const Eigen::Vector3f& centroid_camera) {
  const Eigen::Vector3d c = centroid_camera.cast<double>();
  const Eigen::Vector3d z = c.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  x.normalize();
  Pose F = Pose::Identity();
  F.linear().col(0) = x;
  F.linear().col(1) = z.cross(x);
  F.linear().col(2) = z;
  F.translation() = c;
  return F;
}

std::vector<float> roll_histogram(const OrientedCloud& cloud,
                                  const Eigen::Vector3f& centroid_camera) {
  // two halves: normals' in-plane angle (CRH-like, weighted by in-plane length) and the points'
  // angle about the centroid (weighted by distance: the silhouette, which still carries roll when
  // the camera looks straight at a flat face)
  std::vector<float> h(2 * kRollBins, 0.0f);
  const Eigen::Matrix3f Rt = view_frame(centroid_camera).linear().transpose().cast<float>();
  const auto add = [&](int half, const Eigen::Vector3f& q) {
    const float w = std::hypot(q.x(), q.y());
    if (w < 1e-6f) return;
    double a = std::atan2(q.y(), q.x());
    if (a < 0) a += 2 * std::numbers::pi;
    const double f = a / (2 * std::numbers::pi) * kRollBins;
    const int b0 = static_cast<int>(std::floor(f)) % kRollBins;
    const float t = static_cast<float>(f - std::floor(f));
    h[static_cast<std::size_t>(half * kRollBins + b0)] += w * (1 - t);
    h[static_cast<std::size_t>(half * kRollBins + (b0 + 1) % kRollBins)] += w * t;
  };
  for (const auto& n : cloud.normals) add(0, Rt * n);
  for (const auto& p : cloud.points) add(1, Rt * (p - centroid_camera));
  for (int half = 0; half < 2; ++half) {
    double sum = 0;
    for (int i = 0; i < kRollBins; ++i) sum += h[static_cast<std::size_t>(half * kRollBins + i)];
    if (sum > 0) {
      for (int i = 0; i < kRollBins; ++i)
        h[static_cast<std::size_t>(half * kRollBins + i)] /= static_cast<float>(sum);
    }
  }
  return h;
}

std::vector<double> best_rolls(const std::vector<float>& scene, const std::vector<float>& model,
                               int count) {
  const int B = kRollBins;
  std::vector<double> score(static_cast<std::size_t>(B), 0.0);
  if (scene.size() != model.size() || scene.size() % static_cast<std::size_t>(B) != 0) return {0.0};
  const int halves = static_cast<int>(scene.size()) / B;
  for (int s = 0; s < B; ++s) {
    double acc = 0;
    for (int h = 0; h < halves; ++h) {
      for (int i = 0; i < B; ++i) {
        acc += static_cast<double>(model[static_cast<std::size_t>(h * B + i)]) *
               scene[static_cast<std::size_t>(h * B + (i + s) % B)];
      }
    }
    score[static_cast<std::size_t>(s)] = acc;
  }
  std::vector<std::pair<double, double>> peaks;  // (score, angle)
  for (int s = 0; s < B; ++s) {
    const double l = score[static_cast<std::size_t>((s + B - 1) % B)],
                 c = score[static_cast<std::size_t>(s)],
                 r = score[static_cast<std::size_t>((s + 1) % B)];
    if (c >= l && c > r) {
      // parabolic sub-bin refinement
      const double den = l - 2 * c + r;
      const double off = std::abs(den) > 1e-12 ? 0.5 * (l - r) / den : 0.0;
      peaks.emplace_back(c, (s + off) * 2 * std::numbers::pi / B);
    }
  }
  if (peaks.empty()) peaks.emplace_back(0.0, 0.0);
  std::sort(peaks.begin(), peaks.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> out;
  for (std::size_t i = 0; i < peaks.size() && static_cast<int>(i) < count; ++i)
    out.push_back(peaks[i].second);
  return out;
}

}  // namespace trackpick::perception
