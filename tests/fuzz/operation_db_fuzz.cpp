// Operation DB of taught grasps (data/grasps.yaml): grasp::OperationDb::load.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/grasp/operation_db.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      trackpick::fuzz::write_scratch("grasps.yaml", trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(
      path, [&] { (void)trackpick::grasp::OperationDb::load(path); });
  return 0;
}
