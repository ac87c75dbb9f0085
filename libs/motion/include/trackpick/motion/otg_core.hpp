#pragma once
/// @file Per-DoF solver core of the online trajectory generator, independent of the DoF count.
/// Used by Otg<N> and the CLI; all functions are real-time safe (no allocation, no exceptions).
#include <array>
#include <cstddef>

#include "trackpick/motion/profile.hpp"

namespace trackpick::motion {

/// Result of an OTG call. Errors are negative (the CLI prints these values).
enum class [[nodiscard]] Result : int{
    Working = 0,                     ///< trajectory running, output valid
    Finished = 1,                    ///< target reached at the end of this cycle
    ErrorInvalidInput = -100,        ///< see OtgError for the DoF and field
    ErrorTrajectoryDuration = -101,  ///< duration beyond the supported 1e7 s
    ErrorSynchronization = -110,     ///< no common duration could be realized by every DoF
    ErrorNumerical = -111,           ///< no valid profile found (numerical failure)
};

/// True for error results.
constexpr bool is_error(Result r) noexcept { return static_cast<int>(r) < 0; }
/// Short name of a result.
const char* to_string(Result r) noexcept;

/// Control interface: reach a target position (with v, a) or only a target velocity (with a).
enum class Interface { Position, Velocity };
/// Synchronization of the DoFs (see issue #3).
enum class Synchronization { Time, Phase, None };
/// Duration rounding.
enum class DurationDiscretization { Continuous, Discrete };

/// Input field named by an invalid-input error.
enum class Field {
  None,
  CurrentPosition,
  CurrentVelocity,
  CurrentAcceleration,
  TargetPosition,
  TargetVelocity,
  TargetAcceleration,
  MaxVelocity,
  MinVelocity,
  MaxAcceleration,
  MinAcceleration,
  MaxJerk,
  MinimumDuration,
  CycleTime,
};
/// snake_case name of a field.
const char* to_string(Field f) noexcept;

/// Which DoF and field made the input invalid.
struct OtgError {
  int dof = -1;
  Field field = Field::None;
};

namespace detail {

/// One DoF's problem; vmin <= 0 <= vmax, amin < 0 < amax, jmax > 0 once validated.
struct DofInput {
  double p0 = 0, v0 = 0, a0 = 0, pt = 0, vt = 0, at = 0;
  double vmax = 0, vmin = 0, amax = 0, amin = 0, jmax = 0;
};

/// Compact profile candidate (main part after the brake prefix).
struct Candidate {
  double duration = 0.0;
  std::array<double, 7> t{};
  std::array<double, 7> j{};
  /// The checked integration's end state of each phase with t > 0 (others not written), times
  /// `orient` (+-1; 0: no end states, build() integrates t and j): the same bits as
  /// Profile::push() from the same start (the negation is exact, as is the integration's symmetry
  /// under it), so a profile is built by copying them.
  double orient = 0.0;
  std::array<double, 7> pe, ve, ae;
  /// An empty candidate (what Candidate{} gives, without zeroing the end states).
  void clear() noexcept {
    duration = 0.0;
    t = {};
    j = {};
    orient = 0.0;
  }
};

/// Scratch and result of one DoF's step 1.
struct DofWork {
  static constexpr int kMaxCand = 24;
  Profile brake;  // brake prefix only (may be empty), ends at the main part's start
  int n_cand = 0;
  std::array<Candidate, kMaxCand> cand;  // sorted by duration after step 1
  static constexpr int kMaxBlocked = 6;
  int n_blocked = 0;
  std::array<double, kMaxBlocked> blocked_lo{}, blocked_hi{};  // total-duration blocked (lo, hi)
  double t_min = 0.0;  // total minimum duration (brake + main)
  // a start that will inevitably overshoot a velocity limit unless it reaches the target first:
  // the direct motions above are bounded in duration, longer ones brake first (alternative part,
  // used for total durations >= alt_from)
  bool has_alt = false;
  double alt_from = 0.0;
  Profile alt_brake;
  int n_alt = 0;
  std::array<Candidate, kMaxCand> alt_cand;
};

struct PlanOptions {
  Interface interface = Interface::Position;
  Synchronization sync = Synchronization::Time;
  bool discrete = false;
  double cycle = 0.001;
  double min_duration = 0.0;
};

/// Checks one DoF's input; returns the first bad field (Field::None when valid).
Field validate(const DofInput& in, Interface interface) noexcept;

/// Step 1 for one DoF: brake prefix, all extremal profiles, minimum duration and (when
/// `blocked` is set, needed for time synchronization only) the blocked intervals.
bool step1(const DofInput& in, Interface interface, DofWork& w, bool blocked = true) noexcept;

/// Step 2: a profile of exactly `total` seconds (brake included) into `out`. False if none.
bool step2(const DofInput& in, Interface interface, const DofWork& w, double total,
           Profile& out) noexcept;

/// Plans all DoFs. `work` and `out` have n entries; `independent` receives per-DoF minimum
/// durations. Real-time safe.
Result plan(const DofInput* in, std::size_t n, const PlanOptions& opt, DofWork* work, Profile* out,
            double* independent, double& duration, OtgError& err) noexcept;

}  // namespace detail
}  // namespace trackpick::motion
