#pragma once
// A small dense phase-1 simplex (feasibility of a linear program), the independent method of the
// OTG optimality tests: time-discretized trajectories are linear in their jerks.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "trackpick/motion/otg_core.hpp"

namespace trackpick::motion::test {

// Phase 1 of the simplex method: is {x >= 0 : A_le x <= b_le, A_eq x = b_eq} non-empty?
class Feasibility {
 public:
  explicit Feasibility(int n) : n_(n) {}
  void le(std::vector<double> a, double b) { rows_.push_back({std::move(a), b, false}); }
  void eq(std::vector<double> a, double b) { rows_.push_back({std::move(a), b, true}); }

  bool feasible() const {
    const int m = static_cast<int>(rows_.size());
    // columns: n structural, one slack per inequality, one artificial per row needing one
    int n_slack = 0, n_art = 0;
    for (const auto& r : rows_) {
      if (!r.eq) ++n_slack;
      if (r.eq || r.b < 0) ++n_art;
    }
    const int cols = n_ + n_slack + n_art + 1;  // last column = rhs
    std::vector<double> T(static_cast<std::size_t>((m + 1) * cols), 0.0);
    auto at = [&](int i, int j) -> double& { return T[static_cast<std::size_t>(i * cols + j)]; };
    std::vector<int> basis(m);
    int s = 0, a = 0;
    for (int i = 0; i < m; ++i) {
      const auto& r = rows_[i];
      const double sg = r.b < 0 ? -1.0 : 1.0;
      for (int j = 0; j < n_; ++j) at(i, j) = sg * r.a[j];
      at(i, cols - 1) = sg * r.b;
      if (!r.eq) {
        at(i, n_ + s) = sg;
        ++s;
      }
      if (r.eq || r.b < 0) {
        at(i, n_ + n_slack + a) = 1.0;
        basis[i] = n_ + n_slack + a;
        ++a;
      } else {
        basis[i] = n_ + s - 1;
      }
    }
    // objective: minimize the sum of artificials -> reduced costs row m
    for (int i = 0; i < m; ++i) {
      if (basis[i] >= n_ + n_slack) {
        for (int j = 0; j < cols; ++j) at(m, j) -= at(i, j);
      }
    }
    for (int j = n_ + n_slack; j < cols - 1; ++j) at(m, j) = 0.0;
    for (int it = 0; it < 50000; ++it) {
      // Dantzig (most negative reduced cost); Bland (first improving column, cannot cycle)
      // after many iterations
      int pc = -1;
      double most = -1e-11;
      for (int j = 0; j < cols - 1; ++j) {
        if (at(m, j) < most) {
          pc = j;
          if (it > 2000) break;
          most = at(m, j);
        }
      }
      if (pc < 0) break;
      int pr = -1;
      double best = 0.0;
      for (int i = 0; i < m; ++i) {
        if (at(i, pc) > 1e-12) {
          const double ratio = at(i, cols - 1) / at(i, pc);
          if (pr < 0 || ratio < best - 1e-15 ||
              (std::abs(ratio - best) <= 1e-15 && basis[i] < basis[pr])) {
            pr = i;
            best = ratio;
          }
        }
      }
      if (pr < 0) break;
      const double pv = at(pr, pc);
      for (int j = 0; j < cols; ++j) at(pr, j) /= pv;
      for (int i = 0; i <= m; ++i) {
        if (i == pr) continue;
        const double f = at(i, pc);
        if (f != 0.0) {
          for (int j = 0; j < cols; ++j) at(i, j) -= f * at(pr, j);
        }
      }
      basis[pr] = pc;
    }
    double scale = 1.0;
    for (const auto& r : rows_) scale = std::max(scale, std::abs(r.b));
    return -at(m, cols - 1) <= 1e-9 * scale;
  }

 private:
  struct Row {
    std::vector<double> a;
    double b;
    bool eq;
  };
  int n_;
  std::vector<Row> rows_;
};

// Discretized trajectories: piecewise-constant jerk u_k = J (2 z_k - 1), z_k in [0, 1], on N
// equal steps of h. States at a time t are affine in z; Row holds those coefficients.
class Discretized {
 public:
  Discretized(int n, double h, double jerk) : n_(n), h_(h), j_(jerk), lp_(n) {
    for (int k = 0; k < n; ++k) {
      std::vector<double> r(static_cast<std::size_t>(n), 0.0);
      r[static_cast<std::size_t>(k)] = 1.0;
      lp_.le(r, 1.0);
    }
  }
  // coefficients of (p - p0 - v0 t - a0 t^2/2), (v - v0 - a0 t), (a - a0) at time t in the jerks
  void at_time(double t, std::vector<double>& cp, std::vector<double>& cv,
               std::vector<double>& ca) const {
    cp.assign(static_cast<std::size_t>(n_), 0.0);
    cv = ca = cp;
    for (int k = 0; k < n_; ++k) {
      const double t0 = k * h_, t1 = std::min(t, t0 + h_);
      if (t1 <= t0) break;
      const auto i = static_cast<std::size_t>(k);
      ca[i] = t1 - t0;
      cv[i] = ((t - t0) * (t - t0) - (t - t1) * (t - t1)) / 2.0;
      cp[i] = (std::pow(t - t0, 3) - std::pow(t - t1, 3)) / 6.0;
    }
  }
  // lo <= c0 + sum_k c_k u_k <= hi (eq: = lo)
  void bound(const std::vector<double>& cu, double c0, double lo, double hi, bool eq = false) {
    std::vector<double> cz(static_cast<std::size_t>(n_));
    double off = c0;
    for (std::size_t k = 0; k < cz.size(); ++k) {
      cz[k] = 2.0 * j_ * cu[k];
      off -= j_ * cu[k];
    }
    if (eq) {
      lp_.eq(cz, lo - off);
      return;
    }
    if (std::isfinite(hi)) lp_.le(cz, hi - off);
    if (std::isfinite(lo)) {
      for (auto& x : cz) x = -x;
      lp_.le(cz, off - lo);
    }
  }
  // sum_k (cv_k + s ca_k) u_k + c0 <= hi: a linear combination of two states
  void combo_le(const std::vector<double>& c1, const std::vector<double>& c2, double s, double c0,
                double hi) {
    std::vector<double> c(c1.size());
    for (std::size_t k = 0; k < c.size(); ++k) c[k] = c1[k] + s * c2[k];
    bound(c, c0, -HUGE_VAL, hi);
  }
  bool feasible() const { return lp_.feasible(); }
  int steps() const { return n_; }
  double step() const { return h_; }

 private:
  int n_;
  double h_, j_;
  Feasibility lp_;
};

// Is there a trajectory of duration T for the velocity interface (no velocity limits, a within
// [amin, amax], final v and a exact)? A feasible LP is a trajectory (a is piecewise linear, so its
// knots bound it).
inline bool velocity_feasible(const detail::DofInput& d, double T, int N) {
  Discretized D(N, T / N, d.jmax);
  std::vector<double> cp, cv, ca;
  for (int m = 1; m <= N; ++m) {
    const double t = m == N ? T : m * D.step();
    D.at_time(t, cp, cv, ca);
    if (m == N) {
      D.bound(ca, d.a0, d.at, d.at, true);
      D.bound(cv, d.v0 + d.a0 * t, d.vt, d.vt, true);
    } else {
      D.bound(ca, d.a0, d.amin, d.amax);
    }
  }
  return D.feasible();
}

}  // namespace trackpick::motion::test
