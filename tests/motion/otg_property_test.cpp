// Seeded random property suites over 1, 3 and 7 DoF (TRACKPICK_SEED, TRACKPICK_SCALE=100 soak).
#include <gtest/gtest.h>

#include <cstdio>

#include "otg_check.hpp"
#include "support/seed.hpp"

namespace trackpick::motion {
namespace {

using test::Category;

struct SuiteStats {
  std::size_t problems = 0, failures = 0;
};

template <std::size_t N>
void run_suite(std::uint64_t seed, std::size_t count, Synchronization sync, Interface itf,
               SuiteStats& st) {
  std::mt19937_64 rng(seed);
  Otg<N> otg(0.001);
  OtgInput<N> in;
  Trajectory<N> traj;
  std::array<detail::DofInput, N> dofs;
  std::uniform_int_distribution<int> cat_dist(0, static_cast<int>(Category::kCount) - 1);
  for (std::size_t k = 0; k < count; ++k) {
    const auto cat = static_cast<Category>(cat_dist(rng));
    for (std::size_t i = 0; i < N; ++i) {
      // multi-DoF on a moving target: one DoF with an ordinary target, so the others must
      // loop back to their state in its duration
      const bool ordinary = cat == Category::OnMovingTarget && N > 1 && i == 0;
      dofs[i] = test::random_dof(rng, ordinary ? Category::Normal : cat);
      test::set_dof(in, i, dofs[i], true);
    }
    in.synchronization = sync;
    in.control_interface = itf;
    OtgError err;
    const Result r = otg.calculate(in, traj, err);
    ++st.problems;
    if (is_error(r)) {
      if (st.failures++ < 5) {
        std::string all;
        for (std::size_t i = 0; i < N; ++i) {
          const auto& q = dofs[i];
          char buf[600];
          std::snprintf(
              buf, sizeof buf,
              "\n  dof %zu: %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g", i,
              q.p0, q.v0, q.a0, q.pt, q.vt, q.at, q.vmax, q.vmin, q.amax, q.amin, q.jmax);
          all += buf;
        }
        ADD_FAILURE() << "problem " << k << " (" << test::name(cat) << "): " << to_string(r)
                      << " dof " << err.dof << all;
      }
      continue;
    }
    const double T = traj.duration();
    for (std::size_t i = 0; i < N; ++i) {
      const double Ti = sync == Synchronization::None ? traj.profile(i).duration : T;
      std::string msg = test::check_profile(traj.profile(i), dofs[i], itf, Ti);
      if (sync == Synchronization::Time && msg.empty()) {
        if (Ti < traj.independent_min_durations()[i] - 1e-12) msg = "shorter than own minimum";
      }
      if (!msg.empty()) {
        if (st.failures++ < 5) {
          char buf[600];
          std::snprintf(buf, sizeof buf,
                        "problem %zu (%s) dof %zu: %s\n  in: "
                        "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g",
                        k, test::name(cat), i, msg.c_str(), dofs[i].p0, dofs[i].v0, dofs[i].a0,
                        dofs[i].pt, dofs[i].vt, dofs[i].at, dofs[i].vmax, dofs[i].vmin,
                        dofs[i].amax, dofs[i].amin, dofs[i].jmax);
          ADD_FAILURE() << buf;
        }
        break;
      }
    }
    if (sync == Synchronization::Time) {
      // the common duration is the largest minimum unless blocked intervals push it further
      double tmax = 0.0;
      for (std::size_t i = 0; i < N; ++i)
        tmax = std::max(tmax, traj.independent_min_durations()[i]);
      if (T < tmax - 1e-12) {
        if (st.failures++ < 5) ADD_FAILURE() << "sync duration below a DoF's minimum";
      }
    }
  }
}

template <std::size_t N>
void run_shard(const char* what, std::uint64_t seed, std::size_t count, Synchronization sync,
               Interface itf) {
  SuiteStats st;
  run_suite<N>(seed, count, sync, itf, st);
  std::printf("%s (seed %llu): %zu problems, %zu failures\n", what,
              static_cast<unsigned long long>(seed), st.problems, st.failures);
  EXPECT_EQ(st.failures, 0u);
}

// CI: 1,000,000 position-interface problems over 1, 3 and 7 DoF (plus 180,000 velocity
// interface), split into shards that ctest runs in parallel; TRACKPICK_SCALE=100 for a soak.
// Shard k of a suite uses seed test_seed(base) + k.
#define OTG_SHARD(Name, N, base, k, count, sync, itf)                                        \
  TEST(OtgProperty, Name) {                                                                  \
    run_shard<N>(#Name, trackpick::test::test_seed(base) + (k),                              \
                 trackpick::test::test_scale(count), Synchronization::sync, Interface::itf); \
  }

OTG_SHARD(OneDofPosition0, 1, 11, 0, 150000, Time, Position)
OTG_SHARD(OneDofPosition1, 1, 11, 1, 150000, Time, Position)
OTG_SHARD(OneDofPosition2, 1, 11, 2, 150000, Time, Position)
OTG_SHARD(OneDofPosition3, 1, 11, 3, 150000, Time, Position)
OTG_SHARD(ThreeDofTimeSync0, 3, 13, 0, 50000, Time, Position)
OTG_SHARD(ThreeDofTimeSync1, 3, 13, 1, 50000, Time, Position)
OTG_SHARD(ThreeDofTimeSync2, 3, 13, 2, 50000, Time, Position)
OTG_SHARD(ThreeDofTimeSync3, 3, 13, 3, 50000, Time, Position)
OTG_SHARD(ThreeDofNoSync, 3, 19, 0, 50000, None, Position)
OTG_SHARD(SevenDofTimeSync0, 7, 17, 0, 25000, Time, Position)
OTG_SHARD(SevenDofTimeSync1, 7, 17, 1, 25000, Time, Position)
OTG_SHARD(SevenDofTimeSync2, 7, 17, 2, 25000, Time, Position)
OTG_SHARD(SevenDofTimeSync3, 7, 17, 3, 25000, Time, Position)
OTG_SHARD(SevenDofTimeSync4, 7, 17, 4, 25000, Time, Position)
OTG_SHARD(SevenDofTimeSync5, 7, 17, 5, 25000, Time, Position)
OTG_SHARD(OneDofVelocity, 1, 23, 0, 150000, Time, Velocity)
OTG_SHARD(SevenDofVelocity, 7, 29, 0, 30000, Time, Velocity)

}  // namespace
}  // namespace trackpick::motion
