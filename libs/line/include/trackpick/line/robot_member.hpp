#pragma once
/// @file A robot cell as one robot of a line (cell::LineMember over the LineBus; docs/line.md):
/// it reports every part its cell recognized (type and u, the part's line coordinate minus the
/// belt's travel), takes the coordinator's assignments, reports what became of each part, and
/// sends a heartbeat a few times a second of wall time from a thread of its own (so a robot
/// whose world waits for its upstream neighbour is still seen alive).
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "trackpick/cell/line_member.hpp"
#include "trackpick/cell/run_control.hpp"
#include "trackpick/dds/line_bus.hpp"
#include "trackpick/line/assign.hpp"

namespace trackpick::line {

class SectionLink;

class RobotMember final : public cell::LineMember {
 public:
  /// Robot `robot` of the line (its section's index).
  RobotMember(int robot, const LineGeometry& geometry);
  ~RobotMember() override;
  RobotMember(const RobotMember&) = delete;
  RobotMember& operator=(const RobotMember&) = delete;

  /// Start reporting on `bus` (`bus` and `link` outlive the member; `link` gives the simulator's
  /// feed numbers, null on a real cell): heartbeats begin, state "starting" until the cell's
  /// line begins ("running").
  void attach(dds::LineBus* bus, const SectionLink* link);
  /// The bus's handlers (assignments and commands). The commands: "end" (the run ends),
  /// "pause" (the cell holds between parts, run_control.hpp; the heartbeat says "pausing" while the
  /// part in hand is finished, then "paused"; the coordinator assigns it nothing meanwhile),
  /// "resume" or "start", "speed" V (the transfers' tool-speed cap [m/s], 0: the arm's own; a
  /// negative or non-finite V is refused).
  void on_assignment(const dds::LineAssignment& a);
  void on_command(const std::string& command, double value);
  /// The operator's pause and speed of this robot's run (RunOptions::control).
  const cell::RunControl& control() const noexcept { return control_; }
  /// The heartbeat's state from now on ("ended").
  void set_state(const std::string& state);
  /// Stop the heartbeats (before the bus goes; the destructor does it too).
  void stop_heartbeat();

  // cell::LineMember
  void begin(double s_start_m, double s_exit_m) override;
  void recognized(int part, const std::string& type, double s_m, double travel_m,
                  double t_s) override;
  cell::LineClaim claim(int part) override;
  void serving(int part, double t_s) override;
  void finished(int part, const cell::PartRecord& rec, int true_id, double t_s) override;
  void tick(double t_s, double travel_m) override;
  bool ended() const override { return ended_.load(); }
  const std::atomic<bool>* ended_flag() const { return &ended_; }

  /// The assignment latencies seen: recognition report to assignment received [ms].
  std::vector<double> latencies_ms() const;

 private:
  struct Local {
    double u = 0;
    std::string type;
    std::int64_t report_ns = 0;
    int line_part = -1;
    double latency_ms = -1;
  };
  void heartbeat_loop();
  void publish(const dds::PartReport& r);

  int robot_;
  LineGeometry g_;
  cell::RunControl control_;
  double s_start_ = 0, s_exit_ = 0;
  dds::LineBus* bus_ = nullptr;
  const SectionLink* link_ = nullptr;
  mutable std::mutex m_;
  std::map<int, Local> local_;  // by the cell's part number
  std::map<int, int> owner_;    // line part -> robot
  std::map<int, int> answer_;   // the cell's part number -> line part (answers to reports)
  std::string state_ = "starting";
  double t_s_ = 0, travel_m_ = 0, cycle_sum_ = 0;
  int cycles_ = 0;
  std::atomic<bool> ended_{false}, quit_{false};
  std::thread heartbeat_;
};

}  // namespace trackpick::line
