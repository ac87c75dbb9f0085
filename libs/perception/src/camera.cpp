#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/hal_frame.hpp"

#include <cmath>
#include <fstream>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/hal/distortion.hpp"

namespace trackpick::perception {

std::vector<Eigen::Vector3f> back_project(const DepthImage& depth, const Intrinsics& K,
                                          int stride) {
  std::vector<Eigen::Vector3f> out;
  if (depth.width <= 0 || depth.height <= 0 || stride < 1) return out;
  out.reserve(depth.z_m.size() / static_cast<std::size_t>(stride * stride));
  if (K.distorted()) {  // rays through the lens model (pinhole below, unchanged)
    for (int v = 0; v < depth.height; v += stride) {
      for (int u = 0; u < depth.width; u += stride) {
        const float z = depth.at(u, v);
        if (!(z > 0.0f) || !std::isfinite(z)) continue;
        double x = 0, y = 0;
        hal::pixel_to_ray(K, u, v, x, y);
        out.emplace_back(static_cast<float>(x) * z, static_cast<float>(y) * z, z);
      }
    }
    return out;
  }
  const float ifx = static_cast<float>(1.0 / K.fx), ify = static_cast<float>(1.0 / K.fy);
  for (int v = 0; v < depth.height; v += stride) {
    for (int u = 0; u < depth.width; u += stride) {
      const float z = depth.at(u, v);
      if (!(z > 0.0f) || !std::isfinite(z)) continue;
      out.emplace_back((static_cast<float>(u) - static_cast<float>(K.cx)) * z * ifx,
                       (static_cast<float>(v) - static_cast<float>(K.cy)) * z * ify, z);
    }
  }
  return out;
}

Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
             const Eigen::Vector3d& up_hint) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d down = -up_hint;
  down -= down.dot(z) * z;
  if (down.norm() < 1e-6) {  // looking along the hint: pick any perpendicular
    down = z.unitOrthogonal();
  }
  const Eigen::Vector3d y = down.normalized();
  const Eigen::Vector3d x = y.cross(z);
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

CameraFile load_camera_file(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  root.allow_only({"fx", "fy", "cx", "cy", "width", "height", "dist", "T_base_camera",
                   "working_area", "depth_unit"});
  CameraFile c;
  c.intrinsics.fx = root.get_double("fx", 1.0, 1e5);
  c.intrinsics.fy = root.get_double("fy", 1.0, 1e5);
  c.intrinsics.cx = root.get_double("cx", -1e4, 1e4);
  c.intrinsics.cy = root.get_double("cy", -1e4, 1e4);
  c.intrinsics.width = static_cast<int>(root.get_int("width", 1, 20000));
  c.intrinsics.height = static_cast<int>(root.get_int("height", 1, 20000));
  if (root.has("dist")) {  // optional lens distortion: k1 k2 p1 p2 k3 (OpenCV order)
    const ConfigNode d = root.at("dist");
    const std::vector<double> k = d.as_doubles(5);
    for (std::size_t i = 0; i < 5; ++i) {
      if (!std::isfinite(k[i]) || std::abs(k[i]) > 100.0)
        d.fail("coefficients must be finite, |k| <= 100");
      c.intrinsics.dist[i] = k[i];
    }
  }
  if (root.has("depth_unit") && root.get_string("depth_unit") != "mm") {
    root.at("depth_unit").fail("only 'mm' (16-bit PNG in millimetres) is supported");
  }
  if (root.has("T_base_camera")) {
    const ConfigNode t = root.at("T_base_camera");
    if (t.is_sequence()) {
      const std::vector<double> m = t.as_doubles(16);
      Eigen::Matrix4d M;
      for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = m[static_cast<std::size_t>(i)];
      const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
      if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4)
        t.fail("rotation part is not orthonormal");
      c.T_base_camera.linear() = R;
      c.T_base_camera.translation() = M.topRightCorner<3, 1>();
    } else {
      t.allow_only({"position", "rotvec"});
      const std::vector<double> p = t.at("position").as_doubles(3),
                                r = t.at("rotvec").as_doubles(3);
      c.T_base_camera = make_pose({p[0], p[1], p[2]}, {r[0], r[1], r[2]});
    }
  }
  if (root.has("working_area")) {
    const ConfigNode a = root.at("working_area");
    a.allow_only({"min", "max"});
    const std::vector<double> lo = a.at("min").as_doubles(3), hi = a.at("max").as_doubles(3);
    c.area_min = {lo[0], lo[1], lo[2]};
    c.area_max = {hi[0], hi[1], hi[2]};
    if ((c.area_max - c.area_min).minCoeff() <= 0) a.fail("max must exceed min on every axis");
    c.has_working_area = true;
  }
  return c;
}

void save_camera_file(const std::string& path, const CameraFile& cam) {
  std::ofstream f(path);
  if (!f) throw Error(path + ": cannot write");
  f.precision(12);
  const Intrinsics& K = cam.intrinsics;
  f << "fx: " << K.fx << "\nfy: " << K.fy << "\ncx: " << K.cx << "\ncy: " << K.cy
    << "\nwidth: " << K.width << "\nheight: " << K.height << "\ndepth_unit: mm\n";
  if (K.distorted())
    f << "dist: [" << K.dist[0] << ", " << K.dist[1] << ", " << K.dist[2] << ", " << K.dist[3]
      << ", " << K.dist[4] << "]\n";
  const Eigen::Vector3d p = cam.T_base_camera.translation();
  const Eigen::Vector3d r = rotation_vector(cam.T_base_camera.linear());
  f << "T_base_camera:\n  position: [" << p.x() << ", " << p.y() << ", " << p.z()
    << "]\n  rotvec: [" << r.x() << ", " << r.y() << ", " << r.z() << "]\n";
  if (cam.has_working_area) {
    f << "working_area:\n  min: [" << cam.area_min.x() << ", " << cam.area_min.y() << ", "
      << cam.area_min.z() << "]\n  max: [" << cam.area_max.x() << ", " << cam.area_max.y() << ", "
      << cam.area_max.z() << "]\n";
  }
  if (!f) throw Error(path + ": write failed");
}

}  // namespace trackpick::perception

namespace trackpick::perception {

void from_hal(const hal::RgbdFrame& in, const Pose& T_base_kinect, RgbdFrame& out) {
  out.intrinsics = in.intrinsics;
  out.T_base_camera = T_base_kinect;
  out.stamp_s = static_cast<double>(in.stamp_ns) * 1e-9;
  out.depth.width = in.depth.width;
  out.depth.height = in.depth.height;
  out.depth.z_m.assign(in.depth.data.begin(), in.depth.data.end());
  out.rgb.width = in.rgb.width;
  out.rgb.height = in.rgb.height;
  out.rgb.rgb.assign(in.rgb.data.begin(), in.rgb.data.end());
}

RgbdFrame from_hal(const hal::RgbdFrame& in, const Pose& T_base_kinect) {
  RgbdFrame out;
  from_hal(in, T_base_kinect, out);
  return out;
}

}  // namespace trackpick::perception
