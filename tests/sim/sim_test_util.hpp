#pragma once
// Shared helpers for the sim tests: the default cell with the spawner off.
#include <string>

#include "trackpick/model/cell_config.hpp"

namespace trackpick::sim::test {

inline model::CellConfig quiet_cell() {
  model::CellConfig c = model::load_cell_config(model::default_data_dir() + "/cell.yaml");
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  return c;
}

// minimum-jerk blend 0..1
inline double min_jerk(double tau) {
  if (tau <= 0) return 0;
  if (tau >= 1) return 1;
  return tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
}

}  // namespace trackpick::sim::test
