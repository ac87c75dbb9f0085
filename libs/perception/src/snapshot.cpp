// The Kinect snapshot folder (see snapshot.hpp).
#include "trackpick/perception/snapshot.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "trackpick/common/error.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/perception/image_io.hpp"

namespace trackpick::perception {
namespace {
namespace fs = std::filesystem;

// write through `write(tmp)` to a sibling temporary name, then rename it over `final_path`
template <class Write>
void write_then_rename(const fs::path& final_path, Write&& write) {
  // the image writers pick the encoder by extension: keep it last
  const fs::path tmp = final_path.parent_path() /
                       (final_path.stem().string() + ".partial" + final_path.extension().string());
  try {
    write(tmp.string());
    fs::rename(tmp, final_path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

constexpr const char* kTruthHeader =
    "# type stable_pose x y z [m] rx ry rz [rad, rotation vector], base frame";

}  // namespace

void write_snapshot(const std::string& dir, const Snapshot& s) {
  const fs::path d(dir);
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec) throw Error(fmt::format("{}: cannot create the snapshot folder: {}", dir, ec.message()));
  write_then_rename(d / "kinect_depth.png",
                    [&](const std::string& p) { write_depth_png_mm(p, s.frame.depth); });
  if (!s.frame.rgb.rgb.empty())
    write_then_rename(d / "kinect_rgb.png",
                      [&](const std::string& p) { write_rgb(p, s.frame.rgb); });
  CameraFile cam;
  cam.intrinsics = s.frame.intrinsics;
  cam.T_base_camera = s.frame.T_base_camera;
  cam.has_working_area = s.has_working_area;
  cam.area_min = s.area_min;
  cam.area_max = s.area_max;
  write_then_rename(d / "camera.yaml", [&](const std::string& p) { save_camera_file(p, cam); });
  if (s.truth.empty()) return;
  write_then_rename(d / "truth.txt", [&](const std::string& p) {
    std::ofstream f(p);
    if (!f) throw Error(p + ": cannot write");
    f << kTruthHeader << "\n";
    for (const PlacedPart& part : s.truth) {
      const Eigen::Vector3d t = part.T_base_part.translation(),
                            r = rotation_vector(part.T_base_part.linear());
      f << fmt::format("{} {} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n", part.type,
                       part.stable_pose_id, t.x(), t.y(), t.z(), r.x(), r.y(), r.z());
    }
    f.flush();
    if (!f) throw Error(p + ": write failed");
  });
}

Snapshot read_snapshot(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::is_directory(d)) throw Error(dir + ": not a snapshot folder (no such directory)");
  const fs::path cam_path = fs::exists(d / "camera.yaml") ? d / "camera.yaml" : d / "kinect.yaml";
  if (!fs::exists(cam_path)) throw Error(dir + ": no camera.yaml (intrinsics, T_base_camera)");
  Snapshot s;
  const CameraFile cam = load_camera_file(cam_path.string());
  s.frame.intrinsics = cam.intrinsics;
  s.frame.T_base_camera = cam.T_base_camera;
  s.has_working_area = cam.has_working_area;
  s.area_min = cam.area_min;
  s.area_max = cam.area_max;
  s.frame.depth = read_depth_png_mm((d / "kinect_depth.png").string());
  if (s.frame.depth.width != cam.intrinsics.width || s.frame.depth.height != cam.intrinsics.height)
    throw Error(fmt::format("{}: kinect_depth.png is {}x{} but camera.yaml says {}x{}", dir,
                            s.frame.depth.width, s.frame.depth.height, cam.intrinsics.width,
                            cam.intrinsics.height));
  if (fs::exists(d / "kinect_rgb.png")) s.frame.rgb = read_rgb((d / "kinect_rgb.png").string());
  if (fs::exists(d / "truth.txt")) {
    std::ifstream f(d / "truth.txt");
    std::string line;
    int n = 0;
    while (std::getline(f, line)) {
      ++n;
      if (line.empty() || line[0] == '#') continue;
      std::istringstream in(line);
      PlacedPart p;
      double x, y, z, rx, ry, rz;
      if (!(in >> p.type >> p.stable_pose_id >> x >> y >> z >> rx >> ry >> rz) ||
          !std::isfinite(x + y + z + rx + ry + rz))
        throw Error(fmt::format(
            "{}/truth.txt line {}: expected `type stable_pose x y z rx ry rz`, got `{}`", dir, n,
            line));
      p.T_base_part = Pose::Identity();
      p.T_base_part.translation() = Eigen::Vector3d(x, y, z);
      p.T_base_part.linear() = rotation_from_vector(Eigen::Vector3d(rx, ry, rz));
      s.truth.push_back(std::move(p));
    }
  }
  return s;
}

}  // namespace trackpick::perception
