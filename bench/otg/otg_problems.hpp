#pragma once
// The benchmark's fixed problem sets, the rows of issue #30: 7-DoF arbitrary target states (time
// sync), 7-DoF targets at rest, 7-DoF limits 10..1e6 (each drawn independently), 7-DoF phase sync
// (collinear problems), 7-DoF velocity interface, 1-DoF arbitrary. Shared by otg_bench and
// otg_plans (the callgrind driver).
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "motion/otg_check.hpp"

namespace trackpick::motion::bench {

enum class Kind { Arbitrary, Rest, High, Phase, Velocity, OneDof };

inline constexpr Kind kKinds[] = {Kind::Arbitrary, Kind::Rest,     Kind::High,
                                  Kind::Phase,     Kind::Velocity, Kind::OneDof};

inline const char* name(Kind k) {
  switch (k) {
    case Kind::Arbitrary:
      return "arbitrary";
    case Kind::Rest:
      return "rest";
    case Kind::High:
      return "high";
    case Kind::Phase:
      return "phase";
    case Kind::Velocity:
      return "velocity";
    case Kind::OneDof:
      return "one-dof";
  }
  return "?";
}

// parses a set name; false when unknown
inline bool parse(const char* s, Kind& k) {
  for (Kind c : kKinds) {
    if (std::strcmp(s, name(c)) == 0) {
      k = c;
      return true;
    }
  }
  return false;
}

// one DoF whose start lies within the limits: v and a within them and ramping a to zero at full
// jerk ends within the velocity limits (the held-out sets' condition; a start outside them is
// the brake's case, covered by the tests)
inline bool inside(const detail::DofInput& d) {
  const double vz = d.v0 + d.a0 * std::abs(d.a0) / (2.0 * d.jmax);
  return vz <= d.vmax && vz >= d.vmin;
}
inline detail::DofInput inside(std::mt19937_64& rng, test::Category cat) {
  for (;;) {
    const detail::DofInput d = test::random_dof(rng, cat);
    if (inside(d)) return d;
  }
}

// limits 10..1e6 drawn independently (log-uniform) for velocity, acceleration and jerk, the states
// scaled with them, positions in [-10, 10]: a DoF with v0 = 2.4e5 and amax = 20 needs 5.5e4 s, and
// the others must synchronize to that
inline detail::DofInput high_limits(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> E(1.0, 6.0);
  for (;;) {
    detail::DofInput d = test::random_dof(rng, test::Category::Normal);
    const double sv = std::pow(10.0, E(rng)) / d.vmax, sa = std::pow(10.0, E(rng)) / d.amax;
    d.vmax *= sv;
    d.vmin *= sv;
    d.v0 *= sv;
    d.vt *= sv;
    d.amax *= sa;
    d.amin *= sa;
    d.a0 *= sa;
    d.at *= sa;
    d.jmax = std::pow(10.0, E(rng));
    d.p0 *= 10.0;
    d.pt *= 10.0;
    if (detail::validate(d, Interface::Position) == Field::None && inside(d)) return d;
  }
}

// a collinear 7-DoF problem (phase synchronization applies): one line problem lifted along a
// random direction, each DoF with its own limits
inline void collinear(std::mt19937_64& rng, OtgInput<7>& in) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (;;) {
    std::array<double, 7> u{};
    double nu = 0.0;
    for (auto& x : u) {
      x = U(rng);
      nu += x * x;
    }
    std::array<detail::DofInput, 7> d;
    double vlim = HUGE_VAL, alim = HUGE_VAL;
    for (std::size_t i = 0; i < 7; ++i) {
      u[i] /= std::sqrt(nu);
      d[i] = inside(rng, test::Category::Normal);
      vlim = std::min(vlim, std::min(d[i].vmax, -d[i].vmin) / std::abs(u[i]));
      alim = std::min(alim, std::min(d[i].amax, -d[i].amin) / std::abs(u[i]));
    }
    const double D = 0.1 + 2.0 * (0.5 + 0.5 * U(rng));
    const double v0 = 0.8 * vlim * U(rng), a0 = 0.8 * alim * U(rng);
    const double vt = 0.8 * vlim * U(rng), at = 0.8 * alim * U(rng);
    bool ok = true;
    for (std::size_t i = 0; i < 7; ++i) {
      d[i].pt = d[i].p0 + u[i] * D;
      d[i].v0 = u[i] * v0;
      d[i].a0 = u[i] * a0;
      d[i].vt = u[i] * vt;
      d[i].at = u[i] * at;
      ok = ok && detail::validate(d[i], Interface::Position) == Field::None && inside(d[i]);
    }
    if (!ok) continue;
    for (std::size_t i = 0; i < 7; ++i) test::set_dof(in, i, d[i], true);
    in.synchronization = Synchronization::Phase;
    return;
  }
}

// n problems of a 7-DoF set (not OneDof); fixed seed: the same problem set on every run
inline std::vector<OtgInput<7>> problems(Kind kind, std::size_t n) {
  std::mt19937_64 rng(2024 + static_cast<int>(kind));
  std::vector<OtgInput<7>> v;
  for (std::size_t k = 0; k < n; ++k) {
    OtgInput<7> in;
    if (kind == Kind::Phase) {
      collinear(rng, in);
    } else {
      for (std::size_t i = 0; i < 7; ++i) {
        detail::DofInput d =
            kind == Kind::High ? high_limits(rng) : inside(rng, test::Category::Normal);
        if (kind == Kind::Rest) d.vt = d.at = 0.0;
        test::set_dof(in, i, d, true);
      }
    }
    if (kind == Kind::Velocity) in.control_interface = Interface::Velocity;
    v.push_back(in);
  }
  return v;
}

// n 1-DoF arbitrary problems
inline std::vector<OtgInput<1>> problems_1dof(std::size_t n) {
  std::mt19937_64 rng(2024 + static_cast<int>(Kind::OneDof));
  std::vector<OtgInput<1>> v;
  for (std::size_t k = 0; k < n; ++k) {
    OtgInput<1> in;
    test::set_dof(in, 0, inside(rng, test::Category::Normal), true);
    v.push_back(in);
  }
  return v;
}

inline constexpr std::size_t kProblems = 2000;

}  // namespace trackpick::motion::bench
