#pragma once
// Shared helpers for the cell tests: the default cell file with the spawner and the belt off.
#include <string>

#include "trackpick/cell/sim_backend.hpp"
#include "trackpick/sim/cell_config.hpp"

namespace trackpick::cell::test {

inline std::string cell_file() { return sim::default_data_dir() + "/cell.yaml"; }

inline sim::CellConfig quiet_cell() {
  sim::CellConfig c = sim::load_cell_config(cell_file());
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  c.spawner.clear_platforms_after_s = 0.0;  // the tests inspect and clear the platforms themselves
  return c;
}

// backend options: no cameras (faster), optional seed and log directory
inline SimBackendOptions options(bool cameras = false, std::uint64_t seed = 0,
                                 const std::string& out_dir = "") {
  SimBackendOptions o;
  o.cameras = cameras;
  o.seed = seed;
  o.out_dir = out_dir;
  return o;
}

}  // namespace trackpick::cell::test
