// Cell file (data/cell.yaml): model::load_cell_config with the repository's data folder for the
// files it refers to, then the cross-field validation.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/model/cell_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("cell.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    const auto cell = trackpick::model::load_cell_config(path, TRACKPICK_FUZZ_DATA);
    trackpick::model::validate(cell);
  });
  return 0;
}
