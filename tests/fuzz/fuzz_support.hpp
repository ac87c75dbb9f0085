#pragma once
/// @file Shared pieces of the loader harnesses (tests/fuzz/*_fuzz.cpp). Each harness defines
/// LLVMFuzzerTestOneInput; it is linked either with libFuzzer (TRACKPICK_FUZZ=ON) or with
/// replay_main.cpp, which feeds it the seed corpus and the regression inputs under ctest.
///
/// The property every harness checks: a loader given any bytes either returns a value or throws
/// trackpick::Error whose message names the input (the file path or the origin string). Any
/// other exception, a crash, a sanitizer report or an error message that does not say which file
/// is wrong is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "trackpick/common/error.hpp"

namespace trackpick::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// A scratch directory private to this process (created once, under TMPDIR or /tmp).
std::string scratch_dir();

/// Writes the input to `scratch_dir()/name` (replacing it) and returns the path.
std::string write_scratch(const std::string& name, std::string_view bytes);

/// Reports a finding and aborts (libFuzzer then saves the input as a crash).
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Runs `load`; accepts a return or a trackpick::Error whose message contains `must_name`.
template <class F>
void expect_value_or_named_error(const std::string& must_name, F&& load) {
  try {
    load();
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.find(must_name) == std::string::npos) {
      finding("error message does not name '" + must_name + "': " + msg);
    }
  } catch (const std::exception& e) {
    finding(std::string("exception other than trackpick::Error escaped: ") + e.what());
  }
}

}  // namespace trackpick::fuzz
