// Teach script (`trackpick teach --script`, libs/cell teach.hpp): cell::parse_teach_script; a
// parsed script's steps must hold only the values the parser promises to check.
#include <cmath>
#include <string>

#include "fuzz_support.hpp"
#include "trackpick/cell/teach.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(trackpick::fuzz::as_text(data, size));
  trackpick::fuzz::expect_value_or_named_error("fuzz_teach.yaml", [&] {
    const auto script = trackpick::cell::parse_teach_script(text, "fuzz_teach.yaml");
    for (const auto& s : script.steps) {
      if (!s.force_N.allFinite() || !s.torque_Nm.allFinite() || !std::isfinite(s.duration_s))
        trackpick::fuzz::finding("a teach step with a non-finite value parsed");
      if (s.force_N.norm() > 200.0 * std::sqrt(3.0) + 1e-9 ||
          s.torque_Nm.norm() > 20.0 * std::sqrt(3.0) + 1e-9)
        trackpick::fuzz::finding("a teach step above the force or torque limit parsed");
    }
  });
  return 0;
}
