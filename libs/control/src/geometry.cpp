#include "trackpick/control/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::control {

double segment_segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) noexcept {
  // closest points of two segments (Ericson, Real-Time Collision Detection, §5.1.9)
  constexpr double eps = 1e-12;
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

double point_box_distance(const Eigen::Vector3d& p, const Box& box) noexcept {
  const Eigen::Vector3d local = box.T_base_box.inverse() * p;
  const Eigen::Vector3d outside = (local.cwiseAbs() - box.half).cwiseMax(0.0);
  return outside.norm();
}

double segment_box_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Box& box) noexcept {
  const Pose inv = box.T_base_box.inverse();
  const Eigen::Vector3d la = inv * a, lb = inv * b;
  auto dist = [&](double t) {
    const Eigen::Vector3d p = la + t * (lb - la);
    return (p.cwiseAbs() - box.half).cwiseMax(0.0).norm();
  };
  // the distance to a convex set is convex along a line: golden-section search
  constexpr double g = 0.6180339887498949;
  double lo = 0, hi = 1;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = dist(x1), f2 = dist(x2);
  const double len = (lb - la).norm();
  while ((hi - lo) * len > 1e-10 && hi - lo > 1e-12) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = dist(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = dist(x2);
    }
  }
  return std::min({dist(0.0), dist(1.0), dist(0.5 * (lo + hi))});
}

double capsule_capsule_clearance(const Capsule& c1, const Capsule& c2) noexcept {
  return segment_segment_distance(c1.a, c1.b, c2.a, c2.b) - c1.radius - c2.radius;
}

double capsule_box_clearance(const Capsule& c, const Box& box) noexcept {
  return segment_box_distance(c.a, c.b, box) - c.radius;
}

}  // namespace trackpick::control
