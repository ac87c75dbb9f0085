// Robot description as URDF (urdfdom): load_robot_urdf_string, chain to the only leaf.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/robot/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error("fuzz_robot.urdf", [&] {
    const auto model = trackpick::robot::load_robot_urdf_string(text, "fuzz_robot.urdf");
    model.validate();
  });
  return 0;
}
