#include "trackpick/control/executive.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/common/log.hpp"
#include "trackpick/control/logger.hpp"

namespace trackpick::control {
namespace {

timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000LL);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000LL);
  return ts;
}

// absolute-time sleep on CLOCK_MONOTONIC; restarts after signals
void sleep_until(std::int64_t deadline_ns) noexcept {
  const timespec ts = to_timespec(deadline_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

RealtimeStatus configure_realtime_thread(int priority, bool lock_memory) noexcept {
  RealtimeStatus s;
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  s.fifo = (rc == 0);
  s.fifo_errno = rc;
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      s.memory_locked = true;
    } else {
      s.lock_errno = errno;
    }
  }
  return s;
}

Executive::Executive(RtCycle& cycle, PassiveTask* passive, Logger* logger, ExecutiveConfig config)
    : cycle_(cycle), passive_(passive), logger_(logger), config_(config) {
  if (config_.period_ns <= 0) throw Error("executive: period_ns must be > 0");
  if (config_.passive_divider < 1) throw Error("executive: passive_divider must be >= 1");
  if (config_.overrun_stop_after < 1) throw Error("executive: overrun_stop_after must be >= 1");
}

Executive::~Executive() { stop(); }

void Executive::start() {
  if (running_.load()) return;
  stop_.store(false);
  rt_ready_.store(0);
  consecutive_ = 0;
  if (logger_ != nullptr) logger_->start();
  running_.store(true, std::memory_order_release);
  // common start time, aligned to the next period boundary plus a margin for thread start-up
  const std::int64_t now = monotonic_ns();
  t0_ns_ = (now / config_.period_ns + 5) * config_.period_ns;
  rt_thread_ = std::thread([this] { rt_main(); });
  while (rt_ready_.load(std::memory_order_acquire) == 0) std::this_thread::yield();
  if (config_.request_realtime && !rt_status_.fifo) {
    spdlog::warn("executive: SCHED_FIFO refused ({}); RT thread runs best effort",
                 std::strerror(rt_status_.fifo_errno));
  }
  if (config_.lock_memory && !rt_status_.memory_locked) {
    spdlog::warn("executive: mlockall refused ({}); pages may fault in the RT path",
                 std::strerror(rt_status_.lock_errno));
  }
  if (passive_ != nullptr) passive_thread_ = std::thread([this] { passive_main(); });
}

void Executive::stop() {
  if (!running_.load()) return;
  stop_.store(true, std::memory_order_release);
  if (rt_thread_.joinable()) rt_thread_.join();
  if (passive_thread_.joinable()) passive_thread_.join();
  if (logger_ != nullptr) logger_->stop();
  running_.store(false, std::memory_order_release);
}

void Executive::run_for(double seconds) {
  start();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop();
}

void Executive::rt_main() {
  if (config_.request_realtime) {
    rt_status_ = configure_realtime_thread(config_.rt_priority, config_.lock_memory);
  } else if (config_.lock_memory) {
    rt_status_ = configure_realtime_thread(0, true);
    // priority 0 with SCHED_FIFO is invalid: that call only locks memory here
    rt_status_.fifo = false;
  }
  rt_ready_.store(1, std::memory_order_release);

  const std::int64_t period = config_.period_ns;
  std::int64_t deadline = t0_ns_;
  bool previous_overrun = false;
  while (!stop_.load(std::memory_order_acquire)) {
    sleep_until(deadline);
    const std::int64_t woke = monotonic_ns();
    CycleTiming timing;
    timing.seq = seq_.load(std::memory_order_relaxed);
    timing.t_ns = deadline - t0_ns_;
    timing.period_ns = period;
    timing.jitter_ns = woke - deadline;
    timing.previous_overrun = previous_overrun;
    cycle_.rt_cycle(timing);
    const std::int64_t end = monotonic_ns();
    stats_.record(end - woke, timing.jitter_ns);
    seq_.store(timing.seq + 1, std::memory_order_relaxed);

    deadline += period;
    previous_overrun = end > deadline;
    if (previous_overrun) {
      // skip the periods already missed so the cycle stays on its time grid
      const std::uint64_t skipped = static_cast<std::uint64_t>((end - deadline) / period) + 1;
      deadline += static_cast<std::int64_t>(skipped) * period;
      stats_.record_overrun(skipped);
      ++consecutive_;
      if (consecutive_ > max_consecutive_) max_consecutive_ = consecutive_;
      if (consecutive_ == config_.overrun_stop_after) cycle_.on_overrun_fault(consecutive_);
    } else {
      consecutive_ = 0;
    }
  }
}

void Executive::passive_main() {
  if (config_.request_realtime) {
    (void)configure_realtime_thread(config_.passive_priority, false);
  }
  const std::int64_t period = config_.period_ns * config_.passive_divider;
  std::int64_t deadline = t0_ns_;
  while (!stop_.load(std::memory_order_acquire)) {
    sleep_until(deadline);
    passive_->passive_tick(deadline - t0_ns_);
    deadline += period;
    const std::int64_t now = monotonic_ns();
    if (now > deadline) deadline += ((now - deadline) / period + 1) * period;
  }
}

void Executive::run_lockstep(std::uint64_t cycles, LockstepPlant* plant) {
  if (running_.load()) throw Error("executive: run_lockstep while the threads run");
  if (logger_ != nullptr) logger_->start();
  const std::int64_t period = config_.period_ns;
  for (std::uint64_t i = 0; i < cycles; ++i) {
    // simulated time may wait for the disk: no record is ever dropped in lockstep
    if (logger_ != nullptr) {
      while (logger_->free_slots() < 2) std::this_thread::yield();
    }
    CycleTiming timing;
    timing.seq = seq_.load(std::memory_order_relaxed);
    timing.t_ns = sim_t_ns_;
    timing.period_ns = period;
    const std::int64_t start = monotonic_ns();
    cycle_.rt_cycle(timing);
    stats_.record(monotonic_ns() - start, 0);
    if (plant != nullptr) plant->advance(period);
    sim_t_ns_ += period;
    seq_.store(timing.seq + 1, std::memory_order_relaxed);
    if (passive_ != nullptr &&
        timing.seq % static_cast<std::uint64_t>(config_.passive_divider) == 0) {
      passive_->passive_tick(timing.t_ns);
    }
  }
}

}  // namespace trackpick::control
