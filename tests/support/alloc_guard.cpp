#include "support/alloc_guard.hpp"

#include <cstdlib>

namespace {
thread_local std::size_t g_allocations = 0;
thread_local int g_active = 0;
[[maybe_unused]] inline void note() noexcept {  // unused when the hook is off
  if (g_active > 0) ++g_allocations;
}
}  // namespace

#ifndef TRACKPICK_GUARD_NO_MALLOC_HOOK
// glibc lets a program replace malloc & co.; forward to the real allocator after counting
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t al, std::size_t n) {
  note();
  return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  note();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  note();
  void* p = __libc_memalign(al, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}
#endif

namespace trackpick::test {

AllocGuard::AllocGuard() noexcept : start_(g_allocations) { ++g_active; }
AllocGuard::~AllocGuard() { --g_active; }
std::size_t AllocGuard::count() const noexcept { return g_allocations - start_; }
bool alloc_guard_available() noexcept {
#ifdef TRACKPICK_GUARD_NO_MALLOC_HOOK
  return false;
#else
  return true;
#endif
}

}  // namespace trackpick::test
