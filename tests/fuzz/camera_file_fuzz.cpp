// Camera description YAML (intrinsics, T_base_camera, working area): load_camera_file.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/perception/camera.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("camera.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::perception::load_camera_file(path); });
  return 0;
}
