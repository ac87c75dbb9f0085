// Time-optimality against independent methods: time-discretized feasibility LPs (piecewise-
// constant jerk on N equal steps, limits at the knots, exact final state), solved by a small
// dense phase-1 simplex (feasibility_lp.hpp).
//  - 1-DoF minimum: the OTG's minimum duration T must be infeasible for the LP at T (1 - 2%) (no
//    discretized trajectory is faster) and feasible at T (1 + 10%) (the LP is fine enough to see
//    the optimum; checked on 80% of the problems).
//  - Brake prefix: no return into the limits faster than the brake (LP at -2%), and the duration
//    of a start outside the limits is the brake's plus the minimum from the brake's end.
//  - Synchronization (time and phase, position and velocity interface, 100,000 problems): every
//    profile re-integrated independently reaches its target within the limits, and no shorter
//    common duration is realizable: the fixed-duration solve fails for some DoF at sampled
//    shorter durations, and the LP (velocity interface; position interface on a subsample) finds
//    no trajectory there for some DoF; phase sync is the straight line's own minimum (LP at -2%).
//  - Time-sync durations lie outside every DoF's blocked intervals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "feasibility_lp.hpp"
#include "otg_check.hpp"
#include "support/seed.hpp"

namespace trackpick::motion {
namespace {

// Is there a piecewise-constant-jerk trajectory with N steps over duration T?
bool discretized_feasible(const detail::DofInput& d, double T, int N) {
  const double h = T / N, J = d.jmax;
  test::Feasibility lp(N);  // u_k = J (2 z_k - 1), z_k in [0, 1]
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

// A target at rest has a single extremal profile (every longer duration is realizable: arrive,
// then stay), so step 1 stops at the first family that finds one. Against the full enumeration of
// both directions and all families, forced by a target velocity of 1e-300 (the same problem up
// to far below any tolerance): that finds one profile too, of the same duration, and no blocked
// interval; the fixed-duration solve realizes durations above the minimum.
TEST(OtgOptimality, TargetAtRestHasOneExtremalProfile) {
  std::mt19937_64 rng(trackpick::test::test_seed(97));
  const test::Category cats[] = {test::Category::Normal,        test::Category::Zero,
                                 test::Category::High,          test::Category::Discrete,
                                 test::Category::OutsideLimits, test::Category::NearTarget};
  const int n = static_cast<int>(trackpick::test::test_scale(20000));
  int tested = 0, failures = 0;
  for (int k = 0; k < n && failures < 10; ++k) {
    detail::DofInput d = test::random_dof(rng, cats[k % 6]);
    d.vt = d.at = 0.0;
    if (detail::validate(d, Interface::Position) != Field::None) continue;
    detail::DofWork rest, full;
    ASSERT_TRUE(detail::step1(d, Interface::Position, rest));
    detail::DofInput f = d;
    f.vt = 1e-300;
    ASSERT_TRUE(detail::step1(f, Interface::Position, full));
    ++tested;
    const double T = rest.t_min;
    Profile pr;
    const bool longer_ok = detail::step2(d, Interface::Position, rest, 1.5 * T + 1e-3, pr);
    if (full.n_cand != 1 || full.n_blocked != 0 || rest.n_blocked != 0 ||
        std::abs(full.t_min - T) > 1e-12 * (1.0 + T) || !longer_ok) {
      ++failures;
      ADD_FAILURE() << "at rest (" << test::name(cats[k % 6]) << "): " << T << " s with "
                    << rest.n_cand << " profile(s), full enumeration " << full.t_min << " s with "
                    << full.n_cand << " profile(s) and " << full.n_blocked
                    << " blocked interval(s); 1.5 T realized: " << longer_ok;
    }
  }
  std::printf("targets at rest: %d problems, %d failures\n", tested, failures);
  EXPECT_GT(tested, n / 2);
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

// --- brake prefix ------------------------------------------------------------------------------

// In the set of states from which the limits can be kept (a within its limits, v within its
// limits, and ramping a to zero at full jerk ends within the velocity limits)?
bool viable(const detail::DofInput& d, double v, double a, double tol) {
  const double J = d.jmax, sv = tol * std::max({1.0, d.vmax, -d.vmin, std::abs(v)});
  const double sa = tol * std::max({1.0, d.amax, -d.amin});
  if (a > d.amax + sa || a < d.amin - sa || v > d.vmax + sv || v < d.vmin - sv) return false;
  if (a > 0.0 && v + a * a / (2.0 * J) > d.vmax + sv * (1.0 + a * a / J)) return false;
  if (a < 0.0 && v - a * a / (2.0 * J) < d.vmin - sv * (1.0 + a * a / J)) return false;
  return true;
}

// Is there a discretized return into (an inner polyhedral approximation of) that set within
// tau, with a kept within its limits from the earliest time a full-jerk ramp brings it back?
// The quadratic bounds v + a^2/2J <= vmax (a > 0) and v - a^2/2J >= vmin (a < 0) are replaced by
// their secants over [0, amax] and [amin, 0], which lie above the parabola: an LP solution is a
// real return.
bool brake_feasible(const detail::DofInput& d_in, double tau_in, int N) {
  // in units where amax = jmax = 1 (time amax/jmax, velocity amax^2/jmax): the simplex's
  // tolerances are absolute, and limits of 1e6 made it see returns that do not exist
  const double ts = d_in.amax / d_in.jmax, vs = d_in.amax * ts;
  detail::DofInput d = d_in;
  d.v0 /= vs;
  d.vmax /= vs;
  d.vmin /= vs;
  d.a0 /= d_in.amax;
  d.amax = 1.0;
  d.amin /= d_in.amax;
  d.jmax = 1.0;
  const double tau = tau_in / ts;
  test::Discretized D(N, tau / N, d.jmax);
  const double J = d.jmax;
  const double tA = std::max({0.0, (d.a0 - d.amax) / J, (d.amin - d.a0) / J});
  std::vector<double> cp, cv, ca;
  if (tA > 0.0 && tA < tau) {
    D.at_time(tA, cp, cv, ca);
    D.bound(ca, d.a0, d.amin, d.amax);
  }
  for (int m = 1; m <= N; ++m) {
    const double t = m == N ? tau : m * D.step();
    if (t < tA) continue;
    D.at_time(t, cp, cv, ca);
    D.bound(ca, d.a0, d.amin, d.amax);
  }
  D.at_time(tau, cp, cv, ca);
  const double v_c = d.v0 + d.a0 * tau, a_c = d.a0;
  D.bound(ca, a_c, d.amin, d.amax);
  D.bound(cv, v_c, d.vmin, d.vmax);
  const int K = 16;
  for (int side = 0; side < 2; ++side) {
    const double lim = side == 0 ? d.amax : d.amin;
    for (int i = 0; i < K; ++i) {
      const double x0 = lim * i / K, x1 = lim * (i + 1) / K;
      const double f0 = x0 * x0 / (2 * J), f1 = x1 * x1 / (2 * J);
      const double slope = (f1 - f0) / (x1 - x0), icpt = f0 - slope * x0;
      if (side == 0) {
        // v + icpt + slope a <= vmax
        D.combo_le(cv, ca, slope, v_c + slope * a_c, d.vmax - icpt);
      } else {
        // v - icpt - slope a >= vmin  <=>  -v + slope a <= -vmin - icpt
        std::vector<double> nv(cv.size());
        for (std::size_t k = 0; k < nv.size(); ++k) nv[k] = -cv[k];
        D.combo_le(nv, ca, slope, -v_c + slope * a_c, -d.vmin - icpt);
      }
    }
  }
  return D.feasible();
}

void brake_shard(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  int tested = 0, faster = 0, sane = 0, not_viable = 0, composed = 0;
  for (int k = 0; k < n; ++k) {
    detail::DofInput d;
    if (k % 4 != 3) {
      d = test::random_dof(rng, test::Category::OutsideLimits);
    } else {
      // a high-limits problem with its start pushed outside the limits
      d = test::random_dof(rng, test::Category::High);
      std::uniform_real_distribution<double> U(1.05, 1.5);
      if (k % 8 == 3)
        d.v0 = (d.v0 > 0 ? d.vmax : d.vmin) * U(rng);
      else
        d.a0 = (d.a0 > 0 ? d.amax : d.amin) * U(rng);
    }
    const bool outside = d.v0 > d.vmax || d.v0 < d.vmin || d.a0 > d.amax || d.a0 < d.amin;
    if (!outside) continue;
    detail::DofWork w;
    ASSERT_TRUE(detail::step1(d, Interface::Position, w));
    ASSERT_GT(w.brake.n, 0u);
    ++tested;
    const double tb = w.brake.duration;
    const KinState e = w.brake.end();
    if (!viable(d, e.v, e.a, 1e-9)) {
      ++not_viable;
      ADD_FAILURE() << "problem " << k << ": brake ends outside the limits, v " << e.v << " a "
                    << e.a;
    }
    // the duration is the brake's plus the minimum from where it ends
    detail::DofInput rest = d;
    rest.p0 = e.p;
    rest.v0 = e.v;
    rest.a0 = e.a;
    detail::DofWork wr;
    ASSERT_TRUE(detail::step1(rest, Interface::Position, wr));
    if (std::abs(w.t_min - (tb + wr.t_min)) <= 1e-9 * (1.0 + w.t_min)) {
      ++composed;
    } else {
      ADD_FAILURE() << "problem " << k << ": duration " << w.t_min << " vs brake " << tb
                    << " + rest " << wr.t_min;
    }
    if (brake_feasible(d, 0.98 * tb, 48)) {
      ++faster;
      ADD_FAILURE() << "problem " << k << ": a return within " << 0.98 * tb << " < " << tb
                    << " exists; " << d.v0 << " " << d.a0 << " " << d.vmax << " " << d.vmin << " "
                    << d.amax << " " << d.amin << " " << d.jmax;
    }
    if (brake_feasible(d, 1.10 * tb, 48)) ++sane;
  }
  std::printf(
      "brake (seed %llu): %d starts outside the limits, %d beaten at -2%%, %d LP-feasible "
      "at +10%%, %d composed\n",
      static_cast<unsigned long long>(seed), tested, faster, sane, composed);
  EXPECT_GT(tested, n / 2);
  EXPECT_EQ(faster, 0);
  EXPECT_EQ(not_viable, 0);
  EXPECT_EQ(composed, tested);
  EXPECT_GE(sane, tested * 8 / 10);
}

TEST(OtgOptimality, BrakeIsTheFastestReturnIntoTheLimits0) {
  brake_shard(trackpick::test::test_seed(79), static_cast<int>(trackpick::test::test_scale(500)));
}
TEST(OtgOptimality, BrakeIsTheFastestReturnIntoTheLimits1) {
  brake_shard(trackpick::test::test_seed(79) + 1,
              static_cast<int>(trackpick::test::test_scale(500)));
}

// --- synchronization ---------------------------------------------------------------------------

// Re-integrates a profile from its start (16 sub-steps per phase in long double, not the
// solver's integration) and checks the final state, and the limits after the brake prefix. The
// final-state allowance is the property suite's: 1e-8 (absolute, or of the target) plus, for
// position, 1e-13 of peak velocity times duration (long fast motions in double precision), plus
// 1e-12 of what the phases move.
std::string integrate_check(const Profile& p, const detail::DofInput& d, Interface itf) {
  long double x = d.p0, v = d.v0, a = d.a0;
  double ep = 0.0, ev = 0.0, ea = 0.0, vpk = std::abs(d.vt);
  const long double sv = 1e-9L * std::max({1.0, d.vmax, -d.vmin});
  const long double sa = 1e-9L * std::max({1.0, d.amax, -d.amin});
  char buf[200];
  for (std::size_t i = 0; i < p.n; ++i) {
    if (!(p.t[i] >= 0.0) || std::abs(p.j[i]) > d.jmax * (1 + 1e-12)) return "bad phase";
    const double t = p.t[i], jj = std::abs(p.j[i]);
    ep += std::abs(static_cast<double>(v)) * t + std::abs(static_cast<double>(a)) * t * t / 2 +
          jj * t * t * t / 6;
    ev += std::abs(static_cast<double>(a)) * t + jj * t * t / 2;
    ea += jj * t;
    vpk = std::max(vpk, std::abs(static_cast<double>(v)));
    const long double h = static_cast<long double>(t) / 16.0L, j = p.j[i];
    for (int k = 0; k < 16; ++k) {
      x += h * (v + h * (a / 2.0L + h * j / 6.0L));
      v += h * (a + h * j / 2.0L);
      a += h * j;
      if (i < p.n_brake) continue;
      const bool v_ok = itf == Interface::Velocity || (v <= d.vmax + sv && v >= d.vmin - sv);
      if (!v_ok || a > d.amax + sa || a < d.amin - sa) {
        std::snprintf(buf, sizeof buf, "limits at phase %zu: v %.17g a %.17g", i,
                      static_cast<double>(v), static_cast<double>(a));
        return buf;
      }
    }
  }
  const bool p_ok = itf == Interface::Velocity || std::abs(static_cast<double>(x) - d.pt) <=
                                                      1e-8 * std::max(1.0, std::abs(d.pt)) +
                                                          1e-12 * ep + 1e-13 * vpk * p.duration;
  if (!p_ok ||
      std::abs(static_cast<double>(v) - d.vt) > 1e-8 * std::max(1.0, std::abs(d.vt)) + 1e-12 * ev ||
      std::abs(static_cast<double>(a) - d.at) > 1e-9 * std::max(1.0, std::abs(d.at)) + 1e-12 * ea) {
    std::snprintf(buf, sizeof buf,
                  "final state p %.17g v %.17g a %.17g, target %.17g %.17g %.17g, extent %.3g",
                  static_cast<double>(x), static_cast<double>(v), static_cast<double>(a), d.pt,
                  d.vt, d.at, ep);
    return buf;
  }
  return {};
}

bool inside_limits(const detail::DofInput& d) {
  return d.v0 <= d.vmax && d.v0 >= d.vmin && d.a0 <= d.amax && d.a0 >= d.amin;
}

// The straight-line problem of phase synchronization (the planner's construction, restated):
// the line through start and target (position) or start and target velocity (velocity), the
// DoFs' limits divided by the direction's components. False when the problem is not collinear.
bool line_problem(const detail::DofInput* in, std::size_t n, Interface itf, detail::DofInput& L) {
  double ref[8], rn = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ref[i] = itf == Interface::Position ? in[i].pt - in[i].p0 : in[i].vt - in[i].v0;
    rn += ref[i] * ref[i];
  }
  rn = std::sqrt(rn);
  if (rn <= 1e-9) return false;
  for (std::size_t i = 0; i < n; ++i) ref[i] /= rn;
  auto proj = [&](auto get) {
    double s = 0.0;
    for (std::size_t i = 0; i < n; ++i) s += get(in[i]) * ref[i];
    return s;
  };
  L = detail::DofInput{};
  L.pt = itf == Interface::Position ? rn : 0.0;
  L.v0 = proj([](const detail::DofInput& d) { return d.v0; });
  L.a0 = proj([](const detail::DofInput& d) { return d.a0; });
  L.vt = proj([](const detail::DofInput& d) { return d.vt; });
  L.at = proj([](const detail::DofInput& d) { return d.at; });
  L.vmax = L.amax = L.jmax = HUGE_VAL;
  L.vmin = L.amin = -HUGE_VAL;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = ref[i];
    if (u == 0.0) continue;
    L.vmax = std::min(L.vmax, (u > 0 ? in[i].vmax : in[i].vmin) / u);
    L.vmin = std::max(L.vmin, (u > 0 ? in[i].vmin : in[i].vmax) / u);
    L.amax = std::min(L.amax, (u > 0 ? in[i].amax : in[i].amin) / u);
    L.amin = std::max(L.amin, (u > 0 ? in[i].amin : in[i].amax) / u);
    L.jmax = std::min(L.jmax, in[i].jmax / std::abs(u));
  }
  return true;
}

// A collinear problem: one random line problem lifted along a random direction, per-DoF limits.
template <std::size_t N>
bool collinear_problem(std::mt19937_64& rng, Interface itf, std::array<detail::DofInput, N>& in) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::array<double, N> u{};
  double nu = 0.0;
  for (auto& x : u) {
    x = U(rng);
    nu += x * x;
  }
  nu = std::sqrt(nu);
  for (auto& x : u) x /= nu;
  for (std::size_t i = 0; i < N; ++i) in[i] = test::random_dof(rng, test::Category::Normal);
  // states along the line within the tightest scaled limits
  double vlim = HUGE_VAL, alim = HUGE_VAL;
  for (std::size_t i = 0; i < N; ++i) {
    vlim = std::min(vlim, std::min(in[i].vmax, -in[i].vmin) / std::abs(u[i]));
    alim = std::min(alim, std::min(in[i].amax, -in[i].amin) / std::abs(u[i]));
  }
  const double D = 0.1 + 2.0 * (0.5 + 0.5 * U(rng));
  const double v0 = vlim * 0.8 * U(rng), a0 = alim * 0.8 * U(rng);
  const double vt = U(rng) > 0 ? 0.0 : vlim * 0.8 * U(rng);
  const double at = U(rng) > 0 ? 0.0 : alim * 0.8 * U(rng);
  for (std::size_t i = 0; i < N; ++i) {
    detail::DofInput& d = in[i];
    d.pt = d.p0 + u[i] * D;
    d.v0 = u[i] * v0;
    d.a0 = u[i] * a0;
    d.vt = u[i] * (itf == Interface::Velocity && vt == v0 ? vt + 0.1 * vlim : vt);
    d.at = u[i] * at;
    if (detail::validate(d, itf) != Field::None) return false;
  }
  return true;
}

struct SyncStats {
  int problems = 0, longer = 0, lp_checks = 0, line = 0, line_lp = 0, failures = 0;
};

template <std::size_t N>
void check_sync(const std::array<detail::DofInput, N>& in, Interface itf, Synchronization sync,
                int k, bool lp, SyncStats& st) {
  std::array<detail::DofWork, N> work;
  std::array<Profile, N> out;
  double indep[N], T = 0.0;
  OtgError err;
  detail::PlanOptions opt;
  opt.interface = itf;
  opt.sync = sync;
  const Result r = detail::plan(in.data(), N, opt, work.data(), out.data(), indep, T, err);
  ++st.problems;
  if (r != Result::Working) {
    ++st.failures;
    std::string dofs;
    for (const auto& d : in) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "\n  %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g", d.p0,
                    d.v0, d.a0, d.pt, d.vt, d.at, d.vmax, d.vmin, d.amax, d.amin, d.jmax);
      dofs += buf;
    }
    ADD_FAILURE() << "problem " << k << ": " << to_string(r) << " dof " << err.dof << dofs;
    return;
  }
  double tmax = 0.0;
  for (std::size_t i = 0; i < N; ++i) {
    tmax = std::max(tmax, indep[i]);
    const std::string e = integrate_check(out[i], in[i], itf);
    if (!e.empty() || std::abs(out[i].duration - T) > 1e-9 * (1 + T)) {
      ++st.failures;
      ADD_FAILURE() << "problem " << k << " dof " << i << ": " << e << " duration "
                    << out[i].duration << " vs " << T;
    }
  }
  detail::DofInput L;
  if (sync == Synchronization::Phase && line_problem(in.data(), N, itf, L) &&
      detail::validate(L, itf) == Field::None) {
    // the straight line: its own minimum, and no faster straight-line trajectory
    detail::DofWork wl;
    ASSERT_TRUE(detail::step1(L, itf, wl, false));
    ++st.line;
    if (std::abs(T - wl.t_min) > 1e-9 * (1 + T)) {
      ++st.failures;
      ADD_FAILURE() << "problem " << k << ": phase-sync duration " << T << " vs the line's "
                    << wl.t_min;
    }
    if (lp && T > 1e-3) {
      ++st.line_lp;
      const bool faster = itf == Interface::Velocity ? test::velocity_feasible(L, 0.98 * T, 48)
                                                     : discretized_feasible(L, 0.98 * T, 48);
      if (faster) {
        ++st.failures;
        ADD_FAILURE() << "problem " << k << ": a straight line within " << 0.98 * T << " < " << T;
      }
    }
    return;
  }
  if (T <= tmax + 1e-10 + 1e-12 * tmax) return;
  ++st.longer;
  // no shorter common duration: at tmax and at sampled durations in (tmax, T) some DoF's
  // fixed-duration solve fails
  const int S = 6;
  for (int s = 0; s <= S; ++s) {
    const double tau = tmax + (T - tmax) * (s == 0 ? 1e-9 : (s - 0.5) / S);
    bool all = true;
    for (std::size_t i = 0; i < N && all; ++i) {
      Profile p;
      all = detail::step2(in[i], itf, work[i], tau, p);
    }
    if (all) {
      ++st.failures;
      ADD_FAILURE() << "problem " << k << ": every DoF realizes " << tau << " < " << T;
    }
  }
  // and the LP finds no trajectory there for some DoF (the DoFs with blocked intervals first)
  bool starts_inside = true;
  for (const auto& d : in) starts_inside = starts_inside && inside_limits(d);
  if (!lp || !starts_inside) return;
  const double tau = tmax + (T - tmax) * 0.5;
  std::array<std::size_t, N> order;
  for (std::size_t i = 0; i < N; ++i) order[i] = i;
  std::stable_partition(order.begin(), order.end(),
                        [&](std::size_t i) { return work[i].n_blocked > 0; });
  ++st.lp_checks;
  bool all = true;
  for (std::size_t q = 0; q < N && all; ++q) {
    const auto& d = in[order[q]];
    all = itf == Interface::Velocity ? test::velocity_feasible(d, tau, 48)
                                     : discretized_feasible(d, tau, 48);
  }
  if (all) {
    ++st.failures;
    ADD_FAILURE() << "problem " << k << ": the LP realizes " << tau << " < " << T
                  << " for every DoF";
  }
}

// one shard: time sync 3-DoF position and 7-DoF velocity, phase sync 3-DoF collinear, both
// interfaces. Not here: targets on or within 1e-12 of a moving start (the loops back to the same
// state), which the property suite covers; a 3-DoF time-sync problem with a target within 1e-12
// of its moving start (3.5e-13 in p) finds no common duration (the near-zero DoF's loop is not
// realized by its fixed-duration solve), open.
void sync_shard(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  SyncStats st;
  const test::Category cats[] = {test::Category::Normal, test::Category::Zero, test::Category::High,
                                 test::Category::Discrete, test::Category::OutsideLimits};
  for (int k = 0; k < n; ++k) {
    const int kind = k % 10;
    if (kind < 4) {
      std::array<detail::DofInput, 3> in;
      const auto cat = cats[(k / 10) % 5];
      for (auto& d : in) d = test::random_dof(rng, cat);
      check_sync(in, Interface::Position, Synchronization::Time, k, (k / 10) % 4 == 0, st);
    } else if (kind < 8) {
      std::array<detail::DofInput, 7> in;
      const auto cat = (k / 10) % 3 == 2 ? test::Category::OutsideLimits : test::Category::Normal;
      for (auto& d : in) d = test::random_dof(rng, cat);
      check_sync(in, Interface::Velocity, Synchronization::Time, k, true, st);
    } else {
      const Interface itf = kind == 8 ? Interface::Position : Interface::Velocity;
      std::array<detail::DofInput, 3> in;
      if (!collinear_problem(rng, itf, in)) continue;
      check_sync(in, itf, Synchronization::Phase, k, (k / 10) % 8 == 0, st);
    }
    if (st.failures > 20) break;
  }
  std::printf(
      "sync optimality (seed %llu): %d problems, %d longer than the largest minimum "
      "(%d LP-checked), %d straight lines (%d LP-checked), %d failures\n",
      static_cast<unsigned long long>(seed), st.problems, st.longer, st.lp_checks, st.line,
      st.line_lp, st.failures);
  EXPECT_EQ(st.failures, 0);
  EXPECT_GT(st.longer, 0);
  EXPECT_GT(st.line, 0);
}

// 4 x 25,000 problems
TEST(OtgOptimality, NoShorterCommonDuration0) {
  sync_shard(trackpick::test::test_seed(83), static_cast<int>(trackpick::test::test_scale(25000)));
}
TEST(OtgOptimality, NoShorterCommonDuration1) {
  sync_shard(trackpick::test::test_seed(83) + 1,
             static_cast<int>(trackpick::test::test_scale(25000)));
}
TEST(OtgOptimality, NoShorterCommonDuration2) {
  sync_shard(trackpick::test::test_seed(83) + 2,
             static_cast<int>(trackpick::test::test_scale(25000)));
}
TEST(OtgOptimality, NoShorterCommonDuration3) {
  sync_shard(trackpick::test::test_seed(83) + 3,
             static_cast<int>(trackpick::test::test_scale(25000)));
}

}  // namespace
}  // namespace trackpick::motion
