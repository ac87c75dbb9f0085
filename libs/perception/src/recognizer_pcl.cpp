// Recognition pipeline (§5.4): crop, RANSAC belt plane, Euclidean clusters, descriptor k-NN
// (FLANN), roll from CRH-like histograms, point-to-plane ICP, hypothesis verification.
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <flann/flann.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <numbers>

#include "plane_fit_pcl.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/hal/distortion.hpp"
#include "trackpick/perception/depth_renderer.hpp"
#include "trackpick/perception/descriptors.hpp"
#include "trackpick/perception/hal_frame.hpp"
#include "trackpick/perception/recognizer.hpp"

namespace trackpick::perception {

namespace {
// nearest surface sample per cell of a voxel grid around the part: O(1) correspondences for ICP
struct ModelSearch {
  pcl::PointCloud<pcl::PointXYZ>::Ptr samples;
  std::vector<Eigen::Vector3f> normals;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  float cell = 0.002f;  // assumed: 2 mm cells (the point-to-plane residual uses the exact normal)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<std::int32_t> nearest;  // sample index per cell
  std::vector<Eigen::Vector3f> check_points,
      check_normals;  // sparse surface samples for a quick visibility check
};

struct Hypothesis {
  int model = -1;
  Pose T_camera_part = Pose::Identity();
  double score = 0;  // coarse inlier fraction
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

Pose exp_se3(const Vector6d& x) {  // (ω, t) small update
  Pose T = Pose::Identity();
  const double a = x.head<3>().norm();
  if (a > 1e-12) T.linear() = Eigen::AngleAxisd(a, x.head<3>() / a).toRotationMatrix();
  T.translation() = x.tail<3>();
  return T;
}

// the convex hull of 2D points, counter-clockwise (monotone chain)
std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k > 0 ? k - 1 : 0);
  return h;
}

double polygon_area(const std::vector<Eigen::Vector2d>& h) {
  double a = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Eigen::Vector2d& p = h[i];
    const Eigen::Vector2d& q = h[(i + 1) % h.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * std::abs(a);
}

double polygon_diameter(const std::vector<Eigen::Vector2d>& h) {
  double d = 0;
  for (std::size_t i = 0; i < h.size(); ++i)
    for (std::size_t j = i + 1; j < h.size(); ++j) d = std::max(d, (h[i] - h[j]).norm());
  return d;
}

// one stable pose per class of poses equal up to the part's symmetry (they differ by a yaw only)
struct BeltPose {
  int stable_id = -1;
  Pose T_plane_part = Pose::Identity();
  double top_m = 0;       // highest point above the belt
  bool yaw_free = false;  // continuous symmetry about the vertical: one yaw is enough
  int yaw_order = 1;      // turns about the vertical that map the resting part onto itself (a plate
                          // lying flat: 2): the yaw seeds need cover only 360° / yaw_order
  double footprint_m2 = 0;        // area of the part's outline seen from above
  double footprint_length_m = 0;  // the outline's diameter
};

std::vector<BeltPose> belt_poses(const ModelEntry& e) {
  std::vector<BeltPose> out;
  std::vector<Eigen::Matrix3d> syms = e.symmetry.discrete;
  if (syms.empty()) syms.push_back(Eigen::Matrix3d::Identity());
  const Eigen::Vector3d a = e.symmetry.axis.normalized();
  for (std::size_t i = 0; i < e.stable_poses.size(); ++i) {
    const Eigen::Vector3d n = e.stable_poses[i].normal_part.normalized();
    bool dup = false;
    for (const BeltPose& r : out) {
      const Eigen::Vector3d nr =
          e.stable_poses[static_cast<std::size_t>(r.stable_id)].normal_part.normalized();
      for (const auto& S : syms) {
        const Eigen::Vector3d m = S * nr;
        dup = dup || (e.symmetry.continuous ? std::abs(m.dot(a) - n.dot(a)) < 1e-3
                                            : m.dot(n) > 1.0 - 1e-6);
      }
    }
    if (dup) continue;
    BeltPose b;
    b.stable_id = static_cast<int>(i);
    b.T_plane_part = e.stable_poses[i].T_plane_part;
    b.top_m = -1e9;
    for (const auto& v : e.mesh.vertices)
      b.top_m = std::max(b.top_m, (b.T_plane_part * v.cast<double>()).z());
    b.yaw_free = e.symmetry.continuous && std::abs((b.T_plane_part.linear() * a).z()) > 0.9999;
    int order = 0;
    for (const auto& S : syms) {
      const Eigen::Matrix3d Rz = b.T_plane_part.linear() * S * b.T_plane_part.linear().transpose();
      order += Rz(2, 2) > 1.0 - 1e-6;
    }
    b.yaw_order = std::max(1, order);
    std::vector<Eigen::Vector2d> xy;
    xy.reserve(e.mesh.vertices.size());
    for (const auto& v : e.mesh.vertices)
      xy.push_back((b.T_plane_part * v.cast<double>()).head<2>());
    const std::vector<Eigen::Vector2d> hull = convex_hull_2d(std::move(xy));
    b.footprint_m2 = polygon_area(hull);
    b.footprint_length_m = polygon_diameter(hull);
    out.push_back(b);
  }
  return out;
}

// voxel-grid average of points (sort by cell key; no PCL, no normals)
std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& pts,
                                              double voxel_m) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys;
  keys.reserve(pts.size());
  const float inv = static_cast<float>(1.0 / voxel_m);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f g = (pts[i] * inv).array().floor();
    const auto k = [](float x) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(x) + (1 << 20)) & 0x1FFFFFu;
    };
    keys.emplace_back((k(g.x()) << 42) | (k(g.y()) << 21) | k(g.z()),
                      static_cast<std::uint32_t>(i));
  }
  std::sort(keys.begin(), keys.end());
  std::vector<Eigen::Vector3f> out;
  for (std::size_t i = 0; i < keys.size();) {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    std::size_t j = i;
    for (; j < keys.size() && keys[j].first == keys[i].first; ++j) sum += pts[keys[j].second];
    out.push_back(sum / static_cast<float>(j - i));
    i = j;
  }
  return out;
}

// the camera-frame point of pixel (u, v) at depth z: through the lens model when the camera has
// one, else the pinhole
Eigen::Vector3f pixel_point(const Intrinsics& K, bool lens, int u, int v, float z, float ifx,
                            float ify) {
  if (lens) {
    double x = 0, y = 0;
    hal::pixel_to_ray(K, u, v, x, y);
    return {static_cast<float>(x) * z, static_cast<float>(y) * z, z};
  }
  return {(static_cast<float>(u) - static_cast<float>(K.cx)) * z * ifx,
          (static_cast<float>(v) - static_cast<float>(K.cy)) * z * ify, z};
}

// the camera-frame points of the valid depth pixels (every `stride`-th) whose rays can reach the
// working area: the image rectangle of its corners (all of the image when a corner lies behind the
// camera)
std::vector<Eigen::Vector3f> back_project(const RgbdFrame& frame, const RecognizerConfig& cfg,
                                          std::vector<std::int32_t>& pixels) {
  const DepthImage& depth = frame.depth;
  const Intrinsics& K = frame.intrinsics;
  const Pose T_camera_base = frame.T_base_camera.inverse();
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
  bool behind = false;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d b((i & 1) ? cfg.area_max.x() : cfg.area_min.x(),
                            (i & 2) ? cfg.area_max.y() : cfg.area_min.y(),
                            (i & 4) ? cfg.area_max.z() : cfg.area_min.z());
    const Eigen::Vector3d c = T_camera_base * b;
    if (c.z() < 0.05) {
      behind = true;
      break;
    }
    const Eigen::Vector2d px = project(K, c);
    u0 = std::min(u0, px.x());
    v0 = std::min(v0, px.y());
    u1 = std::max(u1, px.x());
    v1 = std::max(v1, px.y());
  }
  std::vector<Eigen::Vector3f> out;
  const int s = std::max(1, cfg.stride);
  int iu0 = 0, iv0 = 0, iu1 = depth.width - 1, iv1 = depth.height - 1;
  if (!behind) {
    iu0 = std::clamp(static_cast<int>(std::floor(u0)), 0, depth.width - 1) / s * s;
    iv0 = std::clamp(static_cast<int>(std::floor(v0)), 0, depth.height - 1) / s * s;
    iu1 = std::clamp(static_cast<int>(std::ceil(u1)), 0, depth.width - 1);
    iv1 = std::clamp(static_cast<int>(std::ceil(v1)), 0, depth.height - 1);
  }
  out.reserve(static_cast<std::size_t>((iu1 - iu0) / s + 1) *
              static_cast<std::size_t>((iv1 - iv0) / s + 1));
  pixels.clear();
  pixels.reserve(out.capacity());
  const float ifx = static_cast<float>(1.0 / K.fx), ify = static_cast<float>(1.0 / K.fy);
  const bool lens = K.distorted();  // rays through the lens model; else the pinhole, unchanged
  for (int v = iv0; v <= iv1; v += s) {
    for (int u = iu0; u <= iu1; u += s) {
      const float z = depth.at(u, v);
      if (!(z > 0.0f) || !std::isfinite(z)) continue;
      out.push_back(pixel_point(K, lens, u, v, z, ifx, ify));
      pixels.push_back(v * depth.width + u);
    }
  }
  return out;
}

// the distance between the closest points of two clusters (every pair; only when their bounding
// boxes are within `limit`, else that box distance, more than `limit`)
double closest_distance(const std::vector<Eigen::Vector3f>& a,
                        const std::vector<Eigen::Vector3f>& b, double limit) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  Eigen::Vector3f alo = a[0], ahi = a[0], blo = b[0], bhi = b[0];
  for (const auto& p : a) {
    alo = alo.cwiseMin(p);
    ahi = ahi.cwiseMax(p);
  }
  for (const auto& p : b) {
    blo = blo.cwiseMin(p);
    bhi = bhi.cwiseMax(p);
  }
  const double box = (blo - ahi).cwiseMax(alo - bhi).cwiseMax(0.0f).norm();
  if (box > limit) return box;
  float best2 = std::numeric_limits<float>::infinity();
  for (const auto& p : a)
    for (const auto& q : b) best2 = std::min(best2, (p - q).squaredNorm());
  return std::sqrt(static_cast<double>(best2));
}

// a cluster's length: from the point farthest from its centroid to the point farthest from that
// one (never more than the largest distance between two of its points, mostly nearly it)
double cluster_length(const std::vector<Eigen::Vector3f>& pts) {
  if (pts.empty()) return 0.0;
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<float>(pts.size());
  const auto farthest = [&](const Eigen::Vector3f& from) {
    Eigen::Vector3f far = from;
    float d2 = -1.0f;
    for (const auto& p : pts) {
      if ((p - from).squaredNorm() > d2) {
        d2 = (p - from).squaredNorm();
        far = p;
      }
    }
    return far;
  };
  const Eigen::Vector3f a = farthest(c);
  return static_cast<double>((farthest(a) - a).norm());
}

// one cluster of points above the belt: camera frame (for the fits) and base frame
struct Segment {
  std::vector<Eigen::Vector3f> camera, base;
};

struct PlanarHypothesis {
  int model = -1;
  int belt_pose = -1;
  Pose T_belt_part = Pose::Identity();
  double score = 0;
};
}  // namespace

struct Recognizer::Impl {
  const ModelDb& db;
  RecognizerConfig cfg;
  std::vector<ModelSearch> models;
  std::vector<std::vector<BeltPose>> belt;  // per model
  RgbdFrame hal_buffer;
  std::vector<float> desc_data;
  std::size_t desc_dim = 0;
  std::vector<std::pair<int, int>> desc_owner;  // (model, view)
  std::unique_ptr<flann::Index<flann::L2<float>>> index;
  RasterDepthRenderer renderer;
  double largest_model_m = 0;        // the largest bounding-box diagonal of a model (part frame)
  double smallest_footprint_m2 = 0;  // the smallest area a model covers on the belt (any rest)
  int min_voxel_points = 0;          // cfg.min_voxel_points, lowered for small models
  PlaneFit plane;                    // the belt plane of the frame being recognized
  std::vector<std::int32_t> pixels;  // pixel index of each back-projected point (reused)

  Impl(const ModelDb& d, RecognizerConfig c) : db(d), cfg(std::move(c)) {
    for (std::size_t m = 0; m < db.models.size(); ++m) {
      const ModelEntry& e = db.models[m];
      ModelSearch s;
      std::vector<Eigen::Vector3f> pts;
      sample_surface(e.mesh, 0.001, 3u + static_cast<unsigned>(m), pts,
                     s.normals);  // 1 mm surface samples
      s.samples.reset(new pcl::PointCloud<pcl::PointXYZ>);
      for (const auto& p : pts) s.samples->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      if (s.samples->empty()) throw Error("model " + e.name + ": empty surface");
      Eigen::Vector3f vlo = e.mesh.vertices.front(), vhi = vlo;
      for (const auto& v : e.mesh.vertices) {
        vlo = vlo.cwiseMin(v);
        vhi = vhi.cwiseMax(v);
      }
      largest_model_m = std::max(largest_model_m, static_cast<double>((vhi - vlo).norm()));
      pcl::KdTreeFLANN<pcl::PointXYZ> tree;
      tree.setInputCloud(s.samples);
      Eigen::Vector3f lo = pts[0], hi = pts[0];
      for (const auto& p : pts) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const float margin = static_cast<float>(cfg.icp_max_distance_m);
      s.origin = lo - Eigen::Vector3f::Constant(margin);
      s.dims = (((hi - lo).array() + 2 * margin) / s.cell).ceil().cast<int>() + 1;
      s.nearest.resize(static_cast<std::size_t>(s.dims.prod()));
      std::vector<int> idx(1);
      std::vector<float> d2(1);
      for (int z = 0; z < s.dims.z(); ++z)
        for (int y = 0; y < s.dims.y(); ++y)
          for (int x = 0; x < s.dims.x(); ++x) {
            const Eigen::Vector3f c =
                s.origin + s.cell * Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y),
                                                    static_cast<float>(z));
            tree.nearestKSearch(pcl::PointXYZ(c.x(), c.y(), c.z()), 1, idx, d2);
            s.nearest[static_cast<std::size_t>((z * s.dims.y() + y) * s.dims.x() + x)] = idx[0];
          }
      sample_surface(e.mesh, 0.005, 5u + static_cast<unsigned>(m), s.check_points,
                     s.check_normals);  // assumed: 5 mm
      models.push_back(std::move(s));
      belt.push_back(belt_poses(e));
      for (std::size_t v = 0; v < e.views.size(); ++v) {
        for (const auto& dsc : e.views[v].descriptors) {
          if (desc_dim == 0) desc_dim = dsc.size();
          if (dsc.size() != desc_dim) throw Error("model DB: descriptors of different lengths");
          desc_data.insert(desc_data.end(), dsc.begin(), dsc.end());
          desc_owner.emplace_back(static_cast<int>(m), static_cast<int>(v));
        }
      }
    }
    smallest_footprint_m2 = std::numeric_limits<double>::infinity();
    for (const auto& poses : belt)
      for (const BeltPose& b : poses)
        smallest_footprint_m2 = std::min(smallest_footprint_m2, b.footprint_m2);
    if (!std::isfinite(smallest_footprint_m2)) smallest_footprint_m2 = 0;
    // a cluster of fewer voxels than half the smallest footprint holds cannot be told from a
    // fragment; never fewer than 8 (a fragment fits anything), never more than configured
    min_voxel_points =
        std::clamp(static_cast<int>(0.5 * smallest_footprint_m2 / (cfg.voxel_m * cfg.voxel_m)), 8,
                   std::max(8, cfg.min_voxel_points));
    if (!desc_owner.empty()) {
      flann::Matrix<float> data(desc_data.data(), desc_owner.size(), desc_dim);
      index = std::make_unique<flann::Index<flann::L2<float>>>(data,
                                                               flann::KDTreeSingleIndexParams(10));
      index->buildIndex();
    }
  }

  // 1. back-project (every `stride`-th pixel) and crop to the working area; 2. the belt plane by
  // RANSAC; 3. clusters of the points above it. The clustering distance counts height above the
  // belt at `cluster_height_scale`: a part's top and its lower faces (a channel's walls and its
  // floor, a bracket's upright and its plate) stay one cluster although the camera sees no surface
  // between them, while things far above a part stay apart. A cluster of fewer than
  // `fine_cluster_points` is back-projected again at every pixel of its image region (a small or
  // thin part gets four times the points at stride 2). Sets `plane` and `result.plane_found`.
  std::vector<Segment> segment(const RgbdFrame& frame, RecognitionResult& result) {
    const std::vector<Eigen::Vector3f> cam_pts = back_project(frame, cfg, pixels);
    const Eigen::Matrix3f R = frame.T_base_camera.linear().cast<float>();
    const Eigen::Vector3f t = frame.T_base_camera.translation().cast<float>();
    const Eigen::Vector3f lo = cfg.area_min.cast<float>(), hi = cfg.area_max.cast<float>();
    pcl::PointCloud<pcl::PointXYZ>::Ptr base(new pcl::PointCloud<pcl::PointXYZ>);
    std::vector<std::size_t> base_to_cam;
    for (std::size_t i = 0; i < cam_pts.size(); ++i) {
      const Eigen::Vector3f b = R * cam_pts[i] + t;
      if ((b.array() >= lo.array()).all() && (b.array() <= hi.array()).all()) {
        base->push_back(pcl::PointXYZ(b.x(), b.y(), b.z()));
        base_to_cam.push_back(i);
      }
    }
    plane = PlaneFit{};
    result.plane_found = false;
    const int s = std::max(1, cfg.stride);
    // the fewest points (at the stride) a cluster of the smallest part's footprint gives, a
    // third of it as the floor (at least 3, at most the configured count)
    const double z_area =
        (frame.T_base_camera.inverse() * (0.5 * (cfg.area_min + cfg.area_max))).z();
    const double pitch = std::max(1e-4, z_area / frame.intrinsics.fx) * s;
    const int min_points =
        std::clamp(static_cast<int>(smallest_footprint_m2 / (3.0 * pitch * pitch)), 3,
                   std::max(3, cfg.min_cluster_points / (s * s)));
    std::vector<Segment> out;
    if (base->size() < static_cast<std::size_t>(min_points)) return out;
    PlaneFitParams pp;
    pp.expected_normal = cfg.belt_normal_base;
    pp.threshold_m = cfg.plane_threshold_m;
    plane = fit_plane(*base, pp);
    result.plane_found = plane.found;
    const Eigen::Vector3f n = plane.normal.cast<float>();
    const float d = static_cast<float>(plane.d);
    const float k = static_cast<float>(cfg.cluster_height_scale);
    pcl::PointCloud<pcl::PointXYZ>::Ptr above(new pcl::PointCloud<pcl::PointXYZ>);
    std::vector<std::size_t> above_to_base;
    for (std::size_t i = 0; i < base->size(); ++i) {
      const Eigen::Vector3f b = (*base)[i].getVector3fMap();
      const float h = n.dot(b) + d;
      if (plane.found && !(h > cfg.plane_keep_above_m)) continue;
      const Eigen::Vector3f c = plane.found ? Eigen::Vector3f(b - (1.0f - k) * h * n) : b;
      above->push_back(pcl::PointXYZ(c.x(), c.y(), c.z()));
      above_to_base.push_back(i);
    }
    if (above->size() < static_cast<std::size_t>(min_points)) return out;
    std::vector<pcl::PointIndices> clusters;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(above);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(cfg.cluster_tolerance_m * s);
    ec.setMinClusterSize(min_points);
    ec.setMaxClusterSize(cfg.max_cluster_points);
    ec.setSearchMethod(tree);
    ec.setInputCloud(above);
    ec.extract(clusters);
    for (const auto& cl : clusters) {
      Segment sg;
      std::vector<std::int32_t> px;
      for (int i : cl.indices) {
        const std::size_t bi = above_to_base[static_cast<std::size_t>(i)];
        sg.camera.push_back(cam_pts[base_to_cam[bi]]);
        sg.base.push_back((*base)[bi].getVector3fMap());
        px.push_back(pixels[base_to_cam[bi]]);
      }
      if (s > 1 && static_cast<int>(cl.indices.size()) < cfg.fine_cluster_points)
        refine_segment(frame, px, s, sg);
      out.push_back(std::move(sg));
    }
    return out;
  }

  // a cluster again from every pixel within `s` pixels of one of its pixels `px` (the cluster at
  // stride `s`): valid, in the working area and above the belt plane by `plane_keep_above_m`
  void refine_segment(const RgbdFrame& frame, const std::vector<std::int32_t>& px, int s,
                      Segment& sg) const {
    const DepthImage& depth = frame.depth;
    int u0 = depth.width, v0 = depth.height, u1 = -1, v1 = -1;
    for (const std::int32_t p : px) {
      u0 = std::min(u0, p % depth.width);
      u1 = std::max(u1, p % depth.width);
      v0 = std::min(v0, p / depth.width);
      v1 = std::max(v1, p / depth.width);
    }
    u0 = std::max(0, u0 - s);
    v0 = std::max(0, v0 - s);
    u1 = std::min(depth.width - 1, u1 + s);
    v1 = std::min(depth.height - 1, v1 + s);
    const int w = u1 - u0 + 1, h = v1 - v0 + 1;
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
    for (const std::int32_t p : px) {
      const int pu = p % depth.width - u0, pv = p / depth.width - v0;
      for (int dv = -s + 1; dv < s; ++dv)
        for (int du = -s + 1; du < s; ++du) {
          const int x = pu + du, y = pv + dv;
          if (x >= 0 && y >= 0 && x < w && y < h)
            mask[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                 static_cast<std::size_t>(x)] = 1;
        }
    }
    const Intrinsics& K = frame.intrinsics;
    const bool lens = K.distorted();
    const float ifx = static_cast<float>(1.0 / K.fx), ify = static_cast<float>(1.0 / K.fy);
    const Eigen::Matrix3f R = frame.T_base_camera.linear().cast<float>();
    const Eigen::Vector3f t = frame.T_base_camera.translation().cast<float>();
    const Eigen::Vector3f lo = cfg.area_min.cast<float>(), hi = cfg.area_max.cast<float>();
    const Eigen::Vector3f n = plane.normal.cast<float>();
    const float d = static_cast<float>(plane.d);
    Segment fine;
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        if (!mask[static_cast<std::size_t>(v - v0) * static_cast<std::size_t>(w) +
                  static_cast<std::size_t>(u - u0)])
          continue;
        const float z = depth.at(u, v);
        if (!(z > 0.0f) || !std::isfinite(z)) continue;
        const Eigen::Vector3f c = pixel_point(K, lens, u, v, z, ifx, ify);
        const Eigen::Vector3f b = R * c + t;
        if (!((b.array() >= lo.array()).all() && (b.array() <= hi.array()).all())) continue;
        if (plane.found && !(n.dot(b) + d > cfg.plane_keep_above_m)) continue;
        fine.camera.push_back(c);
        fine.base.push_back(b);
      }
    }
    if (fine.camera.size() >= sg.camera.size()) sg = std::move(fine);
  }

  // nearest model surface sample of a part-frame point
  bool nearest(const ModelSearch& s, const Eigen::Vector3f& p, int& idx, float& d2) const {
    const Eigen::Vector3f g = (p - s.origin) / s.cell;
    const int x = static_cast<int>(std::lround(g.x())), y = static_cast<int>(std::lround(g.y())),
              z = static_cast<int>(std::lround(g.z()));
    if (x < 0 || y < 0 || z < 0 || x >= s.dims.x() || y >= s.dims.y() || z >= s.dims.z())
      return false;
    idx = s.nearest[static_cast<std::size_t>((z * s.dims.y() + y) * s.dims.x() + x)];
    d2 = ((*s.samples)[static_cast<std::size_t>(idx)].getVector3fMap() - p).squaredNorm();
    return true;
  }
  // the same, only when that sample faces the camera at `eye` (part frame): a scene point is seen
  // on a surface facing the camera, so matching it to a back face (the far side of a plate, a
  // thickness away) is a false minimum of the fit
  bool nearest_facing(const ModelSearch& s, const Eigen::Vector3f& p, const Eigen::Vector3f& eye,
                      int& idx, float& d2) const {
    if (!nearest(s, p, idx, d2)) return false;
    const auto i = static_cast<std::size_t>(idx);
    return s.normals[i].dot((*s.samples)[i].getVector3fMap() - eye) < 0.0f;
  }

  // point-to-plane ICP of scene points (camera frame) onto the model surface; returns inlier
  // fraction
  double icp(int model, const std::vector<Eigen::Vector3f>& scene, Pose& T_camera_part,
             int iterations) const {
    const ModelSearch& s = models[static_cast<std::size_t>(model)];
    double max_d = cfg.icp_max_distance_m;
    for (int it = 0; it < iterations; ++it) {
      const Pose T_part_camera = T_camera_part.inverse();
      Matrix6d H = Matrix6d::Zero();
      Vector6d g = Vector6d::Zero();
      int used = 0;
      for (const auto& pc : scene) {
        const Eigen::Vector3f p = (T_part_camera * pc.cast<double>()).cast<float>();
        int idx;
        float d2;
        if (!nearest(s, p, idx, d2) || d2 > max_d * max_d) continue;
        const Eigen::Vector3d q =
            (*s.samples)[static_cast<std::size_t>(idx)].getVector3fMap().cast<double>();
        const Eigen::Vector3d n = s.normals[static_cast<std::size_t>(idx)].cast<double>();
        const Eigen::Vector3d pd = p.cast<double>();
        const double r = n.dot(pd - q);
        Vector6d J;
        J.head<3>() = pd.cross(n);
        J.tail<3>() = n;
        const double w = std::abs(r) < 0.002 ? 1.0 : 0.002 / std::abs(r);  // Huber
        H += w * J * J.transpose();
        g += w * J * r;
        ++used;
      }
      if (used < 6) return 0.0;
      const Vector6d x = H.ldlt().solve(-g);
      if (!x.allFinite()) return 0.0;
      // update in the part frame: p' = exp(x) p  =>  T_part_camera' = exp(x) T_part_camera
      T_camera_part = (exp_se3(x) * T_part_camera).inverse();
      max_d = std::max(3.0 * cfg.inlier_distance_m, 0.7 * max_d);
      if (x.head<3>().norm() < 1e-5 && x.tail<3>().norm() < 1e-5) break;
    }
    return inlier_ratio(model, scene, T_camera_part, nullptr, nullptr);
  }

  // ICP of scene points given in a belt frame (z up, plane z = 0) over the part's (x, y, yaw) only:
  // tilt and height stay those of its stable pose. Returns the inlier fraction.
  double icp_planar(int model, const std::vector<Eigen::Vector3f>& scene_belt,
                    const Eigen::Vector3d& eye_belt, Pose& T_belt_part, int iterations) const {
    const ModelSearch& s = models[static_cast<std::size_t>(model)];
    const Eigen::Vector3d com = db.models[static_cast<std::size_t>(model)].mass.com;
    double max_d = cfg.icp_max_distance_m;
    for (int it = 0; it < iterations; ++it) {
      const Pose T_part_belt = T_belt_part.inverse();
      const Eigen::Matrix3f Rf = T_part_belt.linear().cast<float>();
      const Eigen::Vector3f tf = T_part_belt.translation().cast<float>();
      const Eigen::Vector3f eye = (T_part_belt * eye_belt).cast<float>();
      const Eigen::Matrix3d R_belt_part = T_belt_part.linear();
      const Eigen::Vector3d c = T_belt_part * com;
      Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
      Eigen::Vector3d g = Eigen::Vector3d::Zero();
      int used = 0;
      const float lim2 = static_cast<float>(max_d * max_d);
      for (const auto& pb : scene_belt) {
        const Eigen::Vector3f p = Rf * pb + tf;
        int idx;
        float d2;
        if (!nearest_facing(s, p, eye, idx, d2) || d2 > lim2) continue;
        const Eigen::Vector3f& n = s.normals[static_cast<std::size_t>(idx)];
        const Eigen::Vector3f e = p - (*s.samples)[static_cast<std::size_t>(idx)].getVector3fMap();
        const double r = n.dot(e);
        const Eigen::Vector3d nb = R_belt_part * n.cast<double>();
        const Eigen::Vector3d eb = R_belt_part * e.cast<double>();
        const Eigen::Vector3d q = pb.cast<double>() - c;
        // moving the part by a yaw ω about its COM and (tx, ty) changes r by -n·(ω z×q + t)
        const Eigen::Vector3d J(-(q.x() * nb.y() - q.y() * nb.x()), -nb.x(), -nb.y());
        const double w = std::abs(r) < 0.002 ? 1.0 : 0.002 / std::abs(r);  // Huber
        H += w * J * J.transpose();
        g += w * J * r;
        // plus half-weight point-to-point in the belt plane: a part lying on a broad face shows
        // mostly horizontal surface, whose normals say nothing about (x, y, yaw)
        const Eigen::Vector3d Jx(q.y(), -1.0, 0.0), Jy(-q.x(), 0.0, -1.0);
        const double ww = 0.5 * (eb.head<2>().norm() < 0.002 ? 1.0 : 0.002 / eb.head<2>().norm());
        H += ww * (Jx * Jx.transpose() + Jy * Jy.transpose());
        g += ww * (Jx * eb.x() + Jy * eb.y());
        ++used;
      }
      if (used < 6) return 0.0;
      H(0, 0) += 1e-6 * used;  // yaw of a part symmetric about the vertical is unobservable
      Eigen::Vector3d x = H.ldlt().solve(-g);
      if (!x.allFinite()) return 0.0;
      x[0] = std::clamp(x[0], -0.3, 0.3);
      Pose D = Pose::Identity();
      D.linear() = Eigen::AngleAxisd(x[0], Eigen::Vector3d::UnitZ()).toRotationMatrix();
      D.translation() = c + Eigen::Vector3d(x[1], x[2], 0.0) - D.linear() * c;
      T_belt_part = D * T_belt_part;
      max_d = std::max(3.0 * cfg.inlier_distance_m, 0.7 * max_d);
      if (std::abs(x[0]) < 1e-5 && x.tail<2>().norm() < 1e-5) break;
    }
    return inlier_ratio(model, scene_belt, T_belt_part, &eye_belt, nullptr);
  }

  // fraction of the scene points within the inlier distance of the model surface; with `eye_scene`
  // (the camera centre in the scene points' frame) only of a model surface facing the camera
  double inlier_ratio(int model, const std::vector<Eigen::Vector3f>& scene,
                      const Pose& T_camera_part, const Eigen::Vector3d* eye_scene,
                      double* rms) const {
    const ModelSearch& s = models[static_cast<std::size_t>(model)];
    const Pose T_part_camera = T_camera_part.inverse();
    const Eigen::Vector3f eye = eye_scene != nullptr
                                    ? Eigen::Vector3f((T_part_camera * *eye_scene).cast<float>())
                                    : Eigen::Vector3f::Zero();
    int in = 0;
    double sum = 0;
    const double lim2 = cfg.inlier_distance_m * cfg.inlier_distance_m;
    for (const auto& pc : scene) {
      int idx;
      float d2;
      const Eigen::Vector3f p = (T_part_camera * pc.cast<double>()).cast<float>();
      if ((eye_scene != nullptr ? nearest_facing(s, p, eye, idx, d2) : nearest(s, p, idx, d2)) &&
          d2 < lim2) {
        ++in;
        sum += d2;
      }
    }
    if (rms != nullptr) *rms = in > 0 ? std::sqrt(sum / in) : 0.0;
    return scene.empty() ? 0.0 : static_cast<double>(in) / static_cast<double>(scene.size());
  }

  // the same as explained_ratio() on sparse surface samples facing the camera instead of a
  // rendering (self-occluded samples lie behind the scene surface: no evidence), ~10x cheaper
  double explained_points(int model, const Pose& T_camera_part, const RgbdFrame& frame) const {
    const ModelSearch& s = models[static_cast<std::size_t>(model)];
    const Eigen::Matrix3f R = T_camera_part.linear().cast<float>();
    const Eigen::Vector3f t = T_camera_part.translation().cast<float>();
    const Intrinsics& K = frame.intrinsics;
    const float tol = static_cast<float>(cfg.depth_tolerance_m);
    int ok = 0, bad = 0;
    for (std::size_t i = 0; i < s.check_points.size(); ++i) {
      const Eigen::Vector3f p = R * s.check_points[i] + t;
      if (p.z() < 0.05f || (R * s.check_normals[i]).dot(p) >= 0.0f) continue;
      const int u = static_cast<int>(std::lround(K.fx * p.x() / p.z() + K.cx));
      const int v = static_cast<int>(std::lround(K.fy * p.y() / p.z() + K.cy));
      if (u < 0 || v < 0 || u >= frame.depth.width || v >= frame.depth.height) continue;
      const float zs = frame.depth.at(u, v);
      if (!(zs > 0.0f)) continue;
      if (std::abs(zs - p.z()) < tol)
        ++ok;
      else if (zs > p.z() + tol)
        ++bad;
    }
    return ok + bad > 0 ? static_cast<double>(ok) / (ok + bad) : 0.0;
  }

  // fraction of the model's rendered pixels that the scene depth confirms (not contradicted)
  double explained_ratio(int model, const Pose& T_camera_part, const RgbdFrame& frame) {
    const ModelEntry& e = db.models[static_cast<std::size_t>(model)];
    const Intrinsics& K = frame.intrinsics;
    double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
    for (const auto& v : e.mesh.vertices) {
      const Eigen::Vector3d pc = T_camera_part * v.cast<double>();
      if (pc.z() < 0.05) return 0.0;
      const Eigen::Vector2d px = project(K, pc);
      u0 = std::min(u0, px.x());
      v0 = std::min(v0, px.y());
      u1 = std::max(u1, px.x());
      v1 = std::max(v1, px.y());
    }
    const int iu0 = std::max(0, static_cast<int>(std::floor(u0))),
              iv0 = std::max(0, static_cast<int>(std::floor(v0)));
    const int iu1 = std::min(K.width - 1, static_cast<int>(std::ceil(u1))),
              iv1 = std::min(K.height - 1, static_cast<int>(std::ceil(v1)));
    if (iu0 > iu1 || iv0 > iv1) return 0.0;
    Intrinsics roi = K;
    roi.cx -= iu0;
    roi.cy -= iv0;
    roi.width = iu1 - iu0 + 1;
    roi.height = iv1 - iv0 + 1;
    DepthImage rendered;
    const Pose T_world_camera = T_camera_part.inverse();  // world = part frame
    renderer.render({{&e.mesh, Pose::Identity()}}, roi, T_world_camera, rendered);
    int ok = 0, bad = 0;
    const double tol = cfg.depth_tolerance_m;
    for (int v = 0; v < roi.height; ++v) {
      for (int u = 0; u < roi.width; ++u) {
        const float zr = rendered.at(u, v);
        if (!(zr > 0)) continue;
        const float zs = frame.depth.at(u + iu0, v + iv0);
        if (!(zs > 0)) continue;  // no measurement: neither for nor against
        if (std::abs(zs - zr) < tol)
          ++ok;
        else if (zs > zr + tol)
          ++bad;  // the scene is seen behind the model surface: contradiction
        // zs < zr - tol: something in front occludes the model: no evidence
      }
    }
    return ok + bad > 0 ? static_cast<double>(ok) / (ok + bad) : 0.0;
  }

  // where the camera sees the part's surface on average relative to its COM, in the belt plane:
  // the centroid of the surface samples facing the camera, weighted by their projected area
  // (self-occlusion ignored). A cluster's centroid is that of its visible points, not the COM.
  Eigen::Vector2d visible_centroid_offset(int model, const Pose& T_belt_part,
                                          const Eigen::Vector3d& camera_belt) const {
    const ModelSearch& s = models[static_cast<std::size_t>(model)];
    const Eigen::Matrix3d R = T_belt_part.linear();
    const Eigen::Vector3d com = T_belt_part * db.models[static_cast<std::size_t>(model)].mass.com;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double wsum = 0;
    for (std::size_t i = 0; i < s.check_points.size(); ++i) {
      const Eigen::Vector3d p = R * s.check_points[i].cast<double>() + T_belt_part.translation();
      const Eigen::Vector3d v = p - camera_belt;
      const double w = -(R * s.check_normals[i].cast<double>()).dot(v) / v.norm();
      if (w <= 0) continue;
      sum += w * (p - com).head<2>();
      wsum += w;
    }
    return wsum > 0 ? Eigen::Vector2d(sum / wsum) : Eigen::Vector2d::Zero();
  }

  // hypotheses from the belt prior: each stable pose whose top height matches the cluster's, from
  // evenly spaced yaws, planar ICP on a subsample; the best few refined on the whole cluster and
  // verified (scene inliers, rendered model explained by the scene depth)
  Detection belt_search(const Detection& det, const std::vector<Eigen::Vector3f>& pts_camera,
                        const Eigen::Vector3d& n, double d, const RgbdFrame& frame) {
    Pose T_base_belt = Pose::Identity();
    Eigen::Vector3d x = Eigen::Vector3d::UnitX() - n.x() * n;
    if (x.norm() < 1e-6) x = n.unitOrthogonal();
    x.normalize();
    T_base_belt.linear().col(0) = x;
    T_base_belt.linear().col(1) = n.cross(x);
    T_base_belt.linear().col(2) = n;
    T_base_belt.translation() = -d * n;
    const Pose T_belt_camera = T_base_belt.inverse() * frame.T_base_camera;
    const Eigen::Vector3d eye_belt = T_belt_camera.translation();
    std::vector<Eigen::Vector3f> belt_pts;
    belt_pts.reserve(pts_camera.size());
    const Eigen::Matrix3f R = T_belt_camera.linear().cast<float>();
    const Eigen::Vector3f t = T_belt_camera.translation().cast<float>();
    for (const auto& p : pts_camera) belt_pts.push_back(R * p + t);
    const std::vector<Eigen::Vector3f> fine = voxel_downsample(belt_pts, cfg.voxel_m);
    if (static_cast<int>(fine.size()) < min_voxel_points) return det;  // a fragment fits anything
    std::vector<Eigen::Vector3f> coarse;
    const std::size_t step = std::max<std::size_t>(
        1, fine.size() / static_cast<std::size_t>(std::max(1, cfg.coarse_points)));
    for (std::size_t i = 0; i < fine.size(); i += step) coarse.push_back(fine[i]);
    // the fine fit on at most `fine_icp_points` of them (a large part's thousands of voxels add
    // time, not accuracy); the verification on all
    std::vector<Eigen::Vector3f> fit;
    const std::size_t fit_step = std::max<std::size_t>(
        1, (fine.size() + static_cast<std::size_t>(std::max(1, cfg.fine_icp_points)) - 1) /
               static_cast<std::size_t>(std::max(1, cfg.fine_icp_points)));
    for (std::size_t i = 0; i < fine.size(); i += fit_step) fit.push_back(fine[i]);
    std::vector<float> z;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : fine) {
      z.push_back(p.z());
      c += p.head<2>().cast<double>();
    }
    c /= static_cast<double>(fine.size());
    const auto top_it =
        z.begin() + static_cast<std::ptrdiff_t>(0.98 * static_cast<double>(z.size() - 1));
    std::nth_element(z.begin(), top_it, z.end());
    const double top = *top_it;
    // the cluster's length seen from above: its points lie within the part's outline
    std::vector<Eigen::Vector3f> flat = fine;
    for (auto& p : flat) p.z() = 0.0f;
    const double length = cluster_length(flat);
    std::vector<PlanarHypothesis> hyps;
    double best_coarse = 0;
    for (std::size_t m = 0; m < belt.size(); ++m) {
      for (std::size_t b = 0; b < belt[m].size(); ++b) {
        const BeltPose& bp = belt[m][b];
        if (std::abs(top - bp.top_m) > cfg.belt_height_tolerance_m) continue;
        // no longer than the outline, and no shorter than a third of it (a bracket's plate may
        // hide behind its upright)
        if (length > bp.footprint_length_m + cfg.footprint_margin_m ||
            length < bp.footprint_length_m / 3.0 - cfg.footprint_margin_m)
          continue;
        // the seeds 360° / belt_yaw_seeds apart over the yaws that differ for the part
        const int seeds =
            bp.yaw_free
                ? 1
                : std::max(1, (std::max(1, cfg.belt_yaw_seeds) + bp.yaw_order - 1) / bp.yaw_order);
        for (int k = 0; k < seeds; ++k) {
          PlanarHypothesis h;
          h.model = static_cast<int>(m);
          h.belt_pose = static_cast<int>(b);
          const double yaw = 2.0 * std::numbers::pi * k / (seeds * bp.yaw_order);
          h.T_belt_part = Pose(Eigen::Translation3d(c.x(), c.y(), 0.0)) *
                          Pose(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) * bp.T_plane_part;
          // the cluster centroid is that of the visible surface: put the model's there
          h.T_belt_part.translation().head<2>() -=
              visible_centroid_offset(h.model, h.T_belt_part, eye_belt);
          h.score = icp_planar(h.model, coarse, eye_belt, h.T_belt_part, cfg.icp_coarse_iterations);
          // the rendering check only where the hypothesis can still be refined (at least half
          // the best score so far: the refinement below stops under half the best)
          if (h.score > 0.3 && h.score >= 0.5 * best_coarse)
            h.score = std::min(
                h.score, explained_points(h.model, T_belt_camera.inverse() * h.T_belt_part, frame));
          best_coarse = std::max(best_coarse, h.score);
          hyps.push_back(h);
        }
      }
    }
    std::sort(hyps.begin(), hyps.end(), [](const PlanarHypothesis& a, const PlanarHypothesis& b) {
      return a.score > b.score;
    });
    // refine the best yaw of each (model, stable pose), best first, at most `belt_refine` of them
    // (mirror-image poses of a part score alike on the coarse inliers; the rendering tells them
    // apart) up to two yaws per (model, stable pose) (a local minimum of the coarse ICP), 20° apart
    Detection best = det;
    std::vector<const PlanarHypothesis*> done;
    std::vector<PlanarHypothesis> refined;  // after the fine ICP, for the turned-round pass below
    for (const PlanarHypothesis& h0 : hyps) {
      if (static_cast<int>(done.size()) >= cfg.belt_refine || h0.score < 0.5 * hyps.front().score)
        break;
      int same = 0;
      bool near = false;
      for (const PlanarHypothesis* o : done) {
        if (o->model != h0.model || o->belt_pose != h0.belt_pose) continue;
        ++same;
        near =
            near || Eigen::AngleAxisd(o->T_belt_part.linear().transpose() * h0.T_belt_part.linear())
                            .angle() < 0.35;
      }
      if (same >= 2 || near) continue;
      done.push_back(&h0);
      PlanarHypothesis h = h0;
      icp_planar(h.model, fit, eye_belt, h.T_belt_part, cfg.icp_fine_iterations);
      refined.push_back(h);
      verify_planar(h, det, fine, eye_belt, T_belt_camera, frame, top, best);
    }
    // a part whose far side hides behind its near side (a bracket's base plate behind its upright)
    // shows only the near side: the same points fit the part turned round about the vertical
    // through them, and the coarse ranking may keep only the wrong one of the two. When nothing is
    // confident, try each refined hypothesis turned by half a turn about the cluster's centre.
    if (best.confidence < cfg.min_confidence) {
      const Pose turn = Pose(Eigen::Translation3d(c.x(), c.y(), 0.0)) *
                        Pose(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ())) *
                        Pose(Eigen::Translation3d(-c.x(), -c.y(), 0.0));
      for (PlanarHypothesis h : refined) {
        if (belt[static_cast<std::size_t>(h.model)][static_cast<std::size_t>(h.belt_pose)].yaw_free)
          continue;  // round: no other side
        h.T_belt_part = turn * h.T_belt_part;
        icp_planar(h.model, fit, eye_belt, h.T_belt_part, cfg.icp_fine_iterations);
        verify_planar(h, det, fine, eye_belt, T_belt_camera, frame, top, best);
      }
    }
    return best;
  }

  // scene inliers and rendered model explained of a refined belt hypothesis; `best` takes it when
  // more confident
  void verify_planar(const PlanarHypothesis& h, const Detection& det,
                     const std::vector<Eigen::Vector3f>& fine, const Eigen::Vector3d& eye_belt,
                     const Pose& T_belt_camera, const RgbdFrame& frame, double top,
                     Detection& best) {
    Detection out = det;
    out.inlier_ratio = inlier_ratio(h.model, fine, h.T_belt_part, &eye_belt, &out.rms_m);
    out.T_camera_part = T_belt_camera.inverse() * h.T_belt_part;
    out.explained_ratio = explained_ratio(h.model, out.T_camera_part, frame);
    out.confidence = std::min(out.inlier_ratio, out.explained_ratio);
    if (std::getenv("TRACKPICK_PERCEPTION_DEBUG") != nullptr) {
      const Pose Tb = frame.T_base_camera * out.T_camera_part;
      const Eigen::Vector3d xb = Tb.linear().col(0);
      std::fprintf(
          stderr,
          "belt: cluster %zu pts top %.1f mm: %s pose %d coarse %.2f inl %.2f expl %.2f at (%.4f, "
          "%.4f, %.4f) x axis yaw %.1f deg\n",
          fine.size(), top * 1e3, db.models[static_cast<std::size_t>(h.model)].name.c_str(),
          belt[static_cast<std::size_t>(h.model)][static_cast<std::size_t>(h.belt_pose)].stable_id,
          h.score, out.inlier_ratio, out.explained_ratio, Tb.translation().x(),
          Tb.translation().y(), Tb.translation().z(),
          std::atan2(xb.y(), xb.x()) * 180 / std::numbers::pi);
    }
    if (!more_likely(out, best)) return;
    out.model_index = h.model;
    out.type = db.models[static_cast<std::size_t>(h.model)].name;
    out.T_base_part = frame.T_base_camera * out.T_camera_part;
    out.stable_pose_id =
        belt[static_cast<std::size_t>(h.model)][static_cast<std::size_t>(h.belt_pose)].stable_id;
    best = out;
  }

  // A part seen as two clusters neither of which is recognized alone (a bracket's plate and
  // upright, split where the depth is invalid along the bend) gives two "unknown" detections, or
  // one of another type (the plate alone fits a plate) beside an "unknown" or beside the right one
  // (the upright alone). Each pair of clusters, at least one of them unknown or one's model
  // covering the other's points, whose closest points are within `union_gap_m` and whose union is
  // no longer than the largest model is recognized again as one cluster; a union that reaches
  // `min_confidence` (and is more confident than the known one of the pair) replaces both (points,
  // centroid, cluster points summed). Only pairs with an unknown are tried (normally there are
  // none).
  // `a` is the better of two hypotheses of one cluster: one reaching `min_confidence` before one
  // that does not, then by the product of the scene inlier and model explained ratios. Confidence
  // (their minimum) decides known or unknown; the product ranks: of two similar types (a channel
  // 10 mm longer than another) the wrong one loses on one ratio what the minimum would not see.
  bool more_likely(const Detection& a, const Detection& b) const {
    const bool pa = a.confidence >= cfg.min_confidence, pb = b.confidence >= cfg.min_confidence;
    if (pa != pb) return pa;
    const double sa = a.inlier_ratio * a.explained_ratio, sb = b.inlier_ratio * b.explained_ratio;
    return sa > sb || (sa == sb && a.confidence > b.confidence);
  }

  // the points lie on the surface of the detection's model at its pose (`fragment_on_surface`)
  bool covers(const Detection& d, const std::vector<Eigen::Vector3f>& pts) const {
    return inlier_ratio(d.model_index, pts, d.T_camera_part, nullptr, nullptr) >=
           cfg.fragment_on_surface;
  }

  void join_unknown_pairs(RecognitionResult& result,
                          std::vector<std::vector<Eigen::Vector3f>>& points, const PlaneFit& plane,
                          const RgbdFrame& frame, bool keep_clusters, bool debug) {
    if (!(cfg.union_gap_m > 0.0)) return;
    auto& dets = result.detections;
    for (std::size_t i = 0; i < dets.size(); ++i) {
      for (std::size_t j = i + 1; j < dets.size(); ++j) {
        // two known ones only when one's model at its pose also covers the other's points (a
        // bracket's upright recognized alone and its plate taken for a plate)
        if (dets[i].model_index >= 0 && dets[j].model_index >= 0 &&
            !(covers(dets[i], points[j]) || covers(dets[j], points[i])))
          continue;
        // a known one of the pair is replaced only by a more confident union
        const double keep = std::max(dets[i].model_index >= 0 ? dets[i].confidence : 0.0,
                                     dets[j].model_index >= 0 ? dets[j].confidence : 0.0);
        const double gap = closest_distance(points[i], points[j], cfg.union_gap_m);
        if (gap > cfg.union_gap_m) continue;
        std::vector<Eigen::Vector3f> pts = points[i];
        pts.insert(pts.end(), points[j].begin(), points[j].end());
        const double length = cluster_length(pts);
        if (length > largest_model_m) continue;
        const double ni = dets[i].cluster_points, nj = dets[j].cluster_points;
        const Eigen::Vector3d centroid =
            (dets[i].cluster_centroid_base * ni + dets[j].cluster_centroid_base * nj) /
            std::max(1.0, ni + nj);
        const Detection u = recognize_cluster(pts, centroid, plane, frame, debug);
        if (debug) {
          std::fprintf(stderr,
                       "union of unknown clusters %d + %d pts (gap %.1f mm, length %.1f mm): "
                       "%s conf %.2f\n",
                       dets[i].cluster_points, dets[j].cluster_points, gap * 1e3, length * 1e3,
                       u.type.c_str(), u.confidence);
        }
        if (u.model_index < 0 || !(u.confidence > keep)) continue;
        dets[i] = u;
        points[i] = std::move(pts);
        dets.erase(dets.begin() + static_cast<std::ptrdiff_t>(j));
        points.erase(points.begin() + static_cast<std::ptrdiff_t>(j));
        if (keep_clusters) {
          auto& cb = result.clusters_base;
          cb[i].insert(cb[i].end(), cb[j].begin(), cb[j].end());
          cb.erase(cb.begin() + static_cast<std::ptrdiff_t>(j));
        }
      }
    }
  }

  // One part seen as several clusters (a gap of invalid depth pixels across it: a grazing band, a
  // thin web between a hub's rim and boss) gives one detection per fragment, all of the same part,
  // or a known part plus "unknown" fragments. A cluster whose points lie on the surface of a larger
  // known detection's model (at its pose) is that part: it is merged into it (points, centroid)
  // instead of being reported again.
  void merge_fragments(RecognitionResult& result,
                       const std::vector<std::vector<Eigen::Vector3f>>& points,
                       bool keep_clusters) const {
    auto& dets = result.detections;
    const std::size_t n = dets.size();
    if (n < 2) return;
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    // known detections first, the largest cluster first (its pose is the best constrained; all
    // of them passed the confidence threshold)
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const bool ka = dets[a].model_index >= 0, kb = dets[b].model_index >= 0;
      if (ka != kb) return ka;
      return dets[a].cluster_points > dets[b].cluster_points;
    });
    std::vector<int> into(n, -1);  // detection a fragment is merged into
    std::vector<std::size_t> kept;
    for (const std::size_t j : order) {
      for (const std::size_t i : kept) {
        if (dets[i].model_index < 0) continue;
        const double on_surface =
            inlier_ratio(dets[i].model_index, points[j], dets[i].T_camera_part, nullptr, nullptr);
        if (on_surface >= cfg.fragment_on_surface) {
          into[j] = static_cast<int>(i);
          break;
        }
      }
      if (into[j] < 0) kept.push_back(j);
    }
    if (kept.size() == n) return;
    std::vector<Detection> out;
    std::vector<std::vector<Eigen::Vector3f>> clusters_out;
    for (std::size_t i = 0; i < n; ++i) {
      if (into[i] >= 0) continue;
      Detection d = dets[i];
      Eigen::Vector3d sum = d.cluster_centroid_base * d.cluster_points;
      int count = d.cluster_points;
      std::vector<Eigen::Vector3f> cl;
      if (keep_clusters) cl = result.clusters_base[i];
      for (std::size_t j = 0; j < n; ++j) {
        if (into[j] != static_cast<int>(i)) continue;
        sum += dets[j].cluster_centroid_base * dets[j].cluster_points;
        count += dets[j].cluster_points;
        if (keep_clusters)
          cl.insert(cl.end(), result.clusters_base[j].begin(), result.clusters_base[j].end());
      }
      d.cluster_points = count;
      d.cluster_centroid_base = sum / static_cast<double>(std::max(1, count));
      out.push_back(std::move(d));
      if (keep_clusters) clusters_out.push_back(std::move(cl));
    }
    dets = std::move(out);
    if (keep_clusters) result.clusters_base = std::move(clusters_out);
  }

  // one cluster (camera-frame points): the belt-prior search, else descriptors -> k-NN views ->
  // roll -> ICP -> verification; the most confident hypothesis, "unknown" below `min_confidence`
  // (its confidence kept)
  Detection recognize_cluster(const std::vector<Eigen::Vector3f>& pts,
                              const Eigen::Vector3d& centroid_base, const PlaneFit& plane,
                              const RgbdFrame& frame, bool debug) {
    Detection det;
    det.type = "unknown";
    det.cluster_points = static_cast<int>(pts.size());
    det.cluster_centroid_base = centroid_base;
    det.T_base_part = Pose(Eigen::Translation3d(centroid_base));
    det.T_camera_part = frame.T_base_camera.inverse() * det.T_base_part;
    Detection belt_best = det;
    if (cfg.belt_prior && plane.found) {
      belt_best = belt_search(det, pts, plane.normal, plane.d, frame);
      if (belt_best.confidence >= cfg.min_confidence) return belt_best;
    }
    const OrientedCloud cloud = prepare_cloud(pts, db.params.voxel_m, db.params.normal_radius_m);
    if (cloud.points.size() < 10 || !index) {
      if (belt_best.confidence > det.confidence) det.confidence = belt_best.confidence;
      return det;
    }
    const std::vector<Hypothesis> hyps = descriptor_hypotheses(cloud, plane, frame);
    // refine the best hypothesis of each model (at most 3 in all), verify, keep the most confident
    std::vector<int> refined_models;
    Detection best = det;
    for (const Hypothesis& h0 : hyps) {
      if (refined_models.size() >= 3) break;
      if (std::find(refined_models.begin(), refined_models.end(), h0.model) != refined_models.end())
        continue;
      refined_models.push_back(h0.model);
      Hypothesis h = h0;
      icp(h.model, cloud.points, h.T_camera_part, cfg.icp_fine_iterations);
      int stable_id = -1;
      if (cfg.snap_to_stable_pose && plane.found) {
        Pose snapped = h.T_camera_part;
        if (snap(h.model, frame.T_base_camera, plane.normal, plane.d, snapped, stable_id)) {
          icp(h.model, cloud.points, snapped, cfg.icp_fine_iterations);
          int id2 = -1;
          snap(h.model, frame.T_base_camera, plane.normal, plane.d, snapped,
               id2);  // stay on the plane
          icp(h.model, cloud.points, snapped, 3);
          if (id2 >= 0) stable_id = id2;
          h.T_camera_part = snapped;
        }
      }
      Detection d = det;
      d.inlier_ratio = inlier_ratio(h.model, cloud.points, h.T_camera_part, nullptr, &d.rms_m);
      d.explained_ratio = explained_ratio(h.model, h.T_camera_part, frame);
      d.confidence = std::min(d.inlier_ratio, d.explained_ratio);
      if (debug) {
        std::fprintf(stderr, "cluster %zu pts: hyp %s coarse %.2f inl %.2f expl %.2f stable %d\n",
                     cloud.points.size(), db.models[static_cast<std::size_t>(h.model)].name.c_str(),
                     h0.score, d.inlier_ratio, d.explained_ratio, stable_id);
      }
      if (!more_likely(d, best)) continue;
      d.model_index = h.model;
      d.type = db.models[static_cast<std::size_t>(h.model)].name;
      d.T_camera_part = h.T_camera_part;
      d.T_base_part = frame.T_base_camera * h.T_camera_part;
      d.stable_pose_id = stable_id;
      best = d;
    }
    if (more_likely(belt_best, best)) best = belt_best;
    if (best.confidence < cfg.min_confidence) {
      det.confidence = best.confidence;
      best = det;
    }
    return best;
  }

  // the descriptor path's coarse hypotheses for a cluster, best first: its k nearest views per
  // model, a few rolls per view, a coarse ICP on a subsample (re-seeded from the nearest stable
  // pose when the part rests on the belt)
  std::vector<Hypothesis> descriptor_hypotheses(const OrientedCloud& cloud, const PlaneFit& plane,
                                                const RgbdFrame& frame) const {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (const auto& p : cloud.points) c += p;
    c /= static_cast<float>(cloud.points.size());
    const Pose F_scene = view_frame(c);
    const std::vector<float> roll_s = roll_histogram(cloud, c);
    auto descs = compute_descriptors(cloud, db.params.descriptor, db.params.normal_radius_m);
    // k nearest views per model: rank every view by descriptor distance (exact FLANN search over
    // the whole index), so that each part type gets its own candidates
    std::vector<std::pair<int, int>> views;
    std::vector<int> per_model(db.models.size(), 0);
    for (auto& dsc : descs) {
      const int k = static_cast<int>(desc_owner.size());
      std::vector<int> idx(static_cast<std::size_t>(k));
      std::vector<float> dist(static_cast<std::size_t>(k));
      flann::Matrix<float> q(dsc.data(), 1, desc_dim);
      flann::Matrix<int> mi(idx.data(), 1, static_cast<std::size_t>(k));
      flann::Matrix<float> md(dist.data(), 1, static_cast<std::size_t>(k));
      index->knnSearch(q, mi, md, k, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED));
      for (int j : idx) {
        if (j < 0) continue;
        const auto owner = desc_owner[static_cast<std::size_t>(j)];
        int& count = per_model[static_cast<std::size_t>(owner.first)];
        if (count >= cfg.k_views * static_cast<int>(descs.size())) continue;
        if (std::find(views.begin(), views.end(), owner) == views.end()) {
          views.push_back(owner);
          ++count;
        }
      }
    }
    // coarse hypotheses on a subsample
    std::vector<Eigen::Vector3f> coarse;
    const std::size_t cstep = std::max<std::size_t>(1, cloud.points.size() / 150);
    for (std::size_t i = 0; i < cloud.points.size(); i += cstep) coarse.push_back(cloud.points[i]);
    std::vector<Hypothesis> hyps;
    for (const auto& [m, v] : views) {
      const ModelView& mv =
          db.models[static_cast<std::size_t>(m)].views[static_cast<std::size_t>(v)];
      const Pose F_view = view_frame(mv.centroid_camera);
      for (double roll : best_rolls(roll_s, mv.roll_histogram, cfg.rolls_per_view)) {
        Hypothesis h;
        h.model = m;
        h.T_camera_part = F_scene * Pose(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ())) *
                          F_view.inverse() * mv.T_camera_part;
        h.score = icp(m, coarse, h.T_camera_part, cfg.icp_coarse_iterations);
        if (cfg.snap_to_stable_pose && plane.found) {
          // parts rest on the belt: re-seed from the nearest stable pose and re-score
          Pose snapped = h.T_camera_part;
          int sid = -1;
          if (snap(m, frame.T_base_camera, plane.normal, plane.d, snapped, sid)) {
            const double sc = icp(m, coarse, snapped, 4);
            if (sc >= h.score) {
              h.score = sc;
              h.T_camera_part = snapped;
            }
          }
        }
        hyps.push_back(h);
      }
    }
    std::sort(hyps.begin(), hyps.end(),
              [](const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; });
    return hyps;
  }

  // rotation within the stable poses: closest stable pose, keep yaw and position
  bool snap(int model, const Pose& T_base_camera, const Eigen::Vector3d& plane_n, double plane_d,
            Pose& T_camera_part, int& stable_id) const {
    const ModelEntry& e = db.models[static_cast<std::size_t>(model)];
    const Pose T_base_part = T_base_camera * T_camera_part;
    // belt frame: z = plane normal
    Eigen::Matrix3d R_base_belt =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), plane_n).toRotationMatrix();
    const Eigen::Matrix3d R_belt_part = R_base_belt.transpose() * T_base_part.linear();
    const Eigen::Vector3d down_part = R_belt_part.transpose() * -Eigen::Vector3d::UnitZ();
    double best = -2;
    stable_id = -1;
    for (std::size_t i = 0; i < e.stable_poses.size(); ++i) {
      const double c = e.stable_poses[i].normal_part.dot(down_part);
      if (c > best) {
        best = c;
        stable_id = static_cast<int>(i);
      }
    }
    if (stable_id < 0 || best < std::cos(15.0 * std::numbers::pi / 180.0)) {
      stable_id = -1;
      return false;
    }
    const StablePose& sp = e.stable_poses[static_cast<std::size_t>(stable_id)];
    // R_belt_part ≈ Rz(yaw) * R_plane_part; find yaw
    const Eigen::Matrix3d M = R_belt_part * sp.T_plane_part.linear().transpose();
    const double yaw = std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1));
    const Eigen::Matrix3d R_new =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        sp.T_plane_part.linear();
    // keep the COM's belt position, set its height above the plane to the stable pose's
    const Eigen::Vector3d com_base = T_base_part * e.mass.com;
    const double height = plane_n.dot(com_base) + plane_d;
    const Eigen::Vector3d com_new = com_base + (sp.com_height_m - height) * plane_n;
    Pose T_base_new = Pose::Identity();
    T_base_new.linear() = R_base_belt * R_new;
    T_base_new.translation() = com_new - T_base_new.linear() * e.mass.com;
    T_camera_part = T_base_camera.inverse() * T_base_new;
    return true;
  }
};

Recognizer::Recognizer(const ModelDb& db, RecognizerConfig config)
    : impl_(std::make_unique<Impl>(db, std::move(config))) {}
Recognizer::~Recognizer() = default;
const ModelDb& Recognizer::db() const { return impl_->db; }
const RecognizerConfig& Recognizer::config() const { return impl_->cfg; }

RecognitionResult Recognizer::recognize(const hal::RgbdFrame& frame, const Pose& T_base_kinect,
                                        bool keep_clusters) {
  from_hal(frame, T_base_kinect, impl_->hal_buffer);
  return recognize(impl_->hal_buffer, keep_clusters);
}

RecognizerConfig belt_recognizer_config(const Pose& T_base_belt, double x_min_m, double x_max_m,
                                        double half_width_m, double max_height_m) {
  RecognizerConfig c;
  c.area_min = Eigen::Vector3d::Constant(1e9);
  c.area_max = Eigen::Vector3d::Constant(-1e9);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? x_max_m : x_min_m,
                                 (i & 2) ? half_width_m : -half_width_m,
                                 (i & 4) ? max_height_m : -0.03);
    const Eigen::Vector3d b = T_base_belt * corner;
    c.area_min = c.area_min.cwiseMin(b);
    c.area_max = c.area_max.cwiseMax(b);
  }
  c.belt_normal_base = T_base_belt.linear().col(2);
  return c;
}

RecognitionResult Recognizer::recognize(const RgbdFrame& frame, bool keep_clusters) {
  Impl& I = *impl_;
  const Stopwatch total;
  const double cpu0 = thread_cpu_ms();
  RecognitionResult result;
  static const bool debug = std::getenv("TRACKPICK_PERCEPTION_DEBUG") != nullptr;
  const DepthImage& depth = frame.depth;
  if (depth.width <= 0 || depth.height <= 0 ||
      depth.z_m.size() !=
          static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height)) {
    result.processing_time_ms = total.micros() * 1e-3;
    result.cpu_time_ms = thread_cpu_ms() - cpu0;
    return result;
  }
  if (depth.width != frame.intrinsics.width || depth.height != frame.intrinsics.height) {
    throw Error("recognize: depth image is " + std::to_string(depth.width) + "x" +
                std::to_string(depth.height) + " but the intrinsics are for " +
                std::to_string(frame.intrinsics.width) + "x" +
                std::to_string(frame.intrinsics.height));
  }
  // 1.-3. back-project, crop, belt plane, clusters (camera- and base-frame points of each)
  std::vector<Segment> segments = I.segment(frame, result);
  result.segmentation_time_ms = total.micros() * 1e-3;
  // 4. per cluster: descriptors -> k-NN views -> roll -> ICP -> verification
  std::vector<std::vector<Eigen::Vector3f>>
      det_points;  // camera-frame points of each detection's cluster
  for (Segment& sg : segments) {
    Eigen::Vector3d centroid_base = Eigen::Vector3d::Zero();
    for (const auto& b : sg.base) centroid_base += b.cast<double>();
    centroid_base /= static_cast<double>(sg.base.size());
    if (keep_clusters) result.clusters_base.push_back(sg.base);
    result.detections.push_back(
        I.recognize_cluster(sg.camera, centroid_base, I.plane, frame, debug));
    det_points.push_back(std::move(sg.camera));
  }
  const PlaneFit& plane = I.plane;
  I.join_unknown_pairs(result, det_points, plane, frame, keep_clusters, debug);
  I.merge_fragments(result, det_points, keep_clusters);
  result.processing_time_ms = total.micros() * 1e-3;
  result.cpu_time_ms = thread_cpu_ms() - cpu0;
  return result;
}

}  // namespace trackpick::perception
