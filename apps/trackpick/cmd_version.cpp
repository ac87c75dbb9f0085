// `trackpick version`: build information.
#include <cstdio>

#include "command.hpp"

namespace {
const trackpick::app::CommandRegistrar reg(1000, [](CLI::App& root) {
  auto* cmd = root.add_subcommand("version", "print the trackpick version");
  cmd->footer("Examples:\n  trackpick version");
  cmd->callback([] { std::printf("trackpick 0.1.0\n"); });
});
}  // namespace
