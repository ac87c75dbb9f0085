// Prints the real-time factor of the simulated cell: physics at 1 kHz with the Kinect (RGB-D +
// depth model) and the webcam streaming at 30 Hz. Usage: sim_realtime_bench [seconds] [cell.yaml]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "trackpick/model/cell_config.hpp"
#include "trackpick/sim/realtime_bench.hpp"
#include "trackpick/sim/world.hpp"

int main(int argc, char** argv) {
  using namespace trackpick::sim;
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  const std::string cell = argc > 2 ? argv[2] : trackpick::model::default_data_dir() + "/cell.yaml";
  try {
    const trackpick::model::CellConfig cfg = trackpick::model::load_cell_config(cell);
    auto world = World::create(cfg, true);
    std::printf("%s", format(run_realtime_bench(*world, seconds)).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sim_realtime_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
