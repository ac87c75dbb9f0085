#pragma once
/// @file The logger (thesis §4.3.3, §4.3.5): the RT thread pushes one LogRecord per cycle into a
/// lock-free ring; the logger thread drains it into a binary file with a self-describing header
/// and a trailer that reports the records written and the records dropped because the ring was
/// full. `read_log` / `log_to_csv` read the file back.
///
/// File format (little endian, version 1):
///   header  "TPLOG\0v1" | u32 version | u32 dof | u32 record_size | u32 field_count |
///           field_count x { char name[24] | u32 type | u32 count | u32 offset }
///   records record_size bytes each, in cycle order
///   trailer "TPLOGEND" | u64 records | u64 dropped | u64 sequence_gaps
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "trackpick/common/spsc_ring.hpp"
#include "trackpick/control/log_record.hpp"

namespace trackpick::control {

inline constexpr std::uint32_t kLogFormatVersion = 1;

/// Receives every record the logger thread drains, on the logger thread, after it is written to
/// the file (the MCAP recording and the live view, record/control_channels.hpp). Never called
/// on the RT side.
class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void on_records(const LogRecord* records, std::size_t n) noexcept = 0;
  /// The logger stopped: no more records.
  virtual void on_stop() noexcept {}
};

/// Writes LogRecords to disk from its own thread. push() is the only RT-side call.
class Logger {
 public:
  /// Ring size in records (16384 = 16 s at 1 kHz of slack for a stalled disk; assumed).
  static constexpr std::size_t kRingCapacity = 16384;
  using Ring = SpscRing<LogRecord, kRingCapacity>;

  /// Create `path` and write the header. @throws trackpick::Error naming the file on failure.
  explicit Logger(const std::string& path);
  ~Logger();
  Logger(const Logger&) = delete;
  Logger& operator=(const Logger&) = delete;

  /// RT side: queue one record. Never blocks; a full ring drops the record and counts it.
  bool push(const LogRecord& record) noexcept { return ring_->push(record); }
  /// Free slots in the ring (RT side, approximate).
  std::size_t free_slots() const noexcept { return Ring::capacity() - ring_->size(); }

  /// Hand every drained record to `sink` as well (nullptr: none). Call before start().
  void set_sink(LogSink* sink) noexcept { sink_ = sink; }

  /// Start the logger thread (idempotent).
  void start();
  /// Drain the ring, stop the thread and write the trailer (idempotent).
  /// @throws trackpick::Error when a write to the file failed.
  void stop();

  const std::string& path() const noexcept { return path_; }
  /// Records written to disk so far.
  std::uint64_t written() const noexcept { return written_.load(std::memory_order_relaxed); }
  /// Records refused by the full ring (never written).
  std::uint64_t dropped() const noexcept { return ring_->dropped(); }
  /// The most records the ring held when the logger thread came to drain it (of kRingCapacity).
  std::size_t ring_high_water() const noexcept { return ring_->high_water(); }
  /// Gaps in the sequence numbers seen by the writer (each gap counts the missing numbers).
  std::uint64_t sequence_gaps() const noexcept { return gaps_.load(std::memory_order_relaxed); }

 private:
  void thread_main();
  std::size_t drain_once();
  void write_trailer();

  std::string path_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<Ring> ring_;
  std::vector<LogRecord> batch_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> gaps_{0};
  std::atomic<bool> write_failed_{false};
  LogSink* sink_ = nullptr;
  std::uint64_t expected_seq_ = 0;
  bool have_seq_ = false;
  bool closed_ = false;
};

/// What a log file contains, from its header and trailer.
struct LogFileInfo {
  std::uint32_t version = 0;
  std::uint32_t dof = 0;
  std::uint32_t record_size = 0;
  std::vector<FieldInfo> fields;  ///< names point into `field_names`
  std::vector<std::string> field_names;
  std::uint64_t records = 0;  ///< records present in the file
  bool has_trailer = false;   ///< false when the writer did not finish (crash, kill)
  std::uint64_t trailer_records = 0;
  std::uint64_t dropped = 0;        ///< records lost to a full ring (from the trailer)
  std::uint64_t sequence_gaps = 0;  ///< from the trailer
};

/// Read a log file: checks header, layout and size, calls `on_record` for each record (when
/// given; raw bytes of record_size). @throws trackpick::Error naming the file and the problem.
LogFileInfo read_log(const std::string& path,
                     const std::function<void(const unsigned char*)>& on_record = {});

/// Convert a binary log to CSV with one column per element (q0..q6, ...), using the layout stored
/// in the file header. Returns the info of the input. @throws trackpick::Error on bad input.
LogFileInfo log_to_csv(const std::string& in_path, const std::string& out_path);

/// Decode a record written with the current layout (file dof and record size must match).
LogRecord decode_record(const unsigned char* bytes) noexcept;

}  // namespace trackpick::control
