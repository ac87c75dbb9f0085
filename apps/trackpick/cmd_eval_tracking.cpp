// `trackpick eval tracking`: success rate of the tracking cell (eye to hand or eye in hand) against
// the belt speed (issue #8): one `trackpick run --scenario MODE` per speed with the same seed (so the same parts
// in the same order), the table printed, the results as JSON.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/sim/faults.hpp"

namespace {

struct EvalTrackingArgs {
  std::string mode = "eye-to-hand";
  std::string strategy = "rendezvous";
  std::string speeds = "0.05,0.10,0.15,0.20";
  int parts = 10;
  std::uint64_t seed = 1;
  std::string json;
  std::string out = "runs/eval_tracking";
  std::string config;
  std::string faults;
  double velocity_ratio = 0.0;
};

std::vector<double> parse_speeds(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !(v > 0 && v <= 0.5))
      throw trackpick::Error("--speeds: '" + item + "' is not a belt speed in (0, 0.5] m/s");
    out.push_back(v);
  }
  if (out.empty()) throw trackpick::Error("--speeds: no speed given");
  return out;
}

const trackpick::app::CommandRegistrar reg(61, [](CLI::App& root) {
  auto* ev = trackpick::app::group(root, "eval", "evaluations that print figures");
  auto a = std::make_shared<EvalTrackingArgs>();
  auto* c = ev->add_subcommand("tracking", "success rate vs belt speed of the tracking cell (issue #8)");
  c->add_option("--mode", a->mode, "eye-to-hand | eye-in-hand")->capture_default_str();
  c->add_option("--strategy", a->strategy, "thesis | rendezvous")->capture_default_str();
  c->add_option("--speeds", a->speeds, "belt speeds [m/s], comma separated")->capture_default_str();
  c->add_option("--parts", a->parts, "parts per speed")->capture_default_str();
  c->add_option("--seed", a->seed, "seed of every run (same parts at every speed)")->capture_default_str();
  c->add_option("--json", a->json, "write the results as JSON");
  c->add_option("--out", a->out, "folder of the runs (one sub-folder per speed)")->capture_default_str();
  c->add_option("--config", a->config, "cell file (default data/cell.yaml)");
  c->add_option("--velocity-ratio", a->velocity_ratio,
                "cap the tool speed while tracking at RATIO x the belt speed in every run (as `trackpick run`; 0 = none)")
      ->capture_default_str();
  c->add_option("--faults", a->faults,
                "fault injection of every run, as `trackpick run --faults` (e.g. drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1)");
  c->callback([a] {
    const auto scenario = trackpick::cell::parse_scenario(a->mode);
    const std::vector<double> speeds = parse_speeds(a->speeds);
    if (!a->faults.empty())  // refused before the first run
      std::printf("faults: %s\n", trackpick::sim::to_spec(trackpick::sim::parse_fault_spec(a->faults)).c_str());
    std::string faults_spec = "none";
    nlohmann::json results = nlohmann::json::array();
    std::printf("%-10s %-10s %8s %8s %10s %8s %8s %8s\n", "strategy", "belt m/s", "ratio", "placed", "success", "cycle s",
                "stops", "collis.");
    for (const double v : speeds) {
      trackpick::cell::RunOptions o;
      o.scenario = scenario;
      o.strategy = a->strategy;
      o.belt_speed_mps = v;
      o.parts = a->parts;
      o.seed = a->seed;
      o.config = a->config;
      o.report = false;
      o.faults = a->faults;
      o.velocity_ratio = a->velocity_ratio;
      const std::string prefix = scenario == trackpick::cell::Scenario::eye_in_hand ? "eye-in-hand_" : "";
      o.out_dir = (std::filesystem::path(a->out) / (prefix + a->strategy + "_" + std::to_string(static_cast<int>(v * 1000 + 0.5)) + "mmps" +
                                                         (a->velocity_ratio > 0 ? "_ratio" + std::to_string(static_cast<int>(a->velocity_ratio * 100 + 0.5)) : std::string()))).string();
      const trackpick::cell::RunSummary s = trackpick::cell::run_cell(o, nullptr, {});
      // the faults as applied in this run (spec, settings, frames dropped, belt factors, extrinsic error)
      const nlohmann::json applied = nlohmann::json::parse(trackpick::cell::summary_json(s))["faults"];
      faults_spec = s.faults.spec;
      int handled = 0;
      for (const auto& p : s.parts)
        if (p.outcome != trackpick::cell::PartOutcome::pending) ++handled;
      const double rate = handled > 0 ? static_cast<double>(s.parts_placed_correct) / handled : 0.0;
      std::printf("%-10s %-10.3f %8.2f %5d/%-2d %10.3f %8.2f %8d %8d\n", a->strategy.c_str(), v, s.velocity_ratio,
                  s.parts_placed_correct, handled, rate, s.mean_cycle_s, s.safety_stops, s.collisions);
      std::fflush(stdout);
      results.push_back({{"belt_speed_mps", v},
                         {"velocity_ratio", s.velocity_ratio},
                         {"velocity_ratio_cap", a->velocity_ratio},
                         {"success_rate", rate},
                         {"mean_cycle_s", s.mean_cycle_s},
                         {"parts", handled},
                         {"placed_correct", s.parts_placed_correct},
                         {"safety_stops", s.safety_stops},
                         {"collisions", s.collisions},
                         {"faults", applied},
                         {"failures", s.failures}});
    }
    if (!a->json.empty()) {
      nlohmann::json j{{"mode", a->mode}, {"strategy", a->strategy}, {"seed", a->seed}, {"parts", a->parts},
                       {"faults", faults_spec}, {"results", results}};
      std::ofstream out(a->json);
      out << j.dump(2) << "\n";
      if (!out) throw trackpick::Error(a->json + ": cannot write JSON");
    }
  });
});

}  // namespace
