#pragma once
/// @file Online trajectory generator (Kroeger Type IV class, thesis section 4.4.2): every cycle
/// the input (current state, target state, limits) may change arbitrarily; the output is the
/// next state of a time-optimal, jerk-limited, synchronized motion from the current state.
///
/// Otg<N> (N > 0) stores everything in fixed arrays: update() allocates nothing, throws nothing
/// and takes no lock. Otg<0> takes the DoF count at run time and allocates at construction only
/// (its OtgInput/OtgOutput must be constructed with the same DoF count).
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <type_traits>
#include <vector>

#include "trackpick/common/clock.hpp"
#include "trackpick/motion/otg_core.hpp"
#include "trackpick/motion/profile.hpp"

namespace trackpick::motion {

/// Per-DoF storage: std::array for N > 0, std::vector (sized once) for N == 0.
template <class T, std::size_t N>
using DofArray = std::conditional_t<N == 0, std::vector<T>, std::array<T, N>>;
/// Per-DoF values [SI units].
template <std::size_t N>
using DofVector = DofArray<double, N>;

namespace detail {
template <class T, std::size_t N>
DofArray<T, N> make_dof_array(std::size_t n) {
  if constexpr (N == 0) {
    return std::vector<T>(n);
  } else {
    (void)n;
    return DofArray<T, N>{};
  }
}
}  // namespace detail

/// Input of one OTG call. Limits are symmetric unless min_velocity/min_acceleration are given
/// (then they must be negative). Units: SI (m or rad, s).
template <std::size_t N>
struct OtgInput {
  explicit OtgInput(std::size_t dofs = N)
      : current_position(detail::make_dof_array<double, N>(dofs)),
        current_velocity(current_position),
        current_acceleration(current_position),
        target_position(current_position),
        target_velocity(current_position),
        target_acceleration(current_position),
        max_velocity(current_position),
        max_acceleration(current_position),
        max_jerk(current_position) {}

  DofVector<N> current_position, current_velocity, current_acceleration;
  DofVector<N> target_position, target_velocity, target_acceleration;
  DofVector<N> max_velocity, max_acceleration, max_jerk;
  std::optional<DofVector<N>> min_velocity, min_acceleration;
  Interface control_interface = Interface::Position;
  Synchronization synchronization = Synchronization::Time;
  DurationDiscretization duration_discretization = DurationDiscretization::Continuous;
  std::optional<double> minimum_duration;  ///< [s]

  std::size_t dofs() const noexcept { return current_position.size(); }
  bool operator==(const OtgInput&) const = default;
};

/// A planned multi-DoF trajectory, queryable at any time.
template <std::size_t N>
class Trajectory {
 public:
  explicit Trajectory(std::size_t dofs = N)
      : profiles_(detail::make_dof_array<Profile, N>(dofs)),
        independent_(detail::make_dof_array<double, N>(dofs)) {}

  /// Duration [s] (all DoFs end together unless synchronization is None).
  double duration() const noexcept { return duration_; }
  /// Each DoF's own minimum duration [s] (as if it moved alone).
  const DofVector<N>& independent_min_durations() const noexcept { return independent_; }
  /// State of every DoF at time t [s] from the trajectory start. Real-time safe.
  void at_time(double t, DofVector<N>& p, DofVector<N>& v, DofVector<N>& a,
               DofVector<N>& j) const noexcept {
    for (std::size_t i = 0; i < profiles_.size(); ++i) {
      const KinState s = profiles_[i].at(t);
      p[i] = s.p;
      v[i] = s.v;
      a[i] = s.a;
      j[i] = s.j;
    }
  }
  /// Position extrema of DoF i over the whole trajectory (to check position limits).
  PositionExtrema position_extrema(std::size_t i) const noexcept {
    return profiles_[i].position_extrema();
  }
  /// Phase list of DoF i.
  const Profile& profile(std::size_t i) const noexcept { return profiles_[i]; }
  std::size_t dofs() const noexcept { return profiles_.size(); }

 private:
  template <std::size_t M>
  friend class Otg;
  DofArray<Profile, N> profiles_;
  DofVector<N> independent_;
  double duration_ = 0.0;
};

/// Output of one OTG call: the state at t + dt and the whole trajectory.
template <std::size_t N>
struct OtgOutput {
  explicit OtgOutput(std::size_t dofs = N)
      : new_position(detail::make_dof_array<double, N>(dofs)),
        new_velocity(new_position),
        new_acceleration(new_position),
        new_jerk(new_position),
        trajectory(dofs) {}

  DofVector<N> new_position, new_velocity, new_acceleration, new_jerk;
  double time = 0.0;                     ///< time on the current trajectory [s]
  bool new_calculation = false;          ///< the input changed and a new trajectory was planned
  double calculation_duration_us = 0.0;  ///< this call's own calculation time [us]
  Trajectory<N> trajectory;
  OtgError error;  ///< DoF and field of an invalid input

  /// Copies the new state into the input's current state (feeding the output back).
  void pass_to_input(OtgInput<N>& in) const noexcept {
    for (std::size_t i = 0; i < new_position.size(); ++i) {
      in.current_position[i] = new_position[i];
      in.current_velocity[i] = new_velocity[i];
      in.current_acceleration[i] = new_acceleration[i];
    }
  }
};

/// The online trajectory generator for N DoFs (N == 0: DoF count given at run time).
template <std::size_t N>
class Otg {
 public:
  /// @param cycle_s control cycle [s], > 0.
  explicit Otg(double cycle_s) requires(N > 0) : cycle_(cycle_s), last_(N) {}
  /// Run-time DoF count; allocates here only.
  Otg(std::size_t dofs, double cycle_s) requires(N == 0)
      : cycle_(cycle_s), work_(dofs), in_(dofs), last_(dofs) {}

  /// Plans a trajectory from the input's current state (offline use). Real-time safe.
  [[nodiscard]] Result calculate(const OtgInput<N>& in, Trajectory<N>& traj,
                                 OtgError& err) noexcept {
    const std::size_t n = in.dofs();
    if (n != work_.size() || traj.dofs() != n) {
      err = {-1, Field::None};
      return Result::ErrorInvalidInput;
    }
    for (std::size_t i = 0; i < n; ++i) {
      detail::DofInput& d = in_[i];
      d.p0 = in.current_position[i];
      d.v0 = in.current_velocity[i];
      d.a0 = in.current_acceleration[i];
      d.pt = in.control_interface == Interface::Position ? in.target_position[i] : 0.0;
      d.vt = in.target_velocity[i];
      d.at = in.target_acceleration[i];
      d.vmax = in.max_velocity[i];
      d.vmin = in.min_velocity ? (*in.min_velocity)[i] : -in.max_velocity[i];
      d.amax = in.max_acceleration[i];
      d.amin = in.min_acceleration ? (*in.min_acceleration)[i] : -in.max_acceleration[i];
      d.jmax = in.max_jerk[i];
      if (in.min_velocity && !((*in.min_velocity)[i] < 0.0)) {
        err = {static_cast<int>(i), Field::MinVelocity};
        return Result::ErrorInvalidInput;
      }
      if (in.min_acceleration && !((*in.min_acceleration)[i] < 0.0)) {
        err = {static_cast<int>(i), Field::MinAcceleration};
        return Result::ErrorInvalidInput;
      }
    }
    detail::PlanOptions opt;
    opt.interface = in.control_interface;
    opt.sync = in.synchronization;
    opt.discrete = in.duration_discretization == DurationDiscretization::Discrete;
    opt.cycle = cycle_;
    opt.min_duration = in.minimum_duration ? *in.minimum_duration : 0.0;
    return detail::plan(in_.data(), n, opt, work_.data(), traj.profiles_.data(),
                        traj.independent_.data(), traj.duration_, err);
  }

  /// One control cycle: re-plans when the input changed, then samples at t + dt.
  /// Real-time safe for N > 0 (no allocation, exception or lock).
  [[nodiscard]] Result update(const OtgInput<N>& in, OtgOutput<N>& out) noexcept {
    const Stopwatch sw;
    out.new_calculation = false;
    if (!have_last_ || !(in == last_)) {
      const Result r = calculate(in, out.trajectory, out.error);
      if (is_error(r)) {
        have_last_ = false;
        out.calculation_duration_us = sw.micros();
        return r;
      }
      last_ = in;
      have_last_ = true;
      out.time = 0.0;
      out.new_calculation = true;
    }
    out.time += cycle_;
    out.trajectory.at_time(out.time, out.new_position, out.new_velocity, out.new_acceleration,
                           out.new_jerk);
    // the fed-back state is "the same input": no re-planning while following the trajectory
    out.pass_to_input(last_);
    out.calculation_duration_us = sw.micros();
    return out.time >= out.trajectory.duration() - 1e-12 ? Result::Finished : Result::Working;
  }

  double cycle() const noexcept { return cycle_; }

 private:
  double cycle_;
  DofArray<detail::DofWork, N> work_{};
  DofArray<detail::DofInput, N> in_{};
  OtgInput<N> last_;
  bool have_last_ = false;
};

}  // namespace trackpick::motion
