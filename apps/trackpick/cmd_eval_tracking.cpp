// `trackpick eval tracking`: success rate of the tracking cell (eye to hand or eye in hand) against
// the belt speed (issue #8): one `trackpick run --scenario MODE` per speed with the same seed (so
// the same parts in the same order), the table printed, the results as JSON.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "trackpick/cell/report.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/faults.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace {

struct EvalTrackingArgs {
  std::string mode = "eye-to-hand";
  std::string strategy = "rendezvous";
  std::string speeds = "0.05,0.10,0.15,0.20";
  int parts = 10;
  std::uint64_t seed = 1;
  std::string json;
  std::string plot;
  std::string out = "runs/eval_tracking";
  std::string config;
  std::string faults;
  double velocity_ratio = 0.0;
  std::string ratios;
};

// the JSON written beside its name and renamed into place: a failed write leaves the old file
// the run's failure counts by cause name
nlohmann::json failure_counts(const trackpick::cell::RunSummary& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [cause, n] : s.failures) j[trackpick::cell::to_string(cause)] = n;
  return j;
}

void write_json_atomically(const nlohmann::json& j, const std::filesystem::path& path) {
  const std::filesystem::path tmp = path.parent_path() / (".tmp." + path.filename().string());
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw trackpick::Error(path.string() + ": cannot write JSON");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw trackpick::Error(path.string() + ": cannot write JSON (" + ec.message() + ")");
  }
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
      "tracking", "success rate vs belt speed and velocity ratio of the tracking cell (issue #8)");
  c->add_option("--mode", a->mode, "eye-to-hand | eye-in-hand")->capture_default_str();
  c->add_option("--strategy", a->strategy,
                "thesis | rendezvous, or both comma separated (same parts for each)")
      ->capture_default_str();
  c->add_option("--speeds", a->speeds, "belt speeds [m/s], comma separated")->capture_default_str();
  c->add_option("--parts", a->parts, "parts per run")->capture_default_str();
  c->add_option("--seed", a->seed,
                "seed of every run (same parts at every speed, ratio and strategy)")
      ->capture_default_str();
  c->add_option("--json", a->json, "write the results as JSON");
  c->add_option("--plot", a->plot,
                "draw success rate vs velocity ratio into this .svg or .png (python3-matplotlib)");
  c->add_option("--out", a->out,
                "folder of the runs (one sub-folder per strategy, speed and ratio)")
      ->capture_default_str();
  c->add_option("--config", a->config, "cell file (default data/cell.yaml)");
  auto* one = c->add_option("--velocity-ratio", a->velocity_ratio,
                            "cap the tool speed while tracking at RATIO x the belt speed in every "
                            "run (as `trackpick run`; 0 = none)")
                  ->capture_default_str();
  c->add_option("--ratios", a->ratios,
                "sweep the velocity-ratio cap: one run per cap, comma separated (0 = no cap)")
      ->excludes(one);
  c->add_option("--faults", a->faults,
                "fault injection of every run, as `trackpick run --faults` (e.g. "
                "drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1)");
  c->callback([a] {
    // every option checked before the first run
    const auto scenario = trackpick::cell::parse_scenario(a->mode);
    const std::vector<double> speeds =
        trackpick::app::parse_number_list(a->speeds, "--speeds", 0.0, 0.5, "m/s");
    std::vector<std::string> strategies = trackpick::app::split_list(a->strategy, "--strategy");
    for (const auto& st : strategies) (void)trackpick::cell::parse_strategy(st);
    const double none = 0.0;
    const std::vector<double> ratios =
        a->ratios.empty() ? std::vector<double>{a->velocity_ratio}
                          : trackpick::app::parse_number_list(a->ratios, "--ratios", 1.0, 50.0,
                                                              "(tool speed / belt speed)", &none);
    if (a->parts < 1) throw trackpick::Error("--parts must be at least 1");
    if (!a->plot.empty()) {
      const auto ext = std::filesystem::path(a->plot).extension();
      if (ext != ".svg" && ext != ".png")
        throw trackpick::Error("--plot " + a->plot + ": the file must end in .svg or .png");
    }
    if (!a->faults.empty())
      std::printf("faults: %s\n",
                  trackpick::model::to_spec(trackpick::model::parse_fault_spec(a->faults)).c_str());
    std::string faults_spec = "none";
    nlohmann::json results = nlohmann::json::array();
    std::printf("%-10s %-10s %6s %8s %8s %10s %8s %8s %8s %8s\n", "strategy", "belt m/s", "cap",
                "ratio", "placed", "success", "cycle s", "stops", "collis.", "p.cont.");
    const std::string prefix =
        scenario == trackpick::cell::Scenario::eye_in_hand ? "eye-in-hand_" : "";
    for (const auto& strategy : strategies) {
      for (const double v : speeds) {
        for (const double cap : ratios) {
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
          o.out_dir =
              (std::filesystem::path(a->out) / run_folder(prefix, strategy, v, cap)).string();
          const trackpick::cell::RunSummary s =
              trackpick::cell::run_cell(o, trackpick::simcell::sim_backend_factory(), nullptr, {});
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
          std::printf("%-10s %-10.3f %6s %8.2f %5d/%-2d %10.3f %8.2f %8d %8d %8d\n",
                      strategy.c_str(), v, cap > 0 ? fmt::format("{:.2f}", cap).c_str() : "none",
                      s.velocity_ratio, s.parts_placed_correct, handled, rate, s.mean_cycle_s,
                      s.safety_stops, s.collisions, s.part_contacts);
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
                             {"faults", applied},
                             {"failures", failure_counts(s)}});
        }
      }
    }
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
    const nlohmann::json j{{"mode", a->mode},          {"strategies", strategies},
                           {"seed", a->seed},          {"parts", a->parts},
                           {"faults", faults_spec},    {"results", results},
                           {"lowest_ratio_90", lowest}};
    std::filesystem::path json_path = a->json;
    if (json_path.empty() && !a->plot.empty())
      json_path = std::filesystem::path(a->out) / "results.json";
    if (!json_path.empty()) {
      write_json_atomically(j, json_path);
      std::printf("results: %s\n", json_path.string().c_str());
    }
    if (!a->plot.empty()) {
      trackpick::cell::write_tracking_plot({json_path}, a->plot);
      std::printf("plot: %s\n", a->plot.c_str());
    }
  });
});

}  // namespace
