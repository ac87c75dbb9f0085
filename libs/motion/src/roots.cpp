// Real-root isolation for the family polynomials: the roots of the derivative split the interval
// into monotone pieces, each holding at most one root, found by safeguarded Newton/bisection.
#include <algorithm>
#include <cmath>

#include "algebra.hpp"

namespace trackpick::motion::detail {
namespace {

// The bodies below are templates on the degree D (D = 0: the run-time `deg`), so that the loops
// over the coefficients of the common low degrees unroll.
template <int D>
constexpr int degree(int deg) {
  return D > 0 ? D : deg;
}

template <int D>
double magnitude(const double* c, int deg_rt, double x) {
  const int deg = degree<D>(deg_rt);
  double r = 0.0, xp = 1.0;
  const double ax = std::abs(x);
  for (int i = 0; i <= deg; ++i) {
    r += std::abs(c[i]) * xp;
    xp *= ax;
  }
  return r;
}

template <int D>
double horner(const double* c, int deg_rt, double x) {
  const int deg = degree<D>(deg_rt);
  double r = c[deg];
  for (int i = deg - 1; i >= 0; --i) r = r * x + c[i];
  return r;
}

// value and derivative in one Horner pass
template <int D>
void eval2(const double* c, int deg_rt, double x, double& f, double& d) {
  const int deg = degree<D>(deg_rt);
  f = c[deg];
  d = 0.0;
  for (int i = deg - 1; i >= 0; --i) {
    d = d * x + f;
    f = f * x + c[i];
  }
}

template <int D>
double solve_bracket(const double* c, int deg, double a, double b, double fa, double fb,
                     double tol) {
  // invariant: sign(f(a)) == sign(fa) != sign(f(b)); start from the secant point, then Newton
  // steps that stay inside the bracket, else bisection
  double x = a - fa * (b - a) / (fb - fa);
  if (!(x > std::min(a, b) && x < std::max(a, b))) x = 0.5 * (a + b);
  for (int it = 0; it < 100; ++it) {
    double f, d;
    eval2<D>(c, deg, x, f, d);
    if (f == 0.0) return x;
    if ((f < 0) == (fa < 0)) {
      a = x;
      fa = f;
    } else {
      b = x;
    }
    double xn = (d != 0.0) ? x - f / d : 0.5 * (a + b);
    const bool inside = xn > std::min(a, b) && xn < std::max(a, b);
    // relative tolerance, but never coarser than 1e-16 absolute near zero: roots of badly
    // scaled polynomials can sit at 1e-11 inside a unit domain
    const double scale = std::max(1.0, std::abs(x));
    const double step_tol = tol * std::abs(x) + 1e-16 * scale;
    // converged: a Newton step within the tolerance ends here even when it points just outside
    // the bracket (x is then one of its ends; bisecting would throw the root away)
    if (d != 0.0 && std::abs(xn - x) <= step_tol) return inside ? xn : x;
    if (!inside) xn = 0.5 * (a + b);
    if (std::abs(xn - x) <= step_tol || std::abs(b - a) <= 4e-16 * scale) return xn;
    x = xn;
  }
  return x;
}

int roots_tol(const double* c_in, int deg, double lo, double hi, double* out, int cap, double tol);

// no root on [lo, hi] when |f(mid)| exceeds the Taylor bound of |f - f(mid)| over the interval
// (most family polynomials have no root in their domain): taylor_excludes() for a degree known
// at compile time, the same loops for the run-time degree
template <int D>
bool excluded(const double* c, int deg_rt, double lo, double hi) {
  if constexpr (D > 0) return taylor_excludes<D>(c, lo, hi);
  const int deg = degree<D>(deg_rt);
  double b[kMaxDeg + 1];
  for (int i = 0; i <= deg; ++i) b[i] = c[i];
  const double mid = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
#pragma GCC unroll 6
  for (int k = 0; k < deg; ++k) {
#pragma GCC unroll 6
    for (int i = deg - 1; i >= k; --i) b[i] += mid * b[i + 1];
  }
  double bound = 0.0, rp = 1.0;
  for (int k = 1; k <= deg; ++k) {
    rp *= r;
    bound += std::abs(b[k]) * rp;
  }
  return std::abs(b[0]) - bound > 1e-12 * (std::abs(b[0]) + bound);
}

// roots_tol() after the leading terms were dropped: degree D >= 3 (or D = 0, run-time deg >= 3);
// big: the largest term's magnitude on [lo, hi]; tested: excluded() is known false already
template <int D>
int roots_body(const double* c, int deg_rt, double lo, double hi, double* out, int cap, double tol,
               double big, bool tested = false) {
  const int deg = degree<D>(deg_rt);
  if (!tested && excluded<D>(c, deg, lo, hi)) return 0;
  int n = 0;
  // critical points from the derivative
  double d[kMaxDeg + 1];
  // (zeroed for the run-time degree: gcc cannot see that only d[0..deg-1] is read)
  if constexpr (D == 0) std::fill(d, d + kMaxDeg + 1, 0.0);
  for (int i = 1; i <= deg; ++i) d[i - 1] = i * c[i];
  double crit[kMaxDeg + 2];
  const int nc = roots_tol(d, deg - 1, lo, hi, crit + 1, kMaxDeg, 1e-9);
  crit[0] = lo;
  crit[nc + 1] = hi;
  // |f| near rounding counts as a root: below 1e-13 of the terms' magnitude, which is at most
  // (deg + 1) big on [lo, hi] (computed only below that bound)
  const double tiny_bound = 1e-13 * (deg + 1) * big;
  auto tiny = [&](double f, double x) {
    return std::abs(f) <= tiny_bound && std::abs(f) <= 1e-13 * magnitude<D>(c, deg, x);
  };
  double fprev = horner<D>(c, deg, lo);
  for (int k = 0; k <= nc && n < cap; ++k) {
    const double a = crit[k], b = crit[k + 1];
    const double fb = horner<D>(c, deg, b);
    const bool tiny_a = tiny(fprev, a);
    if (tiny_a) {
      if (n == 0 || std::abs(out[n - 1] - a) > 1e-14 * std::max(1.0, std::abs(a))) out[n++] = a;
    } else if ((fprev < 0) != (fb < 0) && fb != 0.0) {
      out[n++] = solve_bracket<D>(c, deg, a, b, fprev, fb, tol);
    }
    fprev = fb;
  }
  if (n < cap && tiny(fprev, hi)) {
    if (n == 0 || std::abs(out[n - 1] - hi) > 1e-14 * std::max(1.0, std::abs(hi))) out[n++] = hi;
  }
  return n;
}

// roots_tol() once the degree is final (leading terms dropped); big: the largest term's magnitude
int roots_final(const double* c, int deg, double lo, double hi, double* out, int cap, double tol,
                double big) {
  if (deg == 0) return 0;
  int n = 0;
  if (deg == 1) {
    const double x = -c[0] / c[1];
    if (x >= lo && x <= hi) out[n++] = x;
    return n;
  }
  if (deg == 2) {
    const double a = c[2], b = c[1], cc = c[0];
    double disc = b * b - 4 * a * cc;
    const double tol2 = 1e-14 * (b * b + std::abs(4 * a * cc));
    if (disc < 0.0 && disc > -tol2) disc = 0.0;
    if (disc < 0.0) return 0;
    const double s = std::sqrt(disc);
    const double qq = -0.5 * (b + (b >= 0 ? s : -s));
    double r1 = qq / a, r2 = (qq != 0.0) ? cc / qq : r1;
    if (r1 > r2) std::swap(r1, r2);
    if (r1 >= lo && r1 <= hi) out[n++] = r1;
    if (r2 >= lo && r2 <= hi && n < cap && r2 != r1) out[n++] = r2;
    return n;
  }
  switch (deg) {
    case 3:
      return roots_body<3>(c, 3, lo, hi, out, cap, tol, big);
    case 4:
      return roots_body<4>(c, 4, lo, hi, out, cap, tol, big);
    case 5:
      return roots_body<5>(c, 5, lo, hi, out, cap, tol, big);
    case 6:
      return roots_body<6>(c, 6, lo, hi, out, cap, tol, big);
    default:
      return roots_body<0>(c, deg, lo, hi, out, cap, tol, big);
  }
}

// the leading terms that cannot matter on [lo, hi] dropped (a template on the degree D as given,
// D = 0: the run-time deg, so that the magnitude loop unrolls), then roots_final()
template <int D>
int roots_drop(const double* c, int deg_rt, double lo, double hi, double* out, int cap,
               double tol) {
  // the exclusion test first, on the polynomial as given (it ends most searches, which then need
  // no magnitudes): negligible leading terms change f by 1e-15 of its largest term at most
  if constexpr (D >= 3) {
    if (excluded<D>(c, D, lo, hi)) return 0;
  }
  int deg = degree<D>(deg_rt);
  const double m = std::max({1.0, std::abs(lo), std::abs(hi)});
  double big = 0.0, md = 1.0;  // md = m^deg
  {
    double mp = 1.0;
    for (int i = 0; i <= degree<D>(deg_rt); ++i, mp *= m) {
      md = mp;
      big = std::max(big, std::abs(c[i]) * mp);
    }
  }
  if (big == 0.0) return 0;
  while (deg > 0 && std::abs(c[deg]) * md <= 1e-15 * big) {
    --deg;
    md /= m;
  }
  // (the degree as given, the usual case: straight to its body)
  if constexpr (D >= 3) {
    if (deg == D) return roots_body<D>(c, D, lo, hi, out, cap, tol, big, true);
  }
  return roots_final(c, deg, lo, hi, out, cap, tol, big);
}

// roots to relative tolerance tol; the critical points that split the interval need much less
// than the roots (f is flat there: an error d in a critical point moves f by O(d^2))
int roots_tol(const double* c, int deg, double lo, double hi, double* out, int cap, double tol) {
  if (!(hi >= lo) || cap <= 0) return 0;
  switch (deg) {
    case 2:
      return roots_drop<2>(c, 2, lo, hi, out, cap, tol);
    case 3:
      return roots_drop<3>(c, 3, lo, hi, out, cap, tol);
    case 4:
      return roots_drop<4>(c, 4, lo, hi, out, cap, tol);
    case 5:
      return roots_drop<5>(c, 5, lo, hi, out, cap, tol);
    case 6:
      return roots_drop<6>(c, 6, lo, hi, out, cap, tol);
    default:
      return roots_drop<0>(c, deg, lo, hi, out, cap, tol);
  }
}

}  // namespace

int real_roots(const double* c, int deg, double lo, double hi, double* out, int cap) {
  return roots_tol(c, deg, lo, hi, out, cap, 1e-16);
}

}  // namespace trackpick::motion::detail
