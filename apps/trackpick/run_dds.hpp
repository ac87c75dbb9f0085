#pragma once
// `trackpick run --dds DOMAIN`: the run's DDS bridge (libs/dds, docs/dds.md).
#include <atomic>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "trackpick/cell/run.hpp"
#include "trackpick/dds/cell_bridge.hpp"

namespace trackpick::app {

/// `--dds DOMAIN` (-1: off) and `--dds-config FILE`.
struct DdsArgs {
  int domain = -1;
  std::string config;
};
/// Adds them to `run`.
void add_dds_options(CLI::App& run, DdsArgs& args);

/// The bridge of a run on DDS domain `domain` (with the Cyclone DDS configuration file
/// `config_file`, "" none), its joint names the run's arm's; a "stop" command sets `stop` (the
/// run ends after the current part, as Ctrl-C), the others are refused in the log. Hooks it into
/// `options` (control_observer, run_observer).
/// @throws Error naming the file or what DDS refused.
std::unique_ptr<dds::CellBridge> make_run_bridge(cell::RunOptions& options, int domain,
                                                 const std::string& config_file,
                                                 std::atomic<bool>& stop);

}  // namespace trackpick::app
