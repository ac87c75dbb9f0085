// Grasp revision database (JSON, tracking): tracking::RevisionDb::load.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/tracking/revision_db.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("revisions.json", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::tracking::RevisionDb::load(path); });
  return 0;
}
