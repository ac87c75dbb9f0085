#pragma once
// Internal: exact-arithmetic helpers for the profile families.
//  - Lau: a Laurent polynomial in one parameter x (exponents -kE..kE) with a tracked range, so
//    products of short polynomials stay cheap.
//    (used for the families' W(x) = w^2; the residual polynomials come from families_gen.hpp)
//  - Dual: value and derivative, to Newton-polish roots on the very same family description.
//  - real_roots: all real roots of a polynomial inside an interval (derivative isolation).
#include <algorithm>
#include <cmath>

namespace trackpick::motion::detail {

inline constexpr int kE = 6;           // largest |exponent| a Laurent polynomial holds
inline constexpr int kN = 2 * kE + 1;  // number of coefficients

struct Lau {
  double c[kN];              // c[i] multiplies x^(i - kE)
  int lo = kE, hi = kE - 1;  // used index range [lo, hi]; empty when hi < lo

  Lau() = default;
  static Lau constant(double v) {
    Lau r;
    r.lo = r.hi = kE;
    r.c[kE] = v;
    return r;
  }
  static Lau monomial(int e, double v = 1.0) {
    Lau r;
    r.lo = r.hi = kE + e;
    r.c[kE + e] = v;
    return r;
  }
  double at(int i) const { return (i >= lo && i <= hi) ? c[i] : 0.0; }
};

inline Lau operator+(const Lau& a, const Lau& b) {
  const bool ea = a.hi < a.lo, eb = b.hi < b.lo;
  Lau r;
  if (ea && eb) return r;
  r.lo = ea ? b.lo : eb ? a.lo : std::min(a.lo, b.lo);
  r.hi = ea ? b.hi : eb ? a.hi : std::max(a.hi, b.hi);
  for (int i = r.lo; i <= r.hi; ++i) r.c[i] = a.at(i) + b.at(i);
  return r;
}
inline Lau operator*(double s, const Lau& a) {
  Lau r = a;
  for (int i = r.lo; i <= r.hi; ++i) r.c[i] *= s;
  return r;
}
inline Lau operator-(const Lau& a, const Lau& b) { return a + (-1.0) * b; }
inline Lau operator*(const Lau& a, const Lau& b) {
  Lau r;
  if (a.hi < a.lo || b.hi < b.lo) return r;
  r.lo = std::max(0, a.lo + b.lo - kE);
  r.hi = std::min(kN - 1, a.hi + b.hi - kE);
  for (int i = r.lo; i <= r.hi; ++i) r.c[i] = 0.0;
  for (int i = a.lo; i <= a.hi; ++i) {
    for (int k = b.lo; k <= b.hi; ++k) {
      const int e = i + k - kE;
      if (e >= 0 && e < kN) r.c[e] += a.c[i] * b.c[k];
    }
  }
  return r;
}

struct Dual {
  double v = 0.0, d = 0.0;
};
inline Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
inline Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
inline Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.v * b.d + a.d * b.v}; }
inline Dual operator*(double s, Dual a) { return {s * a.v, s * a.d}; }
inline Dual operator*(Dual a, double s) { return {s * a.v, s * a.d}; }
inline Dual operator+(Dual a, double s) { return {a.v + s, a.d}; }
inline Dual operator+(double s, Dual a) { return {a.v + s, a.d}; }
inline Dual operator-(Dual a, double s) { return {a.v - s, a.d}; }
inline Dual operator-(double s, Dual a) { return {s - a.v, -a.d}; }
inline Dual operator-(Dual a) { return {-a.v, -a.d}; }

inline double value_of(double x) { return x; }
inline double value_of(const Dual& x) { return x.v; }

// Horner evaluation of c[0] + c[1] x + ... + c[deg] x^deg.
inline double poly_eval(const double* c, int deg, double x) {
  double r = c[deg];
  for (int i = deg - 1; i >= 0; --i) r = r * x + c[i];
  return r;
}

inline constexpr int kMaxDeg = 4 * kE + 4;

// Real roots of the polynomial c (degree deg) inside [lo, hi]; writes at most `cap` roots in
// ascending order and returns their number. Double roots (tangencies) are reported once.
int real_roots(const double* c, int deg, double lo, double hi, double* out, int cap);

/// No root of the degree-D polynomial c on [lo, hi]: |f(mid)| exceeds the Taylor bound of
/// |f - f(mid)| over the interval (real_roots()' first test; inline, so that the many searches it
/// ends need no call)
template <int D>
inline bool taylor_excludes(const double* c, double lo, double hi) {
  double b[D + 1];
  for (int i = 0; i <= D; ++i) b[i] = c[i];
  const double mid = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
#pragma GCC unroll 6
  for (int k = 0; k < D; ++k) {
#pragma GCC unroll 6
    for (int i = D - 1; i >= k; --i) b[i] += mid * b[i + 1];
  }
  double bound = 0.0, rp = 1.0;
  for (int k = 1; k <= D; ++k) {
    rp *= r;
    bound += std::abs(b[k]) * rp;
  }
  return std::abs(b[0]) - bound > 1e-12 * (std::abs(b[0]) + bound);
}

}  // namespace trackpick::motion::detail
