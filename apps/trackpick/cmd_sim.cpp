// `trackpick sim ...`: the simulated cell: part generator, snapshots, videos, real-time bench.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "command.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/image_io.hpp"
#include "trackpick/sim/realtime_bench.hpp"
#include "trackpick/sim/world.hpp"

namespace {
using namespace trackpick;

struct SimOptions {
  std::string config;
  long seed = -1;
  bool gantry = false;
};

model::CellConfig load(const SimOptions& o) {
  const std::string path =
      o.config.empty() ? (std::filesystem::path(model::default_data_dir()) / "cell.yaml").string()
                       : o.config;
  model::CellConfig c = model::load_cell_config(path);
  if (o.seed >= 0) c.seed = static_cast<std::uint64_t>(o.seed);
  if (o.gantry) c.robot_file.clear();
  return c;
}

void add_common(CLI::App* cmd, SimOptions& o) {
  cmd->add_option("--config", o.config, "cell file (default data/cell.yaml)");
  cmd->add_option("--seed", o.seed, "seed (overrides the file)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--gantry", o.gantry, "hold the gripper on the gantry carrier instead of the arm");
}

void cmd_parts(const std::string& out) {
  auto parts = model::design_parts();
  // the folder's other parts (added with `parts add`) stay, after the built-in ones
  std::size_t kept = 0;
  if (std::filesystem::exists(std::filesystem::path(out) / "parts.yaml")) {
    for (auto& p : model::load_parts(out)) {
      bool builtin = false;
      for (const auto& d : model::design_parts()) builtin |= d.name == p.name;
      if (builtin) continue;
      parts.push_back(std::move(p));
      ++kept;
    }
  }
  model::write_parts(parts, out);
  for (const auto& p : parts) {
    std::printf("%-8s %6.1f g  %5.1f x %5.1f x %5.1f mm  %zu stable poses (%d classes) -> %s/%s\n",
                p.name.c_str(), p.mass_kg * 1e3, p.extent.x() * 1e3, p.extent.y() * 1e3,
                p.extent.z() * 1e3, p.stable_poses.size(),
                p.stable_poses.empty() ? 0 : 1 + p.stable_poses.back().pose_class, out.c_str(),
                p.mesh_file.c_str());
  }
  std::printf("wrote %s/parts.yaml (the 3 built-in parts rewritten, %zu other part(s) kept)\n",
              out.c_str(), kept);
}

void cmd_snapshot(const SimOptions& o, const std::string& out, double max_wait) {
  const auto cfg = load(o);
  auto world = sim::World::create(cfg, true);
  // put the tool over the belt, pointing down, so the webcam sees the conveyor edge (Fig. 7.9)
  if (world->has_arm()) {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    T.translation() =
        world->T_world_belt() * Eigen::Vector3d(cfg.conveyor.light_sensor_x_m + 0.1, 0.0, 0.11);
    const int n = world->arm_dof();
    Eigen::VectorXd q0(n), qd(n), tau(n);
    world->arm_state(q0, qd, tau);
    std::mt19937_64 rng(cfg.seed);
    bool found = false;
    Eigen::VectorXd q = q0;
    // several tool yaws and seeded starts: the damped least-squares solve is local
    for (int attempt = 0; attempt < 24 && !found; ++attempt) {
      Pose Ty = T;
      Ty.rotate(Eigen::AngleAxisd(M_PI / 2 * (attempt % 4), Eigen::Vector3d::UnitZ()));
      q = q0;
      if (attempt >= 4)
        for (int i = 0; i < n; ++i) q[i] += std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
      found = world->solve_tool_pose(Ty, q);
    }
    if (found)
      world->set_arm_configuration(q);
    else
      std::fprintf(stderr,
                   "trackpick: warning: no arm configuration found with the tool over the belt; "
                   "the arm stays at home\n");
  }
  sim::HoldController hold(*world);
  if (world->belt_speed_command() <= 0.0) world->set_belt_speed(0.1);
  // run until the first part has passed the light sensor and reached the working area
  const double entry = cfg.spawner.entry_x_m;
  double arrived_at = -1.0;
  while (world->time_s() < max_wait) {
    hold.apply();
    world->step();
    if (arrived_at < 0 && world->counters().light_edges >= 1) arrived_at = world->time_s();
    if (arrived_at >= 0 && world->time_s() - arrived_at > 0.4) break;
  }
  if (arrived_at < 0)
    throw Error("no part reached the light sensor within " + std::to_string(max_wait) +
                " s (spawner off or belt stopped?)");
  (void)entry;
  std::filesystem::create_directories(out);
  hal::RgbImage rgb;
  hal::DepthImage depth;
  world->render(sim::CameraId::kKinect, &rgb, nullptr, &depth);
  sim::write_png(out + "/kinect_rgb.png", rgb);
  sim::write_depth_png_mm(out + "/kinect_depth.png", depth);
  world->render(sim::CameraId::kWebcam, &rgb, nullptr, nullptr);
  sim::write_png(out + "/webcam_rgb.png", rgb);
  world->render(sim::CameraId::kOverview, &rgb, nullptr, nullptr);
  sim::write_png(out + "/overview_rgb.png", rgb);
  int on_belt = 0;
  for (const auto& p : world->parts()) on_belt += p.phase == sim::PartPhase::kOnBelt;
  std::printf(
      "t = %.3f s, %d part(s) on the belt, GL %s: wrote "
      "%s/{kinect_rgb,kinect_depth,webcam_rgb,overview_rgb}.png\n",
      world->time_s(), on_belt, world->gl_backend().c_str(), out.c_str());
}

void cmd_record(const SimOptions& o, const std::string& out, double seconds) {
  const auto cfg = load(o);
  auto world = sim::World::create(cfg, true);
  sim::HoldController hold(*world);
  if (world->belt_speed_command() <= 0.0) world->set_belt_speed(0.1);
  const auto& cam = cfg.camera("overview");
  sim::VideoWriter video(out, cam.width, cam.height, cam.rate_hz);
  hal::RgbImage rgb;
  const auto every = static_cast<std::int64_t>(1.0 / (cam.rate_hz * world->timestep_s()) + 0.5);
  while (world->time_s() < seconds) {
    hold.apply();
    world->step();
    if (world->step_count() % every == 0) {
      world->render(sim::CameraId::kOverview, &rgb, nullptr, nullptr);
      video.write(rgb);
    }
  }
  video.close();
  std::printf("wrote %s: %d frames (%.1f s), %d parts spawned, %d missed\n", out.c_str(),
              video.frames(), seconds, world->counters().spawned, world->counters().missed);
}

void cmd_bench(const SimOptions& o, double seconds) {
  const auto cfg = load(o);
  auto world = sim::World::create(cfg, true);
  const auto r = sim::run_realtime_bench(*world, seconds);
  std::printf("%s", sim::format(r).c_str());
}

const trackpick::app::CommandRegistrar reg(40, [](CLI::App& root) {
  auto* sim = root.add_subcommand("sim", "the simulated cell (MuJoCo)");
  sim->require_subcommand(1);

  static std::string parts_out;
  auto* parts = sim->add_subcommand(
      "parts",
      "rewrite the built-in parts' meshes (STL), mass properties and stable poses; keeps the "
      "folder's other parts");
  parts->add_option("--out", parts_out,
                    "output folder: STL files and parts.yaml (default: the data folder's parts/)");
  parts->footer(
      "Examples:\n"
      "  trackpick sim parts --out parts      # then point the cell file's parts.directory there");
  parts->callback([] {
    cmd_parts(parts_out.empty()
                  ? (std::filesystem::path(model::default_data_dir()) / "parts").string()
                  : parts_out);
  });

  static SimOptions snap_opt;
  static std::string snap_out;
  static double snap_wait = 30.0;
  auto* snap = sim->add_subcommand("snapshot",
                                   "write kinect_rgb.png, kinect_depth.png (16-bit mm), "
                                   "webcam_rgb.png after the first parts arrive");
  snap->add_option("--out", snap_out, "output folder")->required();
  snap->add_option("--max-wait", snap_wait, "give up after this many simulated seconds [s]")
      ->capture_default_str();
  add_common(snap, snap_opt);
  snap->footer(
      "Examples:\n"
      "  trackpick sim snapshot --out snap\n"
      "  trackpick sim snapshot --out snap_gantry --gantry --seed 3");
  snap->callback([] { cmd_snapshot(snap_opt, snap_out, snap_wait); });

  static SimOptions rec_opt;
  static std::string rec_out;
  static double rec_seconds = 10.0;
  auto* rec =
      sim->add_subcommand("record", "record the overview camera to an MP4 with the belt running");
  rec->add_option("--out", rec_out, "output folder: cell.mp4")->required();
  rec->add_option("--seconds", rec_seconds, "simulated seconds [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  add_common(rec, rec_opt);
  rec->footer("Examples:\n  trackpick sim record --seconds 10 --out video      # video/cell.mp4");
  rec->callback([] {
    std::filesystem::create_directories(rec_out);
    cmd_record(rec_opt, (std::filesystem::path(rec_out) / "cell.mp4").string(), rec_seconds);
  });

  static SimOptions bench_opt;
  static double bench_seconds = 10.0;
  auto* bench = sim->add_subcommand(
      "bench", "real-time factor of physics at 1 kHz with the Kinect and webcam at 30 Hz");
  bench->add_option("--seconds", bench_seconds, "simulated seconds [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  add_common(bench, bench_opt);
  bench->footer("Examples:\n  trackpick sim bench --seconds 10");
  bench->callback([] { cmd_bench(bench_opt, bench_seconds); });
});
}  // namespace
