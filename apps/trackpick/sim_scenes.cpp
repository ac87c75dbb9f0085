#include "sim_scenes.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "trackpick/cell/camera_extrinsics.hpp"
#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/hal_frame.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::app {

namespace {
Pose far_away(int i) {  // parked out of every camera's view (never stepped)
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(20.0 + 0.5 * i, 20.0, 0.2);
  return T;
}
}  // namespace

SimSceneSource::SimSceneSource(const std::vector<perception::ModelEntry>& models,
                               SimSceneConfig config, std::uint64_t seed)
    : models_(models), config_(std::move(config)), seed_(seed) {
  for (auto& m : models_) m.views.clear();
  const std::string path =
      config_.cell_file.empty()
          ? (std::filesystem::path(model::default_data_dir()) / "cell.yaml").string()
          : config_.cell_file;
  cell_ = model::load_cell_config(path);
  cell_.spawner.enabled = false;
  cell_.conveyor.start_running = false;
  cell_.conveyor.initial_speed_mps = 0.0;
  cell_.seed = seed;
  world_ = sim::World::create(cell_, true);
  if (!cell_.robot_file.empty()) {
    const robot::RobotModel rm =
        robot::load_robot((std::filesystem::path(cell_.data_dir) / cell_.robot_file).string());
    T_base_world_ = rm.T_world_base.inverse();
  }
  {
    cell::CameraExtrinsics truth;
    truth.T_base_kinect = true_T_base_kinect();
    const cell::CameraExtrinsics e = cell::load_camera_extrinsics(cell_, truth);
    T_base_kinect_ = e.T_base_kinect;
    kinect_source_ = e.kinect_source;
  }
  bool any = false;
  for (const auto& t : world_->part_types()) {
    int idx = -1;
    for (std::size_t m = 0; m < models_.size(); ++m) {
      if (models_[m].name == t.name) idx = static_cast<int>(m);
    }
    model_of_type_.push_back(idx);
    any = any || idx >= 0;
  }
  if (!any) throw Error("sim scenes: none of the DB's models is a part of the cell (" + path + ")");
  if (config_.min_parts < 1 || config_.max_parts < config_.min_parts)
    throw Error("sim scenes: bad part count range");
}

SimSceneSource::~SimSceneSource() = default;

std::string SimSceneSource::describe() const {
  std::ostringstream os;
  os << "sim (MuJoCo cell " << cell_.source
     << ", Kinect rendered with the sim depth model, mounting "
     << (kinect_source_ == "nominal" ? std::string("the true one")
                                     : "calibrated (" + kinect_source_ + ")")
     << ", " << config_.min_parts << "-" << config_.max_parts << " parts at belt x in ["
     << config_.x_min_m << ", " << config_.x_max_m << "] m, seed " << seed_ << ")";
  return os.str();
}

perception::RecognizerConfig SimSceneSource::recognizer_config() const {
  // the cell's recognizer: the tuning file's settings over the belt top (as `trackpick run`)
  return cell::run_recognizer_config(cell_, T_base_world_ * world_->T_world_belt(),
                                     cell::load_cell_settings(cell_));
}

perception::LabelledScene SimSceneSource::scene(std::size_t index) {
  std::mt19937_64 rng(seed_ * 0x9E3779B97F4A7C15ULL + index);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const auto& types = world_->part_types();
  const auto& pool = world_->parts();
  for (std::size_t i = 0; i < pool.size(); ++i)
    world_->place_part(static_cast<int>(i), far_away(static_cast<int>(i)));
  std::vector<int> usable;
  for (std::size_t t = 0; t < types.size(); ++t) {
    if (model_of_type_[t] >= 0 && !types[t].stable_poses.empty())
      usable.push_back(static_cast<int>(t));
  }
  perception::LabelledScene s;
  const int n = config_.min_parts +
                static_cast<int>(uni(rng) * (config_.max_parts - config_.min_parts + 1) - 1e-9);
  std::vector<std::pair<Eigen::Vector2d, double>> placed;
  std::vector<bool> taken(pool.size(), false);
  const Pose T_world_belt = world_->T_world_belt();
  for (int k = 0; k < n; ++k) {
    const int t =
        usable[std::min(usable.size() - 1,
                        static_cast<std::size_t>(uni(rng) * static_cast<double>(usable.size())))];
    const model::PartType& pt = types[static_cast<std::size_t>(t)];
    const int sp =
        std::min(static_cast<int>(pt.stable_poses.size()) - 1,
                 static_cast<int>(uni(rng) * static_cast<double>(pt.stable_poses.size())));
    const double yaw = (2.0 * uni(rng) - 1.0) * std::numbers::pi;
    const double radius = 0.5 * pt.extent.norm();
    bool ok = false;
    Eigen::Vector2d c;
    for (int attempt = 0; attempt < 50 && !ok; ++attempt) {
      c = Eigen::Vector2d(config_.x_min_m + (config_.x_max_m - config_.x_min_m) * uni(rng),
                          (2.0 * uni(rng) - 1.0) * config_.lateral_m);
      ok = true;
      for (const auto& [pc, pr] : placed)
        ok = ok && (pc - c).norm() > pr + radius + config_.min_gap_m;
    }
    if (!ok) continue;
    int slot = -1;
    for (std::size_t i = 0; i < pool.size() && slot < 0; ++i) {
      if (pool[i].type == t && !taken[i]) slot = static_cast<int>(i);
    }
    if (slot < 0) continue;
    taken[static_cast<std::size_t>(slot)] = true;
    placed.emplace_back(c, radius);
    // the COM at (c, com height) in the belt frame: origin offset by the rotated COM
    const model::StablePose& st = pt.stable_poses[static_cast<std::size_t>(sp)];
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                              st.R_rest_part.toRotationMatrix();
    Pose T_belt_part = Pose::Identity();
    T_belt_part.linear() = R;
    T_belt_part.translation() = Eigen::Vector3d(c.x(), c.y(), st.com_height_m) - R * pt.com;
    const Pose T_world_part = T_world_belt * T_belt_part;
    world_->place_part(slot, T_world_part);
    perception::PlacedPart p;
    p.model_index = model_of_type_[static_cast<std::size_t>(t)];
    const perception::ModelEntry& e = models_[static_cast<std::size_t>(p.model_index)];
    p.type = e.name;
    p.T_base_part = T_base_world_ * T_world_part;
    // the DB's stable pose with the same face down
    const Eigen::Vector3d down_part =
        st.R_rest_part.toRotationMatrix().transpose() * -Eigen::Vector3d::UnitZ();
    double best = -2.0;
    for (std::size_t i = 0; i < e.stable_poses.size(); ++i) {
      const double d = e.stable_poses[i].normal_part.dot(down_part);
      if (d > best) {
        best = d;
        p.stable_pose_id = static_cast<int>(i);
      }
    }
    s.parts.push_back(p);
  }
  // one physics step (arm held by its bias torques) so that the sensor noise differs per scene
  if (world_->has_arm()) {
    Eigen::VectorXd tau;
    world_->arm_bias_torque(tau);
    (void)world_->set_arm_torque(tau);
  }
  world_->step();
  hal_frame_.intrinsics = world_->intrinsics(sim::CameraId::kKinect);
  world_->render(sim::CameraId::kKinect, &hal_frame_.rgb, nullptr, &hal_frame_.depth);
  hal_frame_.stamp_ns = static_cast<std::int64_t>(index) * 33'333'333;
  perception::from_hal(hal_frame_, T_base_kinect(), s.frame);
  return s;
}

}  // namespace trackpick::app
