// Strict YAML reading (ConfigNode), which every YAML loader goes through: parse any text, then
// walk the whole tree through the typed accessors the loaders use.
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/common/config.hpp"

namespace {

void walk(const trackpick::ConfigNode& n, int depth) {
  if (depth > 64) return;
  if (n.is_map()) {
    for (const auto& [key, child] : n.items()) walk(child, depth + 1);
  } else if (n.is_sequence()) {
    for (const auto& child : n.elements()) walk(child, depth + 1);
  } else {
    trackpick::fuzz::expect_value_or_named_error("fuzz.yaml", [&] { (void)n.as_string(); });
    trackpick::fuzz::expect_value_or_named_error("fuzz.yaml",
                                                 [&] { (void)n.as_double(-1.0, 1.0); });
    trackpick::fuzz::expect_value_or_named_error("fuzz.yaml", [&] { (void)n.as_int(-1000, 1000); });
    trackpick::fuzz::expect_value_or_named_error("fuzz.yaml", [&] { (void)n.as_bool(); });
    trackpick::fuzz::expect_value_or_named_error("fuzz.yaml", [&] { (void)n.as_doubles(3); });
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error(
      "fuzz.yaml", [&] { walk(trackpick::ConfigNode::load_string(text, "fuzz.yaml"), 0); });
  return 0;
}
