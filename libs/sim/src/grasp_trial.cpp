#include "trackpick/sim/grasp_trial.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "trackpick/common/error.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {
namespace {

double min_jerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
}

// the carrier (x, y, z, yaw from home) driven along min-jerk segments by a joint PD
struct Carrier {
  World& w;
  HoldController hold;
  Eigen::Vector3d home;
  double peak_accel = 0.0;
  Eigen::Vector3d last_v = Eigen::Vector3d::Zero();
  Carrier(World& world, const Eigen::Vector3d& h) : w(world), hold(world), home(h) {}
  Eigen::Vector3d tool() const { return w.T_world_tool().translation(); }
  void step_once() {
    hold.apply();
    const Eigen::Vector3d p0 = tool();
    w.step();
    const Eigen::Vector3d v = (tool() - p0) / w.timestep_s();
    peak_accel = std::max(peak_accel, ((v - last_v) / w.timestep_s()).norm());
    last_v = v;
  }
  void wait(double s) {
    for (int i = 0; i < static_cast<int>(s / w.timestep_s()); ++i) step_once();
  }
  void move_to(const Eigen::Vector3d& target, double T, double yaw) {
    const Eigen::VectorXd q0 = hold.target();
    Eigen::VectorXd q1 = q0;
    q1.head<3>() = target - home;
    q1[3] = yaw;
    const int n = std::max(1, static_cast<int>(T / w.timestep_s()));
    for (int i = 1; i <= n; ++i) {
      hold.set_target(q0 + (q1 - q0) * min_jerk(static_cast<double>(i) / n));
      step_once();
    }
  }
  void grip(std::uint8_t pos, hal::GripperMode mode, double force_n) {
    hal::GripperCommand c;
    c.activate = true;
    c.mode = mode;
    c.position = pos;
    c.speed = 255;
    c.force = static_cast<std::uint8_t>(
        std::clamp(std::lround((force_n - hal::kGripperMinForceN) /
                               (hal::kGripperMaxForceN - hal::kGripperMinForceN) * 255.0),
                   0L, 255L));
    c.go = true;
    w.set_gripper_command(c);
  }
};

}  // namespace

TrialResult run_grasp_trial(const model::CellConfig& cell, const TrialGrasp& g,
                            const TrialLimits& limits) {
  model::CellConfig c = cell;
  if (!c.robot_file.empty()) {  // the pads as far from the palm as on the arm
    const std::string path = (std::filesystem::path(c.data_dir) / c.robot_file).string();
    const Pose T = robot::load_robot(path).T_flange_tool;
    c.carrier.tool_depth_m = (T.rotation().transpose() * T.translation()).z();
  }
  c.robot_file.clear();
  c.spawner.enabled = false;
  c.spawner.types = {g.part_type};
  c.spawner.pool_per_type = 1;
  c.conveyor.start_running = false;
  c.conveyor.initial_speed_mps = 0.0;
  c.faults = {};
  World w(c, std::nullopt, false);
  Carrier rig(w, c.carrier.home);
  TrialResult r;
  const int t = w.part_type_index(g.part_type);
  if (t < 0) throw Error("grasp trial: unknown part type '" + g.part_type + "'");
  const auto& poses = w.part_types()[static_cast<std::size_t>(t)].stable_poses;
  if (g.stable_pose < 0 || g.stable_pose >= static_cast<int>(poses.size()))
    throw Error(fmt::format("grasp trial: '{}' has no stable pose {}", g.part_type, g.stable_pose));
  const int s = w.spawn_part(t, 0.0, 0.0, limits.part_yaw_rad, g.stable_pose);
  if (s < 0) throw Error("grasp trial: no part body for '" + g.part_type + "'");
  const auto& part = w.parts()[static_cast<std::size_t>(s)];
  auto fail = [&](std::string why) {
    r.why = std::move(why);
    r.collisions = w.collision_episodes();
    r.sim_time_s = w.time_s();
    return r;
  };
  rig.grip(hal::gripper_position_for_opening(g.opening_m), g.mode, g.force_n);
  rig.wait(0.9);  // activation, mode change, the part settles
  const Pose T_tool = part.T_world_part * g.T_part_tool;
  if (T_tool.rotation().col(2).dot(-Eigen::Vector3d::UnitZ()) < std::cos(0.1))
    return fail("not a grasp from above (tool z is not down)");
  const Eigen::Vector3d x = T_tool.rotation().col(0);
  const double yaw = std::atan2(x.y(), x.x());
  const Eigen::Vector3d p = T_tool.translation();
  const Eigen::Vector3d up(0.0, 0.0, 1.0);
  rig.move_to(p + up * (g.approach_m + 0.10), 0.8, yaw);
  rig.move_to(p + up * g.approach_m, 0.4, yaw);
  rig.move_to(p, 0.8, yaw);
  r.approach_contacts = w.part_contact_episodes();
  if (r.approach_contacts > 0) return fail("the open fingers touched the part on the way down");
  rig.grip(255, g.mode, g.force_n);
  rig.wait(1.2);
  r.closed_opening_m = w.gripper_status().opening_m;
  if (!w.gripper_status().object_detected) return fail("the fingers closed on nothing");
  const double z0 = part.T_world_part.translation().z();
  rig.move_to(p + up * 0.15, 0.8, yaw);
  rig.wait(0.2);
  if (part.T_world_part.translation().z() - z0 < limits.min_lift_m ||
      part.phase != PartPhase::kHeld)
    return fail("the part stayed behind on the lift");
  const Pose before = w.T_world_tool().inverse() * part.T_world_part;
  rig.peak_accel = 0.0;
  const Eigen::Vector3d top = rig.tool();
  rig.move_to(top + Eigen::Vector3d(0.30, -0.15, 0.0), 0.5, yaw);  // ~1.2 m/s, ~7 m/s^2
  rig.move_to(top, 0.5, yaw);
  rig.move_to(top + Eigen::Vector3d(0.0, 0.0, -0.08), 0.3, yaw);  // up and down
  rig.move_to(top, 0.3, yaw);
  // a turn about the vertical as the arm's base swings the part from the belt to a platform
  const double turn = yaw > 0 ? -1.5 : 1.5;
  rig.move_to(top, 0.6, yaw + turn);
  rig.move_to(top, 0.6, yaw);
  rig.wait(0.2);
  r.peak_accel = rig.peak_accel;
  const Pose after = w.T_world_tool().inverse() * part.T_world_part;
  r.slip_m = (after.translation() - before.translation()).norm();
  r.turn_rad = Eigen::AngleAxisd(after.rotation() * before.rotation().transpose()).angle();
  r.collisions = w.collision_episodes();
  r.sim_time_s = w.time_s();
  if (part.phase != PartPhase::kHeld || !w.gripper_status().object_detected)
    return fail("the part fell out of the hand in the shake");
  if (r.slip_m > limits.max_slip_m || r.turn_rad > limits.max_turn_rad)
    return fail(fmt::format("the part moved in the hand in the shake ({:.1f} mm, {:.1f} deg)",
                            r.slip_m * 1e3, r.turn_rad * 180 / M_PI));
  if (r.collisions > 0) return fail("the hand touched the belt or the conveyor");
  r.held = true;
  return r;
}

}  // namespace trackpick::sim
