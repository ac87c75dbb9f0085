#pragma once
/// @file Seeds derived from seeds: splitmix64's finaliser (Steele, Lea, Flood 2014), so that one
/// user seed gives independent, reproducible streams per part, image, camera or fault.
#include <cstdint>

namespace trackpick {

/// One splitmix64 step: a well-mixed 64-bit value of `x` (x + golden gamma, then the finaliser).
constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// The seed of stream `salt` of `seed` (stream s is splitmix64's (s+1)-th output from `seed`).
constexpr std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t salt) noexcept {
  return splitmix64(seed + 0x9E3779B97F4A7C15ull * salt);
}

}  // namespace trackpick
