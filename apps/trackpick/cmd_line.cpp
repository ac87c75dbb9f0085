// `trackpick line`: several robots on one belt (docs/line.md). The command runs the line's
// coordinator and infeed, and starts one process per robot (`trackpick line-robot`, its own
// simulated section of the belt, its own controller), all talking DDS.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "command.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/dds/line_bus.hpp"
#include "trackpick/line/coordinator.hpp"
#include "trackpick/line/robot_member.hpp"
#include "trackpick/line/section_link.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

extern char** environ;

namespace {

using namespace trackpick;
namespace fs = std::filesystem;

std::atomic<bool> g_line_stop{false};
extern "C" void on_line_signal(int) { g_line_stop.store(true); }

// the options the line and its robots share
struct Shared {
  int robots = 3;
  double belt_speed = 0.10;
  double pitch = 1.2;
  std::uint64_t seed = 1;
  std::string config;  // "" : <data>/line_cell.yaml
  std::string scenario = "eye-to-hand";
  double velocity_ratio = -1;  // -1: the tuning file's tracking.velocity_ratio
  int domain = 0;
  std::string dds_config;  // "" : <data>/dds/loopback.xml
  bool verbose = false;
};

std::string dds_config_of(const Shared& s) {
  const std::string f = s.dds_config.empty() ? robot::data_path("dds/loopback.xml") : s.dds_config;
  if (!fs::exists(f)) throw Error("--dds-config: file not found: " + f);
  return "file://" + fs::absolute(f).string();
}
std::string cell_file_of(const Shared& s) {
  return s.config.empty() ? robot::data_path("line_cell.yaml") : s.config;
}

void add_shared(CLI::App* c, Shared& s) {
  c->add_option("--belt-speed", s.belt_speed, "belt speed [m/s] (0.02..0.5)")
      ->check(CLI::Range(0.02, 0.5))
      ->capture_default_str();
  c->add_option("--seed", s.seed, "random seed of the infeed and the sensors")
      ->capture_default_str();
  c->add_option("--config", s.config,
                "cell file of every robot's section (default: the data folder's line_cell.yaml)");
  c->add_option("--scenario", s.scenario, "eye-to-hand or eye-in-hand")
      ->check(CLI::IsMember({"eye-to-hand", "eye-in-hand"}))
      ->capture_default_str();
  c->add_option("--velocity-ratio", s.velocity_ratio,
                "the tool speed while tracking capped at this x the belt speed (0: none; default: "
                "the tuning file's)")
      ->check(CLI::Range(0.0, 20.0));
  c->add_option("--pitch", s.pitch, "distance along the belt from one robot to the next [m]")
      ->check(CLI::Range(1.0, 5.0))
      ->capture_default_str();
  c->add_option("--domain", s.domain, "DDS domain of the line (0..232)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  c->add_option("--dds-config", s.dds_config,
                "Cyclone DDS configuration file (default: data/dds/loopback.xml, this machine "
                "only)");
  c->add_flag("-v,--verbose", s.verbose, "the robots log every look, grasp and step");
}

line::LineGeometry geometry_of(const Shared& s, const model::CellConfig& cell) {
  line::LineGeometry g;
  g.pitch_m = s.pitch;
  g.belt_speed_mps = s.belt_speed;
  g.entry_x_m = cell.spawner.entry_x_m;
  g.exit_x_m = 0.5 * cell.conveyor.length_m - 0.05;  // short of the belt's end
  if (!(g.exit_x_m > g.entry_x_m) || g.pitch_m <= g.length_m())
    throw Error(fmt::format("line: the pitch {:.2f} m must exceed a section's belt ({:.2f} m)",
                            g.pitch_m, g.length_m()));
  return g;
}

// ---- one robot of the line

const app::CommandRegistrar robot_reg(31, [](CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "line-robot", "one robot of a line (started by `trackpick line`; its section of the belt)");
  static Shared s;
  static int robot = 0;
  static std::string out;
  cmd->add_option("--robot", robot, "this robot's index along the line (0: the first)")->required();
  cmd->add_option("--robots", s.robots, "robots on the line")->capture_default_str();
  cmd->add_option("--out", out, "output folder of this robot's run")->required();
  add_shared(cmd, s);
  cmd->footer(
      "Examples:\n"
      "  trackpick line-robot --robot 0 --robots 3 --belt-speed 0.1 --seed 1 --out "
      "runs/line/robot_0\n"
      "Started by trackpick line, which coordinates it over DDS; alone it waits for the line.");
  cmd->callback([] {
    const std::string cell_file = cell_file_of(s);
    const model::CellConfig cell = model::load_cell_config(cell_file);
    const line::LineGeometry g = geometry_of(s, cell);
    line::RobotMember member(robot, g);
    dds::LineBus* bus_ptr = nullptr;  // the link publishes from the world's steps, once it is set
    line::SectionLink link(
        robot, g,
        [&bus_ptr](const dds::SectionFlow& f) {
          if (bus_ptr) bus_ptr->publish(f);
        },
        member.ended_flag());
    dds::LineBus::Handlers h;
    h.flow = [&link](const dds::SectionFlow& f) { link.on_flow(f); };
    h.assignment = [&member](const dds::LineAssignment& a) { member.on_assignment(a); };
    h.command = [&member](const std::string& c, double v) { member.on_command(c, v); };
    dds::LineBus bus({static_cast<std::uint32_t>(s.domain), dds_config_of(s)}, h);
    bus_ptr = &bus;
    member.attach(&bus, &link);

    cell::RunOptions o;
    o.scenario = cell::parse_scenario(s.scenario);
    o.continuous = true;
    o.parts = 10000;  // the line ends the run
    o.seed = s.seed + static_cast<std::uint64_t>(robot);
    o.config = cell_file;
    o.belt_speed_mps = s.belt_speed;
    o.velocity_ratio =
        s.velocity_ratio >= 0 ? std::optional<double>(s.velocity_ratio) : std::nullopt;
    o.out_dir = out;
    o.record_rate_hz = 0;
    o.line_member = &member;
    o.control = &member.control();
    o.verbose = s.verbose;
    cell::BackendFactory factory = [&link](const model::CellConfig& c,
                                           const cell::BackendRequest& r) {
      model::CellConfig sc = c;
      sc.spawner.enabled = false;  // the line's infeed feeds
      sc.spawner.pool_per_type = std::max(sc.spawner.pool_per_type, 8);
      simcell::SimBackendOptions bo;
      bo.seed = r.seed;
      bo.out_dir = r.out_dir;
      bo.record_rate_hz = r.record_rate_hz;
      bo.record_images_hz = r.record_images_hz;
      bo.before_step = [&link](sim::World& w) { link.before_step(w); };
      return std::unique_ptr<cell::CellBackend>(std::make_unique<simcell::SimBackend>(sc, bo));
    };
    std::signal(SIGTERM, on_line_signal);
    const cell::RunSummary sum = cell::run_cell(o, factory, &g_line_stop, {});
    link.finish();
    member.set_state("ended");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last heartbeat goes out
    member.stop_heartbeat();
    nlohmann::json j;
    j["robot"] = robot;
    j["assignment_latency_ms"] = member.latencies_ms();
    j["parts_in"] = link.parts_in();
    j["parts_out"] = link.parts_out();
    j["wait_for_upstream_wall_s"] = link.wait_wall_s();
    j["parts_placed_correct"] = sum.parts_placed_correct;
    j["mean_cycle_s"] = sum.mean_cycle_s;
    j["collisions"] = sum.collisions;
    j["safety_stops"] = sum.safety_stops;
    j["pauses"] = sum.pauses;
    j["paused_s"] = sum.paused_s;
    std::ofstream(fs::path(out) / "line_member.json") << j.dump(2) << "\n";
    std::printf("robot %d: %d placed correctly, %d parts in, %d handed on\n", robot,
                sum.parts_placed_correct, link.parts_in(), link.parts_out());
  });
});

// ---- the line

struct Children {
  std::vector<pid_t> pid;
  std::vector<bool> done;
  std::vector<int> status;

  int reap() {
    for (std::size_t k = 0; k < pid.size(); ++k) {
      if (done[k]) continue;
      int st = 0;
      if (::waitpid(pid[k], &st, WNOHANG) == pid[k]) {
        done[k] = true;
        status[k] = st;
        return static_cast<int>(k);
      }
    }
    return -1;
  }
  void kill(int k) {
    if (k >= 0 && k < static_cast<int>(pid.size()) && !done[static_cast<std::size_t>(k)])
      ::kill(pid[static_cast<std::size_t>(k)], SIGKILL);
  }
  // every child ended, waited for up to `seconds` (then killed)
  void wait_all(double seconds) {
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      while (reap() >= 0) {
      }
      if (std::all_of(done.begin(), done.end(), [](bool d) { return d; })) return;
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds) {
        for (std::size_t k = 0; k < pid.size(); ++k) kill(static_cast<int>(k));
        for (std::size_t k = 0; k < pid.size(); ++k)
          if (!done[k]) {
            ::waitpid(pid[k], &status[k], 0);
            done[k] = true;
          }
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
};

pid_t spawn_robot(const std::vector<std::string>& args, const std::string& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw Error(fmt::format("line: cannot start {}: {}", argv[0], std::strerror(rc)));
  return pid;
}

// the line's own options
struct LineArgs {
  int parts = 20;
  std::string out = "runs/line";
  std::string spacing = "0.4";
  double rate = 0;
  std::string kill;
  double cycle = 7.5;
  double reach = 4.0;
};

// the coordinator's settings from the options and the cell file
line::CoordinatorConfig line_config(const Shared& s, const LineArgs& a,
                                    const model::CellConfig& cell) {
  line::CoordinatorConfig c;
  c.robots = s.robots;
  c.geometry = geometry_of(s, cell);
  c.cycle_s = a.cycle;
  c.reach_s = a.reach;
  c.feed.parts = a.parts;
  c.feed.seed = s.seed;
  c.feed.lateral_offset_m = cell.spawner.lateral_offset_m;
  c.feed.yaw_range_rad = cell.spawner.yaw_range_rad;
  const std::vector<model::PartType> types =
      model::load_parts((fs::path(cell.data_dir) / cell.parts_dir).string());
  for (const std::string& name : cell.spawner.types)
    for (const model::PartType& t : types)
      if (t.name == name) c.feed.types.push_back({t.name, static_cast<int>(t.stable_poses.size())});
  if (a.rate > 0) {
    if (!(a.rate >= 0.5 && a.rate <= 120))
      throw Error(fmt::format("--rate {} out of range: 0.5..120 parts per minute", a.rate));
    c.feed.spacing_min_m = c.feed.spacing_max_m = s.belt_speed * 60.0 / a.rate;
  } else {
    cell::RunOptions ro;
    cell::parse_spacing(a.spacing, ro);
    c.feed.spacing_min_m = ro.spacing_min_m;
    c.feed.spacing_max_m = ro.spacing_max_m;
  }
  if (c.feed.spacing_min_m < 0.25)
    throw Error(fmt::format("--spacing {:.2f} m: at least 0.25 m (the parts must not touch)",
                            c.feed.spacing_min_m));
  if (!a.kill.empty()) {
    const auto at = a.kill.find('@');
    try {
      if (at == std::string::npos) throw std::invalid_argument("no @");
      c.kill_robot = std::stoi(a.kill.substr(0, at));
      c.kill_at_s = std::stod(a.kill.substr(at + 1));
    } catch (const std::exception&) {
      throw Error("--kill-robot " + a.kill + ": not K@T (robot index, cell time in s)");
    }
    if (c.kill_robot < 0 || c.kill_robot >= s.robots)
      throw Error(fmt::format("--kill-robot {}: no robot {} on a line of {}", a.kill, c.kill_robot,
                              s.robots));
  }
  return c;
}

// a plant's command on rt/trackpick/command to the line: pause, resume, start and speed go to every
// robot (rt/trackpick/line/command), stop ends the line as Ctrl-C does; the rest is refused
// the arm's own tool speed, the bound of a plant's speed command (0: not given, or no arm)
double arm_tool_speed(const std::string& cell_file) {
  const model::CellConfig cell = model::load_cell_config(cell_file);
  if (cell.robot_file.empty()) return 0.0;
  return robot::load_robot((fs::path(cell.data_dir) / cell.robot_file).string()).max_tool_speed;
}

void relay_plant_command(dds::LineBus* bus, const std::string& command, double value,
                         double arm_tool_speed_mps) {
  if (command == "stop") {
    if (!g_line_stop.exchange(true)) spdlog::info("line: stop command: the line ends");
    return;
  }
  if (command != "pause" && command != "resume" && command != "start" && command != "speed") {
    spdlog::warn("line: command '{}' refused: the line takes stop, pause, resume, start, speed",
                 command);
    return;
  }
  if (command == "speed") {
    if (const std::string why = cell::speed_refusal(value, arm_tool_speed_mps); !why.empty()) {
      spdlog::warn("line: speed command refused: {}", why);
      return;
    }
  }
  if (!bus) return;
  try {
    bus->publish_command(command, value);
  } catch (const std::exception& e) {
    spdlog::error("line: {} command: {}", command, e.what());
  }
}

// the command line of robot k's process
std::vector<std::string> robot_args(const std::string& exe, const Shared& s, int k,
                                    const fs::path& dir, const std::string& cell_file,
                                    const std::string& dds_uri) {
  std::vector<std::string> args = {exe,
                                   "line-robot",
                                   "--robot",
                                   std::to_string(k),
                                   "--robots",
                                   std::to_string(s.robots),
                                   "--out",
                                   dir.string(),
                                   "--belt-speed",
                                   fmt::format("{}", s.belt_speed),
                                   "--seed",
                                   std::to_string(s.seed),
                                   "--config",
                                   cell_file,
                                   "--scenario",
                                   s.scenario,
                                   "--pitch",
                                   fmt::format("{}", s.pitch),
                                   "--domain",
                                   std::to_string(s.domain),
                                   "--dds-config",
                                   dds_uri.substr(7)};
  if (s.verbose) args.push_back("--verbose");
  if (s.velocity_ratio >= 0) {
    args.push_back("--velocity-ratio");
    args.push_back(fmt::format("{}", s.velocity_ratio));
  }
  return args;
}

// the line's summary on stdout
void print_line(const Shared& s, const line::LineResult& result, const nlohmann::json& j) {
  std::printf(
      "line of %d robots, belt %.2f m/s, seed %llu: %d/%d parts placed correctly (%.1f %%), "
      "%d picked twice, %d without outcome; %.2f parts per minute\n",
      s.robots, s.belt_speed, static_cast<unsigned long long>(s.seed),
      j["parts_placed_correct"].get<int>(), j["parts_fed"].get<int>(),
      100.0 * j["placed_fraction"].get<double>(), j["parts_picked_twice"].get<int>(),
      j["parts_without_outcome"].get<int>(), j["parts_per_minute"].get<double>());
  for (const auto& r : j["per_robot"]) {
    const std::string stopped =
        r["alive"].get<bool>() ? "" : ", stopped: " + r["stop_reason"].get<std::string>();
    std::printf(
        "  robot %d: %d placed, %.2f per minute, %d assignments, %d collisions, %d "
        "safety stops%s\n",
        r["robot"].get<int>(), r["parts_placed_correct"].get<int>(),
        r["parts_per_minute"].get<double>(), r["parts_assigned"].get<int>(),
        r["collisions"].get<int>(), r["safety_stops"].get<int>(), stopped.c_str());
  }
  for (const auto& [why, n] : j["not_placed_by_reason"].items())
    std::printf("  not placed: %s x%d\n", why.c_str(), n.get<int>());
  const auto& lat = j["assignment_latency_ms"];
  if (lat["n"].get<int>() > 0)
    std::printf(
        "assignment latency (recognized -> assignment received): p50 %.2f ms, p99 "
        "%.2f ms, max %.2f ms over %d parts\n",
        lat["p50"].get<double>(), lat["p99"].get<double>(), lat["max"].get<double>(),
        lat["n"].get<int>());
  if (!result.stop_reason.empty()) std::printf("ended: %s\n", result.stop_reason.c_str());
}

const app::CommandRegistrar line_reg(30, [](CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "line", "several robots on one belt, each in its own process, coordinated over DDS");
  static Shared s;
  static LineArgs a;
  cmd->add_option("--robots", s.robots, "robots along the belt (1: the single-robot baseline)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->add_option("--parts", a.parts, "parts the infeed puts on the belt")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--out", a.out, "output folder: summary.json, robot_K/ per robot")
      ->capture_default_str();
  cmd->add_option("--spacing", a.spacing,
                  "parts this far apart along the belt [m]: METRES or MIN:MAX (random)")
      ->capture_default_str();
  cmd->add_option("--rate", a.rate, "parts per minute instead of --spacing (0.5..120)");
  cmd->add_option("--kill-robot", a.kill,
                  "fault injection K@T: kill robot K's process at T s of its cell time");
  cmd->add_option("--cycle", a.cycle,
                  "the coordinator's first estimate of a robot's time per part [s] (then measured)")
      ->check(CLI::Range(1.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--reach", a.reach,
                  "the coordinator's time for a robot from the start of its move to the close [s]: "
                  "a robot is given a part only with this much of its window left when it is free")
      ->check(CLI::Range(1.0, 20.0))
      ->capture_default_str();
  add_shared(cmd, s);
  cmd->footer(
      "Examples:\n"
      "  trackpick line --robots 3 --belt-speed 0.1 --parts 30 --spacing 0.3 --seed 1 --out "
      "runs/line3\n"
      "  trackpick line --robots 1 --belt-speed 0.1 --parts 30 --spacing 0.3 --seed 1 --out "
      "runs/line1\n"
      "  trackpick line --robots 3 --parts 30 --spacing 0.3 --kill-robot 1@60 --out "
      "runs/line_fault\n"
      "Writes OUT/summary.json (the line's and each robot's counts, parts per minute, assignment "
      "latency) and OUT/robot_K/ (each robot's run and log.txt).");
  cmd->callback([] {
    const std::string cell_file = cell_file_of(s);
    const line::CoordinatorConfig c = line_config(s, a, model::load_cell_config(cell_file));
    const std::string dds_uri = dds_config_of(s);
    fs::create_directories(a.out);

    line::Coordinator coordinator(c);
    dds::LineBus::Handlers handlers = coordinator.handlers();
    std::atomic<dds::LineBus*> relay{nullptr};  // a plant's commands, relayed to every robot
    const double arm_speed = arm_tool_speed(cell_file);
    handlers.plant_command = [&relay, arm_speed](const std::string& command, double value) {
      relay_plant_command(relay.load(), command, value, arm_speed);
    };
    dds::LineBus bus({static_cast<std::uint32_t>(s.domain), dds_uri}, handlers);
    relay.store(&bus);
    coordinator.attach(&bus);

    const std::string exe = fs::read_symlink("/proc/self/exe").string();
    Children ch;
    for (int k = 0; k < s.robots; ++k) {
      const fs::path dir = fs::path(a.out) / fmt::format("robot_{}", k);
      fs::create_directories(dir);
      const std::vector<std::string> args = robot_args(exe, s, k, dir, cell_file, dds_uri);
      ch.pid.push_back(spawn_robot(args, (dir / "log.txt").string()));
      ch.done.push_back(false);
      ch.status.push_back(0);
    }
    std::signal(SIGINT, on_line_signal);
    line::RobotProcesses proc;
    proc.reap = [&ch] { return ch.reap(); };
    proc.kill = [&ch](int k) { ch.kill(k); };
    line::LineResult result;
    try {
      result = coordinator.run(proc, &g_line_stop);
    } catch (...) {
      for (int k = 0; k < s.robots; ++k) ch.kill(k);
      ch.wait_all(10);
      throw;
    }
    ch.wait_all(180);
    std::signal(SIGINT, SIG_DFL);
    for (int k = 0; k < s.robots; ++k) {
      std::ifstream in(fs::path(a.out) / fmt::format("robot_{}", k) / "line_member.json");
      if (!in) continue;
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_discarded() || !j.contains("assignment_latency_ms")) continue;
      for (double v : j["assignment_latency_ms"]) result.latency_ms.push_back(v);
      auto& rr = result.robots[static_cast<std::size_t>(k)];
      rr.collisions = j.value("collisions", -1);
      rr.safety_stops = j.value("safety_stops", -1);
      rr.pauses = j.value("pauses", -1);
      rr.paused_s = j.value("paused_s", -1.0);
    }
    const std::string summary = (fs::path(a.out) / "summary.json").string();
    const std::string text = line::line_summary_json(c, result);
    {
      const std::string tmp = summary + ".tmp";
      std::ofstream f(tmp);
      f << text << "\n";
      f.close();
      if (!f) throw Error("line: cannot write " + summary);
      fs::rename(tmp, summary);
    }
    print_line(s, result, nlohmann::json::parse(text));
    std::printf("summary: %s\n", summary.c_str());
    if (g_line_stop.load()) app::exit_code() = 130;
  });
});

}  // namespace
