#pragma once
/// @file One section of a line's belt in its robot's simulated world (docs/line.md): called
/// before every physics step (simcell::SimBackendOptions::before_step), it puts on the belt the
/// parts the upstream section (or the infeed) handed on, hands on the parts that reach the exit
/// line (taken out of this world, their pose in the belt frame published), and publishes what
/// the simulation saw of the parts here (held, placed, fell: truth, never decisions).
///
/// Time: a section steps to cell time t only once its upstream neighbour has published its flow
/// up to t − lag (LineGeometry::lag_s): every part that enters by t is known (a conservative
/// lockstep of the sections' worlds; the wait is the simulated belt's, between physics steps:
/// the control core's cycle is never entered waiting).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "trackpick/dds/line_bus.hpp"
#include "trackpick/line/assign.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::line {

class SectionLink {
 public:
  /// Section `section` (0: fed by the infeed) of `geometry`; `publish` sends its flow (the
  /// LineBus's, or a test's). `ended` (set by the robot's member) releases a wait.
  SectionLink(int section, const LineGeometry& geometry,
              std::function<void(const dds::SectionFlow&)> publish, const std::atomic<bool>* ended);

  /// The upstream neighbour's flow (section − 1, or the infeed for section 0; other sections'
  /// flows are ignored). Any thread.
  void on_flow(const dds::SectionFlow& flow);

  /// The hook: parts in and out, truth events, the flow every 50 ms of cell time; waits for the
  /// upstream's progress first. @throws Error when a part cannot be put on the belt (the world's
  /// pool of that type is exhausted) or its type is unknown.
  void before_step(sim::World& world);

  /// The line's feed number of the part in world slot `slot` at cell time `t_s` (-1: none).
  int feed_number(int slot, double t_s) const;

  /// The flow's last message: progress "done" (no more parts from here). Call once after the run.
  void finish();

  /// Parts put on the belt and handed on so far; cell time spent waiting for upstream [s wall].
  int parts_in() const { return parts_in_; }
  int parts_out() const { return parts_out_; }
  double wait_wall_s() const { return wait_wall_s_; }

  /// Progress value of a flow that has ended.
  static constexpr double kDone = 1e9;

 private:
  struct Slot {
    int feed = -1;  // the line's feed number, -1: none
    sim::PartPhase phase = sim::PartPhase::kParked;
    bool held = false;   // held in this trip
    double since_s = 0;  // put on this belt then (its state is the world's from the next step)
    double z_rest = -1;  // its height above the belt when it came (-1: not yet seen)
    double moved_x = 0, moved_t = 0;  // where along the belt it last made headway, and when
    double held_since = -1;           // held by the gripper since then (-1: not held)
    bool stuck = false;
  };
  struct History {
    int slot, feed;
    double since_s;
  };
  void flush(double t, bool done);

  int section_;
  LineGeometry g_;
  std::function<void(const dds::SectionFlow&)> publish_;
  const std::atomic<bool>* ended_;

  mutable std::mutex m_;
  std::condition_variable cv_;
  double upstream_progress_ = -1;       // guarded by m_
  std::deque<dds::LinePart> incoming_;  // guarded by m_: in time order

  std::vector<Slot> slots_;
  std::vector<History> history_;  // guarded by m_ (feed_number from the cell's thread: same one)
  std::size_t placements_seen_ = 0;
  dds::SectionFlow out_;
  double next_flush_s_ = 0;
  bool finished_ = false;
  int parts_in_ = 0, parts_out_ = 0;
  double wait_wall_s_ = 0;
};

}  // namespace trackpick::line
