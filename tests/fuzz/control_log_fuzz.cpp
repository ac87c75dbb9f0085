// Binary control log (written by the control logger, read by `trackpick log to-csv`): read_log
// with a record callback, then the CSV conversion.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/control/logger.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("control.log", trackpick::fuzz::as_text(data, size));
  const std::string csv = trackpick::fuzz::scratch_dir() + "/control.csv";
  trackpick::fuzz::expect_value_or_named_error(path, [&] {
    std::size_t seen = 0;
    const auto info = trackpick::control::read_log(path, [&](const unsigned char*) { ++seen; });
    if (seen != info.records) trackpick::fuzz::finding("record callback count != records");
  });
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::control::log_to_csv(path, csv); });
  return 0;
}
