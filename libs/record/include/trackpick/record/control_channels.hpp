#pragma once
/// @file The control core's 1 kHz data as recording channels: joint states, joint commands,
/// tool pose, TF base -> tool and the control status, at a configurable rate (full 1 kHz on
/// request). Runs on the control logger thread (a control::LogSink): the RT thread only pushes
/// its LogRecord into the logger's lock-free ring, as before.
#include <cstdint>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "trackpick/control/logger.hpp"
#include "trackpick/record/recorder.hpp"

namespace trackpick::record {

struct ControlChannelOptions {
  /// Messages per second on each control channel (1..1000; 1000 = every cycle).
  double rate_hz = 100.0;
  /// Joint names (empty: joint_1 .. joint_7).
  std::vector<std::string> joint_names;
  std::string base_frame = "base";
  std::string tool_frame = "tool";
};

/// Registers the control channels on `recorder` and publishes the decimated records.
class ControlChannels final : public control::LogSink {
 public:
  /// @throws Error on a rate out of 1..1000 Hz.
  ControlChannels(Recorder& recorder, ControlChannelOptions options = {});
  void on_records(const control::LogRecord* records, std::size_t n) noexcept override;
  /// Publish one record (decimated as configured).
  void publish(const control::LogRecord& r);
  /// Records published so far.
  std::uint64_t published() const noexcept { return published_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }
  /// CPU time spent in on_records (formatting the messages, on the logger thread) [s].
  double cpu_s() const noexcept { return cpu_s_; }

 private:
  Recorder& rec_;
  ControlChannelOptions options_;
  std::int64_t period_ns_;
  ChannelId joints_, commands_, pose_, tf_, status_;
  bool have_prev_ = false, have_next_ = false;
  std::int64_t next_t_ = 0;
  control::LogRecord prev_{};
  fmt::memory_buffer buf_;
  std::uint64_t published_ = 0;
  double cpu_s_ = 0;
};

}  // namespace trackpick::record
