// OTG calculation time on the sets of otg_problems.hpp (2,000 problems each). Reports the
// per-call mean (Google Benchmark) and, as counters, mean/p50/p99/worst over the set where each
// problem is re-timed min-of-5 to remove machine noise.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "otg_problems.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/stats.hpp"

namespace {

using namespace trackpick::motion;
using bench::Kind;
using bench::problems;

template <std::size_t N>
void run_set(benchmark::State& st, const std::vector<OtgInput<N>>& set) {
  Otg<N> otg(0.001);
  Trajectory<N> tr;
  OtgError err;
  std::size_t k = 0;
  for (auto _ : st) {
    const Result r = otg.calculate(set[k], tr, err);
    benchmark::DoNotOptimize(r);
    k = (k + 1) % set.size();
  }
  // per-problem min-of-5 times
  std::vector<double> us;
  us.reserve(set.size());
  for (const auto& in : set) {
    double best = 1e30;
    for (int rep = 0; rep < 5; ++rep) {
      const trackpick::Stopwatch sw;
      const Result r = otg.calculate(in, tr, err);
      benchmark::DoNotOptimize(r);
      best = std::min(best, sw.micros());
    }
    us.push_back(best);
  }
  const trackpick::Summary s = trackpick::summarize(us);
  st.counters["mean_us"] = s.mean;
  st.counters["p50_us"] = s.p50;
  st.counters["p99_us"] = s.p99;
  st.counters["worst_us"] = s.max;
}

void run(benchmark::State& st, Kind kind) { run_set(st, problems(kind, bench::kProblems)); }

void BM_Otg7Arbitrary(benchmark::State& st) { run(st, Kind::Arbitrary); }
void BM_Otg7TargetAtRest(benchmark::State& st) { run(st, Kind::Rest); }
void BM_Otg7HighLimits(benchmark::State& st) { run(st, Kind::High); }
void BM_Otg7PhaseSync(benchmark::State& st) { run(st, Kind::Phase); }
void BM_Otg7Velocity(benchmark::State& st) { run(st, Kind::Velocity); }
void BM_Otg1Arbitrary(benchmark::State& st) { run_set(st, bench::problems_1dof(bench::kProblems)); }

BENCHMARK(BM_Otg7Arbitrary)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg7TargetAtRest)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg7HighLimits)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg7PhaseSync)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg7Velocity)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg1Arbitrary)->Unit(benchmark::kMicrosecond)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
