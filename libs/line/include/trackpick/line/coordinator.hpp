#pragma once
/// @file The line's coordinator and infeed (`trackpick line`, docs/line.md).
///
/// The infeed puts the parts on the line's belt (seeded: types in shuffled rounds, lateral offset,
/// yaw, stable pose, the spacing), as the upstream flow of section 0. The coordinator assigns
/// every part a robot recognized to the robot that can take it soonest (its predicted window,
/// the parts already assigned to it, the one it serves), answers each robot's report, reassigns
/// a part a robot let pass (or the parts of a robot that stopped) to the robots downstream, and
/// keeps the line's record: every fed part ends placed, fallen, past the line's end or lost with
/// a robot that stopped, from the sections' truth and the robots' reports. A robot that stops
/// (its process ended, or no heartbeat for `heartbeat_timeout_s`) has its section relayed: the
/// parts on its stretch of belt ride on to the next section as they were last handed in.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "trackpick/dds/line_bus.hpp"
#include "trackpick/line/assign.hpp"

namespace trackpick::line {

/// One part type the infeed may feed: its name and how many stable poses it has.
struct FeedType {
  std::string name;
  int stable_poses = 1;
};

struct InfeedConfig {
  int parts = 20;
  std::uint64_t seed = 1;
  std::vector<FeedType> types;
  double spacing_min_m = 0.4, spacing_max_m = 0.4;  ///< along the belt between parts [m]
  double lateral_offset_m = 0.05;                   ///< uniform in [-value, value]
  double yaw_range_rad = 3.14159265358979;          ///< uniform in [-value, value]
  double first_entry_s = 6.0;  ///< the first part enters section 0 (the cells have started) [s]
};

/// The infeed's parts, in order: `t_s` is when each leaves the infeed (enters section 0 one
/// lag later, LineGeometry::lag_s). @throws Error on an empty type list or a bad spacing.
std::vector<dds::LinePart> make_infeed(const InfeedConfig& feed, const LineGeometry& geometry);

struct CoordinatorConfig {
  int robots = 3;
  LineGeometry geometry;
  InfeedConfig feed;
  /// A robot's move to the close, with a margin for the coordinator's estimate of when it is
  /// free (the cell's own continuous.reach_time_s is 3 s) [s]; assumed
  double reach_s = 4.0;
  double cycle_s = 7.5;              ///< a robot's time per part until it reports its own (assumed)
  double heartbeat_timeout_s = 5.0;  ///< wall time without a heartbeat: the robot stopped
  double ready_timeout_s = 900.0;    ///< wall time for every robot to report ready
  /// Fault injection: kill robot `kill_robot` (-1: none) once its cell time passes `kill_at_s`.
  int kill_robot = -1;
  double kill_at_s = 0;
  /// Cell time after the last part's entry by which every part must be done [s] (then the
  /// remaining ones are recorded as still on the line).
  double drain_s = 90.0;
};

/// The fate of one fed part in the line's record.
struct LinePartRecord {
  int part = -1;  ///< feed number
  std::string type;
  double entry_s = 0;   ///< entered section 0 [s]
  std::string outcome;  ///< "placed_correct", "placed_wrong", "dropped", "missed", "lost", "" open
  std::string reason;
  int robot = -1;         ///< the robot that placed it (or last had it assigned)
  double done_s = -1;     ///< when its outcome was known [s]
  std::set<int> held_in;  ///< sections where a gripper held it
  int placements = 0;
  std::vector<int> assigned;  ///< the robots it was assigned to, in order
};

struct RobotRecord {
  int robot = 0;
  bool alive = true;
  double stopped_at_s = -1;  ///< its last cell time when it stopped
  std::string stop_reason;
  int assigned = 0, placed_correct = 0, finished = 0;
  /// from the robot's own run once it ended (-1: unknown, e.g. killed): arm/gripper contacts
  /// with anything but the grasped part, safety stops, the operator's pauses and their cell time
  int collisions = -1, safety_stops = -1, pauses = -1;
  double paused_s = -1;
  double cycle_sum_s = 0;
  int cycles = 0;
};

struct LineResult {
  std::vector<LinePartRecord> parts;
  std::vector<RobotRecord> robots;
  std::vector<double> latency_ms;  ///< recognition report -> assignment received, every part
  double first_entry_s = 0, last_outcome_s = 0;
  bool completed = false;  ///< every part has an outcome
  std::string stop_reason;
};

/// The coordinator's process-facing side: whether robot processes still run and how to kill one.
struct RobotProcesses {
  std::function<int()> reap;  ///< a robot whose process ended since the last call, or -1
  std::function<void(int)> kill;
};

class Coordinator {
 public:
  explicit Coordinator(CoordinatorConfig config);
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  /// The bus's handlers; attach the bus built with them before run().
  dds::LineBus::Handlers handlers();
  void attach(dds::LineBus* bus);

  /// Wait for every robot's "ready", feed, coordinate until every part has its outcome (or
  /// `stop`), then command "end". @throws Error when a robot stops before it is ready.
  LineResult run(const RobotProcesses& processes, const std::atomic<bool>* stop);

  /// The choice alone (tests): the view of robot k as the coordinator holds it now.
  std::vector<RobotView> robot_views(double t_s) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The line's summary.json (docs/line.md): the line's and each robot's counts and rates.
std::string line_summary_json(const CoordinatorConfig& config, const LineResult& result);

}  // namespace trackpick::line
