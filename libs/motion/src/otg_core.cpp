// Planner over all DoFs: validation, step 1 per DoF, synchronization (time with blocked
// intervals, phase along a straight line, none), step 2, and the velocity interface.
#include "trackpick/motion/otg_core.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::motion {

const char* to_string(Result r) noexcept {
  switch (r) {
    case Result::Working:
      return "working";
    case Result::Finished:
      return "finished";
    case Result::ErrorInvalidInput:
      return "invalid input";
    case Result::ErrorTrajectoryDuration:
      return "trajectory duration beyond 1e7 s";
    case Result::ErrorSynchronization:
      return "synchronization impossible";
    case Result::ErrorNumerical:
      return "numerical failure";
  }
  return "unknown";
}

const char* to_string(Field f) noexcept {
  switch (f) {
    case Field::None:
      return "none";
    case Field::CurrentPosition:
      return "current_position";
    case Field::CurrentVelocity:
      return "current_velocity";
    case Field::CurrentAcceleration:
      return "current_acceleration";
    case Field::TargetPosition:
      return "target_position";
    case Field::TargetVelocity:
      return "target_velocity";
    case Field::TargetAcceleration:
      return "target_acceleration";
    case Field::MaxVelocity:
      return "max_velocity";
    case Field::MinVelocity:
      return "min_velocity";
    case Field::MaxAcceleration:
      return "max_acceleration";
    case Field::MinAcceleration:
      return "min_acceleration";
    case Field::MaxJerk:
      return "max_jerk";
    case Field::MinimumDuration:
      return "minimum_duration";
    case Field::CycleTime:
      return "cycle_time";
  }
  return "unknown";
}

namespace detail {

void brake_position(const DofInput& in, Profile& b, bool inevitable);
int position_step1(const DofInput& in, const KinState& s, Candidate* out, int cap, bool search,
                   bool loops, bool* off_family);
bool position_step2(const DofInput& in, const KinState& s, double T, Candidate& out,
                    bool allow_fallback);

namespace {

constexpr double kMaxDuration = 1e7;

void brake_velocity(const DofInput& in, Profile& b) {
  b.reset(in.p0, in.v0, in.a0);
  if (in.a0 > in.amax) b.push((in.a0 - in.amax) / in.jmax, -in.jmax);
  if (in.a0 < in.amin) b.push((in.amin - in.a0) / in.jmax, in.jmax);
  b.n_brake = b.n;
}

// velocity change (v, a) -> (vt, at) with one vertex or plateau; dir +1: / \ , -1: \ /.
// The vertex solves al^2 = J dv + (a0^2 + at^2)/2; both roots are profiles when they lie above a0
// and at (root -1: the lower vertex, a shallow / \ that is longer than the \ / of the other
// orientation's upper root): both are ends of the realizable durations (between them, and
// beyond the longer, the fixed-duration family may have no profile)
// (every such profile of both orientations, in the order upper roots first, each orientation
// +1 before -1; the vertex equation is solved once per orientation)
int velocity_min(const DofInput& in, const KinState& s, Candidate* out) {
  const double J = in.jmax;
  struct Side {
    double dir, a0, at, dv, A, sq, amx;
    bool real;
  } side[2];
  for (int d = 0; d < 2; ++d) {
    Side& e = side[d];
    e.dir = d == 0 ? 1.0 : -1.0;
    e.a0 = e.dir * s.a;
    e.at = e.dir * in.at;
    e.dv = e.dir * (in.vt - s.v);
    e.A = e.dir > 0 ? in.amax : -in.amin;
    const double q = J * e.dv + (e.a0 * e.a0 + e.at * e.at) / 2.0;
    e.real = !(q < 0.0);
    e.sq = e.real ? std::sqrt(q) : 0.0;
    e.amx = std::max(e.a0, e.at);
  }
  int n = 0;
  for (int r = 0; r < 4; ++r) {
    const Side& e = side[r % 2];
    if (!e.real) continue;
    const bool lower = r >= 2;
    const double al = lower ? -e.sq : e.sq;
    if (al < e.amx - 1e-12 * (1.0 + std::abs(al))) continue;
    if (lower && !(al < 0.0)) continue;  // a double root is the upper one
    const double a0 = e.a0, at = e.at, A = e.A;
    Candidate& c = out[n];
    c.clear();
    if (al > A) {
      c.t[0] = (A - a0) / J;
      c.t[1] = (e.dv - (2 * A * A - a0 * a0 - at * at) / (2 * J)) / A;
      c.t[2] = (A - at) / J;
    } else {
      c.t[0] = std::max(0.0, (al - a0) / J);
      c.t[2] = std::max(0.0, (al - at) / J);
    }
    if (c.t[1] < 0.0) continue;
    c.j[0] = e.dir * J;
    c.j[2] = -e.dir * J;
    c.duration = c.t[0] + c.t[1] + c.t[2];
    ++n;
  }
  return n;
}

// fixed duration T: ramp a0 -> alpha (jerk sign s1), plateau, ramp alpha -> at (sign s2)
bool velocity_fixed(const DofInput& in, const KinState& s, double T, Candidate& out) {
  const double J = in.jmax, a0 = s.a, at = in.at, dv = in.vt - s.v;
  const double tol = 1e-12 * (1.0 + T);
  for (int combo = 0; combo < 4; ++combo) {
    const double s1 = (combo & 1) ? -1.0 : 1.0, s2 = (combo & 2) ? -1.0 : 1.0;
    // dv = s1 (al^2 - a0^2)/2J + al t2 + s2 (at^2 - al^2)/2J, t2 = T - s1 (al - a0)/J - s2 (at -
    // al)/J
    const double qa = (s2 - s1) / (2.0 * J);
    const double qb = T + s1 * a0 / J - s2 * at / J;
    const double qc = -s1 * a0 * a0 / (2.0 * J) + s2 * at * at / (2.0 * J) - dv;
    double roots[2];
    int nr = 0;
    if (qa == 0.0) {
      if (qb != 0.0) roots[nr++] = -qc / qb;
    } else {
      double disc = qb * qb - 4.0 * qa * qc;
      if (disc < 0.0 && disc > -1e-12 * (qb * qb + std::abs(4.0 * qa * qc))) disc = 0.0;
      if (disc < 0.0) continue;
      const double sq = std::sqrt(disc);
      const double q = -0.5 * (qb + (qb >= 0 ? sq : -sq));
      roots[nr++] = q / qa;
      if (q != 0.0) roots[nr++] = qc / q;
    }
    for (int k = 0; k < nr; ++k) {
      const double al = roots[k];
      if (al > in.amax * (1 + 1e-12) || al < in.amin * (1 + 1e-12)) continue;
      const double t1 = s1 * (al - a0) / J, t3 = s2 * (at - al) / J, t2 = T - t1 - t3;
      if (t1 < -tol || t3 < -tol || t2 < -tol) continue;
      out.clear();
      out.t = {std::max(0.0, t1), std::max(0.0, t2), std::max(0.0, t3), 0, 0, 0, 0};
      out.j = {s1 * J, 0.0, s2 * J, 0, 0, 0, 0};
      out.duration = T;
      // verify (the clamping of tiny negative phases must not move the final state), integrated
      // as Profile::push does, without a Profile's zeroed storage
      double p = 0.0, v = s.v, a = s.a;
      for (int i = 0; i < 3; ++i) {
        if (out.t[i] > 0.0) integrate_phase(p, v, a, out.t[i], out.j[i], p, v, a);
      }
      if (std::abs(v - in.vt) > 1e-9 * (1 + std::abs(in.vt)) ||
          std::abs(a - in.at) > 1e-11 * (1 + std::abs(in.at)))
        continue;
      return true;
    }
  }
  return false;
}

// brake prefix, then the candidate's phases (only the used part of the brake is copied: nothing
// reads a profile beyond its n phases); a candidate's integrated end states are copied, with the
// duration summed in Profile::push()'s order (the same bits)
void build(const Profile& brake, const Candidate& c, Profile& out) {
  out.reset(brake.p[0], brake.v[0], brake.a[0]);
  for (std::size_t k = 0; k < brake.n; ++k) {
    out.t[k] = brake.t[k];
    out.j[k] = brake.j[k];
    out.p[k + 1] = brake.p[k + 1];
    out.v[k + 1] = brake.v[k + 1];
    out.a[k + 1] = brake.a[k + 1];
  }
  out.n = brake.n;
  out.n_brake = brake.n_brake;
  out.duration = brake.duration;
  if (c.orient == 0.0) {
    for (int i = 0; i < 7; ++i) out.push(c.t[i], c.j[i]);
    return;
  }
  std::size_t n = brake.n;
  double duration = brake.duration;
  const double o = c.orient;
  for (int i = 0; i < 7; ++i) {
    const double dt = c.t[i];
    if (!(dt > 0.0)) continue;
    out.t[n] = dt;
    out.j[n] = c.j[i];
    out.p[n + 1] = o * c.pe[i];
    out.v[n + 1] = o * c.ve[i];
    out.a[n + 1] = o * c.ae[i];
    duration += dt;
    ++n;
  }
  out.n = n;
  out.duration = duration;
}

bool finite(double x) { return std::isfinite(x); }

}  // namespace

Field validate(const DofInput& in, Interface interface) noexcept {
  if (!finite(in.p0)) return Field::CurrentPosition;
  if (!finite(in.v0)) return Field::CurrentVelocity;
  if (!finite(in.a0)) return Field::CurrentAcceleration;
  if (!finite(in.pt) && interface == Interface::Position) return Field::TargetPosition;
  if (!finite(in.vt)) return Field::TargetVelocity;
  if (!finite(in.at)) return Field::TargetAcceleration;
  if (!finite(in.vmax) || !(in.vmax > 0.0)) return Field::MaxVelocity;
  if (!finite(in.vmin) || !(in.vmin < 0.0)) return Field::MinVelocity;
  if (!finite(in.amax) || !(in.amax > 0.0)) return Field::MaxAcceleration;
  if (!finite(in.amin) || !(in.amin < 0.0)) return Field::MinAcceleration;
  if (!finite(in.jmax) || !(in.jmax > 0.0)) return Field::MaxJerk;
  if (in.vt > in.vmax || in.vt < in.vmin) return Field::TargetVelocity;
  if (in.at > in.amax || in.at < in.amin) return Field::TargetAcceleration;
  if (interface == Interface::Position) {
    // the target must be reachable without crossing a velocity limit: arriving with a > 0
    // means coming from a lower velocity, at least vt - at^2 / 2j
    const double dv = in.at * in.at / (2.0 * in.jmax);
    if (in.at > 0.0 && in.vt - dv < in.vmin - 1e-12 * (1.0 - in.vmin))
      return Field::TargetAcceleration;
    if (in.at < 0.0 && in.vt + dv > in.vmax + 1e-12 * (1.0 + in.vmax))
      return Field::TargetAcceleration;
  }
  return Field::None;
}

namespace {

// extra boundary durations of the velocity interface: plateau at the start or target level
int velocity_boundaries(const DofInput& in, const KinState& s, double* out, int cap) {
  const double J = in.jmax, a0 = s.a, at = in.at, dv = in.vt - s.v;
  int n = 0;
  for (int k = 0; k < 2 && n < cap; ++k) {
    const double sg = k == 0 ? 1.0 : -1.0;
    const double ramp = std::abs(at - a0) / J;
    const double sr = at >= a0 ? 1.0 : -1.0;
    (void)sg;
    if (k == 0 && a0 != 0.0) {  // plateau at a0, then ramp to at
      const double t2 = (dv - sr * (at * at - a0 * a0) / (2 * J)) / a0;
      if (t2 >= 0.0) out[n++] = t2 + ramp;
    }
    if (k == 1 && at != 0.0) {  // ramp to at, then plateau at at
      const double t2 = (dv - sr * (at * at - a0 * a0) / (2 * J)) / at;
      if (t2 >= 0.0) out[n++] = t2 + ramp;
    }
  }
  return n;
}

// The velocity interface's realizable durations without solving for a profile. A profile of
// duration T ramps to a level al, holds it for t2 = T - t1 - t3 and ramps to at, so al ranges
// over |al - a0| + |al - at| <= J T within [amin, amax], and the velocity change is
//   dv(al) = al T - (al - a0) |al - a0| / 2J - (al - at) |al - at| / 2J,
// whose derivative is t2 >= 0: non-decreasing, so the reachable changes are [dv(L), dv(U)].
// Returns +1 (realizable), -1 (not), 0 (within rounding of an end: left to the fixed-duration
// solve, whose verification decides there).
int velocity_realizable(const DofInput& in, const KinState& s, double T) {
  const double J = in.jmax, a0 = s.a, at = in.at, dv = in.vt - s.v;
  const double spread = std::abs(at - a0), jt = J * T;
  const double amag = std::max(in.amax, -in.amin) + std::abs(a0) + std::abs(at);
  if (std::abs(jt - spread) <= 1e-9 * (amag + jt)) return 0;
  if (jt < spread) return -1;
  const double L = std::max(in.amin, 0.5 * (a0 + at - jt));
  const double U = std::min(in.amax, 0.5 * (a0 + at + jt));
  if (L > U) return -1;
  auto dv_of = [&](double al) {
    return al * T - ((al - a0) * std::abs(al - a0) + (al - at) * std::abs(al - at)) / (2.0 * J);
  };
  const double lo = dv_of(L), hi = dv_of(U);
  const double tol = 1e-9 * (1.0 + std::abs(in.vt) + std::abs(s.v) + amag * T);
  if (dv < lo - tol || dv > hi + tol) return -1;
  if (dv > lo + tol && dv < hi - tol) return 1;
  return 0;
}

// the velocity interface's profile of duration T from the same monotone dv(al): the piece
// between the breakpoints a0 and at that holds dv, where dv(al) is one quadratic (false when
// none or when the verification fails: velocity_fixed() then tries every shape)
bool velocity_fixed_monotone(const DofInput& in, const KinState& s, double T, Candidate& out) {
  const double J = in.jmax, a0 = s.a, at = in.at, dv = in.vt - s.v, jt = J * T;
  if (jt < std::abs(at - a0)) return false;
  double p[4];
  int np = 0;
  p[np++] = std::max(in.amin, 0.5 * (a0 + at - jt));
  const double U = std::min(in.amax, 0.5 * (a0 + at + jt));
  const double b1 = std::min(a0, at), b2 = std::max(a0, at);
  if (b1 > p[0] && b1 < U) p[np++] = b1;
  if (b2 > p[np - 1] && b2 < U) p[np++] = b2;
  p[np++] = U;
  if (!(p[0] <= U)) return false;
  auto dv_of = [&](double al) {
    return al * T - ((al - a0) * std::abs(al - a0) + (al - at) * std::abs(al - at)) / (2.0 * J);
  };
  double f_lo = dv_of(p[0]);
  if (dv < f_lo) return false;
  for (int k = 0; k + 1 < np; ++k) {
    const double f_hi = dv_of(p[k + 1]);
    if (dv > f_hi && k + 2 < np) {
      f_lo = f_hi;
      continue;
    }
    if (dv > f_hi) return false;
    // dv(al) = al T - s1 (al - a0)^2 / 2J - s2 (al - at)^2 / 2J on this piece
    const double m = 0.5 * (p[k] + p[k + 1]);
    const double s1 = m > a0 ? 1.0 : -1.0, s2 = m > at ? 1.0 : -1.0;
    const double qa = -(s1 + s2) / (2.0 * J), qb = T + (s1 * a0 + s2 * at) / J;
    const double qc = -(s1 * a0 * a0 + s2 * at * at) / (2.0 * J) - dv;
    double al;
    if (qa == 0.0) {
      al = -qc / qb;
    } else {
      const double disc = std::max(0.0, qb * qb - 4.0 * qa * qc);
      const double q = -0.5 * (qb + (qb >= 0 ? std::sqrt(disc) : -std::sqrt(disc)));
      const double r1 = q / qa, r2 = q != 0.0 ? qc / q : r1;
      // the root on this piece (dv is monotone: one there)
      al = std::abs(r1 - m) <= std::abs(r2 - m) ? r1 : r2;
    }
    al = std::clamp(al, p[k], p[k + 1]);
    const double t1 = std::abs(al - a0) / J, t3 = std::abs(at - al) / J;
    const double t2 = T - t1 - t3;
    if (t2 < -1e-12 * (1.0 + T)) return false;
    out.clear();
    out.t = {t1, std::max(0.0, t2), t3, 0, 0, 0, 0};
    out.j = {al >= a0 ? J : -J, 0.0, at >= al ? J : -J, 0, 0, 0, 0};
    out.duration = T;
    double pp = 0.0, v = s.v, a = s.a;
    for (int i = 0; i < 3; ++i) {
      if (out.t[i] > 0.0) integrate_phase(pp, v, a, out.t[i], out.j[i], pp, v, a);
    }
    return std::abs(v - in.vt) <= 1e-9 * (1 + std::abs(in.vt)) &&
           std::abs(a - in.at) <= 1e-11 * (1 + std::abs(in.at));
  }
  return false;
}

bool fixed_duration(const DofInput& in, Interface interface, const KinState& s, double T,
                    Candidate& c, bool allow_fallback) {
  if (interface == Interface::Position) return position_step2(in, s, T, c, allow_fallback);
  return velocity_fixed_monotone(in, s, T, c) || velocity_fixed(in, s, T, c);
}

}  // namespace

namespace {

// durations this close to an extremal profile's are realized by that profile: minima of
// different DoFs (or of a re-plan) that agree up to the solver's rounding must not be told apart
constexpr double match_tol(double T) { return 1e-10 + 1e-12 * T; }

// sorts candidates by duration and drops duplicates; returns the new count. An insertion sort
// (what std::sort does for the few candidates a DoF has, the same order), but a candidate already
// in place is not moved out and back: most arrive nearly sorted
int sort_unique(Candidate* c, int n) {
  for (int i = 1; i < n; ++i) {
    if (!(c[i].duration < c[i - 1].duration)) continue;
    const Candidate x = c[i];
    int k = i;
    for (; k > 0 && x.duration < c[k - 1].duration; --k) c[k] = c[k - 1];
    c[k] = x;
  }
  int m = n > 0 ? 1 : 0;
  for (int i = 1; i < n; ++i) {
    if (c[i].duration - c[m - 1].duration > 1e-9 * (1.0 + c[i].duration)) {
      if (m != i) c[m] = c[i];
      ++m;
    }
  }
  return m;
}

void add_blocked(DofWork& w, double lo, double hi) {
  if (w.n_blocked > 0 && std::abs(w.blocked_hi[w.n_blocked - 1] - lo) <= 1e-12 * (1 + lo)) {
    w.blocked_hi[w.n_blocked - 1] = hi;  // merge adjacent blocked pieces
  } else if (w.n_blocked < DofWork::kMaxBlocked) {
    w.blocked_lo[w.n_blocked] = lo;
    w.blocked_hi[w.n_blocked] = hi;
    ++w.n_blocked;
  }
}

// the realizable durations are intervals whose ends are extremal profiles (or boundary
// durations); an interval between two consecutive ends is blocked when its midpoint is not
// realizable. tb: brake duration before the part starting in state s. off_family: a candidate
// the families missed was added (a single ramp), so their count no longer tells the alternation:
// every gap is checked.
void blocked_between(const DofInput& in, Interface interface, const KinState& s, double tb,
                     const Candidate* cand, int m, const double* bounds, int n_bound, bool bounded,
                     bool off_family, DofWork& w) {
  int first = 0;
  if (interface == Interface::Position && m > 1 && cand[0].duration == 0.0) {
    // on a moving target: zero duration, or a loop back to the same state (none shorter than
    // the shortest loop)
    add_blocked(w, tb, tb + cand[1].duration);
    first = 1;
  }
  if (interface == Interface::Position && !off_family && ((m - first) % 2 == 1 || bounded)) {
    // the position interface's extremal durations alternate: the realizable set is
    // [d0, d1] u [d2, d3] u ... u [d_last, inf) (bounded: ends at the last), so (d1, d2),
    // (d3, d4), ... are blocked
    for (int i = first + 1; i + 1 < m; i += 2) {
      add_blocked(w, tb + cand[i].duration, tb + cand[i + 1].duration);
    }
    return;
  }
  // the candidates are sorted: the few boundary durations are inserted into their order
  double ends[DofWork::kMaxCand + 4];
  int ne = 0;
  for (int i = first; i < m; ++i) ends[ne++] = cand[i].duration;
  for (int i = 0; i < n_bound; ++i) {
    if (!(bounds[i] > cand[0].duration)) continue;
    int k = ne++;
    for (; k > 0 && bounds[i] < ends[k - 1]; --k) ends[k] = ends[k - 1];
    ends[k] = bounds[i];
  }
  for (int i = 0; i + 1 < ne; ++i) {
    const double lo = ends[i], hi = ends[i + 1];
    if (hi - lo <= 1e-9 * (1.0 + hi)) continue;
    const double mid = 0.5 * (lo + hi);
    const int known = interface == Interface::Velocity ? velocity_realizable(in, s, mid) : 0;
    if (known > 0) continue;
    Candidate c;
    if (known < 0 || !fixed_duration(in, interface, s, mid, c, true))
      add_blocked(w, tb + lo, tb + hi);
  }
}

bool match_or_solve(const DofInput& in, Interface interface, const Profile& brake,
                    const Candidate* cand, int n, double total, Profile& out) {
  const double T = total - brake.duration;
  if (T < -1e-12) return false;
  for (int i = 0; i < n; ++i) {
    if (std::abs(cand[i].duration - T) <= match_tol(T)) {
      build(brake, cand[i], out);
      return true;
    }
  }
  Candidate c;
  if (!fixed_duration(in, interface, brake.end(), std::max(T, 0.0), c, true)) return false;
  build(brake, c, out);
  return true;
}

// a start inside the limits from which ramping a to zero at full jerk ends within the velocity
// limits: brake_position() pushes nothing for it even when every overshoot counts (its tests
// carry tolerances on top of these), so the alternative brake of a start that only looks like
// overshooting is empty and need not be built
bool brake_free(const DofInput& in) {
  if (!(in.a0 <= in.amax && in.a0 >= in.amin && in.v0 <= in.vmax && in.v0 >= in.vmin)) return false;
  const double vz = in.a0 * in.a0 / (2.0 * in.jmax);
  if (in.a0 > 0.0) return in.v0 + vz <= in.vmax;
  if (in.a0 < 0.0) return in.v0 - vz >= in.vmin;
  return true;
}

}  // namespace

bool step1(const DofInput& in_raw, Interface interface, DofWork& w, bool blocked) noexcept {
  // a state on a limit up to rounding (e.g. fed back from a plateau at the limit) is on it: a
  // 1e-16 excess must not start a brake prefix
  DofInput in = in_raw;
  auto snap = [](double& x, double lo, double hi) {
    const double tol = 1e-12 * (1.0 + std::max(hi, -lo));
    if (x > hi && x <= hi + tol) x = hi;
    if (x < lo && x >= lo - tol) x = lo;
  };
  snap(in.a0, in.amin, in.amax);
  if (interface == Interface::Position) snap(in.v0, in.vmin, in.vmax);
  w.n_cand = 0;
  w.n_blocked = 0;
  w.has_alt = false;
  w.n_alt = 0;
  if (interface == Interface::Position) {
    // brake only where the start is outside the limits; a velocity overshoot that looks
    // inevitable may still be avoided by reaching the target first, so that brake comes second
    if (brake_free(in)) {
      w.brake.reset(in.p0, in.v0, in.a0);
    } else {
      brake_position(in, w.brake, false);
    }
  } else {
    brake_velocity(in, w.brake);
  }
  KinState s = w.brake.end();
  bool off_family = false, alt_off_family = false;
  int n_bound = 0;  // boundary durations that are not profiles themselves (velocity interface)
  double bounds[4];
  if (interface == Interface::Position) {
    w.n_cand = position_step1(in, s, w.cand.data(), DofWork::kMaxCand, true, blocked, &off_family);
    if (w.n_cand == 0) {
      brake_position(in, w.brake, true);
      s = w.brake.end();
      w.n_cand =
          position_step1(in, s, w.cand.data(), DofWork::kMaxCand, true, blocked, &off_family);
    } else if (blocked && !brake_free(in)) {
      // direct motions that avoid an inevitable-looking overshoot keep a > 0 throughout and so
      // are bounded in duration; longer durations need the brake first
      brake_position(in, w.alt_brake, true);
      if (w.alt_brake.n > w.brake.n) {
        w.n_alt = position_step1(in, w.alt_brake.end(), w.alt_cand.data(), DofWork::kMaxCand, false,
                                 true, &alt_off_family);
        // the brake ends on a velocity limit with a != 0, where the families' roots can sit on a
        // domain end: then the fixed-duration search finds the minimum
        if (w.n_alt == 0)
          w.n_alt = position_step1(in, w.alt_brake.end(), w.alt_cand.data(), DofWork::kMaxCand,
                                   true, true, &alt_off_family);
        w.n_alt = sort_unique(w.alt_cand.data(), w.n_alt);
        w.has_alt = w.n_alt > 0;
      }
    }
  } else {
    static_assert(DofWork::kMaxCand >= 4);  // both roots of both orientations
    w.n_cand = velocity_min(in, s, w.cand.data());
    n_bound = velocity_boundaries(in, s, bounds, 4);
  }
  if (w.n_cand == 0) return false;
  const int m = w.n_cand = sort_unique(w.cand.data(), w.n_cand);
  const double tb = w.brake.duration;
  w.t_min = tb + w.cand[0].duration;
  if (blocked)
    blocked_between(in, interface, s, tb, w.cand.data(), m, bounds, n_bound, w.has_alt, off_family,
                    w);
  if (w.has_alt) {
    const double last = tb + w.cand[m - 1].duration;
    const double tba = w.alt_brake.duration;
    const double alt_min = tba + w.alt_cand[0].duration;
    w.alt_from = std::min(last, alt_min);
    if (alt_min > last * (1 + 1e-12)) add_blocked(w, last, alt_min);
    blocked_between(in, interface, w.alt_brake.end(), tba, w.alt_cand.data(), w.n_alt, bounds, 0,
                    false, alt_off_family, w);
  }
  return true;
}

bool step2(const DofInput& in, Interface interface, const DofWork& w, double total,
           Profile& out) noexcept {
  if (match_or_solve(in, interface, w.brake, w.cand.data(), w.n_cand, total, out)) return true;
  return w.has_alt && total >= w.alt_from * (1 - 1e-12) &&
         match_or_solve(in, interface, w.alt_brake, w.alt_cand.data(), w.n_alt, total, out);
}

namespace {

double next_realizable(const DofWork* work, std::size_t n, double T, const PlanOptions& opt) {
  for (int iter = 0; iter < 64; ++iter) {
    if (opt.discrete) T = std::ceil(T / opt.cycle - 1e-9) * opt.cycle;
    bool moved = false;
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < work[i].n_blocked; ++k) {
        // within rounding of an end, the end's own extremal profile realizes T (matched in
        // step 2 with the same tolerance): DoFs that reach equal minima by different arithmetic
        // must not jump over a blocked interval
        const double lo = work[i].blocked_lo[k], hi = work[i].blocked_hi[k];
        if (T > lo + match_tol(lo) && T < hi - match_tol(hi)) {
          T = work[i].blocked_hi[k];
          moved = true;
        }
      }
    }
    if (!moved) break;
  }
  return T;
}

// phase synchronization: one 1-D problem along the line through start and target
bool plan_phase(const DofInput* in, std::size_t n, const PlanOptions& opt, Profile* out,
                double& duration) {
  if (n < 2) return false;
  // reference direction
  auto norm_of = [&](auto get) {
    double s = 0.0;
    for (std::size_t i = 0; i < n; ++i) s += get(i) * get(i);
    return std::sqrt(s);
  };
  auto dp = [&](std::size_t i) {
    return opt.interface == Interface::Position ? in[i].pt - in[i].p0 : 0.0;
  };
  auto v0 = [&](std::size_t i) { return in[i].v0; };
  auto a0 = [&](std::size_t i) { return in[i].a0; };
  auto vt = [&](std::size_t i) { return in[i].vt; };
  auto at = [&](std::size_t i) { return in[i].at; };
  auto dvv = [&](std::size_t i) { return in[i].vt - in[i].v0; };
  double ref[64];
  if (n > 64) return false;
  double rn = opt.interface == Interface::Position ? norm_of(dp) : norm_of(dvv);
  if (rn <= 1e-12) return false;
  for (std::size_t i = 0; i < n; ++i) {
    ref[i] = (opt.interface == Interface::Position ? dp(i) : dvv(i)) / rn;
  }
  auto collinear = [&](auto get, double& proj) {
    proj = 0.0;
    for (std::size_t i = 0; i < n; ++i) proj += get(i) * ref[i];
    double dev = 0.0, mag = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      dev = std::max(dev, std::abs(get(i) - proj * ref[i]));
      mag = std::max(mag, std::abs(get(i)));
    }
    return dev <= 1e-12 * (1.0 + mag);
  };
  DofInput L{};
  double pv0, pa0, pvt, pat;
  if (!collinear(v0, pv0) || !collinear(a0, pa0) || !collinear(vt, pvt) || !collinear(at, pat))
    return false;
  L.p0 = 0.0;
  L.pt = opt.interface == Interface::Position ? rn : 0.0;
  L.v0 = pv0;
  L.a0 = pa0;
  L.vt = pvt;
  L.at = pat;
  L.vmax = L.amax = L.jmax = HUGE_VAL;
  L.vmin = L.amin = -HUGE_VAL;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = ref[i];
    if (std::abs(u) < 1e-300) continue;
    const double hi_v = u > 0 ? in[i].vmax / u : in[i].vmin / u;
    const double lo_v = u > 0 ? in[i].vmin / u : in[i].vmax / u;
    const double hi_a = u > 0 ? in[i].amax / u : in[i].amin / u;
    const double lo_a = u > 0 ? in[i].amin / u : in[i].amax / u;
    L.vmax = std::min(L.vmax, hi_v);
    L.vmin = std::max(L.vmin, lo_v);
    L.amax = std::min(L.amax, hi_a);
    L.amin = std::max(L.amin, lo_a);
    L.jmax = std::min(L.jmax, in[i].jmax / std::abs(u));
  }
  if (validate(L, opt.interface) != Field::None) return false;
  // the line's own work (on the stack: copying DoF 0's work aside and back cost more)
  DofWork wl;
  if (!step1(L, opt.interface, wl)) return false;
  double T = std::max(wl.t_min, opt.min_duration);
  T = next_realizable(&wl, 1, T, opt);
  Profile line;
  if (!step2(L, opt.interface, wl, T, line)) return false;
  for (std::size_t i = 0; i < n; ++i) {
    out[i].reset(in[i].p0, in[i].v0, in[i].a0);
    for (std::size_t k = 0; k < line.n; ++k) out[i].push(line.t[k], ref[i] * line.j[k]);
    out[i].n_brake = line.n_brake;
    // collinear but with components whose start is not on the scaled line (e.g. v0_i != u_i v0)
    const KinState e = out[i].end();
    if (opt.interface == Interface::Position &&
        std::abs(e.p - in[i].pt) > 1e-9 * (1 + std::abs(in[i].pt)))
      return false;
  }
  duration = line.duration;
  return true;
}

}  // namespace

Result plan(const DofInput* in, std::size_t n, const PlanOptions& opt, DofWork* work, Profile* out,
            double* independent, double& duration, OtgError& err) noexcept {
  err = {};
  duration = 0.0;
  if (!(opt.cycle > 0.0) || !std::isfinite(opt.cycle)) {
    err.field = Field::CycleTime;
    return Result::ErrorInvalidInput;
  }
  if (!std::isfinite(opt.min_duration) || opt.min_duration < 0.0) {
    err.field = Field::MinimumDuration;
    return Result::ErrorInvalidInput;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Field f = validate(in[i], opt.interface);
    if (f != Field::None) {
      err.dof = static_cast<int>(i);
      err.field = f;
      return Result::ErrorInvalidInput;
    }
  }
  double T = opt.min_duration;
  for (std::size_t i = 0; i < n; ++i) {
    const bool need_blocked = n > 1 && opt.sync != Synchronization::None;
    if (!step1(in[i], opt.interface, work[i], need_blocked)) {
      err.dof = static_cast<int>(i);
      return Result::ErrorNumerical;
    }
    independent[i] = work[i].t_min;
    T = std::max(T, work[i].t_min);
  }
  if (T > kMaxDuration) return Result::ErrorTrajectoryDuration;
  if (opt.sync == Synchronization::None) {
    for (std::size_t i = 0; i < n; ++i) {
      double Ti = std::max(work[i].t_min, opt.min_duration);
      if (opt.discrete) Ti = next_realizable(&work[i], 1, Ti, opt);  // (no blocked intervals)
      if (!step2(in[i], opt.interface, work[i], Ti, out[i])) {
        err.dof = static_cast<int>(i);
        return Result::ErrorNumerical;
      }
      duration = std::max(duration, out[i].duration);
    }
    return Result::Working;
  }
  if (opt.sync == Synchronization::Phase && plan_phase(in, n, opt, out, duration)) {
    return Result::Working;
  }
  // time synchronization: the smallest common realizable duration; if a DoF's step 2 still
  // fails there (numerically), try the next candidate durations of all DoFs (a single DoF has no
  // blocked intervals: without discretization its minimum is realizable as it is)
  if (n > 1 || opt.discrete) T = next_realizable(work, n, T, opt);
  for (int attempt = 0; attempt < 8; ++attempt) {
    std::size_t failed = n;
    for (std::size_t i = 0; i < n; ++i) {
      if (!step2(in[i], opt.interface, work[i], T, out[i])) {
        failed = i;
        break;
      }
    }
    if (failed == n) {
      duration = T;
      return Result::Working;
    }
    err.dof = static_cast<int>(failed);
    // next larger candidate duration of any DoF
    double next = HUGE_VAL;
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < work[i].n_cand; ++k) {
        const double d = work[i].brake.duration + work[i].cand[k].duration;
        if (d > T * (1 + 1e-12) + 1e-12) next = std::min(next, d);
      }
    }
    if (!std::isfinite(next)) break;
    T = next_realizable(work, n, next, opt);
  }
  return Result::ErrorSynchronization;
}

}  // namespace detail
}  // namespace trackpick::motion
