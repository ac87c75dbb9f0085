// Safety settings (data/control/safety.yaml): SafetyConfig::load_file, then validate.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/control/safety.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("safety.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    const auto cfg = trackpick::control::SafetyConfig::load_file(path);
    cfg.validate(path);
  });
  return 0;
}
