#pragma once
/// @file One DoF of a jerk-limited trajectory: a sequence of constant-jerk phases (an optional
/// brake prefix that brings an out-of-limit start back inside the limits, then up to seven
/// phases of the time-optimal or time-synchronized profile). Real-time safe: fixed storage.
#include <array>
#include <cmath>
#include <cstddef>

namespace trackpick::motion {

/// Kinematic state of one DoF [m or rad, /s, /s^2, /s^3].
struct KinState {
  double p = 0.0, v = 0.0, a = 0.0, j = 0.0;
};

/// Position extremum of one DoF over a trajectory, with the times it is reached [s].
struct PositionExtrema {
  double min = 0.0, max = 0.0, t_min = 0.0, t_max = 0.0;
};

/// End state of one constant-jerk phase of length dt from (p0, v0, a0); the one integration
/// every profile and candidate check uses (bitwise the same everywhere). An end acceleration
/// within the rounding of a0 + jerk dt is zero: a ramp that ends a profile's acceleration (e.g.
/// before a cruise) must not leave 1e-13 that a following hour-long phase integrates into a
/// position error of 1e-4.
inline void integrate_phase(double p0, double v0, double a0, double dt, double jerk, double& p1,
                            double& v1, double& a1) noexcept {
  a1 = a0 + jerk * dt;
  if (std::abs(a1) <= 4e-16 * (std::abs(a0) + std::abs(jerk * dt))) a1 = 0.0;
  v1 = v0 + dt * (a0 + dt * jerk / 2.0);
  p1 = p0 + dt * (v0 + dt * (a0 / 2.0 + dt * jerk / 6.0));
}

/// Piecewise-constant-jerk trajectory of one DoF. Times are relative to the trajectory start.
struct Profile {
  static constexpr std::size_t kMaxPhases = 12;
  std::array<double, kMaxPhases> t{};      ///< phase durations [s]
  std::array<double, kMaxPhases> j{};      ///< phase jerks [/s^3]
  std::array<double, kMaxPhases + 1> p{};  ///< position at each phase start (last = end)
  std::array<double, kMaxPhases + 1> v{};  ///< velocity at each phase start
  std::array<double, kMaxPhases + 1> a{};  ///< acceleration at each phase start
  std::size_t n = 0;                       ///< number of phases
  std::size_t n_brake = 0;                 ///< leading phases that brake an out-of-limit start
  double duration = 0.0;                   ///< total duration [s]

  /// Resets to an empty profile starting at (p0, v0, a0).
  void reset(double p0, double v0, double a0) noexcept {
    n = 0;
    n_brake = 0;
    duration = 0.0;
    p[0] = p0;
    v[0] = v0;
    a[0] = a0;
  }
  /// Appends a phase (ignored when dt <= 0) and integrates its end state.
  void push(double dt, double jerk) noexcept {
    if (!(dt > 0.0) || n >= kMaxPhases) return;
    t[n] = dt;
    j[n] = jerk;
    integrate_phase(p[n], v[n], a[n], dt, jerk, p[n + 1], v[n + 1], a[n + 1]);
    duration += dt;
    ++n;
  }
  /// State at time t (clamped to [0, duration]; beyond the end the motion continues with the
  /// final acceleration, as a real axis would, so a and j stay continuous in the sampled output).
  KinState at(double time) const noexcept;
  /// Final state (after all phases).
  KinState end() const noexcept { return {p[n], v[n], a[n], 0.0}; }
  /// Analytic position extrema over [0, duration].
  PositionExtrema position_extrema() const noexcept;
  /// Largest violation of [vmin, vmax] and [amin, amax] after the brake prefix (0 if none), from
  /// analytic per-phase extrema.
  double limit_violation(double vmax, double vmin, double amax, double amin) const noexcept;
};

}  // namespace trackpick::motion
