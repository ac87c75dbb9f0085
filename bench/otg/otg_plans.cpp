// Plans each problem of otg_bench's sets once: the driver for a load-independent instruction
// count, e.g.
//   valgrind --tool=callgrind build/bench/otg/otg_plans arbitrary
//   callgrind_annotate --inclusive=yes callgrind.out.<pid> | grep 'detail::plan('
// Prints the sum of the durations (a check that two builds plan the same trajectories).
#include <cstdio>
#include <cstring>

#include "otg_problems.hpp"

int main(int argc, char** argv) {
  using namespace trackpick::motion;
  const char* what = argc > 1 ? argv[1] : "arbitrary";
  bench::Kind kind = bench::Kind::Arbitrary;
  if (std::strcmp(what, "rest") == 0) {
    kind = bench::Kind::Rest;
  } else if (std::strcmp(what, "velocity") == 0) {
    kind = bench::Kind::Velocity;
  } else if (std::strcmp(what, "arbitrary") != 0) {
    std::fprintf(stderr, "otg_plans: unknown set '%s' (arbitrary, rest or velocity)\n", what);
    return 2;
  }
  const auto set = bench::problems(kind, 300);
  Otg<7> otg(0.001);
  Trajectory<7> tr;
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
