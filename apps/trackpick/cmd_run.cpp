// `trackpick run`: the main job — the embedded simulated cell runs a scenario and leaves a
// summary, a report and the control log in the output folder.
#include <unistd.h>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

#include "command.hpp"
#include "run_dds.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/devcell/device_backend.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace {

std::atomic<bool> g_stop{false};
trackpick::cell::RunControl g_control;  // the DDS commands' pause and speed

extern "C" void on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends at once
}

void print_progress(const trackpick::cell::RunSummary& s, bool tty) {
  const int n = s.parts_requested;
  const int done = static_cast<int>(s.parts.size());
  if (tty) {
    constexpr int kWidth = 30;
    const int fill = n > 0 ? done * kWidth / n : 0;
    std::fprintf(stderr, "\r[%-*s] %d/%d parts  placed %d  missed %d  t = %.0f s ", kWidth,
                 std::string(static_cast<std::size_t>(fill), '#').c_str(), done, n,
                 s.parts_placed_correct, s.parts_missed, s.sim_time_s);
    std::fflush(stderr);
  } else if (done > 0) {
    static int last = 0;
    if (done != last) {
      last = done;
      const auto& p = s.parts.back();
      std::fprintf(stderr, "part %d/%d: %s -> %s (%.1f s)%s%s\n", done, n,
                   p.true_type.empty() ? p.recognized_type.c_str() : p.true_type.c_str(),
                   to_string(p.outcome), p.cycle_s, p.failure.empty() ? "" : " — ",
                   p.failure.c_str());
    }
  }
}

// what the run did, on stdout (summary.json has it all)
void print_run_summary(const trackpick::cell::RunSummary& s,
                       const trackpick::cell::RunArtifacts& art) {
  std::printf(
      "scenario %s, seed %llu: %d/%d parts placed on the correct platform, %d wrong, %d missed, "
      "%d dropped\n",
      to_string(s.scenario), static_cast<unsigned long long>(s.seed), s.parts_placed_correct,
      static_cast<int>(s.parts.size()), s.parts_placed_wrong, s.parts_missed, s.parts_dropped);
  std::printf(
      "picked %d, grasp retries %d, recognition retries %d, safety stops %d, collisions %d\n",
      s.parts_picked, s.grasp_retries, s.recognition_retries, s.safety_stops, s.collisions);
  std::printf("mean cycle %.2f s; cell time %.1f s in %.1f s wall (%.2fx real time)\n",
              s.mean_cycle_s, s.sim_time_s, s.wall_time_s,
              s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0);
  if (s.scenario != trackpick::cell::Scenario::static_fetch)
    std::printf("strategy %s, belt %.3f m/s, velocity ratio %.2f (max tool speed / belt speed)\n",
                s.strategy.c_str(), s.belt_speed_mps, s.velocity_ratio);
  if (s.faults.spec != "none")
    std::printf(
        "faults %s: Kinect %llu/%llu frames dropped, webcam %llu/%llu, belt factor %.2f..%.2f, "
        "extrinsic error %.1f mm / %.2f deg\n",
        s.faults.spec.c_str(), static_cast<unsigned long long>(s.faults.kinect_dropped),
        static_cast<unsigned long long>(s.faults.kinect_frames),
        static_cast<unsigned long long>(s.faults.webcam_dropped),
        static_cast<unsigned long long>(s.faults.webcam_frames), s.faults.belt_factor_min,
        s.faults.belt_factor_max, s.faults.extrinsic_applied_mm, s.faults.extrinsic_applied_deg);
  std::printf("grasp check: %d correct, %d skewed, %d corrected\n", s.verified_correct,
              s.verified_skewed, s.corrected);
  for (const auto& [cause, n] : s.failures)
    std::printf("  failure: %s x%d\n", trackpick::cell::to_string(cause), n);
  if (s.pauses > 0) std::printf("paused %d times, %.1f s in all\n", s.pauses, s.paused_s);
  if (s.interrupted) std::printf("stopped early: %s\n", s.stop_reason.c_str());
  for (const auto& w : art.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("summary: %s\n", art.summary_json.c_str());
  if (!art.report_html.empty()) std::printf("report:  %s\n", art.report_html.c_str());
  if (!art.control_log.empty()) std::printf("control log: %s\n", art.control_log.c_str());
}

const trackpick::app::CommandRegistrar reg(10, [](CLI::App& root) {
  auto* run = root.add_subcommand("run", "run the cell on the embedded simulation (the main job)");
  static std::string scenario = "static";
  static trackpick::cell::RunOptions opt;
  static double velocity_ratio = 0, max_yaw_correction_deg = 0;  // when given: else the file's
  run->add_option("--scenario", scenario, "static | eye-to-hand | eye-in-hand")
      ->capture_default_str();
  run->add_option("--parts", opt.parts, "parts to handle")->capture_default_str();
  run->add_option("--seed", opt.seed, "seed of the cell (feeder order, poses, sensor noise)")
      ->capture_default_str();
  run->add_option("--config", opt.config, "cell file (default data/cell.yaml)");
  run->add_option("--robot", opt.robot,
                  "robot file (.yaml or .urdf, e.g. data/robot/ur5e.urdf) in place of the cell "
                  "file's robot.file: a 6- or 7-joint arm; the job starts from the cell file's "
                  "initial_q_deg when it fits the arm, else from the arm's home posture");
  run->add_option("--grasps", opt.grasps, "operation database (default data/grasps.yaml)");
  static std::string types;
  run->add_option("--types", types,
                  "feed only these part types, comma-separated (default: the cell file's "
                  "spawner.types; see trackpick parts list)");
  run->add_option("--out", opt.out_dir, "output folder")->capture_default_str();
  run->add_flag("--video", opt.video, "record the overview camera to cell.mp4");
  run->add_flag("!--no-report", opt.report, "skip report.html and its plots");
  run->add_flag("-v,--verbose", opt.verbose, "log every look, grasp and step");
  run->add_option("--strategy", opt.strategy,
                  "interception on the moving belt (tracking scenarios): thesis | rendezvous")
      ->capture_default_str();
  CLI::Option* belt_speed =
      run->add_option("--belt-speed", opt.belt_speed_mps,
                      "belt speed [m/s] of the tracking scenarios (default: the tested 0.10 eye to "
                      "hand, 0.05 eye in hand; 0 = the cell file's)");
  CLI::Option* ratio =
      run->add_option("--velocity-ratio", velocity_ratio,
                      "tracking scenarios: cap the tool speed while tracking at RATIO x the belt "
                      "speed (default: the tuning file's tracking.velocity_ratio, the tested 1.4, "
                      "the thesis's working limit; 0 = only the 0.5 m/s tool limit)");
  run->add_flag("!--no-verify", opt.verify_grasps,
                "skip the wrist-webcam grasp check after each grasp");
  run->add_option("--verifier-model", opt.verifier_model,
                  "grasp verifier model (default data/verifier/grasp_verifier.model)");
  run->add_flag("--webcam-frames", opt.webcam_frames,
                "save each grasp check's webcam frame to OUT/webcam/");
  run->add_option("--grasp-yaw-error-deg", opt.grasp_yaw_error_deg,
                  "fault injection: each grasp closes turned by a uniform error in +-DEG about the "
                  "tool axis")
      ->check(CLI::Range(0.0, 45.0));
  CLI::Option* max_yaw =
      run->add_option("--max-yaw-correction-deg", max_yaw_correction_deg,
                      "a skewed grasp estimated within DEG is turned out at the place pose, beyond "
                      "it re-grasped (0: always re-grasp; default: the tuning file's "
                      "grasp_check.max_yaw_correction_deg, 30 shipped)")
          ->check(CLI::Range(0.0, 45.0));
  run->add_option("--faults", opt.faults,
                  "fault injection, e.g. drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1[,seed=N]: "
                  "camera frames dropped "
                  "(fraction) and delivered late [s], belt speed off its set-point by up to "
                  "+-fraction, Kinect extrinsics "
                  "off by METRES/DEGREES; timed device faults at cell time T [s]: "
                  "kinect_stop=T/D, webcam_stop=T/D (no frames for D s), gripper_silent=T/D, "
                  "gripper_fault=T, encoder_glitch=T/COUNTS, belt_step=T/FACTOR, arm_link=T/D, "
                  "safety_stop=T (docs/faults.md); 'none' turns off the cell file's faults: "
                  "section");
  run->add_option("--record-rate", opt.record_rate_hz,
                  "OUT/run.mcap: joint states, tool pose and commands at HZ (1..1000, 1000 = every "
                  "control cycle; 0 = no run.mcap)")
      ->capture_default_str();
  static std::string record_images;
  run->add_option("--record-images", record_images,
                  "camera frames in run.mcap and the live view: at most HZ per camera of the "
                  "frames the cell grabs (0.1..100; default 5), 'all' (every one) or 'off'");
  run->add_option("--live", opt.live_port,
                  "serve the run live (Foxglove WebSocket protocol, Foxglove or Lichtblick) on "
                  "127.0.0.1:PORT (8765 when PORT is left out; 0 = a free port, logged)")
      ->expected(0, 1)
      ->default_str("8765");
  static trackpick::app::DdsArgs dds;
  trackpick::app::add_dds_options(*run, dds);
  run->add_flag("--continuous", opt.continuous,
                "tracking scenarios: the belt never stops for a pick; parts are recognized on the "
                "moving belt, queued and taken in the order the scheduler chooses");
  static std::string spacing;
  run->add_option("--spacing", spacing,
                  "the feeder: parts METRES apart along the belt, or MIN:MAX apart at random "
                  "(default: the cell file's spawner interval)");
  run->add_option("--rate", opt.rate_ppm, "the feeder: this many parts per minute")
      ->check(CLI::Range(0.5, 120.0));
  static bool in_process = false;
  run->add_flag("--in-process", in_process,
                "run on the simulated cell in this process even when the cell file's devices: "
                "section names real devices");
  run->footer(
      "Examples:\n"
      "  trackpick run --scenario static --parts 10 --seed 1 --out runs/demo\n"
      "  trackpick run --config data/plant_cell.yaml --scenario static --parts 20 --out "
      "runs/drivers   (the real drivers, against `trackpick plant`)\n"
      "  trackpick run --scenario eye-to-hand --continuous --spacing 0.4 --parts 20 --out "
      "runs/line\n"
      "  trackpick run --scenario eye-to-hand --parts 5 --out runs/e2h\n"
      "  trackpick run --scenario eye-in-hand --strategy thesis --parts 5 --out runs/eih\n"
      "  trackpick run --scenario eye-to-hand --faults drop=0.3,latency=0.1 --out runs/faults\n"
      "  trackpick run --scenario static --parts 10 --types hub,hexbar --out runs/two\n"
      "Progress goes to stderr; Ctrl-C stops after the current part and keeps summary.json.");
  run->callback([belt_speed, ratio, max_yaw] {
    opt.scenario = trackpick::cell::parse_scenario(scenario);
    if (!types.empty()) opt.types = trackpick::app::split_list(types, "--types");
    if (!spacing.empty()) trackpick::cell::parse_spacing(spacing, opt);
    if (!record_images.empty()) trackpick::cell::parse_record_images(record_images, opt);
    if (opt.scenario != trackpick::cell::Scenario::static_fetch) {
      const bool eih = opt.scenario == trackpick::cell::Scenario::eye_in_hand;
      if (belt_speed->count() == 0) opt.belt_speed_mps = trackpick::app::tested_belt_speed(eih);
    }
    // options left out: the tuning file's values (the cell file's `tuning:`)
    opt.velocity_ratio = ratio->count() > 0 ? std::optional<double>(velocity_ratio) : std::nullopt;
    opt.max_yaw_correction_deg =
        max_yaw->count() > 0 ? std::optional<double>(max_yaw_correction_deg) : std::nullopt;
    const bool tty = ::isatty(STDERR_FILENO) != 0;
    std::signal(SIGINT, on_sigint);
    // a cell file whose devices: section names real devices runs on them (docs/drivers.md)
    trackpick::cell::BackendFactory backend = trackpick::simcell::sim_backend_factory();
    if (!opt.config.empty() && !in_process)
      if (const auto real = trackpick::devcell::real_devices_of(opt.config)) {
        backend = trackpick::devcell::device_backend_factory(*real);
        std::fprintf(stderr, "real devices: the job runs on the drivers of %s\n",
                     opt.config.c_str());
      }
    trackpick::cell::RunArtifacts art;
    std::unique_ptr<trackpick::dds::CellBridge> bridge;
    if (dds.paused && dds.domain < 0)
      throw trackpick::Error("--paused needs --dds: only a start or resume command ends the hold");
    if (dds.paused) g_control.pause();
    if (dds.domain >= 0)
      bridge = trackpick::app::make_run_bridge(opt, dds.domain, dds.config, g_stop, g_control);
    const auto s = trackpick::cell::run_cell(
        opt, backend, &g_stop, [tty](const auto& sum) { print_progress(sum, tty); }, &art);
    std::signal(SIGINT, SIG_DFL);
    if (tty) std::fprintf(stderr, "\n");
    print_run_summary(s, art);
    if (g_stop.load()) trackpick::app::exit_code() = 130;
  });
});

}  // namespace
