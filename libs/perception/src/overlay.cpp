#include "trackpick/perception/overlay.hpp"

#include "trackpick/perception/image_io.hpp"
#include "trackpick/perception/mesh.hpp"

namespace trackpick::perception {

void write_recognition_overlay(const std::string& path, const RgbdFrame& frame,
                               const RecognitionResult& result, const ModelDb& db) {
  std::vector<OverlayPoints> layers;
  std::vector<std::pair<Eigen::Vector2d, std::string>> labels;
  const Pose T_camera_base = frame.T_base_camera.inverse();
  for (const auto& cluster : result.clusters_base) {
    OverlayPoints scene{{}, 90, 160, 255, 1};
    scene.points_camera.reserve(cluster.size());
    for (const auto& p : cluster)
      scene.points_camera.push_back((T_camera_base * p.cast<double>()).cast<float>());
    layers.push_back(std::move(scene));
  }
  for (const Detection& d : result.detections) {
    if (d.model_index >= 0 && d.model_index < static_cast<int>(db.models.size())) {
      OverlayPoints model{{}, 255, 60, 60, 1};
      std::vector<Eigen::Vector3f> pts, nrm;
      sample_surface(db.models[static_cast<std::size_t>(d.model_index)].mesh, 0.004, 1u, pts, nrm);
      for (std::size_t k = 0; k < pts.size(); ++k) {
        // only the surface facing the camera
        const Eigen::Vector3d pc = d.T_camera_part * pts[k].cast<double>();
        const Eigen::Vector3d nc = d.T_camera_part.linear() * nrm[k].cast<double>();
        if (nc.dot(pc) < 0) model.points_camera.push_back(pc.cast<float>());
      }
      layers.push_back(std::move(model));
    }
    const Eigen::Vector3d pc = d.T_camera_part.translation();
    if (pc.z() > 0)
      labels.emplace_back(project(frame.intrinsics, pc) + Eigen::Vector2d(8, -8), d.type);
  }
  write_overlay(path, frame.depth, frame.rgb.rgb.empty() ? nullptr : &frame.rgb, frame.intrinsics,
                layers, labels);
}

}  // namespace trackpick::perception
