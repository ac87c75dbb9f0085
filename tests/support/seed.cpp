#include "support/seed.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace trackpick::test {

std::uint64_t test_seed(std::uint64_t fallback) {
  const char* env = std::getenv("TRACKPICK_SEED");
  const std::uint64_t seed = env ? std::stoull(env) : fallback;
  std::fprintf(stderr, "[seed] %llu%s\n", static_cast<unsigned long long>(seed),
               env ? " (TRACKPICK_SEED)" : "");
  return seed;
}

std::uint64_t test_scale(std::uint64_t n) {
  const char* env = std::getenv("TRACKPICK_SCALE");
  if (!env || !*env) return n;
  // a factor: 100 for a soak run, 0.1 for a sanitizer job (at least one case is kept)
  const double f = std::stod(env);
  const auto scaled = static_cast<std::uint64_t>(std::llround(static_cast<double>(n) * f));
  return f > 0 && scaled == 0 ? 1 : scaled;
}

}  // namespace trackpick::test
