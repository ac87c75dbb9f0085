// Interleaved calculation-time comparison of two builds of the motion library in one process
// (built by compare.sh): for every problem of the benchmark's sets, 5 plans by each build in
// alternation, min of 5 per problem and build; mean, p99 and worst per set, the ratio of means,
// and how many planned durations differ by more than 1e-9 s.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "otg_problems.hpp"

namespace old_side {
void setup();
double time_one(int k, int idx, double& duration);
}  // namespace old_side
namespace new_side {
void setup();
double time_one(int k, int idx, double& duration);
}  // namespace new_side

namespace {
struct Summary {
  double mean, p99, worst;
};
Summary summarize(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  double s = 0.0;
  for (double x : v) s += x;
  const auto i99 = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1;
  return {s / static_cast<double>(v.size()), v[i99], v.back()};
}
}  // namespace

int main() {
  using namespace trackpick::motion;
  old_side::setup();
  new_side::setup();
  std::printf("%-10s %26s %26s %7s %9s\n", "set", "old mean / p99 / worst us",
              "new mean / p99 / worst us", "ratio", "durations");
  for (int k = 0; k < 6; ++k) {
    const int n = static_cast<int>(bench::kProblems);
    std::vector<double> to(static_cast<std::size_t>(n)), tn(static_cast<std::size_t>(n));
    int differ = 0;
    for (int i = 0; i < n; ++i) {
      double bo = 1e30, bn = 1e30, d_old = 0.0, d_new = 0.0;
      for (int rep = 0; rep < 5; ++rep) {
        if (rep % 2 == 0) {
          bo = std::min(bo, old_side::time_one(k, i, d_old));
          bn = std::min(bn, new_side::time_one(k, i, d_new));
        } else {
          bn = std::min(bn, new_side::time_one(k, i, d_new));
          bo = std::min(bo, old_side::time_one(k, i, d_old));
        }
      }
      to[static_cast<std::size_t>(i)] = bo;
      tn[static_cast<std::size_t>(i)] = bn;
      if (std::abs(d_old - d_new) > 1e-9 * (1.0 + d_old)) ++differ;
    }
    const Summary so = summarize(to), sn = summarize(tn);
    std::printf("%-10s %8.3f / %6.3f / %7.3f %8.3f / %6.3f / %7.3f %7.3f %9d\n",
                bench::name(bench::kKinds[k]), so.mean, so.p99, so.worst, sn.mean, sn.p99, sn.worst,
                sn.mean / so.mean, differ);
  }
  return 0;
}
