// Stable poses (convex hull via PCL/qhull) and symmetry detection (PCL kd-tree).
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/surface/convex_hull.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/stable_poses.hpp"

namespace trackpick::perception {

namespace {
// solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee 1983)
double solid_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = a.dot(b.cross(c));
  const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return std::abs(2.0 * std::atan2(num, den));
}

bool inside_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& c, const Eigen::Vector3d& n, double margin) {
  // p on the plane of the triangle; inside when on the inner side of all three edges by `margin`
  const Eigen::Vector3d v[3] = {a, b, c};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = v[(i + 1) % 3] - v[i];
    const Eigen::Vector3d inward = n.cross(e).normalized();
    if ((p - v[i]).dot(inward) < margin) return false;
  }
  return true;
}

struct HullFace {
  Eigen::Vector3d a, b, c, n;
  double offset, area;
};
}  // namespace

std::vector<StablePose> compute_stable_poses(const TriangleMesh& mesh, double merge_deg) {
  if (mesh.vertices.size() < 4) throw Error("stable poses: mesh has fewer than 4 vertices");
  const MassProperties mp = mass_properties(mesh);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& v : mesh.vertices) cloud->push_back(pcl::PointXYZ(v.x(), v.y(), v.z()));
  pcl::ConvexHull<pcl::PointXYZ> hull;
  hull.setInputCloud(cloud);
  hull.setDimension(3);
  pcl::PointCloud<pcl::PointXYZ> hull_points;
  std::vector<pcl::Vertices> polygons;
  hull.reconstruct(hull_points, polygons);
  if (polygons.empty()) throw Error("stable poses: degenerate (flat) mesh has no 3-D convex hull");
  std::vector<HullFace> faces;
  for (const auto& poly : polygons) {
    const auto P = [&](std::size_t i) {
      const auto& q = hull_points[poly.vertices[i]];
      return Eigen::Vector3d(q.x, q.y, q.z);
    };
    for (std::size_t i = 1; i + 1 < poly.vertices.size(); ++i) {
      HullFace f{P(0), P(i), P(i + 1), Eigen::Vector3d::Zero(), 0, 0};
      Eigen::Vector3d cr = (f.b - f.a).cross(f.c - f.a);
      f.area = 0.5 * cr.norm();
      if (f.area < 1e-12) continue;
      f.n = cr.normalized();
      if (f.n.dot(f.a - mp.com) < 0) {
        f.n = -f.n;
        std::swap(f.b, f.c);
      }
      f.offset = f.n.dot(f.a);
      faces.push_back(f);
    }
  }
  // group coplanar faces
  const double cos_merge = std::cos(merge_deg * std::numbers::pi / 180.0);
  std::vector<int> group(faces.size(), -1);
  std::vector<std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (group[i] >= 0) continue;
    group[i] = static_cast<int>(groups.size());
    groups.push_back({i});
    for (std::size_t j = i + 1; j < faces.size(); ++j) {
      if (group[j] < 0 && faces[i].n.dot(faces[j].n) > cos_merge &&
          std::abs(faces[i].offset - faces[j].offset) < 5e-4) {
        group[j] = group[i];
        groups.back().push_back(j);
      }
    }
  }
  std::vector<StablePose> out;
  double total = 0;
  for (const auto& g : groups) {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    double omega = 0, offset = 0, area = 0;
    for (std::size_t i : g) {
      n += faces[i].area * faces[i].n;
      offset += faces[i].area * faces[i].offset;
      area += faces[i].area;
      omega += solid_angle(faces[i].a - mp.com, faces[i].b - mp.com, faces[i].c - mp.com);
    }
    n.normalize();
    offset /= area;
    const Eigen::Vector3d p = mp.com - (n.dot(mp.com) - offset) * n;
    bool inside = false;
    for (std::size_t i : g) {
      // project the face onto the merged plane before testing
      const auto proj = [&](const Eigen::Vector3d& q) {
        return Eigen::Vector3d(q - (n.dot(q) - offset) * n);
      };
      inside = inside ||
               inside_triangle(p, proj(faces[i].a), proj(faces[i].b), proj(faces[i].c), n, -1e-9);
    }
    if (!inside) continue;
    StablePose sp;
    sp.normal_part = n;
    const Eigen::Matrix3d R =
        Eigen::Quaterniond::FromTwoVectors(n, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
    sp.T_plane_part.linear() = R;
    const Eigen::Vector3d rc = R * mp.com;
    sp.T_plane_part.translation() = Eigen::Vector3d(-rc.x(), -rc.y(), offset);
    sp.com_height_m = offset - n.dot(mp.com);
    sp.probability = omega;
    total += omega;
    out.push_back(sp);
  }
  if (out.empty())
    throw Error(
        "stable poses: no hull face supports the centre of mass (open or degenerate mesh?)");
  for (auto& sp : out) sp.probability /= total;
  std::stable_sort(out.begin(), out.end(), [](const StablePose& a, const StablePose& b) {
    return a.probability > b.probability;
  });
  return out;
}

Symmetry find_symmetries(const TriangleMesh& mesh, double tolerance_m) {
  const MassProperties mp = mass_properties(mesh);
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double spacing = std::max(0.0007, (hi - lo).norm() / 150.0);
  std::vector<Eigen::Vector3f> pts, nrm;
  sample_surface(mesh, spacing, 7u, pts, nrm);
  std::vector<Eigen::Vector3f> dense, dn;
  sample_surface(mesh, spacing / 2.0, 11u, dense, dn);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : dense) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const double limit = tolerance_m + 0.5 * spacing;
  // strict: every sample within the limit (a 36° turn of a hexagon passes the RMS test)
  const auto fits = [&](const Eigen::Matrix3d& R, bool strict = false) {
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    double sum = 0;
    for (const auto& p : pts) {
      const Eigen::Vector3d q = mp.com + R * (p.cast<double>() - mp.com);
      tree.nearestKSearch(pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()),
                                        static_cast<float>(q.z())),
                          1, idx, d2);
      if (std::sqrt(d2[0]) > (strict ? 1.0 : 3.0) * limit) return false;
      sum += d2[0];
    }
    return std::sqrt(sum / static_cast<double>(pts.size())) < limit;
  };
  Symmetry sym;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(mp.inertia);
  Eigen::Matrix3d E = es.eigenvectors();
  if (E.determinant() < 0) E.col(2) = -E.col(2);
  const Eigen::Vector3d ev = es.eigenvalues();
  const auto close = [](double a, double b) {
    return std::abs(a - b) <= 0.02 * std::max(std::abs(a), std::abs(b));
  };
  // continuous symmetry about the distinct axis when the other two moments agree
  int distinct = -1;
  if (close(ev[0], ev[1]) && !close(ev[1], ev[2])) distinct = 2;
  if (close(ev[1], ev[2]) && !close(ev[0], ev[1])) distinct = 0;
  if (distinct >= 0) {
    const Eigen::Vector3d axis = E.col(distinct);
    bool all = true;
    for (double deg : {13.0, 29.0, 47.0, 90.0, 137.0}) {
      all = all && fits(Eigen::AngleAxisd(deg * std::numbers::pi / 180.0, axis).toRotationMatrix());
    }
    if (all) {
      sym.continuous = true;
      sym.axis = axis;
    }
  }
  // n-fold rotations about the distinct axis (a hexagonal bar: 6) when it is not continuous
  std::vector<Eigen::Matrix3d> about_axis;
  if (distinct >= 0 && !sym.continuous) {
    const Eigen::Vector3d axis = E.col(distinct);
    for (int n : {12, 10, 8, 6, 5, 4, 3}) {
      // every multiple must fit: a near miss (72° on a hexagon) fails at 144°
      std::vector<Eigen::Matrix3d> rs;
      bool all = true;
      for (int k = 1; k < n && all; ++k) {
        rs.push_back(Eigen::AngleAxisd(2.0 * std::numbers::pi * k / n, axis).toRotationMatrix());
        all = fits(rs.back(), true);
      }
      if (!all) continue;
      about_axis = rs;
      break;
    }
  }
  // discrete candidates: the 24 rotations mapping principal axes onto principal axes
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& pm : perms) {
    for (int s = 0; s < 8; ++s) {
      Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) P(r, pm[r]) = (s >> r) & 1 ? -1.0 : 1.0;
      if (P.determinant() < 0) continue;
      const Eigen::Matrix3d R = E * P * E.transpose();
      if ((R - Eigen::Matrix3d::Identity()).norm() < 1e-9) {
        sym.discrete.push_back(R);
        continue;
      }
      if (sym.continuous && std::abs((R * sym.axis).dot(sym.axis) - 1.0) < 1e-6)
        continue;  // covered
      if (fits(R)) sym.discrete.push_back(R);
    }
  }
  // the group generated by both sets (products of symmetries are symmetries)
  const std::size_t flips = sym.discrete.size();
  for (const auto& A : about_axis) {
    for (std::size_t i = 0; i < flips; ++i) {
      const Eigen::Matrix3d C = A * sym.discrete[i];
      const bool known =
          std::any_of(sym.discrete.begin(), sym.discrete.end(),
                      [&](const Eigen::Matrix3d& D) { return (D - C).norm() < 1e-6; });
      if (!known) sym.discrete.push_back(C);
    }
  }
  return sym;
}

double symmetric_rotation_error(const Symmetry& sym, const Eigen::Matrix3d& R_est,
                                const Eigen::Matrix3d& R_true) {
  double best = std::numbers::pi;
  const std::vector<Eigen::Matrix3d> ident{Eigen::Matrix3d::Identity()};
  const auto& set = sym.discrete.empty() ? ident : sym.discrete;
  for (const auto& S : set) {
    const Eigen::Matrix3d Rt = R_true * S;
    double e;
    if (sym.continuous) {
      e = std::acos(std::clamp((R_est * sym.axis).dot(Rt * sym.axis), -1.0, 1.0));
    } else {
      e = Eigen::AngleAxisd(R_est.transpose() * Rt).angle();
    }
    best = std::min(best, e);
  }
  return best;
}

}  // namespace trackpick::perception
