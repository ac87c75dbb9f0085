#include "trackpick/perception/depth_renderer.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::perception {

void RasterDepthRenderer::render(const std::vector<MeshInstance>& instances, const Intrinsics& K,
                                 const Pose& T_world_camera, DepthImage& depth,
                                 std::vector<std::uint16_t>* instance_id) {
  depth.resize(K.width, K.height);
  if (instance_id != nullptr) instance_id->assign(depth.z_m.size(), 0);
  const Pose T_camera_world = T_world_camera.inverse();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const float near = static_cast<float>(near_m_);
  // inverse depth buffer: larger = closer; 0 = empty
  std::vector<float>& zbuf = depth.z_m;
  for (std::size_t inst = 0; inst < instances.size(); ++inst) {
    const MeshInstance& mi = instances[inst];
    if (mi.mesh == nullptr) continue;
    const Eigen::Matrix4f T = (T_camera_world * mi.T_world_mesh).matrix().cast<float>();
    cam_vertices_.resize(mi.mesh->vertices.size());
    for (std::size_t i = 0; i < cam_vertices_.size(); ++i) {
      cam_vertices_[i] = T.topLeftCorner<3, 3>() * mi.mesh->vertices[i] + T.topRightCorner<3, 1>();
    }
    for (const Eigen::Vector3i& tri : mi.mesh->triangles) {
      const Eigen::Vector3f& a = cam_vertices_[static_cast<std::size_t>(tri[0])];
      const Eigen::Vector3f& b = cam_vertices_[static_cast<std::size_t>(tri[1])];
      const Eigen::Vector3f& c = cam_vertices_[static_cast<std::size_t>(tri[2])];
      if (a.z() < near || b.z() < near || c.z() < near) continue;
      const float ax = fx * a.x() / a.z() + cx, ay = fy * a.y() / a.z() + cy;
      const float bx = fx * b.x() / b.z() + cx, by = fy * b.y() / b.z() + cy;
      const float qx = fx * c.x() / c.z() + cx, qy = fy * c.y() / c.z() + cy;
      const float area = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax);
      if (std::abs(area) < 1e-12f) continue;
      const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({ax, bx, qx}))));
      const int u1 = std::min(K.width - 1, static_cast<int>(std::floor(std::max({ax, bx, qx}))));
      const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({ay, by, qy}))));
      const int v1 = std::min(K.height - 1, static_cast<int>(std::floor(std::max({ay, by, qy}))));
      if (u0 > u1 || v0 > v1) continue;
      const float inv_area = 1.0f / area;
      const float iza = 1.0f / a.z(), izb = 1.0f / b.z(), izc = 1.0f / c.z();
      for (int v = v0; v <= v1; ++v) {
        const float py = static_cast<float>(v);
        for (int u = u0; u <= u1; ++u) {
          const float px = static_cast<float>(u);
          // barycentrics (both windings accepted: the sign of `area` normalizes them)
          const float w0 = ((bx - px) * (qy - py) - (by - py) * (qx - px)) * inv_area;
          const float w1 = ((qx - px) * (ay - py) - (qy - py) * (ax - px)) * inv_area;
          const float w2 = 1.0f - w0 - w1;
          // top-left rule not needed for depth; a small epsilon closes seams between triangles
          if (w0 < -1e-6f || w1 < -1e-6f || w2 < -1e-6f) continue;
          const float iz = w0 * iza + w1 * izb + w2 * izc;  // 1/z is affine in screen space
          const std::size_t idx = static_cast<std::size_t>(v) * static_cast<std::size_t>(K.width) +
                                  static_cast<std::size_t>(u);
          if (iz > zbuf[idx]) {
            zbuf[idx] = iz;
            if (instance_id != nullptr) (*instance_id)[idx] = static_cast<std::uint16_t>(inst + 1);
          }
        }
      }
    }
  }
  for (float& z : zbuf) z = z > 0.0f ? 1.0f / z : 0.0f;
}

}  // namespace trackpick::perception
