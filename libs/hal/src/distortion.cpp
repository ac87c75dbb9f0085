#include "trackpick/hal/distortion.hpp"

#include <cmath>

namespace trackpick::hal {

void distort_normalized(const std::array<double, 5>& d, double x, double y, double& x_d,
                        double& y_d) noexcept {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  x_d = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  y_d = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
}

void undistort_normalized(const std::array<double, 5>& d, double x_d, double y_d, double& x,
                          double& y) noexcept {
  x = x_d;
  y = y_d;
  if (d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0 && d[3] == 0.0 && d[4] == 0.0) return;
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  for (int i = 0; i < 50; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    const double dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    if (!(std::abs(radial) > 1e-12)) return;  // outside the model's domain: best effort
    const double nx = (x_d - dx) / radial, ny = (y_d - dy) / radial;
    const bool done = std::abs(nx - x) < 1e-14 && std::abs(ny - y) < 1e-14;
    x = nx;
    y = ny;
    if (done) return;
  }
}

void pixel_to_ray(const Intrinsics& K, double u, double v, double& x, double& y) noexcept {
  const double x_d = (u - K.cx) / K.fx, y_d = (v - K.cy) / K.fy;
  undistort_normalized(K.dist, x_d, y_d, x, y);
}

void ray_to_pixel(const Intrinsics& K, double x, double y, double& u, double& v) noexcept {
  double x_d = x, y_d = y;
  if (K.distorted()) distort_normalized(K.dist, x, y, x_d, y_d);
  u = K.fx * x_d + K.cx;
  v = K.fy * y_d + K.cy;
}

}  // namespace trackpick::hal
