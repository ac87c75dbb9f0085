// Robot description in our D-H YAML format (data/robot/*.yaml): load_robot_yaml_string.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/robot/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error("fuzz_robot.yaml", [&] {
    const auto model = trackpick::robot::load_robot_yaml_string(text, "fuzz_robot.yaml");
    model.validate();
  });
  return 0;
}
