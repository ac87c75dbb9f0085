#include "trackpick/control/logger.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/alloc_guard.hpp"
#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/executive.hpp"

namespace tc = trackpick::control;
namespace fs = std::filesystem;

namespace {

std::string temp_path(const std::string& name) {
  return trackpick::test::scratch_path(name).string();
}

// pushes a record per cycle with values derived from the sequence number
class LoggingCycle : public tc::RtCycle {
 public:
  explicit LoggingCycle(tc::Logger& log) : log_(log) {}
  void rt_cycle(const tc::CycleTiming& t) noexcept override {
    tc::LogRecord r;
    r.t_ns = t.t_ns;
    r.seq = t.seq;
    for (int j = 0; j < tc::kDof; ++j) r.q[j] = 0.001 * static_cast<double>(t.seq) + j;
    r.skill_id = 3;
    r.jitter_ns = static_cast<std::int32_t>(t.jitter_ns);
    (void)log_.push(r);
  }
  void on_overrun_fault(std::uint32_t) noexcept override {}

 private:
  tc::Logger& log_;
};

tc::ExecutiveConfig no_rt() {
  tc::ExecutiveConfig c;
  c.request_realtime = false;
  c.lock_memory = false;
  return c;
}

}  // namespace

TEST(Logger, SixtySecondsLockstepNoMissingSequence) {
  const std::string path = temp_path("log60.bin");
  {
    tc::Logger log(path);
    LoggingCycle cycle(log);
    tc::Executive exec(cycle, nullptr, &log, no_rt());
    exec.run_lockstep(60'000, nullptr);  // 60 s of 1 kHz simulated cycles
    log.stop();
    EXPECT_EQ(log.dropped(), 0u);
    EXPECT_EQ(log.written(), 60'000u);
  }
  std::uint64_t expect = 0;
  bool ordered = true;
  const auto info = trackpick::control::read_log(path, [&](const unsigned char* p) {
    const auto r = tc::decode_record(p);
    if (r.seq != expect || r.t_ns != static_cast<std::int64_t>(expect) * tc::kPeriodNs ||
        r.q[2] != 0.001 * static_cast<double>(expect) + 2) {
      ordered = false;
    }
    ++expect;
  });
  EXPECT_TRUE(ordered);
  EXPECT_EQ(info.records, 60'000u);
  EXPECT_TRUE(info.has_trailer);
  EXPECT_EQ(info.dropped, 0u);
  EXPECT_EQ(info.sequence_gaps, 0u);
  EXPECT_EQ(info.dof, static_cast<std::uint32_t>(tc::kDof));
  EXPECT_EQ(info.record_size, sizeof(tc::LogRecord));
  fs::remove(path);
}

TEST(Logger, WallClockRunLogsEveryCycle) {
  const std::string path = temp_path("logwall.bin");
  std::uint64_t cycles = 0;
  {
    tc::Logger log(path);
    LoggingCycle cycle(log);
    tc::Executive exec(cycle, nullptr, &log, no_rt());
    exec.run_for(0.3);
    cycles = exec.cycles();
    EXPECT_EQ(log.dropped(), 0u);
  }
  std::uint64_t expect = 0;
  bool contiguous = true;
  const auto info = tc::read_log(path, [&](const unsigned char* p) {
    contiguous = contiguous && tc::decode_record(p).seq == expect++;
  });
  EXPECT_TRUE(contiguous);
  EXPECT_EQ(info.records, cycles);
  fs::remove(path);
}

TEST(Logger, FullRingIsCountedNotHidden) {
  const std::string path = temp_path("logfull.bin");
  const std::size_t extra = 500;
  {
    tc::Logger log(path);  // thread not started: nothing drains
    tc::LogRecord r;
    std::size_t accepted = 0;
    {
      trackpick::test::AllocGuard guard;
      for (std::size_t i = 0; i < tc::Logger::kRingCapacity + extra; ++i) {
        r.seq = i;
        accepted += log.push(r) ? 1 : 0;
      }
      if (trackpick::test::alloc_guard_available()) {
        EXPECT_EQ(guard.count(), 0u);
      }
    }
    EXPECT_EQ(accepted, tc::Logger::kRingCapacity);
    EXPECT_EQ(log.dropped(), extra);
    log.stop();
  }
  const auto info = tc::read_log(path);
  EXPECT_EQ(info.records, tc::Logger::kRingCapacity);
  EXPECT_EQ(info.dropped, extra);
  fs::remove(path);
}

// the ring's high-water mark: the records the logger thread found waiting (its catch-up after a
// stall), readable while it runs and after it stopped
TEST(Logger, RingHighWaterIsTheBacklogTheWriterFound) {
  const std::string path = temp_path("loghw.bin");
  tc::Logger log(path);  // not started: 1200 records wait for the first drain
  tc::LogRecord r;
  for (std::uint64_t i = 0; i < 1200; ++i) {
    r.seq = i;
    ASSERT_TRUE(log.push(r));
  }
  EXPECT_EQ(log.ring_high_water(), 0u);
  log.start();
  log.stop();
  EXPECT_EQ(log.ring_high_water(), 1200u);
  EXPECT_EQ(log.written(), 1200u);
  fs::remove(path);
}

// read back in pieces (a soak's log is gigabytes): a log of many reads' worth comes back whole,
// every record once and in order, the last piece short
TEST(Logger, ALogOfManyReadsComesBackWholeInOrder) {
  const std::string path = temp_path("logbig.bin");
  const std::uint64_t n = 3 * ((1u << 20) / sizeof(tc::LogRecord)) + 17;
  {
    tc::Logger log(path);
    log.start();
    tc::LogRecord r;
    for (std::uint64_t i = 0; i < n; ++i) {
      r.seq = i;
      r.t_ns = static_cast<std::int64_t>(i) * 1000000;
      r.q[0] = static_cast<double>(i);
      while (!log.push(r)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    log.stop();
  }
  std::uint64_t next = 0;
  bool in_order = true;
  const auto info = tc::read_log(path, [&](const unsigned char* bytes) {
    const tc::LogRecord r = tc::decode_record(bytes);
    in_order = in_order && r.seq == next && r.q[0] == static_cast<double>(next);
    ++next;
  });
  EXPECT_TRUE(in_order);
  EXPECT_EQ(next, n);
  EXPECT_EQ(info.records, n);
  EXPECT_TRUE(info.has_trailer);
  EXPECT_EQ(info.trailer_records, n);
  EXPECT_EQ(info.dropped, 0u);
  fs::remove(path);
}

// the recording's hook (issue #25): every record written reaches the sink, in order, on the
// logger side; the RT side's push stays allocation-free with a sink attached
TEST(Logger, SinkSeesEveryRecordInOrderThenTheStop) {
  struct Sink final : tc::LogSink {
    std::vector<std::uint64_t> seqs;
    int stops = 0;
    void on_records(const tc::LogRecord* r, std::size_t n) noexcept override {
      for (std::size_t i = 0; i < n; ++i) seqs.push_back(r[i].seq);
    }
    void on_stop() noexcept override { ++stops; }
  } sink;
  const std::string path = temp_path("logsink.bin");
  {
    tc::Logger log(path);
    log.set_sink(&sink);
    log.start();
    tc::LogRecord r;
    {
      trackpick::test::AllocGuard guard;
      for (std::uint64_t i = 0; i < 5000; ++i) {
        r.seq = i;
        (void)log.push(r);
      }
      if (trackpick::test::alloc_guard_available()) {
        EXPECT_EQ(guard.count(), 0u);
      }
    }
    log.stop();
    EXPECT_EQ(sink.stops, 1);
    log.stop();  // idempotent: no second stop reaches the sink
    EXPECT_EQ(sink.stops, 1);
  }
  ASSERT_EQ(sink.seqs.size(), 5000u);
  for (std::uint64_t i = 0; i < 5000; ++i) ASSERT_EQ(sink.seqs[i], i);
  EXPECT_EQ(tc::read_log(path).records, 5000u);
  fs::remove(path);
}

TEST(Logger, GapsInSequenceAreReported) {
  const std::string path = temp_path("loggap.bin");
  {
    tc::Logger log(path);
    tc::LogRecord r;
    for (std::uint64_t s : {0u, 1u, 2u, 5u, 6u}) {
      r.seq = s;
      ASSERT_TRUE(log.push(r));
    }
    log.stop();
    EXPECT_EQ(log.sequence_gaps(), 2u);
  }
  EXPECT_EQ(tc::read_log(path).sequence_gaps, 2u);
  fs::remove(path);
}

TEST(Logger, CsvHasOneColumnPerElement) {
  const std::string path = temp_path("logcsv.bin");
  const std::string csv = temp_path("logcsv.csv");
  {
    tc::Logger log(path);
    tc::LogRecord r;
    for (std::uint64_t s = 0; s < 10; ++s) {
      r.seq = s;
      r.t_ns = static_cast<std::int64_t>(s) * 1000;
      r.q[6] = -0.5 * static_cast<double>(s);
      r.safety_flags = 4;
      ASSERT_TRUE(log.push(r));
    }
    log.stop();
  }
  const auto info = tc::log_to_csv(path, csv);
  EXPECT_EQ(info.records, 10u);
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t_ns,seq,q0,q1,q2,q3,q4,q5,q6,qd0", 0), 0u) << header;
  int columns = 1;
  for (char c : header) columns += c == ',' ? 1 : 0;
  EXPECT_EQ(columns, 2 + 6 * tc::kDof + 7 + 1 + 6);
  int rows = 0;
  std::string last;
  while (std::getline(in, row)) {
    ++rows;
    last = row;
  }
  EXPECT_EQ(rows, 10);
  EXPECT_EQ(last.rfind("9000,9,0,0,0,0,0,0,-4.5,", 0), 0u) << last;
  fs::remove(path);
  fs::remove(csv);
}

TEST(Logger, MalformedFilesAreRefusedWithReason) {
  const std::string path = temp_path("logbad.bin");
  {
    std::ofstream out(path, std::ios::binary);
    out << "not a log at all";
  }
  try {
    (void)tc::read_log(path);
    FAIL() << "accepted a non-log";
  } catch (const trackpick::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad magic"), std::string::npos) << e.what();
  }
  // a valid log cut in the middle of a record
  {
    tc::Logger log(path);
    tc::LogRecord r;
    for (std::uint64_t s = 0; s < 3; ++s) {
      r.seq = s;
      ASSERT_TRUE(log.push(r));
    }
    log.stop();
  }
  const auto size = fs::file_size(path);
  fs::resize_file(path, size - 32 - 10);  // trailer and 10 bytes gone
  try {
    (void)tc::read_log(path);
    FAIL() << "accepted a truncated log";
  } catch (const trackpick::Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)tc::read_log(temp_path("does_not_exist.bin")), trackpick::Error);
  EXPECT_THROW(tc::Logger("/nonexistent_dir/x.bin"), trackpick::Error);
  fs::remove(path);
}

namespace {
// a log file written by hand: the header with the given fields (name, type code, count, offset),
// then `records` records of `record_size` zero bytes, no trailer
struct HandField {
  const char* name;
  std::uint32_t type, count, offset;
};
void write_hand_log(const std::string& path, std::uint32_t record_size,
                    const std::vector<HandField>& fields, std::size_t records) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  auto u32 = [&](std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
  out.write("TPLOG\0v1", 8);
  u32(tc::kLogFormatVersion);
  u32(tc::kDof);
  u32(record_size);
  u32(static_cast<std::uint32_t>(fields.size()));
  for (const HandField& f : fields) {
    char name[24] = {};
    std::snprintf(name, sizeof name, "%s", f.name);
    out.write(name, sizeof name);
    u32(f.type);
    u32(f.count);
    u32(f.offset);
  }
  const std::string zeros(record_size * records, '\0');
  out.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
}

std::string read_log_error(const std::string& path) {
  try {
    (void)tc::read_log(path);
  } catch (const trackpick::Error& e) {
    return e.what();
  }
  return "(accepted)";
}
}  // namespace

// tests/fuzz/regression/control_log/hang.tplog: a field of 2^29 + 1 u64 elements "fitted" a
// 32-byte record because count * 8 wrapped in 32 bits; log_to_csv then wrote 2^29 columns per
// record (the fuzzer's hang)
TEST(Logger, AFieldCountThatWrapsIsRefused) {
  const std::string path = temp_path("log_count_wraps.bin");
  write_hand_log(path, 32, {{"t_ns", 2, 1, 0}, {"q", 3, 0x20000001u, 8}}, 1);
  const std::string what = read_log_error(path);
  EXPECT_NE(what.find("field 'q' lies outside the record"), std::string::npos) << what;
  EXPECT_NE(what.find(path), std::string::npos) << what;
  fs::remove(path);
}

// the same wrap to exactly 0 let a record size of 0 through, and the record count was a
// division by it
TEST(Logger, ARecordSizeOfZeroIsRefused) {
  const std::string path = temp_path("log_record_size_zero.bin");
  write_hand_log(path, 0, {{"t_ns", 2, 0x20000000u, 0}}, 0);
  const std::string what = read_log_error(path);
  EXPECT_NE(what.find("record size 0 invalid"), std::string::npos) << what;
  fs::remove(path);
}
