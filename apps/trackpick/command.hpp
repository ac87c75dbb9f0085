#pragma once
/// @file Subcommand registry: each cmd_*.cpp registers its subcommands at static-init time.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace trackpick::app {

/// A registrar adds subcommands to the root app. `order` sorts the help listing.
struct CommandRegistrar {
  CommandRegistrar(int order, std::function<void(CLI::App&)> add);
};

/// Called by main(): adds every registered subcommand to `root`.
void add_all_commands(CLI::App& root);

/// The shared command group `name` ("eval", "bench", "dataset", ...): found if another
/// cmd_*.cpp added it already, otherwise added (requiring one subcommand).
CLI::App* group(CLI::App& root, const std::string& name, const std::string& help);

/// The items of a comma-separated option value, blanks trimmed. @throws Error naming `option`
/// when the text or an item is empty.
std::vector<std::string> split_list(const std::string& text, const std::string& option);

/// A comma-separated list of numbers, each in (lo, hi] (or exactly `also`, when given, e.g. 0 for
/// "none"). @throws Error naming `option`, the item and the range (`unit` e.g. "m/s").
std::vector<double> parse_number_list(const std::string& text, const std::string& option, double lo,
                                      double hi, const std::string& unit,
                                      const double* also = nullptr);

/// The tested belt speed [m/s] the tracking commands default to: eye to hand (0.10) or eye in
/// hand (0.05). (The velocity-ratio cap's default is the tuning file's tracking.velocity_ratio.)
double tested_belt_speed(bool eye_in_hand);

/// The root app as `trackpick` builds it: description, the global `--data DIR` option and every
/// registered subcommand (parsing runs the chosen one). The CLI conventions test walks it.
void configure_app(CLI::App& app);

/// A renamed option: `old_name` stays accepted (hidden from --help) only to fail with a message
/// naming `now` (e.g. "--cell is now --config"), so old scripts get a clear error.
void renamed_option(CLI::App* cmd, const std::string& old_name, const std::string& now);

/// Exit status a subcommand sets (0 by default); main() returns it.
int& exit_code();

}  // namespace trackpick::app
