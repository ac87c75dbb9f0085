#pragma once
/// @file The line's geometry and the coordinator's choice of robot for a part (docs/line.md).
///
/// The line is N equal sections of one belt, robot k's section starting at k × pitch along it.
/// Each section is simulated by its robot's own world (its belt from `entry_x_m` to `exit_x_m`
/// in its belt frame); a part leaving section k at its exit line enters section k + 1 at its
/// entry line `lag_s()` later (the stretch between them carries it unchanged). A part's line
/// coordinate minus the belt's travel, u, stays fixed while it rides the belt: the robots and
/// the coordinator name a part by it.
#include <vector>

namespace trackpick::line {

struct LineGeometry {
  double pitch_m = 1.2;      ///< robot k's section begins at k × pitch along the line
  double entry_x_m = -0.42;  ///< a section's belt frame: where parts come in [m]
  double exit_x_m = 0.45;    ///< ... and where they leave for the next section [m]
  double belt_speed_mps = 0.1;
  double length_m() const { return exit_x_m - entry_x_m; }
  /// From a section's exit line to the next one's entry line [s].
  double lag_s() const { return (pitch_m - length_m()) / belt_speed_mps; }
};

/// What the coordinator knows of a robot when it assigns a part.
struct RobotView {
  bool alive = true;
  double window_start_m = 0, window_end_m = 0;  ///< its tracking window, line coordinates
  double free_at_s = 0;  ///< when it has served the parts already assigned to it (predicted)
};

/// The choice for a part at `u_m` when the belt has travelled `travel_m` at cell time `t_s`
/// (belt speed `v_mps` > 0), a robot needing `reach_s` from the start of its move to the close:
/// of the alive robots from `first` on, the one that can begin soonest (at its window's start or
/// when it is free, whichever is later) with its window still open `reach_s` later; when none
/// can, the one that begins soonest all the same (it may still make it; if not the part is
/// reassigned downstream). -1 when no robot from `first` on is alive. `start_s`: when it begins.
int choose_robot(const std::vector<RobotView>& robots, double u_m, double travel_m, double t_s,
                 double v_mps, double reach_s, int first, double* start_s = nullptr);

}  // namespace trackpick::line
