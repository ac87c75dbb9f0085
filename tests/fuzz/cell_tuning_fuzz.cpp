// Cell tuning file (data/cell_tuning.yaml, named by the cell file's `tuning:`):
// cell::load_cell_settings_file, every key range-checked, unknown keys refused.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/cell/cell_settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("cell_tuning.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::cell::load_cell_settings_file(path); });
  return 0;
}
