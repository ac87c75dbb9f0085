// Time-optimality against an independent method: a time-discretized feasibility LP (piecewise-
// constant jerk on N equal steps, limits at the knots, exact final state), solved by a small
// dense phase-1 simplex written here. The OTG's 1-DoF minimum duration T must be infeasible for
// the LP at T (1 - 2%) (no discretized trajectory is faster) and feasible at T (1 + 10%)
// (the LP is fine enough to see the optimum; checked on 80% of the problems). Time-sync durations
// are checked to lie outside every DoF's blocked intervals and to be realizable by every DoF.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "otg_check.hpp"
#include "support/seed.hpp"

namespace trackpick::motion {
namespace {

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

// Is there a piecewise-constant-jerk trajectory with N steps over duration T?
bool discretized_feasible(const detail::DofInput& d, double T, int N) {
  const double h = T / N, J = d.jmax;
  Feasibility lp(N);  // u_k = J (2 z_k - 1), z_k in [0, 1]
  for (int k = 0; k < N; ++k) {
    std::vector<double> r(N, 0.0);
    r[k] = 1.0;
    lp.le(r, 1.0);
  }
  // state at knot m as c0 + sum_k c_k u_k; with u = J (2 z - 1)
  auto add = [&](const std::vector<double>& cu, double c0, double lo, double hi, bool eq) {
    std::vector<double> cz(N);
    double off = c0;
    for (int k = 0; k < N; ++k) {
      cz[k] = 2.0 * J * cu[k];
      off -= J * cu[k];
    }
    if (eq) {
      lp.eq(cz, lo - off);
      return;
    }
    lp.le(cz, hi - off);
    std::vector<double> neg(N);
    for (int k = 0; k < N; ++k) neg[k] = -cz[k];
    lp.le(neg, off - lo);
  };
  for (int m = 1; m <= N; ++m) {
    const double tm = m * h;
    std::vector<double> ca(N, 0.0), cv(N, 0.0), cp(N, 0.0);
    for (int k = 0; k < m; ++k) {
      const double t0 = k * h, t1 = t0 + h;
      ca[k] = h;
      cv[k] = h * (tm - t1) + h * h / 2.0;
      cp[k] = (std::pow(tm - t0, 3) - std::pow(tm - t1, 3)) / 6.0;
    }
    const bool last = m == N;
    add(ca, d.a0, last ? d.at : d.amin, d.amax, last);
    // between knots v can exceed its knot values by at most J h^2 / 2 (a crosses zero inside
    // a step only if |a| <= J h there): tightened knot bounds make every LP solution a valid
    // continuous trajectory, so a feasible LP is a proof that a faster trajectory exists
    const double ex = J * h * h / 2.0;
    add(cv, d.v0 + d.a0 * tm, last ? d.vt : d.vmin + ex, d.vmax - ex, last);
    if (last) add(cp, d.p0 + d.v0 * tm + d.a0 * tm * tm / 2.0, d.pt, d.pt, true);
  }
  return lp.feasible();
}

void lp_shard(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  int faster_found = 0, lp_sane = 0, tested = 0;
  for (int k = 0; k < n; ++k) {
    // normal and zero-component problems with starts inside the limits (no brake prefix)
    const auto cat = k % 2 ? test::Category::Normal : test::Category::Zero;
    const detail::DofInput d = test::random_dof(rng, cat);
    detail::DofWork w;
    ASSERT_TRUE(detail::step1(d, Interface::Position, w));
    if (w.brake.n > 0 || w.t_min < 1e-3) continue;
    ++tested;
    const double T = w.t_min;
    if (discretized_feasible(d, 0.98 * T, 48)) {
      ++faster_found;
      std::printf(
          "faster discretized trajectory at %.6f < %.6f: %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
          "%.17g %.17g\n",
          0.98 * T, T, d.p0, d.v0, d.a0, d.pt, d.vt, d.at, d.vmax, d.amax, d.jmax);
    }
    if (discretized_feasible(d, 1.10 * T, 48)) ++lp_sane;
  }
  std::printf(
      "optimality (seed %llu): %d problems, %d beaten by the LP at -2%%, %d LP-feasible at +10%%\n",
      static_cast<unsigned long long>(seed), tested, faster_found, lp_sane);
  EXPECT_EQ(faster_found, 0);
  EXPECT_GE(lp_sane, tested * 8 / 10);  // the LP itself sees the optimum region
}

// 4 x 600 sampled problems (about 2,200 tested after skipping braked and very short ones)
TEST(OtgOptimality, OneDofMinimumAgainstDiscretizedLp0) {
  lp_shard(trackpick::test::test_seed(61), static_cast<int>(trackpick::test::test_scale(600)));
}
TEST(OtgOptimality, OneDofMinimumAgainstDiscretizedLp1) {
  lp_shard(trackpick::test::test_seed(61) + 1, static_cast<int>(trackpick::test::test_scale(600)));
}
TEST(OtgOptimality, OneDofMinimumAgainstDiscretizedLp2) {
  lp_shard(trackpick::test::test_seed(61) + 2, static_cast<int>(trackpick::test::test_scale(600)));
}
TEST(OtgOptimality, OneDofMinimumAgainstDiscretizedLp3) {
  lp_shard(trackpick::test::test_seed(61) + 3, static_cast<int>(trackpick::test::test_scale(600)));
}

// Time sync: the common duration is realizable by every DoF (outside its blocked intervals),
// and no smaller duration >= the largest minimum is realizable by all.
TEST(OtgOptimality, TimeSyncDurationAvoidsBlockedIntervals) {
  std::mt19937_64 rng(trackpick::test::test_seed(67));
  int with_blocked = 0;
  const int n = static_cast<int>(trackpick::test::test_scale(1500));
  for (int k = 0; k < n; ++k) {
    std::array<detail::DofInput, 3> in;
    for (auto& d : in) d = test::random_dof(rng, test::Category::Normal);
    std::array<detail::DofWork, 3> work;
    std::array<Profile, 3> out;
    double indep[3], T = 0.0;
    OtgError err;
    const Result r =
        detail::plan(in.data(), 3, detail::PlanOptions{}, work.data(), out.data(), indep, T, err);
    ASSERT_FALSE(is_error(r)) << to_string(r);
    double tmax = 0.0;
    for (int i = 0; i < 3; ++i) tmax = std::max(tmax, indep[i]);
    bool any = false;
    for (int i = 0; i < 3; ++i) {
      for (int b = 0; b < work[i].n_blocked; ++b) {
        any = true;
        EXPECT_FALSE(T > work[i].blocked_lo[b] + 1e-12 && T < work[i].blocked_hi[b] - 1e-12);
        // the blocked interval really is blocked: its midpoint has no profile
        Profile p;
        const double mid = 0.5 * (work[i].blocked_lo[b] + work[i].blocked_hi[b]);
        EXPECT_FALSE(detail::step2(in[i], Interface::Position, work[i], mid, p))
            << "problem " << k << " dof " << i;
      }
    }
    if (any) ++with_blocked;
    // T is the largest minimum unless that one was blocked for some DoF
    bool tmax_blocked = false;
    for (int i = 0; i < 3; ++i) {
      for (int b = 0; b < work[i].n_blocked; ++b) {
        if (tmax > work[i].blocked_lo[b] && tmax < work[i].blocked_hi[b]) tmax_blocked = true;
      }
    }
    if (tmax_blocked) {
      EXPECT_GT(T, tmax);
      // no smaller common duration: at sampled durations in [tmax, T) some DoF has no profile
      // (step 2 here includes the reduced-jerk search, a method independent of the intervals)
      for (int s = 0; s < 6; ++s) {
        const double tau = tmax + (T - tmax) * (s + 0.5) / 6.0;
        bool all = true;
        for (int i = 0; i < 3 && all; ++i) {
          Profile p;
          all = detail::step2(in[i], Interface::Position, work[i], tau, p);
        }
        EXPECT_FALSE(all) << "problem " << k << ": all DoFs realize " << tau << " < " << T;
      }
    } else {
      EXPECT_NEAR(T, tmax, 1e-12);
    }
  }
  std::printf("time sync: %d problems, %d with blocked intervals\n", n, with_blocked);
  EXPECT_GT(with_blocked, 0);
}

}  // namespace
}  // namespace trackpick::motion
