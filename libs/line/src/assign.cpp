#include "trackpick/line/assign.hpp"

#include <algorithm>
#include <limits>

namespace trackpick::line {

int choose_robot(const std::vector<RobotView>& robots, double u, double travel, double t, double v,
                 double reach, int first, double* start_out) {
  int best_ok = -1, best_any = -1;
  double start_ok = std::numeric_limits<double>::infinity(), start_any = start_ok;
  for (int k = std::max(first, 0); k < static_cast<int>(robots.size()); ++k) {
    const RobotView& r = robots[static_cast<std::size_t>(k)];
    if (!r.alive) continue;
    // the part reaches the window's start and end at these cell times
    const double t_in = t + (r.window_start_m - (u + travel)) / v;
    const double t_out = t + (r.window_end_m - (u + travel)) / v;
    const double start = std::max({t_in, r.free_at_s, t});
    if (start + reach <= t_out && start < start_ok) {
      best_ok = k;
      start_ok = start;
    }
    if (start < start_any) {
      best_any = k;
      start_any = start;
    }
  }
  const int k = best_ok >= 0 ? best_ok : best_any;
  if (start_out) *start_out = best_ok >= 0 ? start_ok : start_any;
  return k;
}

}  // namespace trackpick::line
