// The cell's camera mountings: calibration files or the nominal mounting (camera_extrinsics.hpp).
#include "trackpick/cell/camera_extrinsics.hpp"

#include <fmt/format.h>

#include <cmath>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/calibration.hpp"

namespace trackpick::cell {
namespace {

Pose load_one(const model::CameraConfig& cam, const std::string& parent, const Pose& nominal) {
  const perception::ExtrinsicsFile f = perception::load_extrinsics_yaml(cam.calibration);
  if (f.parent != parent)
    throw Error(fmt::format("{}: cameras.{} is mounted on the {}, but the file gives T_{}_camera",
                            cam.calibration, cam.name, parent == "base" ? "world (base)" : "flange",
                            f.parent));
  if (!f.camera.empty() && f.camera != cam.name)
    throw Error(fmt::format("{}: the file calibrates camera '{}', not '{}'", cam.calibration,
                            f.camera, cam.name));
  const double d = (f.T_parent_camera.translation() - nominal.translation()).norm();
  const double a =
      Eigen::AngleAxisd(f.T_parent_camera.linear() * nominal.linear().transpose()).angle();
  if (d > kMaxExtrinsicsOffsetM || a > kMaxExtrinsicsOffsetRad)
    throw Error(
        fmt::format("{}: T_{}_camera is {:.1f} mm and {:.1f} deg from the cell file's {} mounting "
                    "(at most {:.0f} mm and "
                    "{:.0f} deg): not a calibration of this cell",
                    cam.calibration, parent, d * 1e3, a * 180 / M_PI, cam.name,
                    kMaxExtrinsicsOffsetM * 1e3, kMaxExtrinsicsOffsetRad * 180 / M_PI));
  return f.T_parent_camera;
}

}  // namespace

CameraExtrinsics load_camera_extrinsics(const model::CellConfig& cell,
                                        const CameraExtrinsics& nominal) {
  CameraExtrinsics e = nominal;
  for (const auto& cam : cell.cameras) {
    if (cam.calibration.empty()) continue;
    if (cam.name == "kinect") {
      e.T_base_kinect = load_one(cam, "base", nominal.T_base_kinect);
      e.kinect_source = cam.calibration;
    } else if (cam.name == "webcam") {
      e.T_flange_webcam = load_one(cam, "flange", nominal.T_flange_webcam);
      e.webcam_source = cam.calibration;
    } else {
      throw Error(fmt::format(
          "{}: cameras.{}.calibration: only the kinect and the webcam take a calibration",
          cell.source, cam.name));
    }
  }
  return e;
}

}  // namespace trackpick::cell
