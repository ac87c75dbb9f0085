#pragma once
// The quiet cell (no feeder, belt stopped) with the shipped operation database and sequence, for
// the pick and place tests.
#include "sim_test_cell.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell::test {

struct PickCell {
  model::CellConfig cell = quiet_cell();
  simcell::SimBackend b{cell, options()};
  grasp::OperationDb db = grasp::OperationDb::load(model::default_data_dir() + "/grasps.yaml");
  SequenceConfig seq = load_sequence_config(cell_file(), b.cell_config());
  PickPlace pp{b, db, seq, b.cell_config(), part_stable_up(b.cell_config())};
};

// a part spawned under the light sensor and left 1 s to settle (phase parked when the spawn failed)
inline TruePart settled_at_sensor(simcell::SimBackend& b, const model::CellConfig& cell, int type,
                                  double lateral, double yaw_rad, int pose) {
  const int slot =
      b.world().spawn_part(type, cell.conveyor.light_sensor_x_m, lateral, yaw_rad, pose);
  TruePart out;
  if (slot < 0) return out;
  b.advance(1.0);
  for (const TruePart& p : b.parts())
    if (p.id == slot) out = p;
  return out;
}

}  // namespace trackpick::cell::test
