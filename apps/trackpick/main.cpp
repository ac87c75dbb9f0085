// trackpick: one CLI for the robot cell. Subcommands live in cmd_*.cpp.
#include <cstdio>
#include <exception>

#include "command.hpp"
#include "trackpick/common/log.hpp"

int main(int argc, char** argv) {
  trackpick::init_logging();
  CLI::App app;
  trackpick::app::configure_app(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    // setup and I/O errors: one line naming the problem, non-zero exit
    std::fprintf(stderr, "trackpick: error: %s\n", e.what());
    return 1;
  }
  return trackpick::app::exit_code();
}
