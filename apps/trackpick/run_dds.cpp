#include "run_dds.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::app {

namespace {

// the arm the run drives: --robot, else the cell file's robot.file
std::shared_ptr<const robot::RobotModel> run_arm(const cell::RunOptions& o) {
  const std::string cell_file = o.config.empty() ? robot::data_path("cell.yaml") : o.config;
  const model::CellConfig cell = model::load_cell_config(cell_file);
  std::string file = o.robot;
  if (file.empty() && !cell.robot_file.empty())
    file = (std::filesystem::path(cell.data_dir) / cell.robot_file).string();
  if (file.empty())
    throw Error("--dds: the cell has no arm (robot.file is empty in " + cell_file + ")");
  return std::make_shared<const robot::RobotModel>(robot::load_robot(file));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("--dds-config: cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

void add_dds_options(CLI::App& run, DdsArgs& args) {
  run.add_option("--dds", args.domain,
                 "publish the run on DDS with ROS 2 conventions on domain DOMAIN (ROS_DOMAIN_ID; "
                 "rt/joint_states, rt/tf, rt/trackpick/detections, rt/trackpick/part_states, the "
                 "camera images, camera info and the Kinect's point cloud) and take commands on "
                 "rt/trackpick/command (docs/dds.md); off when "
                 "left out")
      ->type_name("DOMAIN");
  run.add_option("--dds-config", args.config,
                 "Cyclone DDS configuration file for --dds (e.g. data/dds/loopback.xml; default: "
                 "$CYCLONEDDS_URI or Cyclone's defaults)")
      ->check(CLI::ExistingFile);
  run.add_flag("--paused", args.paused,
               "begin paused: the cell takes no part until a start (or resume) command on "
               "rt/trackpick/command (needs --dds)");
}

void take_command(const dds::CellCommand& c, std::atomic<bool>& stop, cell::RunControl& control,
                  double arm_tool_speed_mps) {
  // a command is a state: one that changes nothing (sent again by a node that repeats it) is
  // taken without a word
  if (c.command == "stop") {
    if (!stop.exchange(true))
      spdlog::info("dds: stop command: the run ends after the current part");
  } else if (c.command == "pause") {
    if (!control.paused())
      spdlog::info("dds: pause command: the cell holds after the current part");
    control.pause();
  } else if (c.command == "resume" || c.command == "start") {
    if (control.paused()) spdlog::info("dds: {} command: the cell takes parts", c.command);
    control.resume();
  } else if (c.command == "speed") {
    if (const std::string why = cell::speed_refusal(c.value, arm_tool_speed_mps); !why.empty()) {
      spdlog::warn("dds: speed command refused: {}", why);
    } else if (c.value != control.tool_speed()) {
      (void)control.set_tool_speed(c.value);
      spdlog::info("dds: speed command: transfers capped at {:.3f} m/s from the next motion",
                   c.value > 0 ? c.value : arm_tool_speed_mps);
    }
  } else {
    spdlog::warn("dds: command '{}' refused: this cell takes stop, pause, resume, start, speed",
                 c.command);
  }
}

std::unique_ptr<dds::CellBridge> make_run_bridge(cell::RunOptions& options, int domain,
                                                 const std::string& config_file,
                                                 std::atomic<bool>& stop,
                                                 cell::RunControl& control) {
  if (domain < 0 || domain > 232)
    throw Error("--dds: domain " + std::to_string(domain) + " out of 0..232");
  dds::BridgeOptions bo;
  bo.domain = static_cast<std::uint32_t>(domain);
  if (!config_file.empty()) bo.config = read_file(config_file);
  bo.arm = run_arm(options);
  for (const auto& j : bo.arm->joints) bo.joint_names.push_back(j.name);
  auto bridge = std::make_unique<dds::CellBridge>(bo);
  const double arm_speed = bo.arm->max_tool_speed;
  bridge->set_command_handler([&stop, &control, arm_speed](const dds::CellCommand& c) {
    take_command(c, stop, control, arm_speed);
  });
  options.control = &control;
  options.control_observer = bridge.get();
  options.run_observer = bridge.get();
  spdlog::info(
      "dds: domain {}: rt/joint_states, rt/trackpick/detections, "
      "rt/trackpick/part_states; commands on rt/trackpick/command",
      domain);
  return bridge;
}

}  // namespace trackpick::app
