// A camera calibration named by the cell file (libs/cell camera_extrinsics.hpp):
// cell::load_camera_extrinsics with the repository's cell (data/cell.yaml, loaded once) whose
// kinect (first input byte even) or webcam (odd) names the rest of the input as its calibration
// file; the nominal mountings are the identity, so the input's pose must lie near it.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/cell/camera_extrinsics.hpp"
#include "trackpick/model/cell_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const trackpick::model::CellConfig base = trackpick::model::load_cell_config(
      std::string(TRACKPICK_FUZZ_DATA) + "/cell.yaml", TRACKPICK_FUZZ_DATA);
  const std::string path = trackpick::fuzz::write_scratch(
      "camera_extrinsics.yaml", trackpick::fuzz::as_text(data + 1, size - 1));
  trackpick::model::CellConfig cell = base;
  const char* camera = data[0] % 2 == 0 ? "kinect" : "webcam";
  for (auto& c : cell.cameras) c.calibration = c.name == camera ? path : "";
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    const auto e =
        trackpick::cell::load_camera_extrinsics(cell, trackpick::cell::CameraExtrinsics{});
    if (!e.T_base_kinect.matrix().allFinite() || !e.T_flange_webcam.matrix().allFinite())
      trackpick::fuzz::finding("a non-finite mounting accepted");
  });
  return 0;
}
