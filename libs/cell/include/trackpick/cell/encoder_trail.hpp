#pragma once
/// @file The conveyor encoder's recent counts by time, so that a pose seen in a camera frame can
/// be stamped with the encoder count at the frame's capture time and carried along the belt to
/// any later time (the continuous line recognizes parts on the moving belt and picks them
/// seconds later).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace trackpick::cell {

/// A fixed-size ring of (time, encoder counts) samples, oldest dropped first. Between two samples
/// the counts are interpolated linearly; before the oldest or after the newest the nearest end
/// sample's rate carries them on (or they stay at it when only one sample is known).
class EncoderTrail {
 public:
  /// `capacity` samples at the most (at least 2).
  explicit EncoderTrail(std::size_t capacity = 4096);
  /// Add the counts at time `t` [s]. A sample older than the newest one is ignored; one at the
  /// same time replaces it.
  void add(double t, std::int64_t counts);
  void clear() noexcept { size_ = 0; }
  bool empty() const noexcept { return size_ == 0; }
  std::size_t size() const noexcept { return size_; }
  std::size_t capacity() const noexcept { return ring_.size(); }
  /// The counts at time `t` [s] (interpolated; 0 when the trail is empty).
  double counts_at(double t) const noexcept;
  /// The belt's travel from `t0` to `t1` [m] on an encoder of `counts_per_metre` (0 when the
  /// scale is unknown or the trail is empty).
  double travel_m(double t0, double t1, double counts_per_metre) const noexcept;

 private:
  struct Sample {
    double t = 0;
    std::int64_t counts = 0;
  };
  const Sample& at(std::size_t i) const noexcept {  // i-th oldest
    return ring_[(head_ + ring_.size() - size_ + i) % ring_.size()];
  }
  std::vector<Sample> ring_;
  std::size_t head_ = 0;  // where the next sample goes
  std::size_t size_ = 0;
};

}  // namespace trackpick::cell
