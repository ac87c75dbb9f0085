#pragma once
/// @file The cell on DDS with ROS 2 conventions (Eclipse Cyclone DDS; docs/dds.md): the arm's
/// joint states on `rt/joint_states` (sensor_msgs/JointState), the Kinect recognitions on
/// `rt/trackpick/detections`, the arm's link frames on `rt/tf`, the part states on
/// `rt/trackpick/part_states` (trackpick's own types, libs/dds/idl/trackpick_dds.idl), the camera
/// images on `rt/kinect/rgb`, `rt/kinect/depth` and `rt/webcam/rgb` (sensor_msgs/Image), and
/// commands taken from `rt/trackpick/command`. The topic names carry ROS 2's "rt/" prefix and the
/// types ROS 2's DDS names
/// (`sensor_msgs::msg::dds_::JointState_`), with ROS 2's default QoS (reliable, volatile, keep
/// last 10), so `ros2 topic echo /joint_states` on the same domain sees the cell.
///
/// The joint states come from the control core's log records (control::LogSink: the logger's
/// thread, never the 1 kHz cycle), the rest from the run's recording (record::RunObserver: the
/// cell's thread); commands arrive on a DDS listener thread and go to the handler.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/control/logger.hpp"
#include "trackpick/record/run_recording.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::dds {

/// A command taken from `rt/trackpick/command`.
struct CellCommand {
  std::string command;  ///< "stop", "pause", "resume", "speed"
  double value = 0;     ///< "speed": [m/s]
};

struct BridgeOptions {
  std::uint32_t domain = 0;  ///< DDS domain id (ROS_DOMAIN_ID), 0..232
  /// Cyclone DDS configuration (XML text, or a `file://` URI); "" : CYCLONEDDS_URI or Cyclone's
  /// defaults (docs/dds.md has a loopback-only one and one for a plant network)
  std::string config;
  double joint_state_rate_hz = 50.0;     ///< joint states per second (1..1000)
  std::vector<std::string> joint_names;  ///< one per joint the records carry (at most kDof)
  std::string base_frame = "base";       ///< header.frame_id of the joint states and detections
  /// The arm: with it, every joint state also goes out as its link frames on `rt/tf`
  /// (tf2_msgs/TFMessage: base_frame -> each link -> tool_frame, each relative to its parent,
  /// from the measured joints; the tool from the record's measured tool pose). nullptr: no tf.
  std::shared_ptr<const robot::RobotModel> arm;
  std::string tool_frame = "tool";
  /// rt/kinect/points takes every this-th pixel of each row and column (1..16)
  int point_cloud_stride = 2;
};

/// The DDS entities of one cell. Construct before the run, destroy after it.
class CellBridge final : public control::LogSink, public record::RunObserver {
 public:
  /// @throws Error naming what failed (the domain's configuration, a topic, a writer).
  explicit CellBridge(const BridgeOptions& options);
  ~CellBridge() override;
  CellBridge(const CellBridge&) = delete;
  CellBridge& operator=(const CellBridge&) = delete;

  /// Called with every command taken (on a DDS thread). Set before the run.
  void set_command_handler(std::function<void(const CellCommand&)> handler);

  /// control::LogSink: the records' joint states on rt/joint_states, at most at the rate.
  void on_records(const control::LogRecord* records, std::size_t n) noexcept override;
  /// record::RunObserver: rt/trackpick/detections and rt/trackpick/part_states.
  void on_detections(std::uint64_t t_ns, const std::string& frame_id, int part, int look,
                     const std::vector<record::DetectionRecord>& dets) override;
  void on_part_state(std::uint64_t t_ns, const record::PartStateRecord& s) override;
  /// rt/kinect/rgb and rt/kinect/depth, rt/webcam/rgb (sensor_msgs/Image: rgb8, and depth as
  /// 32FC1 in metres), rt/kinect/camera_info and rt/webcam/camera_info (sensor_msgs/CameraInfo),
  /// and the Kinect's depth as a point cloud on rt/kinect/points (sensor_msgs/PointCloud2:
  /// organized, every point_cloud_stride-th pixel, x y z rgb as FLOAT32 in the camera's optical
  /// frame, NaN where the depth is invalid), at the recording's image rate.
  void on_camera_frame(const std::string& camera, std::uint64_t t_ns, const std::string& frame_id,
                       const hal::Intrinsics& K, const hal::RgbImage& rgb,
                       const hal::DepthImage* depth) override;

  /// Messages written so far, per topic, and commands taken.
  std::uint64_t joint_states_written() const noexcept;
  std::uint64_t detections_written() const noexcept;
  std::uint64_t part_states_written() const noexcept;
  std::uint64_t images_written() const noexcept;
  std::uint64_t point_clouds_written() const noexcept;
  std::uint64_t camera_infos_written() const noexcept;
  std::uint64_t tf_written() const noexcept;
  std::uint64_t commands_taken() const noexcept;

  struct Impl;  // public for the listener's C callback

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::dds
