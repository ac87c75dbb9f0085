// `trackpick devices check --config FILE`: probe every real device the cell file's devices:
// section names (configure once, bounded by each driver's time-outs) and print its state and
// fault. Exit status 1 when a real device did not answer.
#include <cstdio>
#include <string>

#include "command.hpp"
#include "trackpick/common/config.hpp"
#include "trackpick/drivers/devices.hpp"

namespace {

using namespace trackpick;

const app::CommandRegistrar reg(950, [](CLI::App& root) {
  auto* devices = root.add_subcommand("devices", "real devices behind the HAL");
  devices->require_subcommand(1);
  auto* check = devices->add_subcommand(
      "check", "probe each device of a cell file's devices: section; print state and faults");
  check->footer(
      "Examples:\n"
      "  trackpick devices check --config my_cell.yaml");
  static std::string config;
  check->add_option("--config", config, "cell file with a devices: section")->required();
  check->callback([] {
    const ConfigNode root = ConfigNode::load_file(config);
    if (!root.has("devices")) root.fail("no devices: section (every device is simulated)");
    const drivers::DevicesConfig c = drivers::parse_devices(root.at("devices"));
    bool all_ok = true;
    std::printf("%-9s %-15s %-24s %s\n", "device", "backend", "state", "fault");
    for (const drivers::ProbeReport& r : drivers::probe_devices(c)) {
      std::printf("%-9s %-15s %-24s %s\n", r.device.c_str(), r.backend.c_str(), r.state.c_str(),
                  r.fault.c_str());
      if (r.state == "fault") all_ok = false;
    }
    if (!all_ok) app::exit_code() = 1;
  });
});

}  // namespace
