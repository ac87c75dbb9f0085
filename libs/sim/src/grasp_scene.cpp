// Wrist-webcam images of real simulated grasps (see grasp_scene.hpp).
#include "trackpick/sim/grasp_scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>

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

constexpr double kLift = 0.12;  // lift after closing [m] (assumed: clear of the belt)
constexpr double kPadClear =
    0.023;  // pads (40 mm) stay this far above the belt [m] (as gripper_test)

double wrap_pi(double a) { return std::remainder(a, 2 * M_PI); }

double min_jerk(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (10 - 15 * t + 6 * t * t);
}

}  // namespace

struct GraspScene::Impl {
  CellConfig cfg;
  std::unique_ptr<World> world;
  std::unique_ptr<HoldController> hold;
  std::map<std::string, int> slot;     // pool slot used per type
  std::map<std::string, Pose> taught;  // settled T_tool_part of a perfect grasp
  hal::GripperCommand cmd;

  const Taught& find(const std::string& type) const {
    for (const auto& t : kTaught)
      if (type == t.part && world->part_type_index(type) >= 0) return t;
    std::string known;
    for (const auto& t : kTaught) known += std::string(known.empty() ? "" : ", ") + t.part;
    throw Error("grasp scene: no taught grasp for part type '" + type + "' (known: " + known + ")");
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

  // open the fingers in `mode` high above the belt, away from any part
  void open_high(M mode, const Eigen::Vector3d& above, double yaw) {
    teleport(carrier_q(above, yaw));
    grip(0, mode, 0.5);
    for (int i = 0; i < 3000; ++i) {
      step(0.01);
      const auto& st = world->gripper_status();
      if (st.activated && !st.moving && !st.mode_changing && st.opening_m > 0.15) break;
    }
  }

  void park(int s) {
    Pose T = Pose::Identity();
    T.translation() =
        Eigen::Vector3d(-3.0 - 0.3 * s, -3.0, 0.05);  // on the floor, out of every view
    world->place_part(s, T);
  }

  // the part at rest on the belt in the taught stable pose, yawed by `yaw` about the vertical
  Pose on_belt(const std::string& type, const Taught& g, double x, double lateral,
               double yaw) const {
    const auto& pt = world->part_types()[static_cast<std::size_t>(world->part_type_index(type))];
    const auto& sp = pt.stable_poses.at(static_cast<std::size_t>(g.stable_pose));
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
    const Taught& g = find(shot.part_type);
    const int s = slot_for(shot.part_type);
    for (const auto& [name, other] : slot)
      if (other != s) park(other);
    std::mt19937_64 rng(shot.seed);
    auto uni = [&](double a, double b) {
      return std::uniform_real_distribution<double>(a, b)(rng);
    };
    const double part_yaw = uni(-M_PI, M_PI);
    const double lateral = uni(-0.04, 0.04);
    const double belt_z = cfg.conveyor.top_height_m;
    const double t0 = world->time_s();
    GraspTruth truth;

    const Pose T_part = on_belt(shot.part_type, g, shot.belt_x_m, lateral, part_yaw);
    const Eigen::Vector3d p = T_part * g.point;
    const Eigen::Vector3d a = T_part.rotation() * g.axis;
    // the fingers close along tool x (scissor: tool y); tool x = world x rotated by the yaw
    // (not folded into +-90 deg: the tool meets the part always from the same side, so the
    // bracket, which a half turn would mirror in the image, always looks the same when correct)
    const double taught_yaw = std::atan2(a.y(), a.x()) - (g.mode == M::kScissor ? M_PI / 2 : 0.0);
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
    move(carrier_q(grasp + Eigen::Vector3d(0, 0, kLift), yaw), 0.4);
    step(0.3);

    if (with_part) {
      const Pose T_tool_part = world->T_world_tool().inverse() *
                               world->parts()[static_cast<std::size_t>(s)].T_world_part;
      truth.held = world->gripper_status().object_detected &&
                   world->parts()[static_cast<std::size_t>(s)].T_world_part.translation().z() >
                       T_part.translation().z() + 0.6 * kLift;
      auto it = taught.find(shot.part_type);
      const Pose ref = it != taught.end() ? it->second : T_tool_part;
      const Eigen::Matrix3d R_delta = T_tool_part.rotation() * ref.rotation().transpose();
      const Eigen::Vector3d x = R_delta * Eigen::Vector3d::UnitX();
      truth.skew_rad = std::atan2(x.y(), x.x());
      truth.tilt_rad = std::acos(std::clamp((R_delta * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
      const Eigen::Vector3d d = T_tool_part.translation() - ref.translation();
      truth.offset_x_m = d.x();
      truth.offset_y_m = d.y();
      if (!with_skew) taught[shot.part_type] = T_tool_part;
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
      world->place_part(s, on_belt(shot.part_type, g, bx, by, uni(-M_PI, M_PI)));
      step(0.2);
    }
    truth.sim_time_s = world->time_s() - t0;
    return truth;
  }

  void ensure_taught(const std::string& type) {
    if (taught.count(type)) return;
    GraspShot ref;
    ref.part_type = type;
    ref.force = 0.6;
    ref.seed = 0x7A06487ull;
    const GraspTruth t = run(ref, false);
    if (!t.held)
      throw Error("grasp scene: the taught grasp of '" + type + "' does not hold the part");
  }
};

int grasp_scene_stable_pose(const std::string& part_type) noexcept {
  for (const auto& t : kTaught)
    if (part_type == t.part) return t.stable_pose;
  return -1;
}

GraspScene::GraspScene(const CellConfig& config) : impl_(std::make_unique<Impl>()) {
  CellConfig c = config;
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
  for (const auto& t : kTaught)
    if (std::find(c.spawner.types.begin(), c.spawner.types.end(), t.part) == c.spawner.types.end())
      c.spawner.types.push_back(t.part);
  c.spawner.pool_per_type = 1;
  impl_->cfg = c;
  impl_->world = std::make_unique<World>(c, std::nullopt, true);
  impl_->hold = std::make_unique<HoldController>(*impl_->world);
  impl_->grip(0, M::kBasic, 0.5);
  impl_->step(0.6);  // activation
}

GraspScene::~GraspScene() = default;

std::vector<std::string> GraspScene::part_types() const {
  std::vector<std::string> out;
  for (const auto& t : kTaught)
    if (impl_->world->part_type_index(t.part) >= 0) out.push_back(t.part);
  return out;
}

bool GraspScene::yaw_symmetric(const std::string& part_type) const {
  return impl_->find(part_type).yaw_symmetric;
}

GraspTruth GraspScene::shoot(const GraspShot& shot, hal::RgbImage& out) {
  impl_->find(shot.part_type);
  impl_->ensure_taught(shot.part_type);
  const GraspTruth t = impl_->run(shot, true);
  impl_->world->render(CameraId::kWebcam, &out, nullptr, nullptr);
  if (shot.light != 1.0)
    for (auto& v : out.data)
      v = static_cast<std::uint8_t>(std::clamp(std::lround(v * shot.light), 0L, 255L));
  return t;
}

Pose GraspScene::taught_T_tool_part(const std::string& part_type) const {
  impl_->ensure_taught(part_type);
  return impl_->taught.at(part_type);
}

}  // namespace trackpick::sim
