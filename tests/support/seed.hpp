#pragma once
/// @file Explicit seeds for randomized tests: the default unless TRACKPICK_SEED is set;
/// sizes scale with TRACKPICK_SCALE (a factor: e.g. 100 for a soak run, 0.1 in the sanitizer job).
#include <cstdint>

namespace trackpick::test {
/// TRACKPICK_SEED if set, otherwise `fallback`. The seed used is printed once per process.
std::uint64_t test_seed(std::uint64_t fallback);
/// `n` times TRACKPICK_SCALE (default 1).
std::uint64_t test_scale(std::uint64_t n);
}  // namespace trackpick::test
