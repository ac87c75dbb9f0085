#include <cmath>
#include <filesystem>

#include "trackpick/common/error.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {

ArmDescription arm_description(const robot::RobotModel& model, double rotor_inertia_kgm2) {
  ArmDescription a;
  a.name = model.name;
  a.T_world_base = model.T_world_base;
  a.T_flange_tool = model.T_flange_tool;
  a.tool_mass_kg = model.tool.mass;
  a.tool_com = model.tool.com;
  a.tool_inertia = model.tool.inertia;
  for (Eigen::Index i = 0; i < model.home.size(); ++i) a.home.push_back(model.home[i]);
  for (int i = 0; i < model.dof(); ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    const auto& l = model.links[static_cast<std::size_t>(i)];
    ArmJointDescription d;
    d.name = j.name;
    d.T_before = j.T_before;
    d.T_after = j.T_after;
    d.axis = j.axis;
    d.prismatic = j.type == robot::JointType::prismatic;
    d.limited = j.bounded();
    d.lower_rad = d.limited ? j.lower : 0.0;
    d.upper_rad = d.limited ? j.upper : 0.0;
    // the drive's continuous torque is what the sim applies at most (the controller's budget)
    d.max_torque_nm = j.max_torque;
    d.damping_nms = j.damping;
    d.friction_nm = j.friction;
    d.armature_kgm2 = rotor_inertia_kgm2 * j.gear_ratio * j.gear_ratio;
    d.mass_kg = l.mass;
    d.com = l.com;
    d.inertia = l.inertia;
    // drawn radius shrinks toward the wrist (visual and collision capsule)
    d.visual_radius_m = std::max(0.035, 0.065 - 0.005 * i);
    a.joints.push_back(d);
  }
  return a;
}

std::unique_ptr<World> World::create(const model::CellConfig& config, bool render) {
  if (config.robot_file.empty()) return std::make_unique<World>(config, std::nullopt, render);
  const std::string path = (std::filesystem::path(config.data_dir) / config.robot_file).string();
  if (!std::filesystem::exists(path))
    throw ConfigError(config.source, "robot.file", "robot file not found: " + path);
  const robot::RobotModel model = robot::load_robot(path);
  return std::make_unique<World>(config, arm_description(model, config.robot_rotor_inertia_kgm2),
                                 render);
}

}  // namespace trackpick::sim
