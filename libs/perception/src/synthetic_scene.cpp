#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <sstream>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/scene_source.hpp"

namespace trackpick::perception {

Pose default_synthetic_camera() {
  // assumed layout: Kinect 1.0 m above the belt centre, tilted 10° about the base x axis
  const Eigen::Vector3d eye(0.0, -0.176, 1.0);
  return look_at(eye, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
}

std::vector<ModelEntry> scene_models(const std::string& dir, MeshUnits units) {
  std::vector<ModelEntry> out;
  for (const auto& f : list_mesh_files(dir)) {
    ModelEntry e;
    e.name = std::filesystem::path(f).stem().string();
    e.mesh = load_mesh(f, units);
    e.mass = mass_properties(e.mesh);
    try {
      e.stable_poses = compute_stable_poses(e.mesh);
    } catch (const Error& err) {
      throw Error(f + ": " + err.what());
    }
    e.symmetry = find_symmetries(e.mesh);
    out.push_back(std::move(e));
  }
  if (out.empty()) throw Error(dir + ": no STL, PLY or OBJ meshes found");
  return out;
}

SyntheticSceneSource::SyntheticSceneSource(std::vector<ModelEntry> models,
                                           SyntheticSceneConfig config, std::uint64_t seed)
    : models_(std::move(models)), config_(std::move(config)), seed_(seed) {
  if (models_.empty()) throw Error("synthetic scenes: no models");
  if (config_.T_base_camera.matrix().isIdentity())
    config_.T_base_camera = default_synthetic_camera();
  belt_ = transformed(make_box(2.0, 2.0, 0.02),
                      Pose(Eigen::Translation3d(0, 0, -0.01)));  // top face at z = 0
}

std::string SyntheticSceneSource::describe() const {
  std::ostringstream os;
  os << "synthetic (CPU rasterizer + Kinect v1 noise model, belt plane, " << config_.min_parts
     << "-" << config_.max_parts << " parts per scene, seed " << seed_ << "; not the MuJoCo cell)";
  return os.str();
}

LabelledScene SyntheticSceneSource::scene(std::size_t index) {
  std::mt19937_64 rng(seed_ * 0x9E3779B97F4A7C15ULL + index);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  LabelledScene s;
  const int n = config_.min_parts +
                static_cast<int>(uni(rng) * (config_.max_parts - config_.min_parts + 1) - 1e-9);
  std::vector<std::pair<Eigen::Vector2d, double>> placed;  // (centre, radius)
  std::vector<MeshInstance> inst{{&belt_, Pose::Identity()}};
  for (int k = 0; k < n; ++k) {
    const int m = std::min(static_cast<int>(uni(rng) * static_cast<double>(models_.size())),
                           static_cast<int>(models_.size()) - 1);
    const ModelEntry& e = models_[static_cast<std::size_t>(m)];
    // stable pose by its probability
    double r = uni(rng), acc = 0;
    int sp = 0;
    for (std::size_t i = 0; i < e.stable_poses.size(); ++i) {
      acc += e.stable_poses[i].probability;
      if (r <= acc) {
        sp = static_cast<int>(i);
        break;
      }
      sp = static_cast<int>(i);
    }
    double radius = 0;
    for (const auto& v : e.mesh.vertices)
      radius = std::max(radius, (v.cast<double>() - e.mass.com).norm());
    bool ok = false;
    Eigen::Vector2d c;
    for (int attempt = 0; attempt < 50 && !ok; ++attempt) {
      c = config_.area_min +
          (config_.area_max - config_.area_min).cwiseProduct(Eigen::Vector2d(uni(rng), uni(rng)));
      ok = true;
      for (const auto& [pc, pr] : placed)
        ok = ok && (pc - c).norm() > pr + radius + config_.min_gap_m;
    }
    if (!ok) continue;
    placed.emplace_back(c, radius);
    const double yaw = (uni(rng) * 2 - 1) * std::numbers::pi;
    Pose T = Pose(Eigen::Translation3d(c.x(), c.y(), 0)) *
             Pose(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) *
             e.stable_poses[static_cast<std::size_t>(sp)].T_plane_part;
    s.parts.push_back({e.name, m, T, sp});
  }
  for (const auto& p : s.parts)
    inst.push_back({&models_[static_cast<std::size_t>(p.model_index)].mesh, p.T_base_part});
  s.frame.intrinsics = config_.camera;
  s.frame.T_base_camera = config_.T_base_camera;
  s.frame.stamp_s = static_cast<double>(index) / 30.0;
  renderer_.render(inst, config_.camera, config_.T_base_camera, s.frame.depth);
  if (config_.add_noise) apply_kinect_noise(s.frame.depth, config_.camera, config_.noise, rng());
  return s;
}

}  // namespace trackpick::perception
