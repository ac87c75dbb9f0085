#include "trackpick/perception/model_db.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/depth_renderer.hpp"
#include "trackpick/perception/descriptors.hpp"

namespace trackpick::perception {

namespace {
// icosahedron subdivided `level` times; returns face centres on the unit sphere
std::vector<Eigen::Vector3d> icosphere_face_centres(int level) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    const auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> nf;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      nf.emplace_back(tri[0], a, c);
      nf.emplace_back(tri[1], b, a);
      nf.emplace_back(tri[2], c, b);
      nf.emplace_back(a, b, c);
    }
    f = nf;
  }
  std::vector<Eigen::Vector3d> centres;
  for (const auto& tri : f) {
    centres.push_back((v[static_cast<std::size_t>(tri[0])] + v[static_cast<std::size_t>(tri[1])] +
                       v[static_cast<std::size_t>(tri[2])])
                          .normalized());
  }
  return centres;
}

double mean_spacing_deg(const std::vector<Eigen::Vector3d>& d) {
  double sum = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    double best = -1;
    for (std::size_t j = 0; j < d.size(); ++j) {
      if (i != j) best = std::max(best, d[i].dot(d[j]));
    }
    sum += std::acos(std::clamp(best, -1.0, 1.0));
  }
  return sum / static_cast<double>(d.size()) * 180.0 / std::numbers::pi;
}
}  // namespace

std::vector<Eigen::Vector3d> view_directions(double step_deg, double* realised_step_deg) {
  if (!(step_deg >= 2.0 && step_deg <= 90.0)) {
    throw Error("step-deg: " + std::to_string(step_deg) + " outside [2, 90] degrees");
  }
  std::vector<Eigen::Vector3d> best;
  double best_err = 1e9, best_step = 0;
  for (int level = 0; level <= 4; ++level) {
    auto d = icosphere_face_centres(level);
    const double s = mean_spacing_deg(d);
    if (std::abs(s - step_deg) < best_err) {
      best_err = std::abs(s - step_deg);
      best = std::move(d);
      best_step = s;
    }
    if (s < step_deg) break;
  }
  if (realised_step_deg != nullptr) *realised_step_deg = best_step;
  return best;
}

ModelEntry build_model_entry(const std::string& name, const TriangleMesh& mesh,
                             const DbParams& params, const ProgressFn& progress) {
  ModelEntry e;
  e.name = name;
  e.mesh = mesh;
  e.mass = mass_properties(mesh);
  e.stable_poses = compute_stable_poses(mesh);
  e.symmetry = find_symmetries(mesh);
  const auto dirs = view_directions(params.step_deg);
  RasterDepthRenderer renderer;
  DepthImage depth;
  const std::vector<MeshInstance> inst{{&e.mesh, Pose::Identity()}};
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const Eigen::Vector3d eye = e.mass.com + params.radius_m * dirs[i];
    const Eigen::Vector3d up =
        std::abs(dirs[i].z()) > 0.95 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
    const Pose T_world_camera = look_at(eye, e.mass.com, up);
    renderer.render(inst, params.camera, T_world_camera, depth);
    const auto pts = back_project(depth, params.camera);
    const OrientedCloud cloud = prepare_cloud(pts, params.voxel_m, params.normal_radius_m);
    ModelView view;
    view.T_camera_part = T_world_camera.inverse();
    view.num_points = static_cast<std::uint32_t>(cloud.points.size());
    if (!cloud.points.empty()) {
      Eigen::Vector3f c = Eigen::Vector3f::Zero();
      for (const auto& p : cloud.points) c += p;
      view.centroid_camera = c / static_cast<float>(cloud.points.size());
      view.descriptors = compute_descriptors(cloud, params.descriptor, params.normal_radius_m);
      view.roll_histogram = roll_histogram(cloud, view.centroid_camera);
    }
    e.views.push_back(std::move(view));
    if (progress) progress(i + 1, dirs.size(), name);
  }
  return e;
}

std::vector<std::string> list_mesh_files(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir + ": not a directory");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".stl" || ext == ".ply" || ext == ".obj") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

ModelDb build_model_db(const std::string& dir, const DbParams& params, const ProgressFn& progress) {
  const auto files = list_mesh_files(dir);
  if (files.empty()) throw Error(dir + ": no STL, PLY or OBJ meshes found");
  ModelDb db;
  db.params = params;
  view_directions(params.step_deg, &db.realised_step_deg);
  for (const auto& f : files) {
    const TriangleMesh mesh = load_mesh(f, params.units);
    try {
      db.models.push_back(
          build_model_entry(std::filesystem::path(f).stem().string(), mesh, params, progress));
    } catch (const Error& e) {
      throw Error(f + ": " + e.what());
    }
  }
  return db;
}

}  // namespace trackpick::perception
