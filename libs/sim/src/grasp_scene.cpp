// Wrist-webcam images of real simulated grasps (see grasp_scene.hpp).
#include "trackpick/sim/grasp_scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <tuple>

#include "trackpick/common/error.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {
namespace {

using M = hal::GripperMode;

// One taught grasp per part type: the stable pose it lies in, the grasp centre and closing axis
// in the part frame, the gripper mode (the grasps of tests/sim/gripper_test.cpp, one per type).
struct Taught {
  const char* part;
  int stable_pose;
  Eigen::Vector3d point;
  Eigen::Vector3d axis;
  M mode;
  bool yaw_symmetric;  // a solid of revolution about the tool axis in this grasp
};
const Taught kTaught[] = {
    {"bracket",
     0,
     {-0.039, 0.0, 0.041},
     Eigen::Vector3d::UnitY(),
     M::kScissor,
     false},  // flat: the upright's sides
    {"hub",
     0,
     {0.0, 0.0, 0.033},
     Eigen::Vector3d::UnitX(),
     M::kPinch,
     true},  // upright: around the hub (two coaxial cylinders)
    {"hexbar", 0, {0.0, 0.0, 0.018}, Eigen::Vector3d::UnitX(), M::kPinch, false},  // lying: the end
                                                                                   // faces
};

constexpr double kPadClear =
    0.023;  // pads (40 mm) stay this far above the belt [m] (as gripper_test)

double wrap_pi(double a) { return std::remainder(a, 2 * M_PI); }

double min_jerk(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (10 - 15 * t + 6 * t * t);
}

}  // namespace

struct GraspScene::Impl {
  model::CellConfig cfg;
  std::unique_ptr<World> world;
  std::unique_ptr<HoldController> hold;
  std::vector<SceneGrasp> grasps;
  std::map<std::string, int> slot;                           // pool slot used per type
  std::map<std::tuple<std::string, int, int>, Pose> taught;  // (type, pose, equivalent) -> settled
                                                             // T_tool_part of a perfect grasp
  hal::GripperCommand cmd;

  const SceneGrasp& find(const std::string& type, int stable_pose = -1) const {
    for (const auto& g : grasps)
      if (type == g.part_type && (stable_pose < 0 || g.stable_pose == stable_pose) &&
          world->part_type_index(type) >= 0)
        return g;
    std::string known;
    for (const auto& g : grasps)
      known += (known.empty() ? "" : ", ") + g.part_type + " pose " + std::to_string(g.stable_pose);
    throw Error("grasp scene: no taught grasp for part type '" + type + "'" +
                (stable_pose >= 0 ? " stable pose " + std::to_string(stable_pose) : "") +
                " (known: " + known + ")");
  }

  const model::PartType& part_type(const std::string& type) const {
    return world->part_types()[static_cast<std::size_t>(world->part_type_index(type))];
  }

  // the built-in grasps (pose 0 of each type) as tool poses in the part frame
  SceneGrasp builtin(const Taught& t) const {
    SceneGrasp g;
    g.part_type = t.part;
    g.stable_pose = t.stable_pose;
    g.mode = t.mode;
    g.symmetry_order = t.yaw_symmetric ? 0 : 1;
    const auto& sp = part_type(t.part).stable_poses.at(static_cast<std::size_t>(t.stable_pose));
    const Eigen::Matrix3d R_rest = sp.R_rest_part.toRotationMatrix();
    const Eigen::Vector3d a = R_rest * t.axis;  // closing axis, resting part at yaw 0
    const double yaw = std::atan2(a.y(), a.x()) - (t.mode == M::kScissor ? M_PI / 2 : 0.0);
    const Eigen::Matrix3d R_tool = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
    Eigen::Vector3d p = R_rest * t.point + Eigen::Vector3d(0, 0, sp.origin_height_m);
    p.z() = std::max(p.z(), kPadClear);
    g.T_part_tool.linear() = R_rest.transpose() * R_tool;
    g.T_part_tool.translation() =
        R_rest.transpose() * (p - Eigen::Vector3d(0, 0, sp.origin_height_m));
    return g;
  }

  void step(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / world->timestep_s()));
    for (int i = 0; i < n; ++i) {
      hold->apply();
      world->step();
    }
  }

  // carrier joint targets for a tool centre and yaw (gantry: offsets from home)
  Eigen::VectorXd carrier_q(const Eigen::Vector3d& tool, double yaw) const {
    Eigen::VectorXd q(4);
    q.head<3>() = tool - cfg.carrier.home;
    q[3] = yaw;
    return q;
  }

  void teleport(const Eigen::VectorXd& q) {
    world->set_arm_configuration(q);
    hold->set_target(q);
  }

  void move(const Eigen::VectorXd& q1, double T) {
    const Eigen::VectorXd q0 = hold->target();
    const int n = static_cast<int>(std::lround(T / world->timestep_s()));
    for (int i = 1; i <= n; ++i) {
      hold->set_target(q0 + (q1 - q0) * min_jerk(static_cast<double>(i) / n));
      hold->apply();
      world->step();
    }
  }

  void grip(std::uint8_t position, M mode, double force) {
    cmd.activate = true;
    cmd.mode = mode;
    cmd.position = position;
    cmd.speed = 255;
    cmd.force = static_cast<std::uint8_t>(std::lround(255 * std::clamp(force, 0.0, 1.0)));
    cmd.go = true;
    world->set_gripper_command(cmd);
  }

  // open the fingers in `mode` high above the belt, away from any part: until they stand still at
  // the request (the mode's widest opening: 155 mm in pinch, the spread limit in scissor, where
  // the pads never pass 150 mm; waiting for that alone ran the bracket's 30 s time-out per shot)
  void open_high(M mode, const Eigen::Vector3d& above, double yaw) {
    teleport(carrier_q(above, yaw));
    grip(0, mode, 0.5);
    for (int i = 0; i < 3000; ++i) {
      step(0.01);
      const auto& st = world->gripper_status();
      if (st.activated && !st.moving && !st.mode_changing) break;
    }
  }

  void park(int s) {
    Pose T = Pose::Identity();
    T.translation() =
        Eigen::Vector3d(-3.0 - 0.3 * s, -3.0, 0.05);  // on the floor, out of every view
    world->place_part(s, T);
  }

  // the part at rest on the belt in the taught stable pose, yawed by `yaw` about the vertical
  Pose on_belt(const std::string& type, int stable_pose, double x, double lateral,
               double yaw) const {
    const auto& sp = part_type(type).stable_poses.at(static_cast<std::size_t>(stable_pose));
    Pose T = world->T_world_belt();
    T.translate(Eigen::Vector3d(x, lateral, sp.origin_height_m + 0.0005));
    T.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    T.rotate(sp.R_rest_part);
    return T;
  }

  int slot_for(const std::string& type) {
    auto it = slot.find(type);
    if (it != slot.end()) return it->second;
    const int t = world->part_type_index(type);
    const int s = world->spawn_part(t, 0.0, 0.0, 0.0, 0);
    if (s < 0) throw Error("grasp scene: no pooled part of type '" + type + "'");
    park(s);
    slot[type] = s;
    return s;
  }

  GraspTruth run(const GraspShot& shot, bool with_skew) {
    const SceneGrasp& g = find(shot.part_type, shot.stable_pose);
    const int n_eq = std::max(1, g.symmetry_order);
    const int k = ((shot.equivalent % n_eq) + n_eq) % n_eq;
    const auto key = std::make_tuple(shot.part_type, g.stable_pose, k);
    const int s = slot_for(shot.part_type);
    for (const auto& [name, other] : slot)
      if (other != s) park(other);
    std::mt19937_64 rng(shot.seed);
    auto uni = [&](double a, double b) {
      return std::uniform_real_distribution<double>(a, b)(rng);
    };
    const double yaw_draw = uni(-M_PI, M_PI);
    const double lateral_draw = uni(-0.04, 0.04);
    const double part_yaw = std::isfinite(shot.part_yaw_rad) ? shot.part_yaw_rad : yaw_draw;
    const double lateral = std::isfinite(shot.lateral_m) ? shot.lateral_m : lateral_draw;
    const double belt_z = cfg.conveyor.top_height_m;
    const double t0 = world->time_s();
    GraspTruth truth;

    const Pose T_part = on_belt(shot.part_type, g.stable_pose, shot.belt_x_m, lateral, part_yaw);
    // the taught tool (its k-th equivalent about the approach axis): it points straight down, so
    // only its yaw about the world vertical matters (a half turn mirrors the bracket in the image:
    // both equivalents are separate views with their own reference grasp)
    const Pose T_taught =
        T_part * g.T_part_tool * Eigen::AngleAxisd(2 * M_PI * k / n_eq, Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d p = T_taught.translation();
    const Eigen::Vector3d tx = T_taught.rotation().col(0);
    const double taught_yaw = std::atan2(tx.y(), tx.x());
    // tool z points down, so +skew about the tool axis (clockwise in the image) = +yaw of the tool
    // about the world vertical relative to the part
    const double skew = with_skew ? shot.yaw_misalignment_rad : 0.0;
    const double yaw = wrap_pi(taught_yaw + skew);
    const Eigen::Matrix3d R_tool =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Vector3d off = with_skew ? Eigen::Vector3d(shot.offset_x_m, shot.offset_y_m, 0.0)
                                          : Eigen::Vector3d::Zero();
    Eigen::Vector3d grasp = p - R_tool * off;  // the part shows at +offset in the tool frame
    grasp.z() = std::max(p.z(), belt_z + kPadClear);
    const Eigen::Vector3d high = grasp + Eigen::Vector3d(0, 0, 0.2);

    park(s);
    open_high(g.mode, high, yaw);
    const bool with_part = shot.kind == GraspShot::Kind::kHeld;
    if (with_part) {
      world->place_part(s, T_part);
      step(0.15);
    }
    teleport(carrier_q(grasp, yaw));
    grip(255, g.mode, shot.force);
    for (int i = 0; i < 200 && !world->gripper_status().object_detected; ++i) step(0.01);
    step(0.1);
    const double lift = std::clamp(shot.lift_m, 0.03, 0.30);
    move(carrier_q(grasp + Eigen::Vector3d(0, 0, lift), yaw), 0.4);
    step(0.3);

    if (with_part) {
      const Pose T_tool_part = world->T_world_tool().inverse() *
                               world->parts()[static_cast<std::size_t>(s)].T_world_part;
      truth.held = world->gripper_status().object_detected &&
                   world->parts()[static_cast<std::size_t>(s)].T_world_part.translation().z() >
                       T_part.translation().z() + 0.6 * lift;
      auto it = taught.find(key);
      const Pose ref = it != taught.end() ? it->second : T_tool_part;
      const Eigen::Matrix3d R_delta = T_tool_part.rotation() * ref.rotation().transpose();
      const Eigen::Vector3d x = R_delta * Eigen::Vector3d::UnitX();
      truth.skew_rad = std::atan2(x.y(), x.x());
      truth.tilt_rad = std::acos(std::clamp((R_delta * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
      const Eigen::Vector3d d = T_tool_part.translation() - ref.translation();
      truth.offset_x_m = d.x();
      truth.offset_y_m = d.y();
      if (!with_skew) taught[key] = T_tool_part;
    } else if (shot.kind == GraspShot::Kind::kPartOnBelt) {
      // a missed grasp: the part lies on the belt where the webcam looks
      const Pose T_cam = world->T_world_camera(CameraId::kWebcam);
      const Eigen::Vector3d o = T_cam.translation(), dir = T_cam.rotation().col(2);
      Eigen::Vector3d hit = o;
      if (dir.z() < -1e-3) hit = o + dir * ((belt_z - o.z()) / dir.z());
      const Pose T_belt = world->T_world_belt();
      const double bx =
          std::clamp(hit.x() - T_belt.translation().x() + uni(-0.02, 0.02), -0.45, 0.45);
      const double by =
          std::clamp(hit.y() - T_belt.translation().y() + uni(-0.02, 0.02), -0.09, 0.09);
      world->place_part(s, on_belt(shot.part_type, g.stable_pose, bx, by, uni(-M_PI, M_PI)));
      step(0.2);
    }
    truth.sim_time_s = world->time_s() - t0;
    return truth;
  }

  void ensure_taught(const std::string& type, int stable_pose, int equivalent) {
    const SceneGrasp& g = find(type, stable_pose);
    const int n_eq = std::max(1, g.symmetry_order);
    const int k = ((equivalent % n_eq) + n_eq) % n_eq;
    if (taught.count(std::make_tuple(type, g.stable_pose, k))) return;
    GraspShot ref;
    ref.part_type = type;
    ref.stable_pose = g.stable_pose;
    ref.equivalent = k;
    ref.force = 0.6;
    ref.seed = 0x7A06487ull;
    const GraspTruth t = run(ref, false);
    if (!t.held)
      throw Error("grasp scene: the taught grasp of '" + type + "' stable pose " +
                  std::to_string(g.stable_pose) + " does not hold the part");
  }
};

int grasp_scene_stable_pose(const std::string& part_type) noexcept {
  for (const auto& t : kTaught)
    if (part_type == t.part) return t.stable_pose;
  return -1;
}

GraspScene::GraspScene(const model::CellConfig& config, std::vector<SceneGrasp> grasps)
    : impl_(std::make_unique<Impl>()) {
  model::CellConfig c = config;
  // the gantry carrier: the webcam and gripper are the same on the palm, and so is the pads'
  // distance from it (the arm's tool depth: 0.20 m on the shipped arm, where the carrier's default
  // 0.19 m held every part 1 cm nearer the webcam than the arm does)
  if (!c.robot_file.empty()) {
    const std::string path = (std::filesystem::path(c.data_dir) / c.robot_file).string();
    const Pose T = robot::load_robot(path).T_flange_tool;
    c.carrier.tool_depth_m = (T.rotation().transpose() * T.translation()).z();
  }
  c.robot_file.clear();
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  c.conveyor.initial_speed_mps = 0.0;
  std::vector<std::string> types;
  for (const auto& t : kTaught) types.emplace_back(t.part);
  for (const auto& g : grasps) types.push_back(g.part_type);
  for (const auto& t : types)
    if (std::find(c.spawner.types.begin(), c.spawner.types.end(), t) == c.spawner.types.end())
      c.spawner.types.push_back(t);
  c.spawner.pool_per_type = 1;
  impl_->cfg = c;
  impl_->world = std::make_unique<World>(c, std::nullopt, true);
  impl_->hold = std::make_unique<HoldController>(*impl_->world);
  if (grasps.empty())
    for (const auto& t : kTaught)
      if (impl_->world->part_type_index(t.part) >= 0) grasps.push_back(impl_->builtin(t));
  for (const auto& g : grasps) {
    const int t = impl_->world->part_type_index(g.part_type);
    if (t < 0) throw Error("grasp scene: grasp of unknown part type '" + g.part_type + "'");
    const auto& poses = impl_->world->part_types()[static_cast<std::size_t>(t)].stable_poses;
    if (g.stable_pose < 0 || g.stable_pose >= static_cast<int>(poses.size()))
      throw Error("grasp scene: '" + g.part_type + "' has no stable pose " +
                  std::to_string(g.stable_pose));
    const Eigen::Vector3d z = poses[static_cast<std::size_t>(g.stable_pose)].R_rest_part *
                              g.T_part_tool.rotation().col(2);
    if (z.z() > -0.995)
      throw Error("grasp scene: the grasp of '" + g.part_type + "' stable pose " +
                  std::to_string(g.stable_pose) + " does not come straight down (tool z . down = " +
                  std::to_string(-z.z()) + "): the carrier only turns about the vertical");
  }
  impl_->grasps = std::move(grasps);
  impl_->grip(0, M::kBasic, 0.5);
  impl_->step(0.6);  // activation
}

GraspScene::~GraspScene() = default;

std::vector<std::string> GraspScene::part_types() const {
  std::vector<std::string> out;
  for (const auto& g : impl_->grasps)
    if (std::find(out.begin(), out.end(), g.part_type) == out.end()) out.push_back(g.part_type);
  return out;
}

std::vector<int> GraspScene::stable_poses(const std::string& part_type) const {
  std::vector<int> out;
  for (const auto& g : impl_->grasps)
    if (g.part_type == part_type) out.push_back(g.stable_pose);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

int GraspScene::pose_class(const std::string& part_type, int stable_pose) const {
  const SceneGrasp& g = impl_->find(part_type, stable_pose);
  return impl_->part_type(part_type)
      .stable_poses.at(static_cast<std::size_t>(g.stable_pose))
      .pose_class;
}

int GraspScene::equivalents(const std::string& part_type, int stable_pose) const {
  return std::max(1, impl_->find(part_type, stable_pose).symmetry_order);
}

bool GraspScene::yaw_symmetric(const std::string& part_type, int stable_pose) const {
  return impl_->find(part_type, stable_pose).symmetry_order == 0;
}

GraspTruth GraspScene::shoot(const GraspShot& shot, hal::RgbImage& out) {
  impl_->ensure_taught(shot.part_type, shot.stable_pose, shot.equivalent);
  const GraspTruth t = impl_->run(shot, true);
  impl_->world->render(CameraId::kWebcam, &out, nullptr, nullptr);
  if (shot.light != 1.0)
    for (auto& v : out.data)
      v = static_cast<std::uint8_t>(std::clamp(std::lround(v * shot.light), 0L, 255L));
  return t;
}

Pose GraspScene::taught_T_tool_part(const std::string& part_type, int stable_pose) const {
  const int pose = impl_->find(part_type, stable_pose).stable_pose;
  impl_->ensure_taught(part_type, pose, 0);
  return impl_->taught.at(std::make_tuple(part_type, pose, 0));
}

}  // namespace trackpick::sim
