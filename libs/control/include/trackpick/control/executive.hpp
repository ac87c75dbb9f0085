#pragma once
/// @file The executive (thesis §4.3.5): an RT thread at 1 kHz running the control cycle, a
/// passive thread running the passive skills, and the logger thread; or the same cycle driven
/// in lockstep with simulated time (one physics step per cycle).
#include <atomic>
#include <cstdint>
#include <thread>

#include "trackpick/control/cycle_stats.hpp"
#include "trackpick/control/types.hpp"

namespace trackpick::control {

class Logger;

/// Timing of one RT cycle handed to the cycle function.
struct CycleTiming {
  std::uint64_t seq = 0;  ///< cycle number since start (0, 1, 2, ...)
  std::int64_t t_ns = 0;  ///< scheduled cycle time since start [ns] (simulated in lockstep)
  std::int64_t period_ns = kPeriodNs;
  std::int64_t jitter_ns = 0;     ///< wake-up lateness of this cycle [ns] (0 in lockstep)
  bool previous_overrun = false;  ///< the previous cycle ran past its deadline
};

/// The 1 kHz cycle: read devices, active skill, OTG, IK, joint control, write devices.
/// rt_cycle() runs on the RT thread: it must not allocate, lock, throw or do I/O.
class RtCycle {
 public:
  virtual ~RtCycle() = default;
  /// One control cycle. Real-time: noexcept, no allocation, no lock, no I/O.
  virtual void rt_cycle(const CycleTiming& timing) noexcept = 0;
  /// Called on the RT thread when `consecutive` overruns in a row reached the configured limit.
  virtual void on_overrun_fault(std::uint32_t consecutive) noexcept = 0;
};

/// Passive skills and robot state, run periodically on the passive thread.
class PassiveTask {
 public:
  virtual ~PassiveTask() = default;
  /// One passive tick at time `t_ns` since start. Real-time: no allocation, lock, throw or I/O.
  virtual void passive_tick(std::int64_t t_ns) noexcept = 0;
};

/// Simulated plant advanced by the executive in lockstep mode (e.g. one 1 ms MuJoCo step).
class LockstepPlant {
 public:
  virtual ~LockstepPlant() = default;
  /// Advance the simulation by `dt_ns`. Called after every cycle in lockstep.
  virtual void advance(std::int64_t dt_ns) noexcept = 0;
};

/// Executive settings. Numbers without a thesis source are assumed (reason given).
struct ExecutiveConfig {
  std::int64_t period_ns = kPeriodNs;    ///< 1 kHz (thesis §4.2)
  int passive_divider = 1;               ///< passive period = divider x period (assumed: 1 kHz too,
                                         ///< thesis §4.3.5 makes it real-time for fast reactions)
  std::uint32_t overrun_stop_after = 5;  ///< consecutive overruns before a safety stop (assumed:
                                         ///< 5 ms of stale commands is the most we accept)
  int rt_priority = 80;                  ///< SCHED_FIFO priority of the RT thread (assumed)
  int passive_priority = 70;             ///< SCHED_FIFO priority of the passive thread (assumed)
  bool request_realtime = true;          ///< try SCHED_FIFO (warn once and go on if refused)
  bool lock_memory = true;               ///< try mlockall (warn once and go on if refused)
};

/// Outcome of the real-time setup of the threads.
struct RealtimeStatus {
  bool fifo = false;           ///< RT thread runs SCHED_FIFO
  bool memory_locked = false;  ///< mlockall succeeded
  int fifo_errno = 0;
  int lock_errno = 0;
};

/// Runs an RtCycle at a fixed period, either on real threads against the wall clock or in
/// lockstep with simulated time. Not copyable; one run at a time.
class Executive {
 public:
  Executive(RtCycle& cycle, PassiveTask* passive, Logger* logger, ExecutiveConfig config = {});
  ~Executive();
  Executive(const Executive&) = delete;
  Executive& operator=(const Executive&) = delete;

  /// Start the RT, passive and logger threads (wall-clock mode). Warns once (spdlog) when
  /// SCHED_FIFO or mlockall is not permitted and continues best effort.
  void start();
  /// Stop and join the threads (idempotent). The logger thread drains the ring before exiting.
  void stop();
  bool running() const noexcept { return running_.load(std::memory_order_acquire); }
  /// start(), sleep `seconds` of wall-clock time, stop().
  void run_for(double seconds);

  /// Lockstep mode in the calling thread: `cycles` cycles of simulated time, each followed by
  /// `plant->advance(period)` (if plant) and every passive_divider cycles by the passive tick.
  /// Deterministic: no sleeping; when a logger is attached, its thread drains the ring and the
  /// loop waits for ring space instead of dropping records (simulated time may wait).
  void run_lockstep(std::uint64_t cycles, LockstepPlant* plant);

  /// Timing statistics of the RT cycles (read after stop() or between lockstep runs).
  const CycleStats& stats() const noexcept { return stats_; }
  const RealtimeStatus& realtime_status() const noexcept { return rt_status_; }
  /// Cycles run so far (both modes; atomic, readable at any time).
  std::uint64_t cycles() const noexcept { return seq_.load(std::memory_order_relaxed); }
  /// Largest run of consecutive overruns seen.
  std::uint32_t max_consecutive_overruns() const noexcept { return max_consecutive_; }
  const ExecutiveConfig& config() const noexcept { return config_; }

 private:
  void rt_main();
  void passive_main();

  RtCycle& cycle_;
  PassiveTask* passive_;
  Logger* logger_;
  ExecutiveConfig config_;
  CycleStats stats_;
  RealtimeStatus rt_status_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_{false};
  std::atomic<int> rt_ready_{0};
  std::atomic<std::uint64_t> seq_{0};
  std::int64_t t0_ns_ = 0;
  std::int64_t sim_t_ns_ = 0;
  std::uint32_t consecutive_ = 0;
  std::uint32_t max_consecutive_ = 0;
  std::thread rt_thread_;
  std::thread passive_thread_;
};

/// Try SCHED_FIFO at `priority` for the calling thread and (optionally) mlockall. Never throws.
RealtimeStatus configure_realtime_thread(int priority, bool lock_memory) noexcept;

}  // namespace trackpick::control
