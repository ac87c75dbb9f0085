#pragma once
/// @file The continuous line's choice of the next part: among the parts recognized on the moving
/// belt and waiting in the queue, the one whose window closes first among those the arm can
/// still take (earliest deadline first, the order a line-tracking robot serves a queue in), and
/// the ones it can no longer take (they pass, counted as missed with their reason).
#include <vector>

namespace trackpick::cell {

/// A part waiting in the queue, where it is now along the belt.
struct QueuedPart {
  int id = 0;           ///< its record (PartRegistry id)
  double s_now_m = 0;   ///< its belt coordinate now [m]
  double s_exit_m = 0;  ///< end of its window along the belt [m]
};

/// The choice.
struct LineChoice {
  int next = -1;              ///< the part to take now (-1: none can be taken)
  std::vector<int> too_late;  ///< parts whose window closes before the arm could take them
};

/// The next part at belt speed `v_belt_mps` (> 0) when the arm needs `reach_time_s` from now to
/// close on a part (the approach and the close): a part is still possible when the belt brings
/// it to its exit no sooner than that; of those, the one whose exit comes first (ties: the lower
/// id). Every impossible part goes to `too_late`, in the order given.
LineChoice choose_next_part(const std::vector<QueuedPart>& queue, double v_belt_mps,
                            double reach_time_s);

}  // namespace trackpick::cell
