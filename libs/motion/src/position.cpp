// Position interface, one DoF: brake prefix, step 1 (all extremal profiles of every family ->
// minimum duration and blocked intervals) and step 2 (a profile of a given duration).
//
// A profile is seven constant-jerk phases. Written for the UP direction (first jerk +J); the DOWN
// direction is the mirrored problem (p, v, a negated, limits swapped). Jerk patterns:
//   UDDU: +J 0 -J 0 -J 0 +J      UDUD: +J 0 -J 0 +J 0 -J
// A family fixes which zero-jerk phases exist and at which level; its unknown durations are
// expressed through one parameter x (and possibly w = sqrt(W(x))) after eliminating the
// velocity (and, in step 2, the duration) equation by hand. The position equation then is a
// polynomial in x, whose real roots are the family's profiles (Berscheid & Kroeger, RSS 2021,
// profile families; the algebra here is ours). Its coefficients are closed-form expressions of
// the inputs, expanded once by scripts/gen_otg_families.py into families_gen.hpp (the script
// mirrors the dur() functions below). Each root is Newton-polished on the exact integrated
// residual and the profile is checked against limits and the target before use.
#include <algorithm>
#include <cmath>

#include "algebra.hpp"
#include "families_gen.hpp"
#include "trackpick/motion/otg_core.hpp"

namespace trackpick::motion::detail {
namespace {

constexpr std::array<int, 7> kUddu{+1, 0, -1, 0, -1, 0, +1};
constexpr std::array<int, 7> kUdud{+1, 0, -1, 0, +1, 0, -1};
constexpr double kMaxDuration = 1e7;  // [s] assumed upper bound of any supported trajectory

// oriented (UP) problem
struct Ctx {
  double p0, v0, a0, pt, vt, at;
  double V, Vmin, A, Am, J;  // Vmin <= 0 <= V, A > 0, Am = -amin > 0
  double T = 0.0;            // step 2: required main duration
  double dv;
  double orient;  // +1 UP, -1 DOWN
};

Ctx make_ctx(const DofInput& in, const KinState& s, bool up) {
  Ctx c{};
  const double o = up ? 1.0 : -1.0;
  c.orient = o;
  c.p0 = o * s.p;
  c.v0 = o * s.v;
  c.a0 = o * s.a;
  c.pt = o * in.pt;
  c.vt = o * in.vt;
  c.at = o * in.at;
  c.V = up ? in.vmax : -in.vmin;
  c.Vmin = up ? in.vmin : -in.vmax;
  c.A = up ? in.amax : -in.amin;
  c.Am = up ? -in.amin : in.amax;
  c.J = in.jmax;
  c.dv = c.vt - c.v0;
  return c;
}

// --- generic integration over the number types -------------------------------------------
template <class T>
struct State3 {
  T p, v, a;
};

template <class T>
T cst(double v, const T& like);
template <>
[[maybe_unused]] double cst<double>(double v, const double&) {
  return v;
}
template <>
Dual cst<Dual>(double v, const Dual&) {
  return {v, 0.0};
}

// (the pattern and the active phases as template arguments: the loop unrolls with both known)
template <const std::array<int, 7>& pat, unsigned active, class T>
[[gnu::always_inline]] inline T end_position(const Ctx& c, const T* t, const T& like) {
  T p = cst<T>(c.p0, like), v = cst<T>(c.v0, like), a = cst<T>(c.a0, like);
#pragma GCC unroll 7
  for (int i = 0; i < 7; ++i) {
    if (!(active & (1u << i))) continue;
    const double jj = pat[i] * c.J;
    const T& d = t[i];
    // (tested on the pattern, known at compile time: jj == 0 exactly when pat[i] == 0, J > 0)
    if (pat[i] == 0) {
      p = p + d * (v + d * (0.5 * a));
      v = v + d * a;
    } else {
      p = p + d * (v + d * (0.5 * a + d * (jj / 6.0)));
      v = v + d * (a + d * (0.5 * jj));
      a = a + jj * d;
    }
  }
  return p;
}

// x^e for the small integer exponents of a Laurent polynomial
double ipow(double x, int e) {
  double r = 1.0;
  const double b = e < 0 ? 1.0 / x : x;
  for (int k = e < 0 ? -e : e; k > 0; --k) r *= b;
  return r;
}
[[gnu::always_inline]] inline double lau_eval(const Lau& l, double x) {
  double r = 0.0;
  for (int i = l.lo; i <= l.hi; ++i) r += l.c[i] * ipow(x, i - kE);
  return r;
}
[[gnu::always_inline]] inline double lau_mag(const Lau& l, double x) {
  double r = 0.0;
  for (int i = l.lo; i <= l.hi; ++i) r += std::abs(l.c[i] * ipow(x, i - kE));
  return r;
}
[[gnu::always_inline]] inline double lau_deriv(const Lau& l, double x) {
  double r = 0.0;
  for (int i = l.lo; i <= l.hi; ++i) {
    const int e = i - kE;
    if (e != 0) r += e * l.c[i] * ipow(x, e - 1);
  }
  return r;
}

// the largest x^2 over [lo, hi] widened by solve_family()'s margin
double sq_max(double lo, double hi) {
  const double mg = 1e-10 * (1.0 + std::abs(lo) + std::abs(hi));
  const double m = std::max(std::abs(lo), std::abs(hi)) + mg;
  return m * m;
}

// --- candidate collection ------------------------------------------------------------------
struct Sink {
  Candidate* out;
  int cap;
  int n = 0;
  bool first_only = false;  // step 2: stop at the first valid profile
  bool done() const { return n >= cap || (first_only && n > 0); }
};

// up to seven phases integrated exactly as Profile::push does, without Profile's zeroed storage
// (accept() runs for every candidate root)
struct Phases {
  double t[7], j[7], p[8], v[8], a[8];
  int n = 0;
  double duration = 0.0;
  Phases(double p0, double v0, double a0) {
    p[0] = p0;
    v[0] = v0;
    a[0] = a0;
  }
  void push(double dt, double jerk) {
    if (!(dt > 0.0)) return;
    t[n] = dt;
    j[n] = jerk;
    integrate_phase(p[n], v[n], a[n], dt, jerk, p[n + 1], v[n + 1], a[n + 1]);
    duration += dt;
    ++n;
  }
  KinState end() const { return {p[n], v[n], a[n], 0.0}; }
};

// checks a numeric profile (oriented) and stores it (original orientation)
// (a template on the jerk pattern: the loops unroll with the jerk of every phase known)
template <const std::array<int, 7>& pat>
bool accept(const Ctx& c, double* t, Sink& s, bool fixed_T) {
  double sum = 0.0;
  for (int i = 0; i < 7; ++i) sum += std::abs(t[i]);
  const double tt = 1e-10 * (1.0 + sum);
#pragma GCC unroll 7
  for (int i = 0; i < 7; ++i) {
    // NaN fails here, +inf at the duration bound below
    if (!(t[i] >= -tt)) return false;
    if (t[i] < 0.0) t[i] = 0.0;
  }
  // integrated as Profile::push does (bitwise), the limits checked on the way (analytic extrema)
  const double vtol = 1e-12 * (1.0 + std::max(c.V, -c.Vmin));
  const double atol = 1e-12 * (1.0 + std::max(c.A, c.Am));
  const double a_hi = c.A + atol, a_lo = -c.Am - atol, v_hi = c.V + vtol, v_lo = c.Vmin - vtol;
  if (s.n >= s.cap) return false;
  // the slot the candidate takes if accepted: the end states of the phases with dt > 0 are
  // written there on the way (oriented; build() turns them back)
  Candidate& cd = s.out[s.n];
  double p = c.p0, v = c.v0, a = c.a0, duration = 0.0, vpk = std::abs(c.v0);
#pragma GCC unroll 7
  for (int i = 0; i < 7; ++i) {
    const double dt = t[i];
    if (!(dt > 0.0)) continue;
    const double jerk = pat[i] * c.J;
    double p1, v1, a1;
    integrate_phase(p, v, a, dt, jerk, p1, v1, a1);
    cd.pe[i] = p1;
    cd.ve[i] = v1;
    cd.ae[i] = a1;
    duration += dt;
    if (a1 > a_hi || a1 < a_lo || v1 > v_hi || v1 < v_lo) return false;
    if (pat[i] != 0) {  // jerk != 0, known at compile time
      const double tz = -a / jerk;
      if (tz > 0.0 && tz < dt) {
        const double ve = v - a * a / (2.0 * jerk);
        if (ve > v_hi || ve < v_lo) return false;
      }
    }
    vpk = std::max(vpk, std::abs(v1));
    p = p1;
    v = v1;
    a = a1;
  }
  if (duration > kMaxDuration) return false;
  if (fixed_T && std::abs(duration - c.T) > 1e-12 * (1.0 + c.T)) return false;
  if (std::abs(p - c.pt) > 8e-9 * std::max(1.0, std::abs(c.pt)) + 1e-13 * vpk * duration)
    return false;
  if (std::abs(v - c.vt) > 1e-9 * (1.0 + std::abs(c.vt) + std::abs(c.v0))) return false;
  if (std::abs(a - c.at) > 1e-11 * (1.0 + std::abs(c.at) + c.A)) return false;
  ++s.n;
  cd.duration = duration;
  // (orient and the pattern are +-1 or 0: the same bits as their product with J, signed zeros too)
  const double oj = c.orient * c.J;
#pragma GCC unroll 7
  for (int i = 0; i < 7; ++i) {
    cd.t[i] = t[i];
    cd.j[i] = pat[i] == 0 ? 0.0 * oj : pat[i] > 0 ? oj : -oj;
  }
  cd.orient = c.orient;
  return true;
}

// solve_family(), part 1: the family's parameter domain [lo, hi] (widened by a margin) and
// W(x) = w^2; false when no profile can lie in it
template <class F>
[[gnu::always_inline]] inline bool family_domain(const Ctx& c, const F& f, double& lo, double& hi,
                                                 Lau& W) {
  if (!f.domain(c, lo, hi) || !(lo <= hi)) return false;
  // a little beyond the bounds: roots on a bound (a phase of zero length) must not be lost to
  // rounding; the tiny negative phases this admits are clamped and the result re-checked
  const double margin = 1e-10 * (1.0 + std::abs(lo) + std::abs(hi));
  if (lo != 0.0 || !F::kHasInv) lo -= margin;
  hi += margin;
  if constexpr (F::kHasW) {
    W = f.w2(c);
    // eval() rejects x where W(x) < -1e-9 (1 + |terms|): skip the family when that holds on the
    // whole domain (W is at most quadratic)
    const double w0 = W.at(kE), w1 = W.at(kE + 1), w2 = W.at(kE + 2);
    auto wv = [&](double x) { return w0 + x * (w1 + x * w2); };
    double wmax = std::max(wv(lo), wv(hi));
    if (w2 < 0.0) {
      const double xv = -w1 / (2.0 * w2);
      if (xv > lo && xv < hi) wmax = std::max(wmax, wv(xv));
    }
    const double X = std::max(std::abs(lo), std::abs(hi));
    if (W.lo >= kE && W.hi <= kE + 2 &&
        wmax < -1e-9 * (1.0 + std::abs(w0) + std::abs(w1) * X + std::abs(w2) * X * X) -
                   1e-12 * (std::abs(w1) * X + std::abs(w2) * X * X))
      return false;
  }
  return true;
}

// solve_family(), part 2: the family polynomial's real roots in [lo, hi] (outside the cut
// intervals where no profile lies); fp: the residual polynomials P, Q
template <class F>
[[gnu::always_inline]] inline int family_roots(const Ctx& c, const F& f, double lo, double hi,
                                               const Lau& W, FamilyPoly& fp, double* roots) {
  // no profile for |x| < gap (a family's phase negative there, or no real w): roots only on
  // either side (smaller intervals, which the exclusion test rules out far more often); the
  // polish below still spans [lo, hi]
  double gap = 0.0;
  if constexpr (requires { f.gap(c); }) gap = f.gap(c);
  if constexpr (F::kHasW) {
    // W = w2 x^2 + w0 with w2 > 0 > w0 is negative around 0, beyond the tolerance at which
    // eval() rejects x, for w2 x^2 < -w0 - 2e-9 (1 + |w0|)
    const double w0 = W.at(kE), w1 = W.at(kE + 1), w2 = W.at(kE + 2);
    if (W.lo >= kE && W.hi <= kE + 2 && w1 == 0.0 && w2 > 0.0 && w0 < 0.0) {
      const double r2 = (-w0 - 2e-9 * (1.0 - w0)) / w2;
      if (r2 > 0.0) gap = std::max(gap, std::sqrt(r2) * (1.0 - 1e-12));
    }
  }
  double rlo = lo;  // and none below root_lo()
  if constexpr (requires { f.root_lo(c); }) rlo = std::max(lo, f.root_lo(c));
  if (!(rlo <= hi)) return 0;
  if (gap > 0.0 && -gap <= lo && gap >= hi) return 0;  // no profile anywhere
  // the position residual P + Q w as polynomials (families_gen.hpp), squared out when w occurs:
  // R = P^2 - Q^2 W
  // (not zeroed: poly() writes every coefficient below np and nq, the only ones read; zeroing the
  // 32 entries cost 1.4 % of a plan. gcc -O1 cannot see that and warns)
  if constexpr (requires { f.quadratic_roots(c, rlo, hi, roots); }) {
    fp.np = fp.nq = 0;
    return f.quadratic_roots(c, rlo, hi, roots);
  }
  F::poly(c, fp);
  double coef[kMaxDeg + 1];
  int deg = fp.np - 1;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  if constexpr (requires { F::square(fp, 0.0, coef); }) {
    deg = F::square(fp, W.at(kE), coef);
  } else if (fp.nq > 0) {
    const double wc[3] = {W.at(kE), W.at(kE + 1), W.at(kE + 2)};
    deg = std::max(2 * fp.np - 2, 2 * fp.nq - 2 + 2);
    for (int i = 0; i <= deg; ++i) coef[i] = 0.0;
    for (int i = 0; i < fp.np; ++i) {
      for (int k = 0; k < fp.np; ++k) coef[i + k] += fp.P[i] * fp.P[k];
    }
    for (int i = 0; i < fp.nq; ++i) {
      for (int k = 0; k < fp.nq; ++k) {
        const double qq = fp.Q[i] * fp.Q[k];
        for (int m = 0; m < 3; ++m) coef[i + k + m] -= qq * wc[m];
      }
    }
  } else {
    for (int i = 0; i <= deg; ++i) coef[i] = fp.P[i];
  }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
  if (deg < 0) return 0;
  // (the quartics' exclusion test inline: it ends most of their searches, real_roots() repeats
  // it for the others)
  auto search = [&](double a, double b, double* out, int cap) {
    if (deg == 4 && b >= a && taylor_excludes<4>(coef, a, b)) return 0;
    return real_roots(coef, deg, a, b, out, cap);
  };
  int nr = 0;
  if (rlo > lo) {
    nr = search(rlo, hi, roots, kMaxDeg);
  } else if (gap > 0.0 && (-gap > lo || gap < hi)) {
    if (-gap > lo) nr = search(lo, std::min(-gap, hi), roots, kMaxDeg);
    if (gap < hi) nr += search(std::max(gap, lo), hi, roots + nr, kMaxDeg - nr);
  } else {
    nr = search(lo, hi, roots, kMaxDeg);
  }
  return nr;
}

// every profile of family F: the roots of its polynomial (parts 1 and 2 above), each
// Newton-polished on the exact residual and checked by accept()
template <class F>
void solve_family(const Ctx& c, const F& f, Sink& sink, bool fixed_T) {
  if (sink.done()) return;
  double lo = 0.0, hi = 0.0;
  Lau W{};  // zeroed: gcc -O1 cannot see that W is only read when F::kHasW set it
  if (!family_domain(c, f, lo, hi, W)) return;
  FamilyPoly fp;
  double roots[kMaxDeg];
  const int nr = family_roots(c, f, lo, hi, W, fp, roots);
  if (nr == 0) return;
  // exact residual (dual numbers: value and derivative) at x on branch sigma; fills the durations
  double dtn[7];  // d t_i / dx at the last evaluation
  auto eval = [&](double xv, double sigma, double& res, double& der, double* tn)
      __attribute__((always_inline)) {
    Dual xd{xv, 1.0}, wd{0.0, 0.0}, xid{0.0, 0.0};
    if constexpr (F::kHasW) {
      const double wv = lau_eval(W, xv);
      if (wv < -1e-9 * (1.0 + lau_mag(W, xv))) return false;
      const double s = std::sqrt(std::max(0.0, wv));
      wd = {sigma * s, s > 1e-150 ? sigma * lau_deriv(W, xv) / (2.0 * s) : 0.0};
    }
    if constexpr (F::kHasInv) {
      if (xv != 0.0) xid = {1.0 / xv, -1.0 / (xv * xv)};
    }
    Dual td[7];
    for (auto& e : td) e = {0.0, 0.0};
    f.dur(c, xd, wd, xid, td);
    const Dual pe = end_position<F::kPattern, F::kActive>(c, td, xd);
    res = pe.v - c.pt;
    der = pe.d;
#pragma GCC unroll 7
    for (int i = 0; i < 7; ++i) {
      tn[i] = td[i].v;
      dtn[i] = td[i].d;
    }
    return true;
  };
  // a phase far below zero cannot be repaired by the polish, which moves x by much less than
  // dx_polish (the polynomial root is accurate far beyond that): skip such roots before Newton
  const double dx_polish = 1e-4 * (hi - lo) + 1e-8 * (std::abs(lo) + std::abs(hi));
  const double pscale = std::abs(c.p0) + std::abs(c.pt);
  auto hopeless = [&](const double* tn) {
    double sum = 0.0;
    for (int i = 0; i < 7; ++i) sum += std::abs(tn[i]) + std::abs(dtn[i]) * dx_polish;
    const double tt = 1e-10 * (1.0 + sum);
#pragma GCC unroll 7
    for (int i = 0; i < 7; ++i) {
      if (!((F::kActive >> i) & 1u)) continue;
      if (tn[i] + std::abs(dtn[i]) * dx_polish < -tt) return true;
    }
    return false;
  };
  for (int k = 0; k < nr && !sink.done(); ++k) {
    // the branch of w on which the root lies: P + sigma Q w = 0 (both when Q w vanishes there)
    double s_first = 1.0;
    int n_br = 1;
    if constexpr (F::kHasW) {
      const double xr = roots[k];
      const double pv = poly_eval(fp.P, fp.np - 1, xr), qv = poly_eval(fp.Q, fp.nq - 1, xr);
      const double qw = qv * std::sqrt(std::max(0.0, lau_eval(W, xr)));
      const double rp = std::abs(pv + qw), rm = std::abs(pv - qw);
      s_first = rp <= rm ? 1.0 : -1.0;
      n_br = std::min(rp, rm) * 1e3 < std::max(rp, rm) ? 1 : 2;
    }
    for (int br = 0; br < n_br && !sink.done(); ++br) {
      const double sigma = br == 0 ? s_first : -s_first;
      double xv = roots[k];
      // damped Newton on the exact residual; stops when a full step no longer halves it
      double tn[7], res, der;
      if (!eval(xv, sigma, res, der, tn)) continue;
      if (hopeless(tn)) continue;
      // a root whose residual is already at the rounding of the positions needs no polish (the
      // step would move x by rounding only)
      const bool polished = std::abs(res) <= 1e-15 * (1.0 + pscale);
      for (int it = 0; it < 12 && res != 0.0 && !polished; ++it) {
        if (der == 0.0 || !std::isfinite(der)) break;
        const double step = res / der;
        bool improved = false, fast = false;
        for (double damp = 1.0; damp > 1e-3 && !improved; damp *= 0.5) {
          const double xn = std::clamp(xv - damp * step, lo, hi);
          if (std::abs(xn - xv) <= 1e-16 * (1.0 + std::abs(xv))) break;
          double tn2[7], res2, der2;
          if (!eval(xn, sigma, res2, der2, tn2)) continue;
          if (std::abs(res2) < std::abs(res)) {
            improved = true;
            fast = damp == 1.0 && std::abs(res2) < 0.5 * std::abs(res);
            xv = xn;
            res = res2;
            der = der2;
            for (int i = 0; i < 7; ++i) tn[i] = tn2[i];
          }
        }
        if (!improved || !fast) break;
      }
      double tc[7];
      for (int i = 0; i < 7; ++i) tc[i] = tn[i];
      if (accept<F::kPattern>(c, tc, sink, fixed_T)) continue;
      // where two phases vanish at once (e.g. a re-plan from inside a profile's last ramp: the
      // ramps before and after it have zero length) the root is ill-conditioned, and clamping
      // the slightly negative phase that rounding left misses the target: move x to where that
      // phase is exactly zero instead
      if (!eval(xv, sigma, res, der, tn)) continue;
      int worst = -1;
      double tw = 0.0;
      for (int i = 0; i < 7; ++i) {
        if (((F::kActive >> i) & 1u) && tn[i] < tw) {
          tw = tn[i];
          worst = i;
        }
      }
      if (worst < 0 || !(std::abs(dtn[worst]) > 0.0)) continue;
      const double xz = std::clamp(xv - tn[worst] / dtn[worst], lo, hi);
      const double res_before = res;
      if (!eval(xz, sigma, res, der, tn)) continue;
      // only a true corner: the residual stays tiny against the motion's own extent (accept()'s
      // absolute position tolerance would let a micro-scale problem pass a profile that misses
      // its target)
      double d = 0.0;
      for (int i = 0; i < 7; ++i) d += std::max(0.0, tn[i]);
      const double extent = (std::abs(c.v0) + std::abs(c.vt)) * d + 0.5 * std::abs(c.a0) * d * d +
                            c.J * d * d * d / 6.0;
      if (std::abs(res) <= std::abs(res_before) + 1e-13 * pscale + 1e-8 * extent)
        accept<F::kPattern>(c, tn, sink, fixed_T);
    }
  }
}

// --- step 1 families ---------------------------------------------------------------------
// phase bits
constexpr unsigned b(int i) { return 1u << i; }

// UDDU, no zero-jerk phase: a0 /x \ w2 / at   (x = first peak, second peak = sigma*w)
struct S1None {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S1None(c, o); }
  static constexpr auto kPattern = kUddu;
  static constexpr unsigned kActive = b(0) | b(2) | b(6);
  static constexpr bool kHasW = true;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = c.a0;
    hi = c.A;
    // the velocity at the first peak, v0 + (x^2 - a0^2) / 2J, stays within V (and accept()'s
    // tolerance)
    const double vtol = 2e-12 * (1.0 + std::max(c.V, -c.Vmin));
    const double x2 = 2.0 * c.J * (c.V + vtol - c.v0) + c.a0 * c.a0;
    if (x2 < 0.0) return true;  // start above V up to rounding: leave it to accept()
    const double xm = std::sqrt(x2) * (1.0 + 1e-12);
    hi = std::min(hi, xm);
    lo = std::max(lo, -xm);
    // w^2 = x^2 + C. The second peak w <= min(x, at) (t2, t6 >= 0) allows w = +sqrt only when
    // C <= 0 up to accept()'s tolerance; otherwise w = -sqrt >= -Am bounds x^2 <= Am^2 - C
    const double C = (c.at * c.at - c.a0 * c.a0) / 2.0 - c.J * c.dv;
    const double X = std::max(std::abs(lo), std::abs(hi));
    const double sum = (std::abs(c.A - c.a0) + 2 * (c.A + c.Am) + std::abs(c.at)) / c.J;
    const double d = 4e-10 * (1.0 + sum) * c.J;  // twice accept()'s slack on t2, in acceleration
    const double rnd = 1e-12 * (c.at * c.at + c.a0 * c.a0 + std::abs(c.J * c.dv));
    if (C > 2.0 * X * d + d * d + rnd) {
      // (accept() checks w >= -Am - atol where the falling ramp exists; where it is rounded
      // away, w is within the t2 slack of x >= a0 >= -Am)
      const double am = c.Am + 2e-12 * (1.0 + std::max(c.A, c.Am)) + d;
      const double x2w = am * am - C + rnd + 1e-12 * am * am;
      if (x2w < 0.0) return false;
      const double xw = std::sqrt(x2w) * (1.0 + 1e-12);
      hi = std::min(hi, xw);
      lo = std::max(lo, -xw);
    }
    return true;
  }
  // arriving with at < 0 needs w = -sqrt(x^2 + C) <= at (t6 >= 0 beyond accept()'s slack, d in
  // acceleration, as in domain()): no profile for x^2 < (|at| - d)^2 - C
  double gap(const Ctx& c) const {
    if (!(c.at < 0.0)) return 0.0;
    const double C = (c.at * c.at - c.a0 * c.a0) / 2.0 - c.J * c.dv;
    const double sum = (std::abs(c.A - c.a0) + 2 * (c.A + c.Am) + std::abs(c.at)) / c.J;
    const double d = 4e-10 * (1.0 + sum) * c.J;
    const double rnd = 1e-12 * (c.at * c.at + c.a0 * c.a0 + std::abs(c.J * c.dv));
    const double m = -c.at - d;
    if (!(m > 0.0)) return 0.0;
    const double r2 = m * m - C - rnd;
    return r2 > 0.0 ? std::sqrt(r2) * (1.0 - 1e-12) : 0.0;
  }
  Lau w2(const Ctx& c) const {
    return Lau::monomial(2) + Lau::constant((c.at * c.at - c.a0 * c.a0) / 2.0 - c.J * c.dv);
  }
  // R = P^2 - Q^2 W with W = x^2 + C, P = P0 + P1 x + P3 x^3, Q = Q0 + Q2 x^2 (the generated
  // zeros): the generic product's nonzero terms, added to each coefficient in its order (the
  // zero terms it adds change nothing: the same bits); returns the degree
  static int square(const FamilyPoly& fp, double C, double* coef) {
    const double *P = fp.P, *Q = fp.Q;
    const double q00 = Q[0] * Q[0], q02 = Q[0] * Q[2], q20 = Q[2] * Q[0], q22 = Q[2] * Q[2];
    coef[0] = P[0] * P[0] - q00 * C;
    coef[1] = P[0] * P[1] + P[1] * P[0];
    coef[2] = P[1] * P[1] - q00 - q02 * C - q20 * C;
    coef[3] = P[0] * P[3] + P[3] * P[0];
    coef[4] = P[1] * P[3] + P[3] * P[1] - q02 - q20 - q22 * C;
    // coef[5] = 0 and coef[6] = P3^2 - Q2^2 = 0 exactly (P3 = 1/J^2 = -Q2): a quartic, which the
    // isolation's dropping of negligible leading terms found every time
    return 4;
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    t[0] = (x - c.a0) * (1.0 / c.J);
    t[2] = (x - w) * (1.0 / c.J);
    t[6] = (c.at - w) * (1.0 / c.J);
  }
};

// UDDU, plateau at +A: a0 / A -- \ x / at   (x = second peak)
struct S1Acc0 {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S1Acc0(c, o); }
  static constexpr auto kPattern = kUddu;
  static constexpr unsigned kActive = b(0) | b(1) | b(2) | b(6);
  static constexpr bool kHasW = false;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = -c.Am;
    hi = std::min(c.A, c.at);
    // a valley x < 0 is passed from +A through a = 0 at the velocity peak
    // vt + (x^2 - at^2 / 2) / J, which stays within V (and accept()'s tolerance)
    {
      const double vtol = 2e-12 * (1.0 + std::max(c.V, -c.Vmin));
      const double x2 = c.J * (c.V + vtol - c.vt) + c.at * c.at / 2.0;
      lo = std::max(lo, x2 > 0.0 ? -std::sqrt(x2) * (1.0 + 1e-12) : 0.0);
      if (!(lo <= hi)) return false;
    }
    // t1 = (x^2 - K1) / (J A) must not be negative beyond accept()'s tolerance somewhere
    const double K1 = (2 * c.A * c.A - c.a0 * c.a0 + c.at * c.at) / 2.0 - c.J * c.dv;
    const double x2max = sq_max(lo, hi);
    const double x2min = (lo <= 0.0 && hi >= 0.0) ? 0.0 : std::min(lo * lo, hi * hi);
    const double t1max = (x2max - K1) / (c.J * c.A), t1mag = std::abs(x2min - K1) / (c.J * c.A);
    const double sum = std::abs(c.A - c.a0) / c.J + (2 * (c.A + c.Am) + std::abs(c.at)) / c.J;
    return !(t1max < -2e-10 * (1.0 + sum + t1mag) - 1e-14 * t1mag);
  }
  // t1 = (x^2 - K1) / (J A) is negative beyond accept()'s tolerance (and the rounding of dur()'s
  // terms) for |x| < r: no profile there (e.g. a target at rest, at = 0, leaves x < -r only)
  double gap(const Ctx& c) const {
    const double K1 = (2 * c.A * c.A - c.a0 * c.a0 + c.at * c.at) / 2.0 - c.J * c.dv;
    if (!(K1 > 0.0)) return 0.0;
    const double JA = c.J * c.A;
    const double sum = std::abs(c.A - c.a0) / c.J + (2 * (c.A + c.Am) + std::abs(c.at)) / c.J;
    const double terms = (std::abs(c.J * c.dv) + 2 * c.A * c.A + c.a0 * c.a0 + c.at * c.at) / JA;
    const double slack = 2e-10 * (1.0 + sum + K1 / JA) + 1e-13 * terms;
    const double r2 = K1 - JA * slack;
    return r2 > 0.0 ? std::sqrt(r2) * (1.0 - 1e-12) : 0.0;
  }
  Lau w2(const Ctx&) const { return Lau{}; }
  template <class T>
  void dur(const Ctx& c, const T& x, const T&, const T&, T* t) const {
    const double A = c.A, J = c.J;
    t[0] = cst<T>((A - c.a0) / J, x);
    t[1] =
        (c.dv - (2 * A * A - c.a0 * c.a0 + c.at * c.at) / (2 * J) + x * x * (1.0 / J)) * (1.0 / A);
    t[2] = (A - x) * (1.0 / J);
    t[6] = (c.at - x) * (1.0 / J);
  }
};

// UDDU, plateau at -Am: a0 / x \ -Am -- / at   (x = first peak)
struct S1Acc1 {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S1Acc1(c, o); }
  static constexpr auto kPattern = kUddu;
  static constexpr unsigned kActive = b(0) | b(2) | b(5) | b(6);
  static constexpr bool kHasW = false;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = c.a0;
    hi = c.A;
    // a first peak x > 0 ramps through a = 0 down to -Am: the velocity there,
    // v0 + (2 x^2 - a0^2) / 2J, stays within V (and accept()'s tolerance)
    {
      const double vtol = 2e-12 * (1.0 + std::max(c.V, -c.Vmin));
      const double x2 = c.J * (c.V + vtol - c.v0) + c.a0 * c.a0 / 2.0;
      hi = std::min(hi, x2 > 0.0 ? std::sqrt(x2) * (1.0 + 1e-12) : 0.0);
      if (!(lo <= hi)) return false;
    }
    // t5 = (x^2 - K2) / (J Am) must not be negative beyond accept()'s tolerance somewhere
    const double K2 = (c.a0 * c.a0 + 2 * c.Am * c.Am - c.at * c.at) / 2.0 + c.J * c.dv;
    const double x2max = sq_max(lo, hi);
    const double x2min = (lo <= 0.0 && hi >= 0.0) ? 0.0 : std::min(lo * lo, hi * hi);
    const double t5max = (x2max - K2) / (c.J * c.Am), t5mag = std::abs(x2min - K2) / (c.J * c.Am);
    const double sum = (std::abs(c.A - c.a0) + 2 * (c.A + c.Am) + std::abs(c.at)) / c.J;
    return !(t5max < -2e-10 * (1.0 + sum + t5mag) - 1e-14 * t5mag);
  }
  // t5 = (x^2 - K2) / (J Am) is negative beyond accept()'s tolerance (and the rounding of dur()'s
  // terms) for |x| < r: no profile there
  double gap(const Ctx& c) const {
    const double K2 = (c.a0 * c.a0 + 2 * c.Am * c.Am - c.at * c.at) / 2.0 + c.J * c.dv;
    if (!(K2 > 0.0)) return 0.0;
    const double JAm = c.J * c.Am;
    const double sum = (std::abs(c.A - c.a0) + 2 * (c.A + c.Am) + std::abs(c.at)) / c.J;
    const double terms = (std::abs(c.J * c.dv) + 2 * c.Am * c.Am + c.a0 * c.a0 + c.at * c.at) / JAm;
    const double slack = 2e-10 * (1.0 + sum + K2 / JAm) + 1e-13 * terms;
    const double r2 = K2 - JAm * slack;
    return r2 > 0.0 ? std::sqrt(r2) * (1.0 - 1e-12) : 0.0;
  }
  Lau w2(const Ctx&) const { return Lau{}; }
  template <class T>
  void dur(const Ctx& c, const T& x, const T&, const T&, T* t) const {
    const double Am = c.Am, J = c.J;
    t[0] = (x - c.a0) * (1.0 / J);
    t[2] = (x + Am) * (1.0 / J);
    t[5] = (x * x * (1.0 / J) - (c.a0 * c.a0 + 2 * Am * Am - c.at * c.at) / (2 * J) - c.dv) *
           (1.0 / Am);
    t[6] = cst<T>((c.at + Am) / J, x);
  }
};

// UDDU, both plateaus: a0 / A -- \ -Am -- / at   (x = first plateau duration)
struct S1Acc01 {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S1Acc01(c, o); }
  static constexpr auto kPattern = kUddu;
  static constexpr unsigned kActive = b(0) | b(1) | b(2) | b(5) | b(6);
  static constexpr bool kHasW = false;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = 0.0;
    hi = kMaxDuration;
    // the ramp from +A to -Am passes a = 0 at the velocity peak
    // v0 + (2 A^2 - a0^2) / 2J + A x, which stays within V (and accept()'s tolerance)
    const double vtol = 2e-12 * (1.0 + std::max(c.V, -c.Vmin));
    const double rest = c.V + vtol - c.v0 - (2 * c.A * c.A - c.a0 * c.a0) / (2 * c.J);
    const double xb = rest / c.A;
    const double mag = std::abs(c.V) + std::abs(c.v0) + (2 * c.A * c.A + c.a0 * c.a0) / (2 * c.J);
    hi = std::min(hi, xb + 1e-12 * (std::abs(xb) + mag / c.A));
    if (!(hi >= 0.0)) return false;
    // t5 = (A x + K) / Am grows with x: negative beyond accept()'s tolerance (and the polish's
    // reach) at the domain's end (widened by solve_family()'s margin) means no profile
    const double K =
        ((c.A * c.A - c.a0 * c.a0) + (c.A * c.A - c.Am * c.Am) + (c.at * c.at - c.Am * c.Am)) /
            (2 * c.J) -
        c.dv;
    const double xe = hi + 2e-10 * (1.0 + hi);
    const double t5e = (c.A * xe + K) / c.Am, t5o = std::abs(K) / c.Am;
    const double sum =
        xe + t5o + std::abs(t5e) + (2 * (c.A + c.Am) + std::abs(c.a0) + std::abs(c.at)) / c.J;
    const double rnd = 1e-13 * (c.A * xe + std::abs(K) + std::abs(c.dv)) / c.Am;
    return !(t5e < -2e-10 * (1.0 + sum) - rnd);
  }
  // the same bound below: t5 is negative beyond accept()'s tolerance for x < root_lo
  double root_lo(const Ctx& c) const {
    const double K =
        ((c.A * c.A - c.a0 * c.a0) + (c.A * c.A - c.Am * c.Am) + (c.at * c.at - c.Am * c.Am)) /
            (2 * c.J) -
        c.dv;
    const double x0 = std::max(0.0, -K / c.A);  // t5 = 0
    const double sum =
        x0 + std::abs(K) / c.Am + (2 * (c.A + c.Am) + std::abs(c.a0) + std::abs(c.at)) / c.J;
    const double rnd = 1e-13 * (c.A * x0 + std::abs(K) + std::abs(c.dv)) / c.Am;
    const double s = 2e-10 * (1.0 + sum) + rnd;
    return (-K - c.Am * s) / c.A;
  }
  Lau w2(const Ctx&) const { return Lau{}; }
  // The position residual is a quadratic in x whose leading coefficient A (A + Am) / 2Am is
  // known: its value (integrated as the polish integrates it) and slope at the interval's start
  // give the roots in closed form, without the expanded polynomial (the polish then works on the
  // exact residual as for every family)
  int quadratic_roots(const Ctx& c, double lo, double hi, double* roots) const {
    double t[7] = {0, 0, 0, 0, 0, 0, 0};
    dur(c, lo, 0.0, 0.0, t);
    // the residual integrated as end_position() does, and its slope: a longer first plateau
    // (by dx) carries its velocity and A dx through the rest, t5 grows by A dx / Am and carries
    // its velocity and -Am (A dx / Am) through t6
    double p = c.p0, v = c.v0, a = c.a0, v1 = 0.0, v5 = 0.0;
#pragma GCC unroll 7
    for (int i = 0; i < 7; ++i) {
      if (!(kActive & (1u << i))) continue;
      const double d = t[i];
      if (kPattern[i] == 0) {
        p = p + d * (v + d * (0.5 * a));
        v = v + d * a;
      } else {
        const double jj = kPattern[i] * c.J;
        p = p + d * (v + d * (0.5 * a + d * (jj / 6.0)));
        v = v + d * (a + d * (0.5 * jj));
        a = a + jj * d;
      }
      if (i == 1) v1 = v;
      if (i == 5) v5 = v;
    }
    const double r0 = p - c.pt;
    const double r1 = v1 + c.A * (t[2] + t[5] + t[6]) + c.A / c.Am * (v5 - c.Am * t[6]);
    const double r2 = c.A * (c.A + c.Am) / (2.0 * c.Am);
    // (a root within the rounding of the residual at the start counts: tangent or on it)
    double disc = r1 * r1 - 4.0 * r2 * r0;
    if (disc < 0.0 && disc > -1e-14 * (r1 * r1 + std::abs(4.0 * r2 * r0))) disc = 0.0;
    if (disc < 0.0) return 0;
    const double sq = std::sqrt(disc);
    const double q = -0.5 * (r1 + (r1 >= 0 ? sq : -sq));
    double u1 = q / r2, u2 = q != 0.0 ? r0 / q : u1;  // offsets from lo
    if (u1 > u2) std::swap(u1, u2);
    int n = 0;
    const double w = hi - lo;
    if (u1 >= 0.0 && u1 <= w) roots[n++] = lo + u1;
    if (u2 >= 0.0 && u2 <= w && u2 != u1) roots[n++] = lo + u2;
    return n;
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T&, const T&, T* t) const {
    const double A = c.A, Am = c.Am, J = c.J;
    t[0] = cst<T>((A - c.a0) / J, x);
    t[1] = x;
    t[2] = cst<T>((A + Am) / J, x);
    t[5] =
        (A * x + ((A * A - c.a0 * c.a0) + (A * A - Am * Am) + (c.at * c.at - Am * Am)) / (2 * J) -
         c.dv) *
        (1.0 / Am);
    t[6] = cst<T>((c.at + Am) / J, x);
  }
};

// UDDU with cruise at +V (closed form): each half is a velocity change with a vertex or plateau.
void s1_vel(const Ctx& c, Sink& sink) {
  if (sink.done() || !(c.V > 0.0)) return;
  const double A = c.A, Am = c.Am, J = c.J;
  double t[7] = {0, 0, 0, 0, 0, 0, 0};
  // first half (v0, a0) -> (V, 0): / peak \ .
  double q1 = J * (c.V - c.v0) + c.a0 * c.a0 / 2.0;
  if (q1 < 0.0 && q1 > -1e-12 * (J * std::abs(c.V) + c.a0 * c.a0)) q1 = 0.0;  // start at V
  if (q1 < 0.0) return;
  double a1 = std::sqrt(q1);
  if (a1 < c.a0 - 1e-12 * (1.0 + std::abs(c.a0))) return;
  a1 = std::max(a1, c.a0);
  if (a1 > A) {
    t[0] = (A - c.a0) / J;
    t[1] = (c.V - c.v0 - (A * A - c.a0 * c.a0) / (2 * J) - A * A / (2 * J)) / A;
    t[2] = A / J;
  } else {
    t[0] = (a1 - c.a0) / J;
    t[2] = a1 / J;
  }
  // second half (V, 0) -> (vt, at): \ valley / .
  double q2 = J * (c.V - c.vt) + c.at * c.at / 2.0;
  if (q2 < 0.0 && q2 > -1e-12 * (J * std::abs(c.V) + c.at * c.at)) q2 = 0.0;  // target at V
  if (q2 < 0.0) return;
  double a2 = -std::sqrt(q2);
  if (a2 > c.at + 1e-12 * (1.0 + std::abs(c.at))) return;
  a2 = std::min(a2, c.at);
  if (a2 < -Am) {
    t[4] = Am / J;
    t[5] = (c.V - c.vt - Am * Am / (2 * J) + (c.at * c.at - Am * Am) / (2 * J)) / Am;
    t[6] = (c.at + Am) / J;
  } else {
    t[4] = -a2 / J;
    t[6] = (c.at - a2) / J;
  }
  for (double& e : t) e = std::max(0.0, e);
  {
    // a cruise clearly negative (the usual case) is rejected from the halves' displacements
    // written out, before the exact integration below (their rounding is far below the margin)
    auto half = [&](double v, double a, double r1, double plat, double r2, double j) {
      double p = r1 * (v + r1 * (0.5 * a + r1 * (j / 6.0)));
      v += r1 * (a + r1 * (0.5 * j));
      a += j * r1;
      p += plat * (v + plat * (0.5 * a));
      v += plat * a;
      return p + r2 * (v + r2 * (0.5 * a - r2 * (j / 6.0)));
    };
    const double d1 = half(c.v0, c.a0, t[0], t[1], t[2], J),
                 d2 = half(c.V, 0.0, t[4], t[5], t[6], -J);
    double sum = 0.0;
    for (int i = 0; i < 7; ++i) sum += t[i];
    const double rnd = 1e-12 * (std::abs(c.p0) + std::abs(c.pt) + std::abs(d1) + std::abs(d2));
    if ((c.pt - c.p0 - d1 - d2) / c.V < -2e-10 * (1.0 + sum) - rnd / c.V) return;
  }
  Phases pr(c.p0, c.v0, c.a0);
#pragma GCC unroll 7
  for (int i = 0; i < 7; ++i) pr.push(t[i], kUddu[i] * J);
  t[3] = (c.pt - pr.end().p) / c.V;
  // a negative cruise (the usual case) fails accept()'s first check: the same test here
  double sum = 0.0;
  for (int i = 0; i < 7; ++i) sum += std::abs(t[i]);
  if (!(t[3] >= -1e-10 * (1.0 + sum))) return;
  accept<kUddu>(c, t, sink, false);
}

// --- step 2 families (duration c.T fixed) ---------------------------------------------------
// cruise at a free velocity vp (a = 0 plateau, phase 4); first half / h1 \ , second half
// \ h2 / (UDDU) or / h2 \ (UDUD); each h either a vertex or a plateau at the limit.
template <bool kF1, bool kF2, bool kUdud2>
struct S2Cruise {
  static void poly(const Ctx& c, FamilyPoly& o) {
    if constexpr (kF1 && kF2 && !kUdud2) poly_S2Cruise_110(c, o);
    if constexpr (kF1 && kF2 && kUdud2) poly_S2Cruise_111(c, o);
    if constexpr (kF1 && !kF2 && !kUdud2) poly_S2Cruise_100(c, o);
    if constexpr (kF1 && !kF2 && kUdud2) poly_S2Cruise_101(c, o);
    if constexpr (!kF1 && kF2 && !kUdud2) poly_S2Cruise_010(c, o);
    if constexpr (!kF1 && kF2 && kUdud2) poly_S2Cruise_011(c, o);
    if constexpr (!kF1 && !kF2 && !kUdud2) poly_S2Cruise_000(c, o);
    if constexpr (!kF1 && !kF2 && kUdud2) poly_S2Cruise_001(c, o);
  }
  static constexpr auto kPattern = kUdud2 ? kUdud : kUddu;
  static constexpr unsigned kActive =
      b(0) | b(2) | b(3) | b(4) | b(6) | (kF1 ? b(1) : 0u) | (kF2 ? b(5) : 0u);
  static constexpr bool kHasW = !kF1 && !kF2;
  static constexpr bool kHasInv = false;
  // second-half limit level (magnitude)
  static double l2(const Ctx& c) { return kUdud2 ? c.A : c.Am; }
  // vp as a function of the h1 vertex a1: vp = v0 + (2 a1^2 - a0^2) / 2J
  // vp as a function of the h2 vertex a2: UDDU vp = vt + (2 a2^2 - at^2) / 2J,
  //                                       UDUD vp = vt - (2 a2^2 - at^2) / 2J
  bool domain(const Ctx& c, double& lo, double& hi) const {
    if constexpr (!kF1) {
      lo = std::max(c.a0, 0.0);
      hi = c.A;
      if constexpr (!kF2 && !kUdud2) {
        // UDDU second half: valley -w >= -Am (accept()'s acceleration check), w^2 = x^2 + C
        const double C = c.J * (c.v0 - c.vt) - c.a0 * c.a0 / 2.0 + c.at * c.at / 2.0;
        const double am = c.Am + 2e-12 * (1.0 + std::max(c.A, c.Am));
        const double rnd = 1e-12 * (std::abs(c.J * (c.v0 - c.vt)) + c.a0 * c.a0 + c.at * c.at);
        const double x2w = am * am * (1.0 + 1e-12) - C + rnd;
        if (x2w < 0.0) return false;
        hi = std::min(hi, std::sqrt(x2w) * (1.0 + 1e-12));
      }
    } else if constexpr (!kF2) {
      if (kUdud2) {
        lo = std::max(0.0, c.at);
        hi = c.A;
      } else {
        lo = -c.Am;
        hi = std::min(0.0, c.at);
      }
    } else {
      lo = c.Vmin;
      hi = c.V;
    }
    return true;
  }
  Lau w2(const Ctx& c) const {
    // a2^2 from vp(a1): UDDU a2^2 = J (vp - vt) + at^2/2 ; UDUD a2^2 = J (vt - vp) + at^2/2
    const double s = kUdud2 ? -1.0 : 1.0;
    return Lau::monomial(2, s) +
           Lau::constant(s * (c.J * (c.v0 - c.vt) - c.a0 * c.a0 / 2.0) + c.at * c.at / 2.0);
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    const double A = c.A, J = c.J, L2 = l2(c);
    const double s2 = kUdud2 ? -1.0 : 1.0;  // second half jerk sign of its first ramp is -s2
    T vp = x;
    T a1 = x, a2 = x;  // vertex values (a2 signed)
    if constexpr (!kF1) {
      vp = c.v0 + (2.0 * (x * x) - c.a0 * c.a0) * (1.0 / (2 * J));
      a1 = x;
      if constexpr (!kF2) a2 = kUdud2 ? w : -1.0 * w;
    } else if constexpr (!kF2) {
      a2 = x;
      vp = c.vt + s2 * ((2.0 * (x * x) - c.at * c.at) * (1.0 / (2 * J)));
    }
    // first half
    if constexpr (kF1) {
      t[0] = cst<T>((A - c.a0) / J, x);
      t[1] = (vp - (c.v0 + (2 * A * A - c.a0 * c.a0) / (2 * J))) * (1.0 / A);
      t[2] = cst<T>(A / J, x);
    } else {
      t[0] = (a1 - c.a0) * (1.0 / J);
      t[2] = a1 * (1.0 / J);
    }
    // second half
    if constexpr (kF2) {
      t[4] = cst<T>(L2 / J, x);
      // UDDU: vt = vp - L2^2/2J - L2 t6 + (at^2 - L2^2)/2J ; UDUD mirrored
      t[5] = (s2 * (vp - c.vt) - (2 * L2 * L2 - c.at * c.at) / (2 * J)) * (1.0 / L2);
      t[6] = cst<T>((L2 + s2 * c.at) / J, x);
    } else {
      t[4] = s2 * (-1.0) * a2 * (1.0 / J);
      t[6] = s2 * (c.at - a2) * (1.0 / J);
    }
    T sum = t[0] + t[2] + t[4] + t[6];
    if constexpr (kF1) sum = sum + t[1];
    if constexpr (kF2) sum = sum + t[5];
    t[3] = c.T - sum;
  }
};

// one plateau at a free level x in [-Am, A], the other ramp pair meets at x + sigma w
struct S2FreePlateau {
  static constexpr auto kPattern = kUddu;
  static constexpr bool kHasW = true;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = -c.Am;
    hi = c.A;
    return true;
  }
};

// a0 / x -- \ a2 / at : plateau at free level x, second peak a2 = x + sigma w
struct S2PlateauFirst : S2FreePlateau {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2PlateauFirst(c, o); }
  static constexpr unsigned kActive = b(0) | b(1) | b(2) | b(6);
  Lau w2(const Ctx& c) const {
    return Lau::monomial(1, c.J * c.T - (c.at - c.a0)) +
           Lau::constant((c.at * c.at - c.a0 * c.a0) / 2.0 - c.J * c.dv);
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    const double J = c.J;
    const T a2 = x + w;
    t[0] = (x - c.a0) * (1.0 / J);
    t[2] = (x - a2) * (1.0 / J);
    t[6] = (c.at - a2) * (1.0 / J);
    t[1] = c.T - (t[0] + t[2] + t[6]);
  }
};

// a0 / a1 \ x -- / at : plateau at free level x, first peak a1 = x + sigma w
struct S2PlateauSecond : S2FreePlateau {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2PlateauSecond(c, o); }
  static constexpr unsigned kActive = b(0) | b(2) | b(5) | b(6);
  Lau w2(const Ctx& c) const {
    return Lau::monomial(1, (c.at - c.a0) - c.J * c.T) +
           Lau::constant(-(c.at * c.at - c.a0 * c.a0) / 2.0 + c.J * c.dv);
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    const double J = c.J;
    const T a1 = x + w;
    t[0] = (a1 - c.a0) * (1.0 / J);
    t[2] = (a1 - x) * (1.0 / J);
    t[6] = (c.at - x) * (1.0 / J);
    t[5] = c.T - (t[0] + t[2] + t[6]);
  }
};

// two plateaus, one at its limit, the other at a free level: y = the level's distance from the
// other plateau (A + Am at most)
struct S2TwoPlateaus {
  static constexpr auto kPattern = kUddu;
  static constexpr unsigned kActive = b(0) | b(1) | b(2) | b(5) | b(6);
  static constexpr bool kHasW = false;
  static constexpr bool kHasInv = true;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = 1e-9 * (c.A + c.Am);
    hi = c.A + c.Am;
    return true;
  }
  Lau w2(const Ctx&) const { return Lau{}; }
};

// a0 / a1 -- \ -Am -- / at : first plateau at a free level a1 = y - Am, second at the limit
struct S2PlateauFreeLimit : S2TwoPlateaus {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2PlateauFreeLimit(c, o); }
  template <class T>
  void dur(const Ctx& c, const T& y, const T&, const T& yi, T* t) const {
    const double J = c.J, Am = c.Am;
    const T a1 = y - Am;
    t[0] = (a1 - c.a0) * (1.0 / J);
    t[2] = y * (1.0 / J);
    t[6] = cst<T>((c.at + Am) / J, y);
    const T rest = c.T - (t[0] + t[2] + t[6]);  // = t2 + t6
    // dv = (a1^2 - a0^2)/2J + a1 t2 + (a1^2 - Am^2)/2J - Am t6 + (at^2 - Am^2)/2J, t6 = rest - t2
    const T stuff =
        (2.0 * (a1 * a1) - c.a0 * c.a0 - 2 * Am * Am + c.at * c.at) * (1.0 / (2 * J)) - Am * rest;
    t[1] = (c.dv - stuff) * yi;
    t[5] = rest - t[1];
  }
};

// a0 / A -- \ a2 -- / at : first plateau at the limit, second at a free level a2 = A - y
struct S2PlateauLimitFree : S2TwoPlateaus {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2PlateauLimitFree(c, o); }
  template <class T>
  void dur(const Ctx& c, const T& y, const T&, const T& yi, T* t) const {
    const double J = c.J, A = c.A;
    const T a2 = A - y;
    t[0] = cst<T>((A - c.a0) / J, y);
    t[2] = y * (1.0 / J);
    t[6] = (c.at - a2) * (1.0 / J);
    const T rest = c.T - (t[0] + t[2] + t[6]);  // = t2 + t6
    // dv = (A^2 - a0^2)/2J + A t2 + (A^2 - a2^2)/2J + a2 t6 + (at^2 - a2^2)/2J, t2 = rest - t6
    const T stuff =
        (2 * A * A - c.a0 * c.a0 + c.at * c.at - 2.0 * (a2 * a2)) * (1.0 / (2 * J)) + A * rest;
    t[5] = (stuff - c.dv) * yi;
    t[1] = rest - t[5];
  }
};

// four ramps, UDUD: a0 / a1 \ a2 / a3 \ at. The duration fixes a3 = a2 - a1 + k, and the
// velocity equation is then linear in a2; parameter y = k - a1.
struct S2FourRamps {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2FourRamps(c, o); }
  static constexpr auto kPattern = kUdud;
  static constexpr unsigned kActive = b(0) | b(2) | b(4) | b(6);
  static constexpr bool kHasW = false;
  static constexpr bool kHasInv = true;
  static double k(const Ctx& c) { return (c.J * c.T + c.a0 + c.at) / 2.0; }
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = k(c) - c.A;
    hi = k(c) - c.a0;
    return true;
  }
  Lau w2(const Ctx&) const { return Lau{}; }
  template <class T>
  void dur(const Ctx& c, const T& y, const T&, const T& yi, T* t) const {
    const double J = c.J, kk = k(c);
    const T a1 = kk - y;
    // 2 a1^2 + 4 a2 y + 2 y^2 = 2 J dv + a0^2 + at^2
    const T a2 =
        (2 * J * c.dv + c.a0 * c.a0 + c.at * c.at - 2.0 * (a1 * a1) - 2.0 * (y * y)) * (0.25 * yi);
    const T a3 = a2 + y;  // a2 - a1 + k
    t[0] = (a1 - c.a0) * (1.0 / J);
    t[2] = (a1 - a2) * (1.0 / J);
    t[4] = (a3 - a2) * (1.0 / J);
    t[6] = (a3 - c.at) * (1.0 / J);
  }
};

// UDUD with the first plateau at +A: a0 / A -- \ x / a3 \ at ; (a3 - A)^2 = (x - A)^2 - K/2
struct S2UdudAcc0 {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2UdudAcc0(c, o); }
  static constexpr auto kPattern = kUdud;
  static constexpr unsigned kActive = b(0) | b(1) | b(2) | b(4) | b(6);
  static constexpr bool kHasW = true;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = -c.Am;
    hi = c.A;
    return true;
  }
  static double K(const Ctx& c) {
    const double A = c.A;
    return A * A - c.a0 * c.a0 + 2 * c.J * A * c.T - 2 * A * (2 * A - c.a0 - c.at) + A * A -
           c.at * c.at - 2 * c.J * c.dv;
  }
  Lau w2(const Ctx& c) const {
    return Lau::monomial(2) + Lau::monomial(1, -2 * c.A) + Lau::constant(c.A * c.A - K(c) / 2);
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    const double J = c.J, A = c.A;
    const T a3 = A + w;
    t[0] = cst<T>((A - c.a0) / J, x);
    t[2] = (A - x) * (1.0 / J);
    t[4] = (a3 - x) * (1.0 / J);
    t[6] = (a3 - c.at) * (1.0 / J);
    t[1] = c.T - (t[0] + t[2] + t[4] + t[6]);
  }
};

// UDUD with the second plateau at +A: a0 / x \ a2 / A -- \ at ; (a2 - A)^2 = (x - A)^2 + K/2
struct S2UdudAcc1 {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2UdudAcc1(c, o); }
  static constexpr auto kPattern = kUdud;
  static constexpr unsigned kActive = b(0) | b(2) | b(4) | b(5) | b(6);
  static constexpr bool kHasW = true;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = c.a0;
    hi = c.A;
    return true;
  }
  static double K(const Ctx& c) {
    const double A = c.A;
    return 2 * A * A - c.a0 * c.a0 - c.at * c.at + 2 * c.J * A * c.T -
           2 * A * (2 * A - c.a0 - c.at) - 2 * c.J * c.dv;
  }
  Lau w2(const Ctx& c) const {
    return Lau::monomial(2) + Lau::monomial(1, -2 * c.A) + Lau::constant(c.A * c.A + K(c) / 2);
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    const double J = c.J, A = c.A;
    const T a2 = A + w;
    t[0] = (x - c.a0) * (1.0 / J);
    t[2] = (x - a2) * (1.0 / J);
    t[4] = (A - a2) * (1.0 / J);
    t[6] = cst<T>((A - c.at) / J, x);
    t[5] = c.T - (t[0] + t[2] + t[4] + t[6]);
  }
};

// UDUD with both plateaus at +A: a0 / A -- \ a2 / A -- \ at ; x = first plateau duration,
// (a2 - A)^2 = K2 + A^2 fixed by velocity and duration
struct S2UdudAcc01 {
  static void poly(const Ctx& c, FamilyPoly& o) { poly_S2UdudAcc01(c, o); }
  static constexpr auto kPattern = kUdud;
  static constexpr unsigned kActive = b(0) | b(1) | b(2) | b(4) | b(5) | b(6);
  static constexpr bool kHasW = true;
  static constexpr bool kHasInv = false;
  bool domain(const Ctx& c, double& lo, double& hi) const {
    lo = 0.0;
    hi = c.T;
    return true;
  }
  Lau w2(const Ctx& c) const {
    const double A = c.A;
    const double K2 = (A * A - c.a0 * c.a0) / 2 + c.J * A * c.T - A * (4 * A - c.a0 - c.at) +
                      A * A + (A * A - c.at * c.at) / 2 - c.J * c.dv;
    return Lau::constant(K2 + A * A);
  }
  template <class T>
  void dur(const Ctx& c, const T& x, const T& w, const T&, T* t) const {
    const double J = c.J, A = c.A;
    const T a2 = A + w;
    t[0] = cst<T>((A - c.a0) / J, x);
    t[2] = (A - a2) * (1.0 / J);
    t[4] = t[2];
    t[6] = cst<T>((A - c.at) / J, x);
    t[1] = x;
    t[5] = c.T - (t[0] + t[1] + t[2] + t[4] + t[6]);
  }
};

// --- step 2, every cruise family of both orientations at once --------------------------------
// A cruise profile is two velocity changes with the cruise between: (v0, a0) -> (vp, 0) and
// (vp, 0) -> (vt, at), each one ramp pair (a vertex, or a plateau at the limit). For a given
// cruise velocity vp exactly one direction fits each half, so the eight cruise families in both
// orientations are one function of vp: the position error
//   f(vp) = d1(vp) + vp t3(vp) + d2(vp) - (pt - p0),  t3 = T - t1(vp) - t2(vp).
// Its derivative is f' = t3 + (r1 + r2) / 2 (r1: half 1's ramp into the cruise, r2: half 2's
// ramp out of it; the rest of each half does not move with vp), so f is non-decreasing where
// t3 >= 0, and between the breakpoints below (direction or plateau switches of a half, and
// where t1 + t2 is largest) t3 is monotone. Every piece with t3 >= 0 therefore holds at most one
// root, bracketed by the sign of f at its ends.
struct CruiseHalf {
  double r1 = 0, plat = 0, r2 = 0;  // ramp, plateau, ramp durations
  double j1 = 0;                    // jerk of the first ramp (the second has -j1)
  double level = 0;                 // magnitude of the vertex or plateau acceleration
  double dur() const { return r1 + plat + r2; }
};

// what a half's shape needs beyond the velocity change, fixed for a cruise search: the terms of
// the start and end accelerations and the plateau lengths' constant parts (the same expressions
// as written out per evaluation before, so the same bits)
struct HalfConst {
  double as, ae, s2, mm, up_r1, up_r2, up_k, dn_r1, dn_r2, dn_k;
  HalfConst(double as_, double ae_, double J, double Ahi, double Alo) : as(as_), ae(ae_) {
    s2 = 0.5 * (as * as + ae * ae);
    const double m = std::max(as, ae);
    mm = m * m;
    up_r1 = (Ahi - as) / J;
    up_r2 = (Ahi - ae) / J;
    up_k = (2.0 * Ahi * Ahi - as * as - ae * ae) / (2.0 * J);
    dn_r1 = (as + Alo) / J;
    dn_r2 = (ae + Alo) / J;
    dn_k = (as * as + ae * ae - 2.0 * Alo * Alo) / (2.0 * J);
  }
};

// the velocity change (vs, as) -> (ve, ae) by dv = ve - vs, one of as and ae zero
[[gnu::always_inline]] inline CruiseHalf cruise_half(const HalfConst& k, double dv, double J,
                                                     double Ahi, double Alo) {
  CruiseHalf h;
  const double q = J * dv + k.s2;  // vertex^2 going up
  if (q >= k.mm) {
    h.j1 = J;
    const double al = std::sqrt(q);
    if (al > Ahi) {
      h.level = Ahi;
      h.r1 = k.up_r1;
      h.r2 = k.up_r2;
      h.plat = (dv - k.up_k) / Ahi;
    } else {
      h.level = al;
      h.r1 = (al - k.as) / J;
      h.r2 = (al - k.ae) / J;
    }
  } else {
    h.j1 = -J;
    const double be = std::sqrt(std::max(0.0, 2.0 * k.s2 - q));
    if (be > Alo) {
      h.level = Alo;
      h.r1 = k.dn_r1;
      h.r2 = k.dn_r2;
      h.plat = (k.dn_k - dv) / Alo;
    } else {
      h.level = be;
      h.r1 = (k.as + be) / J;
      h.r2 = (k.ae + be) / J;
    }
  }
  return h;
}

// displacement over a half starting at velocity v, acceleration a
[[gnu::always_inline]] inline double half_distance(const CruiseHalf& h, double v, double a) {
  // ramp, plateau, ramp as integrate_phase() does them, written out (jerk / 6 once: -(j / 6) ==
  // -j / 6 exactly; the plateau's zero-jerk terms add exact zeros there: the same bits)
  const double j6 = h.j1 / 6.0, jh = 0.5 * h.j1;
  double t = h.r1;
  double p = t * (v + t * (0.5 * a + t * j6));
  v += t * (a + t * jh);
  a += h.j1 * t;
  t = h.plat;
  p += t * (v + t * (0.5 * a));
  v += t * a;
  t = h.r2;
  p += t * (v + t * (0.5 * a + t * -j6));
  return p;
}

struct CruiseEval {
  CruiseHalf h1, h2;
  double t3 = 0, f = 0;
};

struct CruiseProblem {
  double p0, v0, a0, pt, vt, at, J, Ahi, Alo, T;
  HalfConst k1{a0, 0.0, J, Ahi, Alo}, k2{0.0, at, J, Ahi, Alo};
  CruiseEval at_vp(double vp, bool with_f = true) const {
    CruiseEval e;
    e.h1 = cruise_half(k1, vp - v0, J, Ahi, Alo);
    e.h2 = cruise_half(k2, vt - vp, J, Ahi, Alo);
    e.t3 = T - e.h1.dur() - e.h2.dur();
    if (with_f) add_f(e, vp);
    return e;
  }
  void add_f(CruiseEval& e, double vp) const {
    e.f = half_distance(e.h1, v0, a0) + vp * e.t3 + half_distance(e.h2, vp, 0.0) + p0 - pt;
  }
  // d t3 / d vp
  static double t3_slope(const CruiseEval& e) {
    const double s1 = e.h1.j1 > 0 ? 1.0 / e.h1.level : -1.0 / e.h1.level;
    const double s2 = e.h2.j1 > 0 ? -1.0 / e.h2.level : 1.0 / e.h2.level;
    return -(s1 + s2);
  }
};

// the root of a monotone g on [a, b] with g(a), g(b) of opposite signs (safeguarded Newton)
template <class G>
double monotone_root(const G& g, double a, double b, double ga, double gb) {
  double x = a - ga * (b - a) / (gb - ga);
  if (!(x > std::min(a, b) && x < std::max(a, b))) x = 0.5 * (a + b);
  const double scale = std::max({1.0, std::abs(a), std::abs(b)});
  for (int it = 0; it < 80; ++it) {
    double gx, dx;
    g(x, gx, dx);
    if (gx == 0.0) return x;
    if ((gx < 0.0) == (ga < 0.0)) {
      a = x;
      ga = gx;
    } else {
      b = x;
    }
    const bool newton = dx != 0.0 && std::isfinite(dx);
    double xn = newton ? x - gx / dx : 0.5 * (a + b);
    const bool inside = xn > std::min(a, b) && xn < std::max(a, b);
    // converged: a Newton step at rounding level ends here even when it points just outside the
    // bracket (x is then one of its ends; bisecting would throw the root away and crawl back);
    // x, where g was evaluated last (the caller reuses that evaluation)
    if (newton && std::abs(xn - x) <= 1e-16 * scale) return x;
    if (!inside) xn = 0.5 * (a + b);
    if (std::abs(xn - x) <= 1e-16 * scale || std::abs(b - a) <= 4e-16 * scale) return xn;
    x = xn;
  }
  return x;
}

// The root of f when [lo, hi] is one run (f non-decreasing), HUGE_VAL when there is none (f of
// one sign). Started from the mean velocity the duration asks for, (pt - p0) / T, which lies in
// the root's piece on most problems (on the high-limits set for 98 % of the roots where both
// halves hold plateaus, three quarters of them), then bracketed by the end on the root's side (f at
// the other end has the start's sign, by the monotony). Newton steps, exact where both halves hold
// plateaus: f is a quadratic of vp there (f'' = dt3/dvp, constant on the piece), so one step lands
// on the root. Ends, like monotone_root(), where it evaluated last (`last`, reused by try_vp()).
double one_run_root(const CruiseProblem& P, double lo, double hi, CruiseEval& e_lo,
                    CruiseEval& e_hi, CruiseEval& last, double& last_vp) {
  double x = std::clamp((P.pt - P.p0) / P.T, lo, hi);
  double a = lo, b = hi;
  const double scale = std::max({1.0, std::abs(lo), std::abs(hi)});
  for (int it = 0; it < 80; ++it) {
    last = P.at_vp(x);
    last_vp = x;
    const double g = last.f;
    if (g == 0.0) return x;
    if (it == 0) {
      // the end on the root's side brackets it (or shows there is none)
      if (g < 0.0) {
        P.add_f(e_hi, hi);
        if (e_hi.f < 0.0) return HUGE_VAL;
        if (e_hi.f == 0.0) {
          last = e_hi;
          last_vp = hi;
          return hi;
        }
      } else {
        P.add_f(e_lo, lo);
        if (e_lo.f > 0.0) return HUGE_VAL;
        if (e_lo.f == 0.0) {
          last = e_lo;
          last_vp = lo;
          return lo;
        }
      }
    }
    if (g < 0.0) {
      a = x;
    } else {
      b = x;
    }
    const double d = last.t3 + 0.5 * (last.h1.r2 + last.h2.r1);
    const bool newton = d > 0.0 && std::isfinite(d);
    double xn = 0.5 * (a + b);
    if (newton) {
      xn = x - g / d;
      if (last.h1.plat > 0.0 && last.h2.plat > 0.0) {
        // g + d u + (s / 2) u^2 = 0, the root nearest u = 0 (the one Newton's step approximates)
        const double sl = CruiseProblem::t3_slope(last);
        const double disc = d * d - 2.0 * sl * g;
        if (disc >= 0.0) xn = x - 2.0 * g / (d + std::sqrt(disc));
      }
    }
    const bool inside = xn > a && xn < b;
    if (newton && std::abs(xn - x) <= 1e-16 * scale) return x;
    if (!inside) xn = 0.5 * (a + b);
    if (std::abs(xn - x) <= 1e-16 * scale || std::abs(b - a) <= 4e-16 * scale) return xn;
    x = xn;
  }
  return x;
}

bool cruise_any(const DofInput& in, const KinState& s, double T, Sink& sink) {
  const CruiseProblem P{s.p, s.v, s.a, in.pt, in.vt, in.at, in.jmax, in.amax, -in.amin, T};
  const double J = P.J, lo = in.vmin, hi = in.vmax;
  if (!(T > 0.0)) return false;
  // t3 is monotone between the breakpoints: each half's direction switch (where its duration is
  // smallest; a plateau threshold keeps it smooth and on the same side) and, between the two
  // switches, where t1 + t2 is largest (t1' = -t2', i.e. equal vertex magnitudes)
  double bp[5];
  int nb = 0;
  bp[nb++] = lo;
  const double vz1 = P.v0 + P.a0 * std::abs(P.a0) / (2.0 * J);
  const double vz2 = P.vt - P.at * std::abs(P.at) / (2.0 * J);
  const double vm =
      0.5 * (P.v0 + P.vt) + (vz1 < vz2 ? 1.0 : -1.0) * (P.at * P.at - P.a0 * P.a0) / (4.0 * J);
  const double u1 = std::min(vz1, vz2), u2 = std::max(vz1, vz2);
  const bool vm_bp = vm > u1 && vm < u2 && vm > lo && vm < hi;
  if (u1 > lo && u1 < hi) bp[nb++] = u1;
  if (vm_bp) bp[nb++] = vm;
  if (u2 > lo && u2 < hi && u2 > u1) bp[nb++] = u2;
  bp[nb++] = hi;
  // the ends (their f only where a bracket needs it)
  CruiseEval e_lo = P.at_vp(lo, false), e_hi = P.at_vp(hi, false);
  // the root search ends where it evaluated f last: try_vp() reuses that evaluation
  CruiseEval last;
  double last_vp = HUGE_VAL;
  auto f_of = [&](double vp, double& f, double& d) {
    last = P.at_vp(vp);
    last_vp = vp;
    f = last.f;
    d = last.t3 + 0.5 * (last.h1.r2 + last.h2.r1);
  };
  auto t3_of = [&](double vp, double& g, double& d) {
    const CruiseEval e = P.at_vp(vp, false);
    g = e.t3;
    d = CruiseProblem::t3_slope(e);
  };
  auto try_vp = [&](double vp) {
    if (vp == HUGE_VAL) return false;
    const CruiseEval e = vp == last_vp ? last : P.at_vp(vp);
    // a true root only: accept()'s absolute position tolerance is loose for micro-scale motions
    const double scale =
        std::abs(P.p0) + std::abs(P.pt) + (std::abs(P.v0) + std::abs(P.vt) + std::abs(vp)) * T;
    if (!(std::abs(e.f) <= 1e-12 * scale)) return false;
    const bool up = e.h1.j1 > 0;
    const bool udud = (e.h2.j1 > 0) == up;
    Ctx c = make_ctx(in, s, up);
    c.T = T;
    double t[7] = {e.h1.r1, e.h1.plat, e.h1.r2, e.t3, e.h2.r1, e.h2.plat, e.h2.r2};
    return udud ? accept<kUdud>(c, t, sink, true) : accept<kUddu>(c, t, sink, true);
  };
  // f is non-decreasing on each run of vp with t3 >= 0 (at most two: t3 is convex between the
  // direction switches, monotone outside): one bracket per run
  auto try_run = [&](double a, double b) {
    if (!(b >= a)) return false;
    const double fa = a == lo ? e_lo.f : P.at_vp(a).f, fb = b == hi ? e_hi.f : P.at_vp(b).f;
    if (fa > 0.0 || fb < 0.0) return false;
    const double vp = fa == 0.0 ? a : fb == 0.0 ? b : monotone_root(f_of, a, b, fa, fb);
    return try_vp(vp);
  };
  // t3 rises towards each half's direction switch and is convex between them, so its minima
  // lie at lo, hi and vm: t3 >= 0 there makes [lo, hi] one run (the switches need no evaluation)
  if (e_lo.t3 >= 0.0 && e_hi.t3 >= 0.0 && (!vm_bp || P.at_vp(vm, false).t3 >= 0.0))
    return try_vp(one_run_root(P, lo, hi, e_lo, e_hi, last, last_vp));
  P.add_f(e_lo, lo);
  P.add_f(e_hi, hi);
  double t3[5];
  t3[0] = e_lo.t3;
  t3[nb - 1] = e_hi.t3;
  for (int i = 1; i + 1 < nb; ++i) t3[i] = P.at_vp(bp[i], false).t3;
  bool in_run = t3[0] >= 0.0;
  double run_lo = bp[0];
  for (int i = 0; i + 1 < nb; ++i) {
    const double a = bp[i], b = bp[i + 1];
    if (!(b > a)) continue;
    const bool ok_b = t3[i + 1] >= 0.0;
    if (in_run && !ok_b) {  // the run ends inside this piece
      if (try_run(run_lo, monotone_root(t3_of, a, b, t3[i], t3[i + 1]))) return true;
      in_run = false;
    } else if (!in_run && ok_b) {  // a run starts inside this piece
      run_lo = t3[i] < 0.0 ? monotone_root(t3_of, a, b, t3[i], t3[i + 1]) : a;
      in_run = true;
    }
  }
  if (in_run && try_run(run_lo, bp[nb - 1])) return true;
  return false;
}

void run_step1(const Ctx& c, Sink& s) {
  s1_vel(c, s);
  solve_family(c, S1None{}, s, false);
  solve_family(c, S1Acc0{}, s, false);
  solve_family(c, S1Acc1{}, s, false);
  solve_family(c, S1Acc01{}, s, false);
}

// the same families for a target at rest, which has a single extremal profile: up to the first
// family that finds it (all of that family's roots are kept: a near-double root gives two
// copies, the shorter is taken as before), the cheap and most frequent families first (counted
// on the benchmark's at-rest set: both plateaus 39 %, cruise 19 %, no plateau 22 %, +A plateau
// 14 %, -Am plateau 7 %)
void run_step1_rest(const Ctx& c, Sink& s) {
  if (s.n > 0) return;
  solve_family(c, S1Acc01{}, s, false);
  if (s.n > 0) return;
  s1_vel(c, s);
  if (s.n > 0) return;
  solve_family(c, S1None{}, s, false);
  if (s.n > 0) return;
  solve_family(c, S1Acc0{}, s, false);
  if (s.n > 0) return;
  solve_family(c, S1Acc1{}, s, false);
}

// both directions family by family, the families that succeed most often first (counted on
// the benchmark's 7-DoF problems); the first valid profile is taken
void run_step2(const Ctx& up, const Ctx& down, Sink& s) {
  auto both = [&](const auto& f) {
    solve_family(up, f, s, true);
    solve_family(down, f, s, true);
  };
  both(S2Cruise<false, false, false>{});
  both(S2Cruise<true, true, false>{});
  both(S2Cruise<true, true, true>{});
  both(S2Cruise<false, false, true>{});
  both(S2Cruise<false, true, false>{});
  both(S2Cruise<true, false, false>{});
  both(S2Cruise<true, false, true>{});
  both(S2Cruise<false, true, true>{});
  both(S2PlateauFirst{});
  both(S2PlateauSecond{});
  both(S2PlateauFreeLimit{});
  both(S2PlateauLimitFree{});
  both(S2FourRamps{});
  both(S2UdudAcc1{});
  both(S2UdudAcc0{});
  both(S2UdudAcc01{});
}

// The brake prefix is the time-optimal return into the limits, taken lexicographically:
//  1. the acceleration: a single ramp at full jerk to the violated acceleration limit (nothing
//     returns a sooner);
//  2. then, with a kept within [amin, amax], the earliest entry into the set of states from which
//     the velocity limits can be kept: vmin <= v <= vmax, and ramping a to zero at full jerk ends
//     within [vmin, vmax] (v + a^2/2J <= vmax for a > 0, v - a^2/2J >= vmin for a < 0). Outside
//     that set on the upper side, -J (holding at amin once reached) lowers v and a as fast as
//     possible; the brake ends where v comes down to vmax (a <= 0 there, the main part starts
//     decelerating), or earlier where v - a^2/2J reaches vmin (more deceleration would make the
//     lower limit inevitable): from there +J keeps v - a^2/2J = vmin and the brake ends where v
//     reaches vmax.
// The main part is the time-optimal (or synchronized) profile from the brake's end state.
// brake_velocity_side works oriented on the upper side: (v, a) with a in [-Am, A], V the upper
// and Vlo the lower velocity limit; phases are pushed in the original orientation o.
void brake_velocity_side(double v, double a, double V, double Vlo, double Am, double J, double o,
                         Profile& b) {
  // rounding of v - a^2/2J along a followed brake (a re-plan from inside its last ramp sits on
  // v - a^2/2J = Vlo up to this)
  const double g_tol = 1e-12 * (1.0 + std::abs(v) + a * a / (2.0 * J) + std::abs(Vlo));
  // time where v(t) = V on the falling branch of the -J ramp: J t^2/2 - a t - (v - V) = 0
  auto ramp_cross = [&](double vv, double aa, double level) {
    const double disc = aa * aa + 2.0 * J * (vv - level);
    return (aa + std::sqrt(std::max(0.0, disc))) / J;
  };
  // time where v - a^2/2J = Vlo on the -J ramp (a < 0 there): J t^2 - 2 a t - (v - a^2/2J - Vlo)
  auto ramp_guard = [&](double vv, double aa) {
    const double disc = aa * aa / 2.0 + J * (vv - Vlo);
    return (aa + std::sqrt(std::max(0.0, disc))) / J;
  };
  const double t_h = (a + Am) / J;  // the -J ramp reaches -Am
  const bool guard_ok = !(a < 0.0 && v - a * a / (2.0 * J) < Vlo - g_tol);  // not hopeless
  double t1 = ramp_cross(v, a, V), th = 0.0;
  bool guarded = false;
  if (t1 > t_h) {
    t1 = t_h;
    const double vh = v + a * t_h - J * t_h * t_h / 2.0;
    th = std::max(0.0, (vh - V) / Am);
    if (guard_ok) {
      const double tg_ramp = ramp_guard(v, a);
      if (tg_ramp < t_h) {
        t1 = tg_ramp;
        th = 0.0;
        guarded = true;
      } else {
        const double tg_hold = (vh - Am * Am / (2.0 * J) - Vlo) / Am;
        if (tg_hold < th) {
          th = std::max(0.0, tg_hold);
          guarded = true;
        }
      }
    }
  } else if (guard_ok) {
    const double tg = ramp_guard(v, a);
    if (tg < t1) {
      t1 = tg;
      guarded = true;
    }
  }
  b.push(t1, -o * J);
  if (th > 0.0) b.push(th, 0.0);
  if (!guarded) return;
  // +J along v - a^2/2J = Vlo until v = V: v1 + a1 t + J t^2/2 = V, first root (a1 < 0)
  const KinState e = b.end();
  const double v1 = o * e.v, a1 = o * e.a;
  if (!(v1 > V) || !(a1 < 0.0)) return;
  const double disc = a1 * a1 - 2.0 * J * (v1 - V);
  const double t3 = disc > 0.0 ? (-a1 - std::sqrt(disc)) / J : -a1 / J;
  b.push(std::max(0.0, t3), o * J);
}

// outside the velocity set on the upper side (oriented): over V, or (when the overshoot counts)
// rising with a > 0 so far that ramping a to zero ends above V
bool over_upper(double v, double a, double V, double J, bool inevitable) {
  // (a brake that ended on the boundary v + a^2/2J = V sits there up to rounding)
  const double tol = 1e-12 * (1.0 + std::abs(v) + a * a / (2.0 * J) + std::abs(V));
  return v > V || (inevitable && a > 0.0 && v + a * a / (2.0 * J) > V + tol);
}

}  // namespace

void brake_position(const DofInput& in, Profile& b, bool inevitable) {
  b.reset(in.p0, in.v0, in.a0);
  const double J = in.jmax;
  // 1. acceleration back into [amin, amax]; a start outside them counts every later overshoot
  const bool outside_a = in.a0 > in.amax || in.a0 < in.amin;
  if (in.a0 > in.amax) b.push((in.a0 - in.amax) / J, -J);
  if (in.a0 < in.amin) b.push((in.amin - in.a0) / J, J);
  const bool count = inevitable || outside_a;
  // 2. velocity: the upper side, then the lower side (mirrored). A start that falls so fast that
  // the lower limit is inevitable (a < 0, v - a^2/2J < vmin) is brought back on the lower side
  // first: +J at once, passing vmax on the way down (decelerating more to reach vmax sooner only
  // deepens the undershoot)
  KinState s = b.end();
  const double g_tol = 1e-12 * (1.0 + std::abs(s.v) + s.a * s.a / (2.0 * J) + std::abs(in.vmin));
  const bool lower_first = s.a < 0.0 && s.v - s.a * s.a / (2.0 * J) < in.vmin - g_tol;
  auto upper = [&](int room) {
    if (over_upper(s.v, s.a, in.vmax, J, count || s.v < in.vmin) && b.n + room <= 5) {
      brake_velocity_side(s.v, s.a, in.vmax, in.vmin, -in.amin, J, 1.0, b);
      s = b.end();
    }
  };
  if (!lower_first) upper(0);
  if (over_upper(-s.v, -s.a, -in.vmin, J, count || s.v > in.vmax) && b.n + 3 <= 5) {
    brake_velocity_side(-s.v, -s.a, -in.vmin, -in.vmax, in.amax, J, -1.0, b);
    s = b.end();
  }
  if (lower_first) upper(3);
  b.n_brake = b.n;
}

bool position_step2(const DofInput& in, const KinState& s, double T, Candidate& out,
                    bool allow_fallback);

namespace {
// A single jerk ramp from a0 to at, the shortest motion whenever it reaches the target: a re-plan
// from inside a profile's last ramp. The families contain it as a corner (two phases of zero
// length), but when the remaining motion is far below the rounding of their polynomial
// coefficients (3.8e-5 s left: the jerk's share of the position is 1e-14) the polynomial has
// lost that root. Taken only
//  - as a solution up to rounding: residuals within 1e-11 absolute and 1e-6 of the motion's own
//    extent (a target within 1e-12 of the start has ramps that miss it by as much as they move);
//  - when no family candidate is near it: at a corner the duration moves with the square
//    (cube) root of a velocity (position) error, so an exact family profile just longer than the
//    ramp is the same motion and the ramp only its rounded neighbour (a re-plan 3.6e-7 s before
//    the last switch).
// Without any family candidate (seen too), longer durations are searched above it.
// True when added; `after`: the ramp's duration and that neighbourhood.
bool single_ramp(const DofInput& in, const KinState& s, Sink& sink, double& after) {
  if (sink.n >= sink.cap || s.a == in.at) return false;
  const double jerk = in.at > s.a ? in.jmax : -in.jmax;
  const double t = (in.at - s.a) / jerk;
  if (!(t > 0.0) || !std::isfinite(t)) return false;
  double p1, v1, a1;
  integrate_phase(s.p, s.v, s.a, t, jerk, p1, v1, a1);
  const double dp = std::abs(p1 - in.pt), dv = std::abs(v1 - in.vt);
  const double extent = (std::abs(s.v) + std::abs(in.vt)) * t + 0.5 * std::abs(s.a) * t * t +
                        in.jmax * t * t * t / 6.0;
  if (!(dp <= 1e-11 * std::max(1.0, std::abs(in.pt)) && dp <= 1e-6 * extent)) return false;
  if (!(dv <= 1e-11 * (1.0 + std::abs(in.vt)) &&
        dv <= 1e-6 * (std::abs(s.a) + std::abs(in.at)) * t))
    return false;
  const double near =
      std::max(1e-6 * (1.0 + t), 4.0 * (std::cbrt(dp / in.jmax) + std::sqrt(dv / in.jmax)));
  after = t + near;
  for (int k = 0; k < sink.n; ++k) {
    if (sink.out[k].duration <= after) return false;
  }
  // velocity within the limits (the accelerations are: both ends are)
  const double vtol = 1e-12 * (1.0 + std::max(in.vmax, -in.vmin));
  double vlo = std::min(s.v, v1), vhi = std::max(s.v, v1);
  if ((s.a < 0.0) != (in.at < 0.0) && s.a != 0.0) {
    const double ve = s.v - s.a * s.a / (2.0 * jerk);
    vlo = std::min(vlo, ve);
    vhi = std::max(vhi, ve);
  }
  if (vhi > in.vmax + vtol || vlo < in.vmin - vtol) return false;
  Candidate& c = sink.out[sink.n++];
  c.clear();
  c.t[0] = t;
  c.j[0] = jerk;
  c.duration = t;
  return true;
}

// where a stop without acceleration limits ends: a ramped to zero, then v to zero by one vertex
// (only a guess at the direction of a motion to a target at rest)
double stop_position(const KinState& s, double J) {
  const double ta = std::abs(s.a) / J, jr = s.a > 0.0 ? -J : J;
  const double v = s.v + ta * (s.a + ta * (0.5 * jr));
  const double p = s.p + ta * (s.v + ta * (0.5 * s.a + ta * (jr / 6.0)));
  return p + v * std::sqrt(std::abs(v) / J);
}

// the shortest duration above lo the fixed-duration families realize, by doubling from hi then
// bisection (realizable durations form [t, inf) here); false if none below 2^80 hi
bool shortest_fixed(const DofInput& in, const KinState& s, double lo, double hi, Candidate& out) {
  int k = 0;
  while (!position_step2(in, s, hi, out, false) && k < 80) {
    hi *= 2.0;
    ++k;
  }
  if (k == 80) return false;
  if (k > 0) lo = hi / 2.0;
  Candidate c;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (position_step2(in, s, mid, c, false)) {
      hi = mid;
      out = c;
    } else {
      lo = mid;
    }
  }
  return true;
}
}  // namespace

int position_step1(const DofInput& in, const KinState& s, Candidate* out, int cap, bool search,
                   bool loops, bool* off_family) {
  *off_family = false;
  Sink sink{out, cap};
  const bool at_target = std::abs(s.p - in.pt) <= 1e-15 * (1.0 + std::abs(in.pt)) &&
                         std::abs(s.v - in.vt) <= 1e-15 * (1.0 + std::abs(in.vt)) &&
                         std::abs(s.a - in.at) <= 1e-15 * (1.0 + std::abs(in.at));
  if (at_target && std::abs(s.v) + std::abs(s.a) == 0.0) {
    out[0].clear();
    return 1;
  }
  if (at_target) {
    // at the target but moving: zero duration, or a loop that returns to the same state
    out[0].clear();
    if (!loops) return 1;
    Sink loop{out + 1, cap - 1};
    for (int dir = 0; dir < 2; ++dir) run_step1(make_ctx(in, s, dir == 0), loop);
    int m = 1;
    for (int k = 0; k < loop.n; ++k) {
      if (out[1 + k].duration > 1e-12) out[m++] = out[1 + k];
    }
    // the shortest loop is not always an extremal profile of the step-1 families (it can be
    // UDUD-shaped): search it (from 1 us up: shorter "loops" would only be rounding)
    if (m == 1 && cap > 1 && shortest_fixed(in, s, 0.0, 1e-6, out[1])) m = 2;
    return m;
  }
  // a start that overshoots a velocity limit once a is ramped to zero has no direct motion
  // except the families' (a stays of one sign); the caller brakes first
  // (a brake that ends where v - a^2/2J reaches vmin sits on that boundary up to rounding)
  const double vz = s.v + s.a * std::abs(s.a) / (2.0 * in.jmax);
  const double vz_tol = 1e-12 * (1.0 + std::abs(s.v) + std::abs(vz));
  const bool overshoots =
      (s.a > 0.0 && vz > in.vmax + vz_tol) || (s.a < 0.0 && vz < in.vmin - vz_tol);
  if (in.vt == 0.0 && in.at == 0.0 && !overshoots) {
    // a target at rest from within the limits: every duration above the minimum is realizable
    // (arrive, then stay), so the families hold one extremal profile (its duplicates on a
    // family boundary agree up to rounding): the first found is the minimum. The direction
    // that reaches the target from the stopping point is tried first
    const bool up = in.pt > stop_position(s, in.jmax);
    run_step1_rest(make_ctx(in, s, up), sink);
    run_step1_rest(make_ctx(in, s, !up), sink);
  } else {
    for (int dir = 0; dir < 2; ++dir) run_step1(make_ctx(in, s, dir == 0), sink);
  }
  const int n_family = sink.n;
  double after = 0.0;
  if (single_ramp(in, s, sink, after)) {
    *off_family = true;
    // no family profile at all: longer durations are realizable from where the fixed-duration
    // families start (searched above the ramp; the gap between is checked by the caller)
    if (n_family == 0 && search && sink.n < cap &&
        shortest_fixed(in, s, after, 2.0 * after, out[sink.n]))
      ++sink.n;
  }
  if (sink.n == 0 && search && !overshoots) {
    // numerically degenerate (e.g. a target within 1e-10 of the start)
    return shortest_fixed(in, s, 0.0, 1e-9, out[0]) ? 1 : 0;
  }
  return sink.n;
}

namespace {
// minimum duration with the jerk limit scaled by lambda (HUGE_VAL when infeasible)
double scaled_min(const DofInput& in, const KinState& s, double lambda, Candidate& best) {
  DofInput r = in;
  r.jmax = in.jmax * lambda;
  Candidate cand[DofWork::kMaxCand];
  Sink sink{cand, DofWork::kMaxCand};
  for (int dir = 0; dir < 2; ++dir) run_step1(make_ctx(r, s, dir == 0), sink);
  double tmin = HUGE_VAL;
  for (int k = 0; k < sink.n; ++k) {
    if (cand[k].duration < tmin) {
      tmin = cand[k].duration;
      best = cand[k];
    }
  }
  return tmin;
}
}  // namespace

bool position_step2(const DofInput& in, const KinState& s, double T, Candidate& out,
                    bool allow_fallback) {
  if (s.p == in.pt && s.v == 0.0 && s.a == 0.0 && in.vt == 0.0 && in.at == 0.0) {
    out.clear();  // at rest on the target: stay
    out.t[3] = T;
    out.duration = T;
    return true;
  }
  {
    Sink sink{&out, 1};
    sink.first_only = true;
    if (cruise_any(in, s, T, sink)) return true;
    Ctx up = make_ctx(in, s, true), down = make_ctx(in, s, false);
    up.T = down.T = T;
    run_step2(up, down, sink);
    if (sink.n > 0) return true;
  }
  if (!allow_fallback) return false;
  // fallback for durations no family above covers: the time-optimal profile under a reduced
  // jerk limit, lambda found by bisection (the minimum duration grows as the jerk shrinks)
  Candidate c;
  double hi = 1.0, lo = 0.5;
  int k = 0;
  while (scaled_min(in, s, lo, c) < T && k < 12) {
    hi = lo;
    lo *= 0.5;
    ++k;
  }
  if (k == 12) return false;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double tm = scaled_min(in, s, mid, c);
    if (std::abs(tm - T) <= 1e-13 * (1.0 + T)) {
      out = c;
      out.duration = T;
      return true;
    }
    if (tm > T)
      lo = mid;
    else
      hi = mid;
    if (hi - lo <= 1e-16) break;
  }
  const double tm = scaled_min(in, s, hi, c);
  if (std::abs(tm - T) <= 1e-11 * (1.0 + T)) {
    out = c;
    out.duration = T;
    return true;
  }
  return false;
}

}  // namespace trackpick::motion::detail
