// The recording tools, beside `trackpick log to-csv` (docs/recording.md):
//   `trackpick log info FILE`: what a control.tplog or run.mcap holds, its size per simulated
//     minute; the MCAP file is read through and checked (exit 2 when it is damaged)
//   `trackpick log to-mcap IN.tplog OUT.mcap [--rate HZ]`: the control log as an MCAP recording
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "command.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/record/control_channels.hpp"
#include "trackpick/record/mcap.hpp"
#include "trackpick/record/recorder.hpp"

namespace {

bool is_mcap(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw trackpick::Error(path + ": cannot open");
  unsigned char b[5] = {};
  const std::size_t n = std::fread(b, 1, 5, f);
  std::fclose(f);
  return n == 5 && b[0] == 0x89 && b[1] == 'M' && b[2] == 'C' && b[3] == 'A' && b[4] == 'P';
}

void print_size(double bytes, double seconds) {
  std::printf("size %.2f MB for %.1f s simulated: %.2f MB per simulated minute\n", bytes / 1e6,
              seconds, seconds > 0 ? bytes / 1e6 / (seconds / 60.0) : 0.0);
}

// registered after cmd_control.cpp (300), which creates `log`
const trackpick::app::CommandRegistrar reg(301, [](CLI::App& root) {
  CLI::App* log = root.get_subcommand("log");
  auto* info = log->add_subcommand("info", "what a control.tplog or run.mcap holds, and its size");
  static std::string file;
  info->add_option("FILE", file, "control.tplog or run.mcap")->required();
  info->footer(
      "Examples:\n"
      "  trackpick log info runs/demo/run.mcap\n"
      "  trackpick log info runs/demo/control.tplog");
  info->callback([] {
    const double bytes = static_cast<double>(std::filesystem::file_size(file));
    if (!is_mcap(file)) {
      const auto li = trackpick::control::read_log(file);
      std::printf("%s: control log v%u, %llu records (1 kHz), dropped %llu, sequence gaps %llu%s\n",
                  file.c_str(), li.version, static_cast<unsigned long long>(li.records),
                  static_cast<unsigned long long>(li.dropped),
                  static_cast<unsigned long long>(li.sequence_gaps),
                  li.has_trailer ? "" : " (no trailer: the writer did not finish)");
      print_size(bytes, 1e-3 * static_cast<double>(li.records));
      if (!li.has_trailer) trackpick::app::exit_code() = 2;
      return;
    }
    try {
      const auto mi = trackpick::record::read_mcap(file);
      const double span = 1e-9 * static_cast<double>(mi.t_end - mi.t_start);
      std::printf("%s: MCAP (library %s), %llu messages in %llu chunks, %zu channels\n",
                  file.c_str(), mi.library.c_str(), static_cast<unsigned long long>(mi.messages),
                  static_cast<unsigned long long>(mi.chunks), mi.channels.size());
      for (const auto& [id, c] : mi.channels) {
        const auto it = mi.schemas.find(c.schema_id);
        const std::uint64_t n = mi.message_counts.count(id) ? mi.message_counts.at(id) : 0;
        std::printf("  %-18s %-26s %8llu messages  %7.1f Hz\n", c.topic.c_str(),
                    it == mi.schemas.end() ? "(no schema)" : it->second.name.c_str(),
                    static_cast<unsigned long long>(n),
                    span > 0 ? static_cast<double>(n) / span : 0.0);
      }
      print_size(bytes, span);
    } catch (const trackpick::record::McapError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      trackpick::app::exit_code() = 2;
    }
  });

  auto* to_mcap = log->add_subcommand("to-mcap", "convert a control.tplog to an MCAP recording");
  static std::string in, out;
  static double rate = 1000.0;
  to_mcap->add_option("IN", in, "control log written by the control core")->required();
  to_mcap->add_option("OUT", out, "MCAP file to write")->required();
  to_mcap->footer(
      "Examples:\n"
      "  trackpick log to-mcap runs/demo/control.tplog runs/demo/control.mcap");
  to_mcap->add_option("--rate", rate, "messages per second on each channel (1..1000)")
      ->capture_default_str();
  to_mcap->callback([] {
    const auto r = trackpick::record::control_log_to_mcap(in, out, rate);
    std::printf("%s: %llu of %llu records at %.0f Hz, %llu messages, dropped %llu\n", out.c_str(),
                static_cast<unsigned long long>(r.published),
                static_cast<unsigned long long>(r.log.records), rate,
                static_cast<unsigned long long>(r.stats.messages),
                static_cast<unsigned long long>(r.stats.dropped));
    if (r.stats.dropped > 0) trackpick::app::exit_code() = 2;
  });
});

}  // namespace
