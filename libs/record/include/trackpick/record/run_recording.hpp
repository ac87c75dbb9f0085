#pragma once
/// @file The recording of one run: OUT/run.mcap and, on request, the live view, fed by one
/// session (recorder.hpp). The control core's data arrives through control_sink() on the
/// control logger thread; the cell publishes its own channels (scene, events, outcomes) into
/// recorder(); scene() draws the cell's parts and belt.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/record/control_channels.hpp"
#include "trackpick/record/recorder.hpp"

namespace trackpick::record {

class LiveServer;

struct RunRecordingOptions {
  std::string mcap_path;  ///< "" : no file
  ControlChannelOptions control;
  int live_port = -1;  ///< -1: no live view; 0: a free port
  std::string live_host = "127.0.0.1";
};

/// One part as the scene draws it (poses in the robot base frame).
struct SceneItem {
  std::string id;     ///< "part_3"
  std::string label;  ///< "hexbar (on belt)"
  Eigen::Isometry3d T_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size{0.05, 0.05, 0.05};  ///< box size [m]
  float r = 0.8f, g = 0.5f, b = 0.1f, a = 1.0f;
};

class RunRecording {
 public:
  /// @throws Error naming the file or the address when either cannot be opened.
  explicit RunRecording(const RunRecordingOptions& options);
  ~RunRecording();
  RunRecording(const RunRecording&) = delete;
  RunRecording& operator=(const RunRecording&) = delete;

  Recorder& recorder() { return *session_; }
  /// Hand to control::Logger::set_sink before the logger starts.
  control::LogSink* control_sink() { return control_.get(); }
  /// The live view's port (0: none).
  std::uint16_t live_port() const;
  /// Publish the scene (TF base -> each item, and a box per item) at `t_ns`.
  void scene(std::uint64_t t_ns, const std::vector<SceneItem>& items);
  /// An event line (/events, foxglove.Log): level 2 info, 3 warning, 4 error.
  void event(std::uint64_t t_ns, int level, const std::string& text);
  /// One part done (/parts/outcome).
  void outcome(std::uint64_t t_ns, int part, const std::string& type, const std::string& outcome,
               bool placed, double translation_error_mm);
  /// Finish the file and stop the live view (idempotent). @throws Error when the file failed.
  void close();
  RecordStats stats() const { return session_->stats(); }
  /// CPU time of the control channels' formatting on the logger thread [s].
  double control_cpu_s() const { return control_->cpu_s(); }
  const std::string& mcap_path() const { return options_.mcap_path; }

 private:
  RunRecordingOptions options_;
  std::unique_ptr<RecordSession> session_;
  std::shared_ptr<LiveServer> live_;
  std::unique_ptr<ControlChannels> control_;
  ChannelId tf_ = 0, scene_ = 0, events_ = 0, outcomes_ = 0;
};

}  // namespace trackpick::record
