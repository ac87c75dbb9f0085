#pragma once
/// @file Lock-free single-producer single-consumer ring buffer with a drop counter.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>

namespace trackpick {

/// Bounded SPSC queue of trivially copyable T. Capacity is a power of two.
/// push() and pop() are wait-free, allocate nothing and never throw (real-time safe).
/// A push into a full ring fails and is counted in dropped().
template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be 2^k");

 public:
  /// Producer side. @return false (and counts a drop) when the ring is full.
  bool push(const T& value) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= Capacity) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & (Capacity - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. @return false when empty.
  bool pop(T& out) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
      // the consumer's exact view of the depth when it comes back for more: the most the
      // producer queued since the last catch-up, measured on the consumer side (no cost to push)
      const std::uint64_t depth = head_cache_ - tail;
      if (depth > high_water_.load(std::memory_order_relaxed))
        high_water_.store(depth, std::memory_order_relaxed);
    }
    out = slots_[tail & (Capacity - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Items currently queued (approximate while both sides run).
  std::size_t size() const noexcept {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) -
                                    tail_.load(std::memory_order_acquire));
  }
  /// Pushes refused because the ring was full.
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// The deepest the ring was when the consumer came back to it (items; 0 before the first pop).
  /// Written by the consumer, readable from any thread.
  std::size_t high_water() const noexcept {
    return static_cast<std::size_t>(high_water_.load(std::memory_order_relaxed));
  }
  static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  static constexpr std::size_t kLine = 64;
  alignas(kLine) std::atomic<std::uint64_t> head_{0};
  std::uint64_t tail_cache_{0};  // producer's view of tail
  alignas(kLine) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t head_cache_{0};               // consumer's view of head
  std::atomic<std::uint64_t> high_water_{0};  // consumer side
  alignas(kLine) std::atomic<std::uint64_t> dropped_{0};
  std::array<T, Capacity> slots_{};
};

}  // namespace trackpick
