// Fault specification (`--faults drop=0.1,latency=0.05,...`): model::parse_fault_spec; a parsed
// spec must print back to one that parses to the same faults.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/model/faults.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(trackpick::fuzz::as_text(data, size));
  trackpick::model::FaultConfig f;
  try {
    f = trackpick::model::parse_fault_spec(text);
  } catch (const trackpick::Error&) {
    return 0;
  } catch (const std::exception& e) {
    trackpick::fuzz::finding(std::string("exception other than trackpick::Error: ") + e.what());
  }
  const std::string spec = trackpick::model::to_spec(f);
  trackpick::fuzz::expect_value_or_named_error("", [&] {
    if (!(trackpick::model::parse_fault_spec(spec) == f))
      trackpick::fuzz::finding("to_spec/parse_fault_spec round trip differs: " + spec);
  });
  return 0;
}
