#pragma once
// Shared helpers for the cell tests: the default cell file with the spawner and the belt off.
#include <string>

#include "trackpick/model/cell_config.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell::test {

inline std::string cell_file() { return model::default_data_dir() + "/cell.yaml"; }

inline model::CellConfig quiet_cell() {
  model::CellConfig c = model::load_cell_config(cell_file());
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  c.spawner.clear_platforms_after_s = 0.0;  // the tests inspect and clear the platforms themselves
  return c;
}

// backend options: no cameras (faster), optional seed and log directory
inline simcell::SimBackendOptions options(bool cameras = false, std::uint64_t seed = 0,
                                          const std::string& out_dir = "") {
  simcell::SimBackendOptions o;
  o.cameras = cameras;
  o.seed = seed;
  o.out_dir = out_dir;
  return o;
}

}  // namespace trackpick::cell::test
