// One side of otg_compare (see compare.sh): the benchmark's problem sets planned by one build of
// the motion library. Compiled twice, into namespace SIDE, once against another commit's library
// (its namespace renamed by the preprocessor), once against this tree's.
#include <chrono>

#include "otg_problems.hpp"

namespace SIDE {

namespace {
using namespace trackpick::motion;
struct Sets {
  std::vector<OtgInput<7>> s7[5];
  std::vector<OtgInput<1>> s1;
  Otg<7> otg7{0.001};
  Otg<1> otg1{0.001};
  Trajectory<7> tr7;
  Trajectory<1> tr1;
};
Sets* sets = nullptr;
}  // namespace

void setup() {
  sets = new Sets;
  for (int k = 0; k < 5; ++k) sets->s7[k] = bench::problems(bench::kKinds[k], bench::kProblems);
  sets->s1 = bench::problems_1dof(bench::kProblems);
}

// one plan of problem idx of set k (index into bench::kKinds): its wall time [us]; duration out
double time_one(int k, int idx, double& duration) {
  OtgError err;
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  Result r;
  if (k == 5) {
    r = sets->otg1.calculate(sets->s1[static_cast<std::size_t>(idx)], sets->tr1, err);
  } else {
    r = sets->otg7.calculate(sets->s7[k][static_cast<std::size_t>(idx)], sets->tr7, err);
  }
  const auto t1 = clock::now();
  duration = is_error(r) ? -1.0 : (k == 5 ? sets->tr1.duration() : sets->tr7.duration());
  return std::chrono::duration<double, std::micro>(t1 - t0).count();
}

}  // namespace SIDE
