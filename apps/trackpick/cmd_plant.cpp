// `trackpick plant --config FILE`: the simulated cell as a plant server in its own process,
// behind the real devices' protocols on 127.0.0.1 (the cell file's devices: section), so that
// `trackpick run --config FILE` runs the job through the real drivers against it.
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <string>

#include <spdlog/spdlog.h>

#include "command.hpp"
#include "trackpick/common/config.hpp"
#include "trackpick/drivers/devices.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/plant/plant_server.hpp"

namespace {

using namespace trackpick;

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true); }

const app::CommandRegistrar reg(12, [](CLI::App& root) {
  auto* plant = root.add_subcommand(
      "plant", "serve the simulated cell over the real devices' protocols (the plant server)");
  static std::string config;
  static plant::PlantOptions opt;
  static std::uint64_t seed = 1;
  plant->add_option("--config", config, "cell file with a devices: section on 127.0.0.1")
      ->required();
  plant->add_option("--seed", seed, "random seed of the feeder and the sensors")
      ->capture_default_str();
  plant->add_option("--parts", opt.parts, "parts fed in total (0: no limit)")
      ->capture_default_str();
  plant->add_option("--out", opt.out_dir, "output folder: truth.json (placements, parts fed)")
      ->required();
  plant
      ->add_option("--kinect-dir", opt.kinect_dir,
                   "folder of the live Kinect recording (the client's FAKENECT_PATH)")
      ->required();
  plant
      ->add_option("--command-timeout", opt.command_timeout_s,
                   "arm watchdog [s]: no command for this long stops the arm (lockstep: the "
                   "longest the cell may think between two control cycles)")
      ->capture_default_str();
  plant->footer(
      "Examples:\n"
      "  trackpick plant --config data/plant_cell.yaml --seed 1 --parts 20 --out runs/plant "
      "--kinect-dir /tmp/trackpick-plant/kinect\n"
      "  fakenect /tmp/trackpick-plant/kinect trackpick run --config data/plant_cell.yaml "
      "--scenario static --parts 20 --seed 1 --out runs/static_drivers\n"
      "Prints READY once every port listens; SIGINT or SIGTERM ends it (truth.json written).");
  plant->callback([] {
    const ConfigNode root = ConfigNode::load_file(config);
    if (!root.has("devices")) root.fail("no devices: section (the plant serves the real devices)");
    const drivers::DevicesConfig devices = drivers::parse_devices(root.at("devices"));
    model::CellConfig cell = model::load_cell_config(config);
    opt.seed = seed;
    std::signal(SIGPIPE, SIG_IGN);  // a reader gone is a write error, not the end of the plant
    plant::PlantServer server(std::move(cell), devices, opt);
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    std::printf("READY arm udp %d, gripper modbus %d, conveyor modbus %d, kinect %s, webcam %s\n",
                devices.arm_udp.port, devices.gripper_robotiq.link.port,
                devices.conveyor_modbus.link.port, opt.kinect_dir.c_str(),
                devices.webcam_v4l2.source.c_str());
    std::fflush(stdout);
    server.run(g_stop);
    const plant::PlantCounts c = server.counts();
    std::printf("plant: %.1f s of cell time, %llu steps, %llu commands, %llu watchdog stops\n",
                c.time_s, static_cast<unsigned long long>(c.steps),
                static_cast<unsigned long long>(c.commands),
                static_cast<unsigned long long>(c.watchdog_stops));
  });
});

}  // namespace
