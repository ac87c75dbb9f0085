// The `sequence:` section of a cell file (libs/cell pick_place.hpp): cell::load_sequence_config
// on the input as the cell file, checked against the repository's cell (data/cell.yaml, loaded
// once) for the platform names.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/model/cell_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const trackpick::model::CellConfig cell = trackpick::model::load_cell_config(
      std::string(TRACKPICK_FUZZ_DATA) + "/cell.yaml", TRACKPICK_FUZZ_DATA);
  const std::string path =
      trackpick::fuzz::write_scratch("sequence_cell.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::cell::load_sequence_config(path, cell); });
  return 0;
}
