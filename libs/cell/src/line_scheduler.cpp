#include "trackpick/cell/line_scheduler.hpp"

#include <limits>

namespace trackpick::cell {

LineChoice choose_next_part(const std::vector<QueuedPart>& queue, double v_belt_mps,
                            double reach_time_s) {
  LineChoice c;
  double best = std::numeric_limits<double>::infinity();
  for (const QueuedPart& p : queue) {
    const double left_s = v_belt_mps > 0 ? (p.s_exit_m - p.s_now_m) / v_belt_mps
                                         : std::numeric_limits<double>::infinity();
    if (!(left_s >= reach_time_s)) {
      c.too_late.push_back(p.id);
      continue;
    }
    if (left_s < best || (left_s == best && p.id < c.next)) {
      best = left_s;
      c.next = p.id;
    }
  }
  return c;
}

}  // namespace trackpick::cell
