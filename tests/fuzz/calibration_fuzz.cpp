// Calibration results (OpenCV FileStorage YAML written by `trackpick calibrate`): intrinsics,
// extrinsics and a named pose; the first input byte picks the reader.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/perception/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace p = trackpick::perception;
  if (size < 1) return 0;
  const std::string path =
      trackpick::fuzz::write_scratch("calib.yaml", trackpick::fuzz::as_text(data + 1, size - 1));
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    switch (data[0] % 3) {
      case 0:
        (void)p::load_intrinsics_yaml(path);
        break;
      case 1:
        (void)p::load_extrinsics_yaml(path);
        break;
      default:
        (void)p::load_pose_yaml(path, "T_flange_camera");
        break;
    }
  });
  return 0;
}
