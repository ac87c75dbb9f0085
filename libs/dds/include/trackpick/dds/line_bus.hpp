#pragma once
/// @file The messages of a line of several robots on one belt (`trackpick line`, docs/line.md)
/// over DDS (Eclipse Cyclone DDS): the sections' part flow, the robots' heartbeats and part
/// reports, the coordinator's assignments and commands, on `rt/trackpick/line/...` with the
/// types of libs/dds/idl/trackpick_dds.idl. Reliable and transient-local with the whole history
/// kept (a process that joins late still gets every flow, report and assignment), except the
/// heartbeats (reliable, volatile, the last few).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"

namespace trackpick::dds {

/// A part crossing from one section of the belt into the next.
struct LinePart {
  int part = -1;  ///< the line's feed number
  std::string type;
  int stable_pose = 0;  ///< from the infeed (has_pose false): spawned in this pose
  double lateral_m = 0, yaw_rad = 0;
  bool has_pose = false;
  Pose T_belt_part = Pose::Identity();  ///< belt frame, x from the exit line
  double t_s = 0;                       ///< when it crosses [s, cell time]
};
/// What the simulation saw of a part in a section ("held": lifted by the gripper, "placed",
/// "fell", "stuck": no longer carried by the belt, "kept": held 30 s).
struct TruthEvent {
  int part = -1;
  std::string event, platform;
  double t_s = 0;
};
/// Everything section `section` (-1: the infeed) handed on up to `progress_s`.
struct SectionFlow {
  int section = -1;
  double progress_s = 0;
  std::vector<LinePart> exits;
  std::vector<TruthEvent> events;
};
struct RobotStatus {
  int robot = 0;
  std::string state;  ///< "ready", "running", "ended"
  double t_s = 0, travel_m = 0;
  double s_start_m = 0, s_exit_m = 0;  ///< its tracking window along the belt
  double cycle_s = 0;                  ///< its mean cycle so far (0: none yet)
  std::int64_t wall_ns = 0;            ///< CLOCK_MONOTONIC when sent
};
struct PartReport {
  int robot = 0, local = 0;
  std::string event;  ///< "recognized", "serving", "finished"
  std::string type;
  double u_m = 0;       ///< line coordinate minus belt travel
  double travel_m = 0;  ///< the belt's travel at t_s
  double t_s = 0;
  std::string outcome, cause, reason;
  int true_part = -1, line_part = -1;
  std::int64_t wall_ns = 0;
  double latency_ms = -1;
};
struct LineAssignment {
  int line_part = -1;
  double u_m = 0;
  std::string type;
  int robot = -1;  ///< -1: none (it passes)
  int reporter = -1, reporter_local = -1;
  std::int64_t report_wall_ns = 0;
};

/// CLOCK_MONOTONIC [ns] (one clock for every process on the machine).
std::int64_t monotonic_ns();

class LineBus {
 public:
  struct Options {
    std::uint32_t domain = 0;  ///< 0..232
    std::string config;        ///< Cyclone XML or file:// URI ("" : CYCLONEDDS_URI / defaults)
  };
  /// The handlers of the topics this process reads (empty: not read). Called on DDS threads.
  struct Handlers {
    std::function<void(const SectionFlow&)> flow;
    std::function<void(const RobotStatus&)> status;
    std::function<void(const PartReport&)> report;
    std::function<void(const LineAssignment&)> assignment;
    /// rt/trackpick/line/command: the coordinator's to every robot (command, value)
    std::function<void(const std::string&, double)> command;
    /// rt/trackpick/command (`trackpick::msg::dds_::CellCommand_`, ROS 2's default QoS): a plant
    /// node's commands to the line as a whole, as a single cell takes them (docs/dds.md)
    std::function<void(const std::string&, double)> plant_command;
  };
  /// @throws Error naming what failed.
  LineBus(const Options& options, Handlers handlers);
  ~LineBus();
  LineBus(const LineBus&) = delete;
  LineBus& operator=(const LineBus&) = delete;

  /// @throws Error when DDS refuses the sample.
  void publish(const SectionFlow& m);
  void publish(const RobotStatus& m);
  void publish(const PartReport& m);
  void publish(const LineAssignment& m);
  void publish_command(const std::string& command, double value = 0.0);

  struct Impl;  // public for the listeners' C callbacks

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::dds
