// `trackpick eval tracking`: success rate of the tracking cell (eye to hand or eye in hand) against
// the belt speed and the velocity-ratio cap: one `trackpick run --scenario S` per strategy, speed
// and cap with the same seed (so the same parts in the same order), a line per run and per part,
// OUT/results.json rewritten after every run (Ctrl-C keeps the runs done).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "json_file.hpp"
#include "trackpick/cell/report.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/faults.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace {

struct EvalTrackingArgs {
  std::string scenario = "eye-to-hand";
  std::string strategy = "rendezvous";
  std::string speeds;  // "" = the tested speed of the scenario
  std::string ratios = "1.4";
  int parts = 50;
  std::uint64_t seed = 1;
  bool plot = false;
  std::string out = "runs/eval_tracking";
  std::string config;
  std::string faults;
};

std::atomic<bool> g_stop{false};

extern "C" void eval_tracking_on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends at once
}

// the run's failure counts by cause name
nlohmann::json failure_counts(const trackpick::cell::RunSummary& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [cause, n] : s.failures) j[trackpick::cell::to_string(cause)] = n;
  return j;
}

std::string run_folder(const std::string& prefix, const std::string& strategy, double v,
                       double ratio) {
  return prefix + strategy + "_" + std::to_string(static_cast<int>(v * 1000 + 0.5)) + "mmps" +
         (ratio > 0 ? "_ratio" + std::to_string(static_cast<int>(ratio * 100 + 0.5))
                    : std::string());
}

const trackpick::app::CommandRegistrar reg(61, [](CLI::App& root) {
  auto* ev = trackpick::app::group(root, "eval", "evaluations that print figures");
  auto a = std::make_shared<EvalTrackingArgs>();
  auto* c = ev->add_subcommand(
      "tracking", "success rate of the tracking cell against belt speed and velocity-ratio cap");
  c->add_option("--scenario", a->scenario, "eye-to-hand | eye-in-hand")->capture_default_str();
  c->add_option("--strategy", a->strategy,
                "thesis | rendezvous, or both comma separated (same parts for each)")
      ->capture_default_str();
  c->add_option("--belt-speeds", a->speeds,
                "belt speeds [m/s], comma separated (default: the tested 0.10 eye to hand, 0.05 "
                "eye in hand)");
  c->add_option("--velocity-ratios", a->ratios,
                "caps of the tool speed while tracking, x the belt speed, comma separated; one "
                "run per cap (0 = no cap)")
      ->capture_default_str();
  c->add_option("--parts", a->parts, "parts per run")->capture_default_str();
  c->add_option("--seed", a->seed,
                "seed of every run (same parts at every speed, ratio and strategy)")
      ->capture_default_str();
  c->add_option("--out", a->out,
                "output folder: results.json (rewritten after every run), report.html, ratio.svg "
                "with --plot, one sub-folder per run")
      ->capture_default_str();
  c->add_flag("--plot", a->plot, "draw success rate vs velocity ratio into OUT/ratio.svg");
  c->add_option("--config", a->config, "cell file (default data/cell.yaml)");
  c->add_option("--faults", a->faults,
                "fault injection of every run, as `trackpick run --faults` (e.g. "
                "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1)");
  trackpick::app::renamed_option(c, "--mode", "--scenario");
  trackpick::app::renamed_option(c, "--speeds", "--belt-speeds");
  trackpick::app::renamed_option(c, "--ratios", "--velocity-ratios");
  trackpick::app::renamed_option(c, "--velocity-ratio", "--velocity-ratios");
  trackpick::app::renamed_option(c, "--json", "--out DIR (DIR/results.json)");
  c->footer(
      "Examples:\n"
      "  trackpick eval tracking --scenario eye-to-hand --parts 10 --out runs/e2h\n"
      "  trackpick eval tracking --scenario eye-in-hand --strategy rendezvous,thesis \\\n"
      "      --velocity-ratios 1.4,1.2 --parts 20 --out runs/eih --plot\n"
      "  trackpick eval tracking --belt-speeds 0.05,0.10,0.15 --velocity-ratios 0 --parts 5\n"
      "Progress goes to stderr; Ctrl-C stops after the current part and keeps results.json.");
  c->callback([a] {
    // every option checked before the first run
    const auto scenario = trackpick::cell::parse_scenario(a->scenario);
    if (scenario == trackpick::cell::Scenario::static_fetch)
      throw trackpick::Error("--scenario static: eval tracking takes eye-to-hand or eye-in-hand");
    const bool eih = scenario == trackpick::cell::Scenario::eye_in_hand;
    const std::vector<double> speeds =
        a->speeds.empty()
            ? std::vector<double>{trackpick::app::tested_belt_speed(eih)}
            : trackpick::app::parse_number_list(a->speeds, "--belt-speeds", 0.0, 0.5, "m/s");
    std::vector<std::string> strategies = trackpick::app::split_list(a->strategy, "--strategy");
    for (const auto& st : strategies) (void)trackpick::cell::parse_strategy(st);
    const double none = 0.0;
    const std::vector<double> ratios = trackpick::app::parse_number_list(
        a->ratios, "--velocity-ratios", 1.0, 50.0, "(tool speed / belt speed)", &none);
    if (a->parts < 1) throw trackpick::Error("--parts must be at least 1");
    if (!a->faults.empty())
      std::printf("faults: %s\n",
                  trackpick::model::to_spec(trackpick::model::parse_fault_spec(a->faults)).c_str());
    std::filesystem::create_directories(a->out);
    const std::filesystem::path json_path = std::filesystem::path(a->out) / "results.json";
    std::string faults_spec = a->faults.empty() ? "none" : a->faults;
    nlohmann::json results = nlohmann::json::array();
    const auto document = [&](bool complete) {
      return nlohmann::json{{"mode", a->scenario},   {"strategies", strategies},
                            {"seed", a->seed},       {"parts", a->parts},
                            {"faults", faults_spec}, {"complete", complete},
                            {"results", results}};
    };
    std::printf("%-10s %-10s %6s %8s %8s %10s %8s %8s %8s %8s\n", "strategy", "belt m/s", "cap",
                "ratio", "placed", "success", "cycle s", "stops", "collis.", "p.cont.");
    std::fflush(stdout);
    const std::string prefix = eih ? "eye-in-hand_" : "";
    const bool tty = ::isatty(STDERR_FILENO) != 0;
    const int runs = static_cast<int>(strategies.size() * speeds.size() * ratios.size());
    int run_no = 0;
    g_stop.store(false);
    std::signal(SIGINT, eval_tracking_on_sigint);
    for (const auto& strategy : strategies) {
      for (const double v : speeds) {
        for (const double cap : ratios) {
          if (g_stop.load()) break;
          ++run_no;
          trackpick::cell::RunOptions o;
          o.scenario = scenario;
          o.strategy = strategy;
          o.belt_speed_mps = v;
          o.parts = a->parts;
          o.seed = a->seed;
          o.config = a->config;
          o.report = false;
          o.faults = a->faults;
          o.velocity_ratio = cap;
          const std::string folder = run_folder(prefix, strategy, v, cap);
          o.out_dir = (std::filesystem::path(a->out) / folder).string();
          // a line per part on stderr (one line rewritten in place on a terminal)
          const std::string label =
              fmt::format("run {}/{} {} {:.3f} m/s cap {}", run_no, runs, strategy, v,
                          cap > 0 ? fmt::format("{:.2f}", cap) : std::string("none"));
          std::size_t printed = 0;
          const auto progress = [&](const trackpick::cell::RunSummary& sum) {
            if (sum.parts.size() == printed) return;
            printed = sum.parts.size();
            const auto& p = sum.parts.back();
            std::fprintf(stderr, "%s%s: part %zu/%d %s%s%s%s", tty ? "\r\033[K" : "", label.c_str(),
                         printed, sum.parts_requested, to_string(p.outcome),
                         p.failure.empty() ? "" : " (", p.failure.c_str(),
                         p.failure.empty() ? "" : ")");
            if (!tty) std::fprintf(stderr, "\n");
            std::fflush(stderr);
          };
          const trackpick::cell::RunSummary s = trackpick::cell::run_cell(
              o, trackpick::simcell::sim_backend_factory(), &g_stop, progress);
          if (tty) std::fprintf(stderr, "\n");
          // the faults as applied in this run (spec, settings, frames dropped, belt factors,
          // extrinsic error)
          const nlohmann::json applied =
              nlohmann::json::parse(trackpick::cell::summary_json(s))["faults"];
          faults_spec = s.faults.spec;
          int handled = 0;
          for (const auto& p : s.parts)
            if (p.outcome != trackpick::cell::PartOutcome::pending) ++handled;
          const double rate =
              handled > 0 ? static_cast<double>(s.parts_placed_correct) / handled : 0.0;
          std::printf("%-10s %-10.3f %6s %8.2f %5d/%-2d %10.3f %8.2f %8d %8d %8d%s\n",
                      strategy.c_str(), v, cap > 0 ? fmt::format("{:.2f}", cap).c_str() : "none",
                      s.velocity_ratio, s.parts_placed_correct, handled, rate, s.mean_cycle_s,
                      s.safety_stops, s.collisions, s.part_contacts,
                      s.interrupted ? "  (stopped early)" : "");
          // the parts whose handling had unplanned part contacts (record index, true type, pose)
          nlohmann::json by_part = nlohmann::json::array();
          for (const auto& p : s.parts)
            if (p.part_contacts > 0)
              by_part.push_back({{"index", p.index},
                                 {"true_type", p.true_type},
                                 {"stable_pose", p.stable_pose},
                                 {"outcome", trackpick::cell::to_string(p.outcome)},
                                 {"part_contacts", p.part_contacts}});
          std::fflush(stdout);
          results.push_back({{"strategy", strategy},
                             {"belt_speed_mps", v},
                             {"velocity_ratio", s.velocity_ratio},
                             {"velocity_ratio_cap", cap},
                             {"success_rate", rate},
                             {"mean_cycle_s", s.mean_cycle_s},
                             {"parts", handled},
                             {"placed_correct", s.parts_placed_correct},
                             {"safety_stops", s.safety_stops},
                             {"collisions", s.collisions},
                             {"part_contacts", s.part_contacts},
                             {"part_contacts_by_part", by_part},
                             {"interrupted", s.interrupted},
                             {"faults", applied},
                             {"failures", failure_counts(s)},
                             {"run", folder}});
          trackpick::app::write_json_atomically(document(false), json_path);
        }
      }
    }
    std::signal(SIGINT, SIG_DFL);
    const bool stopped = g_stop.load();
    // the lowest cap with >= 90 % success, per strategy and speed (of the caps run)
    nlohmann::json lowest = nlohmann::json::array();
    if (ratios.size() > 1 || ratios.front() > 0) {
      for (const auto& strategy : strategies)
        for (const double v : speeds) {
          double best = 0.0;
          for (const auto& r : results)
            if (r["strategy"] == strategy && r["belt_speed_mps"].get<double>() == v &&
                r["velocity_ratio_cap"].get<double>() > 0 &&
                r["success_rate"].get<double>() >= 0.9 &&
                (best == 0.0 || r["velocity_ratio_cap"].get<double>() < best))
              best = r["velocity_ratio_cap"].get<double>();
          std::printf("lowest cap with >= 90 %% success: %s at %.3f m/s: %s\n", strategy.c_str(), v,
                      best > 0 ? fmt::format("{:.2f}", best).c_str() : "none of the caps run");
          lowest.push_back(
              {{"strategy", strategy},
               {"belt_speed_mps", v},
               {"lowest_ratio_90", best > 0 ? nlohmann::json(best) : nlohmann::json()}});
        }
    }
    nlohmann::json j = document(!stopped);
    j["lowest_ratio_90"] = lowest;
    trackpick::app::write_json_atomically(j, json_path);
    std::printf("results: %s\n", json_path.string().c_str());
    if (a->plot && !results.empty()) {
      const std::filesystem::path plot = std::filesystem::path(a->out) / "ratio.svg";
      trackpick::cell::write_tracking_plot({json_path}, plot.string());
      std::printf("plot: %s\n", plot.string().c_str());
    }
    const std::filesystem::path report = std::filesystem::path(a->out) / "report.html";
    trackpick::cell::write_sweep_report(json_path, report,
                                        a->plot && !results.empty() ? "ratio.svg" : "");
    std::printf("report: %s\n", report.string().c_str());
    if (stopped) {
      std::printf("stopped early: %zu of %d runs in %s\n", results.size(), runs,
                  json_path.string().c_str());
      trackpick::app::exit_code() = 130;
    }
  });
});

}  // namespace
