#pragma once
// `trackpick run --dds DOMAIN`: the run's DDS bridge (libs/dds, docs/dds.md).
#include <atomic>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "trackpick/cell/run.hpp"
#include "trackpick/cell/run_control.hpp"
#include "trackpick/dds/cell_bridge.hpp"

namespace trackpick::app {

/// `--dds DOMAIN` (-1: off) and `--dds-config FILE`.
struct DdsArgs {
  int domain = -1;
  std::string config;
  bool paused = false;  ///< `--paused`: the run begins held until a start or resume command
};
/// Adds them to `run`.
void add_dds_options(CLI::App& run, DdsArgs& args);

/// A command of rt/trackpick/command: "stop" sets `stop` (the run ends after the current part, as
/// Ctrl-C), "pause" holds the cell after the current part, "resume" and "start" end the hold,
/// "speed" V caps the arm's transfers at V m/s (0..the arm's own `arm_tool_speed_mps`; 0: its
/// own). Anything else, or a speed out of range, is refused in the log and changes nothing.
void take_command(const dds::CellCommand& c, std::atomic<bool>& stop, cell::RunControl& control,
                  double arm_tool_speed_mps);

/// The bridge of a run on DDS domain `domain` (with the Cyclone DDS configuration file
/// `config_file`, "" none), its joint names the run's arm's; its commands go to take_command().
/// Hooks it into `options` (control, control_observer, run_observer).
/// @throws Error naming the file or what DDS refused.
std::unique_ptr<dds::CellBridge> make_run_bridge(cell::RunOptions& options, int domain,
                                                 const std::string& config_file,
                                                 std::atomic<bool>& stop,
                                                 cell::RunControl& control);

}  // namespace trackpick::app
