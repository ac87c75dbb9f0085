// OTG calculation time: 7-DoF arbitrary target states, 7-DoF targets at rest, velocity
// interface. Reports the per-call mean (Google Benchmark) and, as counters, mean/p50/p99/worst
// over a fixed problem set where each problem is re-timed min-of-5 to remove machine noise.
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

void run(benchmark::State& st, Kind kind) {
  const auto set = problems(kind, 300);
  Otg<7> otg(0.001);
  Trajectory<7> tr;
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

void BM_Otg7Arbitrary(benchmark::State& st) { run(st, Kind::Arbitrary); }
void BM_Otg7TargetAtRest(benchmark::State& st) { run(st, Kind::Rest); }
void BM_Otg7Velocity(benchmark::State& st) { run(st, Kind::Velocity); }

BENCHMARK(BM_Otg7Arbitrary)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg7TargetAtRest)->Unit(benchmark::kMicrosecond)->MinTime(0.5);
BENCHMARK(BM_Otg7Velocity)->Unit(benchmark::kMicrosecond)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
