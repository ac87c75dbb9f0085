// `trackpick eval throughput`: the continuous line's throughput against the belt speed and the
// part spacing: one `trackpick run --scenario S --continuous --spacing D` per speed and spacing
// with the same seed (the same parts in the same order), a line per run, the missed parts by
// reason, the belt span the grasps used; OUT/results.json rewritten after every run (Ctrl-C keeps
// the runs done), OUT/throughput.svg with --plot (success and parts per minute against belt
// speed, the best spacing of each speed).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "command.hpp"
#include "json_file.hpp"
#include "trackpick/cell/report.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace {

namespace tc = trackpick::cell;

struct EvalThroughputArgs {
  std::string scenario = "eye-to-hand";
  std::string strategy = "rendezvous";
  std::string speeds = "0.10";
  std::string spacings = "0.6,0.9,1.2";
  double ratio = 1.4;
  int parts = 20;
  std::uint64_t seed = 1;
  bool plot = false;
  std::string out = "runs/eval_throughput";
  std::string config;
};

std::atomic<bool> g_stop{false};

extern "C" void eval_throughput_on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);
}

// one run's figures
nlohmann::json run_figures(const tc::RunSummary& s, double v, double spacing) {
  int handled = 0;
  std::map<std::string, int> missed;  // by the detail text's cause
  double travel_sum = 0, travel_max = 0;
  int grasps = 0;
  for (const auto& p : s.parts) {
    if (p.outcome == tc::PartOutcome::pending) continue;
    ++handled;
    if (p.outcome != tc::PartOutcome::placed_correct) ++missed[tc::to_string(p.cause)];
    if (p.outcome == tc::PartOutcome::placed_correct && p.grasp_travel_m >= 0) {
      travel_sum += p.grasp_travel_m;
      travel_max = std::max(travel_max, p.grasp_travel_m);
      ++grasps;
    }
  }
  nlohmann::json by_reason = nlohmann::json::object();
  for (const auto& [k, n] : missed) by_reason[k] = n;
  return {
      {"belt_speed_mps", v},
      {"spacing_m", spacing},
      {"parts", handled},
      {"placed_correct", s.parts_placed_correct},
      {"success_rate", handled > 0 ? static_cast<double>(s.parts_placed_correct) / handled : 0.0},
      {"parts_per_minute", s.parts_per_minute},
      {"belt_stops", s.belt_stops},
      {"safety_stops", s.safety_stops},
      {"collisions", s.collisions},
      {"velocity_ratio", s.velocity_ratio},
      {"grasp_travel_mean_m", grasps > 0 ? travel_sum / grasps : 0.0},
      {"grasp_travel_max_m", travel_max},
      {"not_placed", by_reason},
      {"interrupted", s.interrupted}};
}

const trackpick::app::CommandRegistrar reg(62, [](CLI::App& root) {
  auto* ev = trackpick::app::group(root, "eval", "evaluations that print figures");
  auto a = std::make_shared<EvalThroughputArgs>();
  auto* c = ev->add_subcommand(
      "throughput",
      "the continuous line's success and parts per minute against belt speed and "
      "part spacing");
  c->add_option("--scenario", a->scenario, "eye-to-hand | eye-in-hand")->capture_default_str();
  c->add_option("--strategy", a->strategy, "thesis | rendezvous")->capture_default_str();
  c->add_option("--belt-speeds", a->speeds, "belt speeds [m/s], comma separated")
      ->capture_default_str();
  c->add_option("--spacings", a->spacings, "part spacings along the belt [m], comma separated")
      ->capture_default_str();
  c->add_option("--velocity-ratio", a->ratio,
                "cap of the tool speed while tracking, x the belt speed (0 = only the tool limit)")
      ->capture_default_str();
  c->add_option("--parts", a->parts, "parts per run")->capture_default_str();
  c->add_option("--seed", a->seed, "seed of every run (the same parts in every run)")
      ->capture_default_str();
  c->add_option("--out", a->out,
                "output folder: results.json (rewritten after every run), throughput.svg with "
                "--plot, one sub-folder per run")
      ->capture_default_str();
  c->add_flag("--plot", a->plot,
              "draw success and parts per minute against belt speed into OUT/throughput.svg");
  c->add_option("--config", a->config, "cell file (default data/cell.yaml)");
  c->footer(
      "Examples:\n"
      "  trackpick eval throughput --belt-speeds 0.10 --spacings 0.6,0.9,1.2 --parts 20\n"
      "  trackpick eval throughput --belt-speeds 0.1,0.2,0.3 --spacings 1.0 --plot --out "
      "runs/line\n"
      "Progress goes to stderr; Ctrl-C stops after the current part and keeps results.json.");
  c->callback([a] {
    const auto scenario = tc::parse_scenario(a->scenario);
    if (scenario == tc::Scenario::static_fetch)
      throw trackpick::Error(
          "--scenario static: the continuous line is eye-to-hand or eye-in-hand");
    (void)tc::parse_strategy(a->strategy);
    const std::vector<double> speeds =
        trackpick::app::parse_number_list(a->speeds, "--belt-speeds", 0.0, 0.5, "m/s");
    const std::vector<double> spacings =
        trackpick::app::parse_number_list(a->spacings, "--spacings", 0.05, 5.0, "m");
    if (a->parts < 1) throw trackpick::Error("--parts must be at least 1");
    if (!(a->ratio == 0 || (a->ratio > 1 && a->ratio <= 50)))
      throw trackpick::Error(
          fmt::format("--velocity-ratio {} out of range: (1, 50], 0 = no cap", a->ratio));
    std::filesystem::create_directories(a->out);
    const std::filesystem::path json_path = std::filesystem::path(a->out) / "results.json";
    nlohmann::json results = nlohmann::json::array();
    const auto document = [&](bool complete) {
      return nlohmann::json{
          {"mode", a->scenario}, {"strategy", a->strategy}, {"velocity_ratio_cap", a->ratio},
          {"seed", a->seed},     {"parts", a->parts},       {"complete", complete},
          {"results", results}};
    };
    std::printf("%-9s %-9s %8s %9s %8s %7s %8s %8s  %s\n", "belt m/s", "spacing", "placed",
                "success", "parts/min", "stops", "collis.", "grasp m", "not placed");
    std::fflush(stdout);
    g_stop.store(false);
    std::signal(SIGINT, eval_throughput_on_sigint);
    for (const double v : speeds)
      for (const double d : spacings) {
        if (g_stop.load()) break;
        tc::RunOptions o;
        o.scenario = scenario;
        o.strategy = a->strategy;
        o.continuous = true;
        o.belt_speed_mps = v;
        o.spacing_min_m = o.spacing_max_m = d;
        o.velocity_ratio = a->ratio;
        o.parts = a->parts;
        o.seed = a->seed;
        o.config = a->config;
        o.report = false;
        o.record_rate_hz = 0;
        o.out_dir = (std::filesystem::path(a->out) / fmt::format("{}mmps_{}mm",
                                                                 static_cast<int>(v * 1000 + 0.5),
                                                                 static_cast<int>(d * 1000 + 0.5)))
                        .string();
        tc::validate_run_options(o);
        std::size_t printed = 0;  // progress comes every second of cell time too
        const auto progress = [&](const tc::RunSummary& sum) {
          if (sum.parts.empty() || sum.parts.size() == printed) return;
          printed = sum.parts.size();
          const auto& p = sum.parts.back();
          std::fprintf(stderr, "%.2f m/s %.2f m: part %zu/%d %s%s%s\n", v, d, sum.parts.size(),
                       sum.parts_requested, to_string(p.outcome), p.failure.empty() ? "" : ": ",
                       p.failure.c_str());
        };
        const tc::RunSummary s =
            tc::run_cell(o, trackpick::simcell::sim_backend_factory(), &g_stop, progress);
        const nlohmann::json r = run_figures(s, v, d);
        std::string reasons;
        for (const auto& [k, n] : r["not_placed"].items())
          reasons += fmt::format("{}{} {}", reasons.empty() ? "" : ", ", n.get<int>(), k);
        std::printf("%-9.3f %-9.2f %5d/%-2d %9.3f %8.2f %7d %8d %8.3f  %s%s\n", v, d,
                    s.parts_placed_correct, r["parts"].get<int>(), r["success_rate"].get<double>(),
                    s.parts_per_minute, s.belt_stops, s.collisions,
                    r["grasp_travel_mean_m"].get<double>(), reasons.empty() ? "-" : reasons.c_str(),
                    s.interrupted ? "  (stopped early)" : "");
        std::fflush(stdout);
        results.push_back(r);
        trackpick::app::write_json_atomically(document(false), json_path);
      }
    std::signal(SIGINT, SIG_DFL);
    const bool stopped = g_stop.load();
    trackpick::app::write_json_atomically(document(!stopped), json_path);
    std::printf("results: %s\n", json_path.string().c_str());
    if (a->plot && !results.empty()) {
      const std::filesystem::path plot = std::filesystem::path(a->out) / "throughput.svg";
      tc::write_throughput_plot(json_path, plot);
      std::printf("plot: %s\n", plot.string().c_str());
    }
    if (stopped) trackpick::app::exit_code() = 130;
  });
});

}  // namespace
