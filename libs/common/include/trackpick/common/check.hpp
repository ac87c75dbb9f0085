#pragma once
/// @file Always-on invariant checks (TP_DEMAND) and debug-only checks (TP_ASSERT).
#include <cstdio>
#include <cstdlib>

namespace trackpick::detail {
[[noreturn]] inline void demand_failed(const char* cond, const char* msg, const char* file,
                                       int line) noexcept {
  std::fprintf(stderr, "trackpick: invariant failed: %s (%s) at %s:%d\n", cond, msg, file, line);
  std::abort();
}
}  // namespace trackpick::detail

/// Invariant that holds even in Release builds; aborts with a message when broken.
#define TP_DEMAND(cond, msg)                                                         \
  do {                                                                               \
    if (!(cond)) ::trackpick::detail::demand_failed(#cond, msg, __FILE__, __LINE__); \
  } while (0)

#ifdef NDEBUG
#define TP_ASSERT(cond, msg) ((void)0)
#else
#define TP_ASSERT(cond, msg) TP_DEMAND(cond, msg)
#endif
