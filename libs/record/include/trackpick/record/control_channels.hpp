#pragma once
/// @file The control core's 1 kHz data as recording channels: joint states, joint commands,
/// tool pose, TF (base -> tool, or the arm's link frames when the arm is given) and the control
/// status, at a configurable rate (full 1 kHz on request). Runs on the control logger thread (a
/// control::LogSink): the RT thread only pushes its LogRecord into the logger's lock-free ring, as
/// before.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "trackpick/control/logger.hpp"
#include "trackpick/record/recorder.hpp"
#include "trackpick/robot/chain.hpp"

namespace trackpick::record {

struct ControlChannelOptions {
  /// Messages per second on each control channel (1..1000; 1000 = every cycle).
  double rate_hz = 100.0;
  /// Joint names (empty: the arm's joint names, or joint_1 .. joint_7 without an arm); the joint
  /// states and commands carry one value per name (a 6-joint arm: 6).
  std::vector<std::string> joint_names;
  std::string base_frame = "base";
  std::string tool_frame = "tool";
  /// The arm (at most control::kDof joints): /tf then carries its link frames from the measured
  /// joint positions, base_frame -> link 1 -> ... -> link n (the flange) -> tool_frame, each
  /// relative to its parent as a TF tree has it (names from the model's link_names); without
  /// it, base_frame -> tool_frame alone.
  std::shared_ptr<const robot::RobotModel> arm;
};

/// Registers the control channels on `recorder` and publishes the decimated records.
class ControlChannels final : public control::LogSink {
 public:
  /// @throws Error on a rate out of 1..1000 Hz or an arm of more than control::kDof joints.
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
  std::size_t n_ = 0;                     // joints in joint_states (the names' count)
  std::unique_ptr<robot::ChainX> chain_;  // with options_.arm
  std::unique_ptr<robot::ChainData<Eigen::Dynamic>> fk_;
  Eigen::VectorXd q_;
  std::vector<std::string> frames_;  // link frame names, [0] = base_frame
  std::uint64_t published_ = 0;
  double cpu_s_ = 0;
};

/// What `control_log_to_mcap` did.
struct ControlLogToMcap {
  control::LogFileInfo log;     ///< the control log read
  std::uint64_t published = 0;  ///< records published (decimated to the rate)
  RecordStats stats;            ///< of the recording session
};

/// `trackpick log to-mcap`: the control log `in_path` as an MCAP recording `out_path` with the
/// control channels at `rate_hz`. The log's record layout (record size, joint count, fields) must
/// be this build's, else its records cannot be decoded as LogRecord (`log to-csv` reads any
/// layout). @throws Error naming the file (control::read_log's errors, a layout that differs, a
/// rate out of 1..1000 Hz, the MCAP file not writable).
ControlLogToMcap control_log_to_mcap(const std::string& in_path, const std::string& out_path,
                                     double rate_hz);

}  // namespace trackpick::record
