#pragma once
/// @file Conveyor with an incremental encoder and a photoelectric light sensor (thesis §2.1,
/// Fig. 2.2): start/stop, speed set-point, encoder counts, light-sensor edge events.
#include <array>
#include <cstdint>

#include "trackpick/hal/belt_speed_profile.hpp"
#include "trackpick/hal/device.hpp"

namespace trackpick::hal {

/// One light-sensor edge: the beam became blocked (rising) or clear again (falling).
struct LightEdge {
  TimeNs stamp_ns = 0;
  bool blocked = false;  ///< true: beam interrupted (part arrives), false: beam clear
};

/// Measured conveyor state, latched by read().
struct ConveyorStatus {
  TimeNs stamp_ns = 0;
  bool running = false;
  double speed_setpoint_mps = 0.0;
  std::int64_t encoder_counts = 0;  ///< belt travel since activation [counts]
  double counts_per_metre = 0.0;    ///< encoder scale [counts/m]
  bool beam_blocked = false;        ///< current light-sensor state
};

/// Conveyor device. Edge events are queued by the device and popped by the reader;
/// the queue holds kEdgeCapacity events (older ones are dropped and counted).
class Conveyor : public Device {
 public:
  static constexpr int kEdgeCapacity = 64;
  using Device::Device;
  /// Belt speed limits [m/s] (thesis §7.2 experiments; 0-0.5 m/s).
  virtual double max_speed_mps() const noexcept = 0;
  /// Set the belt speed [m/s], 0..max_speed_mps(); takes effect on the next write.
  Result set_speed(double speed_mps) noexcept;
  void start() noexcept { run_request_ = true; }
  void stop() noexcept { run_request_ = false; }
  virtual Result read(TimeNs time_ns, double period_s) noexcept = 0;
  virtual Result write(TimeNs time_ns, double period_s) noexcept = 0;
  const ConveyorStatus& status() const noexcept { return status_; }
  /// Pop the oldest unread light-sensor edge; false when none.
  bool pop_edge(LightEdge& out) noexcept;
  /// Edges lost because the queue was full.
  std::uint64_t dropped_edges() const noexcept { return dropped_edges_; }

  /// Fault injection: while the belt runs, the drive is commanded the set-point times a seeded
  /// speed profile (belt_speed_profile.hpp), restarted at every start; the status keeps the
  /// set-point (the encoder shows the real speed). Not real-time safe (call before running).
  /// @throws Error on out-of-range values.
  void set_speed_faults(const BeltSpeedFaults& faults);
  /// The factor applied by the last drive_speed_mps() while running (1 without faults), and the
  /// smallest and largest factor applied so far.
  double speed_factor() const noexcept { return factor_; }
  double min_speed_factor() const noexcept { return min_factor_; }
  double max_speed_factor() const noexcept { return max_factor_; }

 protected:
  /// The speed a backend commands to its drive at `time_ns` [m/s]: 0 when stopped, else the
  /// set-point (times the fault profile, clamped to 0..max_speed_mps()). RT safe.
  double drive_speed_mps(TimeNs time_ns) noexcept;
  /// Backends push edges from read().
  void push_edge(const LightEdge& e) noexcept;
  ConveyorStatus status_;
  double speed_request_mps_ = 0.0;
  bool run_request_ = false;

 private:
  std::array<LightEdge, kEdgeCapacity> edges_{};
  int head_ = 0;
  int count_ = 0;
  std::uint64_t dropped_edges_ = 0;
  BeltSpeedProfile profile_;
  bool profiled_ = false, was_running_ = false;
  TimeNs started_ns_ = 0;
  double factor_ = 1.0, min_factor_ = 1.0, max_factor_ = 1.0;
};

}  // namespace trackpick::hal
