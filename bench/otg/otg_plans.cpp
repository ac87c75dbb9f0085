// Plans each problem of one of otg_bench's sets once: the driver for a load-independent
// instruction count, e.g.
//   valgrind --tool=callgrind build/bench/otg/otg_plans high
//   callgrind_annotate --inclusive=yes callgrind.out.<pid> | grep 'Otg<7ul>::calculate'
// Sets: arbitrary, rest, high, phase, velocity, one-dof (2,000 problems each). Prints the sum of
// the durations (a check that two builds plan the same trajectories).
#include <cstdio>

#include "otg_problems.hpp"

namespace {

template <std::size_t N>
int plan_all(const char* what, const std::vector<trackpick::motion::OtgInput<N>>& set) {
  using namespace trackpick::motion;
  Otg<N> otg(0.001);
  Trajectory<N> tr;
  OtgError err;
  double sum = 0.0;
  int errors = 0;
  for (const auto& in : set) {
    if (is_error(otg.calculate(in, tr, err))) {
      ++errors;
      continue;
    }
    sum += tr.duration();
  }
  std::printf("%s: %zu plans, %d errors, sum of durations %.12f s\n", what, set.size(), errors,
              sum);
  return errors == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace trackpick::motion;
  const char* what = argc > 1 ? argv[1] : "arbitrary";
  bench::Kind kind;
  if (!bench::parse(what, kind)) {
    std::fprintf(stderr,
                 "otg_plans: unknown set '%s' (arbitrary, rest, high, phase, velocity, one-dof)\n",
                 what);
    return 2;
  }
  if (kind == bench::Kind::OneDof) return plan_all(what, bench::problems_1dof(bench::kProblems));
  return plan_all(what, bench::problems(kind, bench::kProblems));
}
