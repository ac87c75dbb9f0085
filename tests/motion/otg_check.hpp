#pragma once
// Shared random problem generator and trajectory checker for the OTG tests.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "trackpick/motion/otg.hpp"

namespace trackpick::motion::test {

enum class Category {
  Normal,
  Zero,
  High,
  Discrete,
  OutsideLimits,
  NearTarget,
  OnMovingTarget,
  kCount
};

inline const char* name(Category c) {
  switch (c) {
    case Category::Normal:
      return "normal";
    case Category::Zero:
      return "zero";
    case Category::High:
      return "high";
    case Category::Discrete:
      return "discrete";
    case Category::OutsideLimits:
      return "outside";
    case Category::NearTarget:
      return "near";
    case Category::OnMovingTarget:
      return "on-moving-target";
    default:
      return "?";
  }
}

// One DoF of a random problem of the given category (validated target).
inline detail::DofInput random_dof(std::mt19937_64& rng, Category cat) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto pick = [&](std::initializer_list<double> l) {
    std::uniform_int_distribution<std::size_t> k(0, l.size() - 1);
    return *(l.begin() + k(rng));
  };
  for (;;) {
    detail::DofInput d;
    double sv = 1.0, sa = 1.0, sj = 1.0;
    if (cat == Category::High) {
      // limits 10..1e6 (one scale per DoF so durations stay in the 1e-3..1e2 s range)
      sv = sa = sj = std::pow(10.0, 1.0 + 5.0 * (0.5 + 0.5 * U(rng)));
    }
    d.vmax = sv * (0.2 + 2.0 * (0.5 + 0.5 * U(rng)));
    d.amax = sa * (0.2 + 2.0 * (0.5 + 0.5 * U(rng)));
    d.jmax = sj * (0.2 + 4.0 * (0.5 + 0.5 * U(rng)));
    d.vmin = -d.vmax * (U(rng) > 0.7 ? 0.3 + 0.7 * (0.5 + 0.5 * U(rng)) : 1.0);
    d.amin = -d.amax * (U(rng) > 0.7 ? 0.3 + 0.7 * (0.5 + 0.5 * U(rng)) : 1.0);
    const double ps = cat == Category::High ? 10.0 : 1.0;
    d.p0 = ps * U(rng);
    d.pt = ps * U(rng);
    auto in_v = [&] {
      return U(rng) > 0 ? d.vmax * (0.5 + 0.5 * U(rng)) : d.vmin * (0.5 + 0.5 * U(rng));
    };
    auto in_a = [&] {
      return U(rng) > 0 ? d.amax * (0.5 + 0.5 * U(rng)) : d.amin * (0.5 + 0.5 * U(rng));
    };
    d.v0 = in_v();
    d.a0 = in_a();
    d.vt = in_v();
    d.at = in_a();
    switch (cat) {
      case Category::Zero:
        if (U(rng) > 0) d.v0 = 0;
        if (U(rng) > 0) d.a0 = 0;
        if (U(rng) > -0.5) d.vt = 0;
        if (U(rng) > -0.5) d.at = 0;
        if (U(rng) > 0.5) d.pt = d.p0;
        break;
      case Category::Discrete: {
        const double s = pick({1.0, 1e-3, 1e-6});
        d.p0 = s * pick({-1, -0.5, 0, 0.5, 1});
        d.pt = s * pick({-1, -0.5, 0, 0.5, 1});
        d.v0 = s * pick({-0.5, 0, 0.5});
        d.vt = s * pick({-0.5, 0, 0.5});
        d.a0 = s * pick({-0.5, 0, 0.5});
        d.at = s * pick({-0.5, 0, 0.5});
        d.vmax = pick({0.5, 1, 2});
        d.vmin = -d.vmax;
        d.amax = pick({0.5, 1, 2});
        d.amin = -d.amax;
        d.jmax = pick({0.5, 1, 2, 4});
        break;
      }
      case Category::OutsideLimits:
        if (U(rng) > 0) d.v0 = (U(rng) > 0 ? d.vmax : d.vmin) * (1.0 + 0.5 * (0.5 + 0.5 * U(rng)));
        if (U(rng) > 0) d.a0 = (U(rng) > 0 ? d.amax : d.amin) * (1.0 + 0.5 * (0.5 + 0.5 * U(rng)));
        break;
      case Category::NearTarget: {
        const double e = pick({1e-12, 1e-9, 1e-6});
        d.pt = d.p0 + e * U(rng);
        d.vt = std::clamp(d.v0 + e * U(rng), d.vmin, d.vmax);
        d.at = std::clamp(d.a0 + e * U(rng), d.amin, d.amax);
        break;
      }
      default:
        break;
    }
    if (cat == Category::OnMovingTarget) {
      // exactly on a moving target: zero duration alone, any longer one needs a loop back to
      // the same state
      d.pt = d.p0;
      d.vt = d.v0;
      d.at = d.a0;
    }
    if (detail::validate(d, Interface::Position) == Field::None) return d;
  }
}

// Sets DoF i of an OTG input from one DoF's problem; the separate minimum limits too when
// `with_min` (emplaced on first use, sized like the maximum limits).
template <std::size_t N>
void set_dof(OtgInput<N>& in, std::size_t i, const detail::DofInput& d, bool with_min = false) {
  in.current_position[i] = d.p0;
  in.current_velocity[i] = d.v0;
  in.current_acceleration[i] = d.a0;
  in.target_position[i] = d.pt;
  in.target_velocity[i] = d.vt;
  in.target_acceleration[i] = d.at;
  in.max_velocity[i] = d.vmax;
  in.max_acceleration[i] = d.amax;
  in.max_jerk[i] = d.jmax;
  if (with_min) {
    if (!in.min_velocity) in.min_velocity.emplace(in.max_velocity);
    if (!in.min_acceleration) in.min_acceleration.emplace(in.max_acceleration);
    (*in.min_velocity)[i] = d.vmin;
    (*in.min_acceleration)[i] = d.amin;
  }
}

// Checks one DoF's profile against its problem; returns an empty string when fine.
inline std::string check_profile(const Profile& p, const detail::DofInput& d, Interface itf,
                                 double T) {
  auto fmt = [](const char* what, double got, double want) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s: got %.17g want %.17g", what, got, want);
    return std::string(buf);
  };
  if (std::abs(p.duration - T) > 1e-9 * (1 + T)) return fmt("duration", p.duration, T);
  const KinState e = p.end();
  // 1e-8 absolute; for very long fast motions 1e-13 of the travelled extent (double precision)
  double vpk = 0.0;
  for (std::size_t i = 0; i <= p.n; ++i) vpk = std::max(vpk, std::abs(p.v[i]));
  if (itf == Interface::Position &&
      std::abs(e.p - d.pt) > 1e-8 * std::max(1.0, std::abs(d.pt)) + 1e-13 * vpk * p.duration)
    return fmt("final p", e.p, d.pt);
  if (std::abs(e.v - d.vt) > 1e-8 * std::max(1.0, std::abs(d.vt))) return fmt("final v", e.v, d.vt);
  if (std::abs(e.a - d.at) > 1e-10 * std::max(1.0, std::abs(d.at)))
    return fmt("final a", e.a, d.at);
  for (std::size_t i = 0; i < p.n; ++i) {
    if (std::abs(p.j[i]) > d.jmax * (1 + 1e-12)) return fmt("jerk", p.j[i], d.jmax);
    if (!(p.t[i] >= 0.0)) return fmt("phase duration", p.t[i], 0.0);
  }
  // limits after the brake prefix, from analytic extrema of every phase
  const double vt = 1e-12 * std::max({1.0, d.vmax, -d.vmin});
  const double at = 1e-12 * std::max({1.0, d.amax, -d.amin});
  const double vmax = itf == Interface::Position ? d.vmax : HUGE_VAL;
  const double vmin = itf == Interface::Position ? d.vmin : -HUGE_VAL;
  for (std::size_t i = p.n_brake; i < p.n; ++i) {
    auto check_v = [&](double v) { return v <= vmax + vt && v >= vmin - vt; };
    if (!check_v(p.v[i + 1]) || !check_v(p.v[i])) return fmt("velocity limit", p.v[i + 1], vmax);
    if (p.a[i + 1] > d.amax + at || p.a[i + 1] < d.amin - at || p.a[i] > d.amax + at ||
        p.a[i] < d.amin - at)
      return fmt("acceleration limit", p.a[i + 1], d.amax);
    if (p.j[i] != 0.0) {
      const double tz = -p.a[i] / p.j[i];
      if (tz > 0 && tz < p.t[i] && !check_v(p.v[i] - p.a[i] * p.a[i] / (2 * p.j[i])))
        return fmt("velocity extremum", p.v[i] - p.a[i] * p.a[i] / (2 * p.j[i]), vmax);
    }
  }
  // continuity across phase boundaries (sampled just before and after each boundary); the
  // rounding allowance scales with the largest state magnitudes along the profile (a phase that
  // ends near v = 0 from |v| = 1e5 carries 1e-11 of cancellation)
  double ppk = 0.0, apk = 0.0;
  for (std::size_t i = 0; i <= p.n; ++i) {
    ppk = std::max(ppk, std::abs(p.p[i]));
    apk = std::max(apk, std::abs(p.a[i]));
  }
  double tb = 0.0;
  for (std::size_t i = 0; i + 1 < p.n; ++i) {
    tb += p.t[i];
    const double h = 1e-9 * std::max(1.0, tb);
    const KinState s0 = p.at(tb - h), s1 = p.at(tb + h);
    const double tp = 2 * h * (std::abs(s0.v) + std::abs(s1.v)) * 1.01 + 1e-12 * (1 + ppk);
    const double tv = 2 * h * (std::abs(s0.a) + std::abs(s1.a)) * 1.01 + 1e-12 * (1 + vpk);
    const double ta = 2 * h * d.jmax * 1.01 + 1e-12 * (1 + apk);
    if (std::abs(s0.p - s1.p) > tp || std::abs(s0.v - s1.v) > tv || std::abs(s0.a - s1.a) > ta)
      return fmt("continuity at t", tb, 0.0);
  }
  return {};
}

}  // namespace trackpick::motion::test
