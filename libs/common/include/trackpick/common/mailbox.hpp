#pragma once
/// @file Latest-value mailbox: one writer at any rate, one real-time reader, lock-free.
#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace trackpick {

/// Triple-buffered latest-value mailbox for a trivially copyable T.
/// The writer never blocks and never waits; the reader always gets the newest complete value.
/// write() and read() allocate nothing and never throw (real-time safe on both sides).
template <typename T>
class Mailbox {
  static_assert(std::is_trivially_copyable_v<T>, "Mailbox needs a trivially copyable type");

 public:
  /// Writer side: publish a new value.
  void write(const T& value) noexcept {
    buffers_[back_] = value;
    // swap back buffer with the middle one, marking it fresh
    const std::uint32_t prev = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = prev & kIndex;
    writes_.fetch_add(1, std::memory_order_relaxed);
  }

  /// Reader side. @return true and fills `out` when a value newer than the last read exists.
  bool read(T& out) noexcept {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    const std::uint32_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    out = buffers_[front_];
    return true;
  }

  /// Number of values written so far.
  std::uint64_t writes() const noexcept { return writes_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint32_t kFresh = 4;
  static constexpr std::uint32_t kIndex = 3;
  std::array<T, 3> buffers_{};
  std::uint32_t back_ = 0;                // writer-owned
  std::atomic<std::uint32_t> middle_{1};  // shared
  std::uint32_t front_ = 2;               // reader-owned
  std::atomic<std::uint64_t> writes_{0};
};

}  // namespace trackpick
