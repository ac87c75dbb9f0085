#include "trackpick/model/cell_config.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/robot/data_path.hpp"

namespace trackpick::model {
namespace {

Eigen::Vector3d vec3(const ConfigNode& n, double lo, double hi) {
  const auto v = n.as_doubles(3);
  for (double x : v)
    if (!std::isfinite(x) || x < lo || x > hi)
      n.fail("values must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return {v[0], v[1], v[2]};
}
Eigen::Vector2d vec2(const ConfigNode& n, double lo, double hi) {
  const auto v = n.as_doubles(2);
  for (double x : v)
    if (!std::isfinite(x) || x < lo || x > hi)
      n.fail("values must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return {v[0], v[1]};
}

CameraConfig read_camera(const std::string& name, const ConfigNode& n,
                         const std::string& cell_dir) {
  n.allow_only({"mount", "position", "look_at", "up", "fovy_deg", "width", "height", "rate_hz",
                "depth", "min_range_m", "max_range_m", "depth_noise", "noise_at_1m_m",
                "disparity_step_px", "baseline_m", "max_incidence_deg", "floor_texture",
                "calibration"});
  CameraConfig c;
  c.name = name;
  c.mount = n.at("mount").as_choice({"world", "flange"});
  c.position = vec3(n.at("position"), -10.0, 10.0);
  c.look_at = vec3(n.at("look_at"), -10.0, 10.0);
  if ((c.look_at - c.position).norm() < 1e-3)
    n.at("look_at").fail("look_at must differ from position");
  if (n.has("up")) c.up = vec3(n.at("up"), -1.0, 1.0);
  c.fovy_deg = n.get_double("fovy_deg", 10.0, 120.0);
  c.width = static_cast<int>(n.get_int("width", 16, 1920));
  c.height = static_cast<int>(n.get_int("height", 16, 1080));
  c.rate_hz = n.get_double("rate_hz", 1.0, 100.0);
  c.depth = n.get_bool("depth", false);
  c.floor_texture = n.get_bool("floor_texture", true);
  if (n.has("calibration")) {
    const std::string file = n.at("calibration").as_string();
    if (file.empty()) n.at("calibration").fail("empty path (leave the key out for none)");
    const std::filesystem::path p(file);
    c.calibration = p.is_absolute()
                        ? file
                        : (std::filesystem::path(cell_dir.empty() ? "." : cell_dir) / p).string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(c.calibration, ec))
      n.at("calibration").fail("calibration file not found: " + c.calibration);
  }
  if (c.depth) {
    c.min_range_m = n.get_double("min_range_m", 0.1, 2.0);
    c.max_range_m = n.get_double("max_range_m", 0.5, 10.0);
    if (c.max_range_m <= c.min_range_m) n.at("max_range_m").fail("must exceed min_range_m");
    c.depth_noise = n.get_bool("depth_noise", true);
    c.noise_at_1m_m = n.get_double("noise_at_1m_m", 0.0, 0.02);
    c.disparity_step_px = n.get_double("disparity_step_px", 0.0, 1.0);
    c.baseline_m = n.get_double("baseline_m", 0.01, 0.5);
    c.max_incidence_deg = n.get_double("max_incidence_deg", 30.0, 90.0);
  } else {
    for (const char* k : {"min_range_m", "max_range_m", "depth_noise", "noise_at_1m_m",
                          "disparity_step_px", "baseline_m", "max_incidence_deg"})
      if (n.has(k)) n.at(k).fail("only valid for a depth camera (depth: true)");
  }
  return c;
}

}  // namespace

const CameraConfig& CellConfig::camera(const std::string& name) const {
  for (const auto& c : cameras)
    if (c.name == name) return c;
  throw ConfigError(source, "cameras." + name, "missing camera");
}

std::string default_data_dir() {
  // the same lookup as the robot file (TRACKPICK_DATA, then the source tree's data/), so the
  // CLI works from any working directory
  return std::filesystem::path(robot::data_path("cell.yaml")).parent_path().string();
}

CellConfig load_cell_config(const std::string& path, const std::string& data_dir) {
  const ConfigNode root = ConfigNode::load_file(path);
  // `sequence:` (pick-and-place via points) and the file `tuning:` names belong to libs/cell
  // (load_sequence_config, load_cell_settings), not to the sim
  root.allow_only({"seed", "physics", "robot", "carrier", "parts", "conveyor", "gripper", "cameras",
                   "platforms", "spawner", "rendering", "sequence", "faults", "tuning",
                   "devices"});  // devices: read by the drivers (drivers/devices.hpp)
  CellConfig c;
  c.source = path;
  if (!data_dir.empty()) {
    c.data_dir = data_dir;
  } else if (const char* env = std::getenv("TRACKPICK_DATA"); env && *env) {
    c.data_dir = env;
  } else {
    c.data_dir = std::filesystem::path(path).parent_path().string();
    if (c.data_dir.empty()) c.data_dir = ".";
  }
  c.seed = static_cast<std::uint64_t>(root.get_int("seed", 0, 2147483647));
  if (root.has("tuning")) {
    const ConfigNode n = root.at("tuning");
    const std::string file = n.as_string();
    if (file.empty()) n.fail("empty path (leave the key out for the defaults)");
    const std::filesystem::path p(file);
    c.tuning_file = p.is_absolute() ? file : (std::filesystem::path(c.data_dir) / p).string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(c.tuning_file, ec))
      n.fail("tuning file not found: " + c.tuning_file);
  }
  {
    const auto n = root.at("physics");
    n.allow_only({"timestep_s"});
    c.timestep_s = n.get_double("timestep_s", 0.0002, 0.002);
  }
  {
    const auto n = root.at("robot");
    n.allow_only({"file", "initial_q_rad", "rotor_inertia_kgm2", "command_mode"});
    c.robot_file = n.at("file").as_string();
    if (n.has("command_mode")) {
      c.robot_command_mode = n.at("command_mode").as_string();
      if (c.robot_command_mode != "torque" && c.robot_command_mode != "position" &&
          c.robot_command_mode != "velocity")
        n.at("command_mode")
            .fail("'" + c.robot_command_mode + "': expected torque, position or velocity");
    }
    c.robot_rotor_inertia_kgm2 = n.get_double("rotor_inertia_kgm2", 0.0, 0.01, 0.0);
    if (n.has("initial_q_rad")) c.robot_initial_q = n.at("initial_q_rad").as_doubles();
  }
  if (root.has("carrier")) {
    const auto n = root.at("carrier");
    n.allow_only({"home", "mass_kg"});
    c.carrier.home = vec3(n.at("home"), -3.0, 3.0);
    c.carrier.mass_kg = n.get_double("mass_kg", 0.1, 100.0);
  }
  {
    const auto n = root.at("parts");
    n.allow_only({"directory", "friction"});
    c.parts_dir = n.get_string("directory");
    c.part_friction = n.get_double("friction", 0.05, 2.0);
  }
  {
    const auto n = root.at("conveyor");
    n.allow_only({"length_m", "width_m", "top_height_m", "center_xy", "max_speed_mps",
                  "initial_speed_mps", "start_running", "belt_friction", "drive_force_n",
                  "drive_gain", "encoder_counts_per_metre", "light_sensor"});
    auto& v = c.conveyor;
    v.length_m = n.get_double("length_m", 0.3, 5.0);
    v.width_m = n.get_double("width_m", 0.1, 1.0);
    v.top_height_m = n.get_double("top_height_m", 0.2, 1.5);
    v.center_xy = vec2(n.at("center_xy"), -5.0, 5.0);
    v.max_speed_mps = n.get_double("max_speed_mps", 0.01, 0.5);
    v.initial_speed_mps = n.get_double("initial_speed_mps", 0.0, v.max_speed_mps);
    v.start_running = n.get_bool("start_running", false);
    v.belt_friction = n.get_double("belt_friction", 0.05, 2.0);
    v.drive_force_n = n.get_double("drive_force_n", 1.0, 10000.0);
    v.drive_gain = n.get_double("drive_gain", 1.0, 1e6);
    v.encoder_counts_per_metre = n.get_double("encoder_counts_per_metre", 10.0, 1e7);
    const auto ls = n.at("light_sensor");
    ls.allow_only({"x_m", "height_m", "off_delay_s"});
    v.light_sensor_x_m = ls.get_double("x_m", -v.length_m / 2, v.length_m / 2);
    v.light_sensor_height_m = ls.get_double("height_m", 0.002, 0.1);
    v.light_sensor_off_delay_s = ls.get_double("off_delay_s", 0.0, 1.0);
  }
  {
    const auto n = root.at("gripper");
    n.allow_only({"mass_kg", "pad_friction", "finger_gain", "basic_spread_m", "wide_spread_m",
                  "pinch_spread_m", "pad_length_m", "pad_width_m"});
    auto& g = c.gripper;
    g.mass_kg = n.get_double("mass_kg", 0.5, 10.0);
    g.pad_friction = n.get_double("pad_friction", 0.05, 2.0);
    g.finger_gain = n.get_double("finger_gain", 10.0, 1e6);
    g.basic_spread_m = n.get_double("basic_spread_m", 0.01, 0.07);
    g.wide_spread_m = n.get_double("wide_spread_m", 0.01, 0.07);
    g.pinch_spread_m = n.get_double("pinch_spread_m", 0.01, 0.07);
    g.pad_length_m = n.get_double("pad_length_m", 0.01, 0.1);
    g.pad_width_m = n.get_double("pad_width_m", 0.01, 0.06);
  }
  {
    const auto n = root.at("cameras");
    n.allow_only({"kinect", "webcam", "overview"});
    for (const char* name : {"kinect", "webcam", "overview"})
      c.cameras.push_back(
          read_camera(name, n.at(name), std::filesystem::path(path).parent_path().string()));
    if (!c.camera("kinect").depth)
      n.at("kinect").fail("the kinect must be a depth camera (depth: true)");
    if (c.camera("webcam").mount != "flange")
      n.at("webcam").at("mount").fail("the webcam is eye-in-hand: mount must be 'flange'");
  }
  for (const auto& n : root.at("platforms").elements()) {
    n.allow_only({"name", "center", "size_xy"});
    PlatformConfig p;
    p.name = n.get_string("name");
    p.center = vec3(n.at("center"), -5.0, 5.0);
    p.size_xy = vec2(n.at("size_xy"), 0.05, 2.0);
    c.platforms.push_back(p);
  }
  if (c.platforms.size() != 2)
    root.at("platforms")
        .fail("the cell has two place platforms (thesis §7), got " +
              std::to_string(c.platforms.size()));
  {
    const auto n = root.at("spawner");
    n.allow_only({"enabled", "first_at_s", "interval_s", "lateral_offset_m", "yaw_range_rad",
                  "entry_x_m", "types", "pool_per_type", "max_parts", "entry_clearance_m",
                  "clear_platforms_after_s"});
    auto& s = c.spawner;
    s.enabled = n.get_bool("enabled", true);
    s.first_at_s = n.get_double("first_at_s", 0.0, 3600.0);
    const auto iv = n.at("interval_s").as_doubles(2);
    if (!(iv[0] >= 0.5 && iv[1] >= iv[0] && iv[1] <= 600.0))
      n.at("interval_s").fail("needs [min, max] with 0.5 <= min <= max <= 600 s");
    s.interval_min_s = iv[0];
    s.interval_max_s = iv[1];
    s.lateral_offset_m = n.get_double("lateral_offset_m", 0.0, c.conveyor.width_m / 2 - 0.04);
    s.yaw_range_rad = n.get_double("yaw_range_rad", 0.0, 3.1416);
    s.entry_x_m =
        n.get_double("entry_x_m", -c.conveyor.length_m / 2 + 0.03, c.conveyor.length_m / 2 - 0.1);
    for (const auto& t : n.at("types").elements()) s.types.push_back(t.as_string());
    if (s.types.empty()) n.at("types").fail("at least one part type");
    s.pool_per_type = static_cast<int>(n.get_int("pool_per_type", 1, 16));
    if (n.has("max_parts")) s.max_parts = static_cast<int>(n.get_int("max_parts", 0, 1000000));
    if (n.has("entry_clearance_m"))
      s.entry_clearance_m = n.get_double("entry_clearance_m", 0.0, 0.5);
    if (n.has("clear_platforms_after_s"))
      s.clear_platforms_after_s = n.get_double("clear_platforms_after_s", 0.0, 3600.0);
  }
  if (root.has("rendering")) {
    const auto n = root.at("rendering");
    n.allow_only({"shadows", "antialias"});
    c.shadows = n.get_bool("shadows", false);
    c.antialias = n.get_bool("antialias", false);
  }
  if (root.has("faults")) c.faults = read_fault_config(root.at("faults"));
  validate(c);
  return c;
}

void validate(const CellConfig& c) {
  if (c.spawner.entry_x_m >= c.conveyor.light_sensor_x_m)
    throw ConfigError(
        c.source, "spawner.entry_x_m",
        "parts must enter upstream of the light sensor (entry_x_m < conveyor.light_sensor.x_m)");
  if (const auto& b = c.calibration_board) {
    if (b->mount != "gripper" && b->mount != "world")
      throw ConfigError(c.source, "calibration_board.mount",
                        "'" + b->mount + "' is not gripper or world");
    if (b->cols < 2 || b->rows < 2 || b->cols > 30 || b->rows > 30)
      throw ConfigError(c.source, "calibration_board", "needs 2..30 inner corners per side");
    if (!(b->square_m >= 0.005 && b->square_m <= 0.2))
      throw ConfigError(c.source, "calibration_board.square_m", "outside [0.005, 0.2] m");
    if (!(b->margin_m >= 0 && b->margin_m <= 0.1))
      throw ConfigError(c.source, "calibration_board.margin_m", "outside [0, 0.1] m");
    if (!b->T_mount_board.matrix().allFinite())
      throw ConfigError(c.source, "calibration_board.T_mount_board", "not finite");
  }
}

Pose T_world_belt(const ConveyorConfig& cv) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(cv.center_xy.x(), cv.center_xy.y(), cv.top_height_m);
  return T;
}

}  // namespace trackpick::model
