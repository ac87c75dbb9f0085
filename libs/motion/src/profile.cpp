// Profile integration, sampling and analytic extrema.
#include "trackpick/motion/profile.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::motion {

KinState Profile::at(double time) const noexcept {
  double tl = std::max(0.0, time);
  for (std::size_t i = 0; i < n; ++i) {
    if (tl <= t[i]) {
      const double jj = j[i];
      return {p[i] + tl * (v[i] + tl * (a[i] / 2.0 + tl * jj / 6.0)),
              v[i] + tl * (a[i] + tl * jj / 2.0), a[i] + tl * jj, jj};
    }
    tl -= t[i];
  }
  // past the end: continue with constant final acceleration
  const double af = a[n], vf = v[n], pf = p[n];
  return {pf + tl * (vf + tl * af / 2.0), vf + tl * af, af, 0.0};
}

PositionExtrema Profile::position_extrema() const noexcept {
  PositionExtrema e{p[0], p[0], 0.0, 0.0};
  double t0 = 0.0;
  auto consider = [&](double pos, double time) {
    if (pos < e.min) {
      e.min = pos;
      e.t_min = time;
    }
    if (pos > e.max) {
      e.max = pos;
      e.t_max = time;
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    consider(p[i + 1], t0 + t[i]);
    // roots of v(t) = v + a t + j t^2 / 2 inside the phase
    const double A = j[i] / 2.0, B = a[i], C = v[i];
    double r[2];
    int nr = 0;
    if (std::abs(A) < 1e-300) {
      if (B != 0.0) r[nr++] = -C / B;
    } else {
      const double disc = B * B - 4 * A * C;
      if (disc >= 0.0) {
        const double s = std::sqrt(disc);
        const double q = -0.5 * (B + (B >= 0 ? s : -s));
        if (q != 0.0) {
          r[nr++] = q / A;
          r[nr++] = C / q;
        } else {
          r[nr++] = 0.0;
        }
      }
    }
    for (int k = 0; k < nr; ++k) {
      const double tt = r[k];
      if (tt > 0.0 && tt < t[i]) {
        consider(p[i] + tt * (v[i] + tt * (a[i] / 2.0 + tt * j[i] / 6.0)), t0 + tt);
      }
    }
    t0 += t[i];
  }
  return e;
}

double Profile::limit_violation(double vmax, double vmin, double amax, double amin) const noexcept {
  double worst = 0.0;
  auto check_v = [&](double vv) { worst = std::max({worst, vv - vmax, vmin - vv}); };
  auto check_a = [&](double aa) { worst = std::max({worst, aa - amax, amin - aa}); };
  for (std::size_t i = n_brake; i < n; ++i) {
    check_v(v[i]);
    check_v(v[i + 1]);
    check_a(a[i]);
    check_a(a[i + 1]);
    if (j[i] != 0.0) {
      const double tt = -a[i] / j[i];  // a = 0 inside the phase: velocity extremum
      if (tt > 0.0 && tt < t[i]) check_v(v[i] - a[i] * a[i] / (2.0 * j[i]));
    }
  }
  return worst;
}

}  // namespace trackpick::motion
