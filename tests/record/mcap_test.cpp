// The MCAP writer and reader: a written file reads back with every schema, channel and message;
// the reader refuses damaged files naming the problem; the session and the control channels
// publish at the configured rate.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trackpick/common/error.hpp"
#include "trackpick/record/control_channels.hpp"
#include "trackpick/record/mcap.hpp"
#include "trackpick/record/recorder.hpp"
#include "trackpick/record/schemas.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/kinematics.hpp"
#include "trackpick/robot/model.hpp"

namespace fs = std::filesystem;
using namespace trackpick::record;

namespace {

fs::path temp_file(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("trackpick_record_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::vector<std::uint8_t> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// a file of two channels over several chunks
fs::path write_sample(McapCompression compression, std::size_t chunk_size = 4096) {
  const fs::path p = temp_file(compression == McapCompression::zstd ? "z.mcap" : "n.mcap");
  McapWriterOptions o;
  o.compression = compression;
  o.chunk_size = chunk_size;
  McapWriter w(p.string(), o);
  const auto s = w.add_schema("foxglove.Log", "jsonschema", R"({"type":"object"})");
  const auto a = w.add_channel(s, "/a", "json");
  const auto b = w.add_channel(0, "/b", "json", {{"k", "v"}});
  for (int i = 0; i < 500; ++i) {
    w.write(a, 1000u * i, bytes("{\"i\":" + std::to_string(i) + "}"));
    if (i % 5 == 0) w.write(b, 1000u * i + 1, bytes("{}"));
  }
  w.close();
  return p;
}

}  // namespace

TEST(McapTest, WrittenFileReadsBackWithEveryMessageInOrder) {
  for (McapCompression c : {McapCompression::zstd, McapCompression::none}) {
    const fs::path p = write_sample(c);
    std::map<std::string, std::vector<std::uint64_t>> times;
    std::map<std::string, std::uint32_t> next_seq;
    const McapFileInfo info = read_mcap(p.string(), [&](const McapMessage& m) {
      times[m.channel->topic].push_back(m.log_time);
      EXPECT_EQ(m.sequence, next_seq[m.channel->topic]++);
      if (m.channel->topic == "/a") {
        ASSERT_NE(m.schema, nullptr);
        EXPECT_EQ(m.schema->name, "foxglove.Log");
        const std::string text(m.data.begin(), m.data.end());
        EXPECT_EQ(text, "{\"i\":" + std::to_string(times["/a"].size() - 1) + "}");
      } else {
        EXPECT_EQ(m.schema, nullptr);
        EXPECT_EQ(m.channel->metadata.at("k"), "v");
      }
    });
    EXPECT_EQ(info.library, "trackpick");
    EXPECT_EQ(info.messages, 600u);
    EXPECT_GT(info.chunks, 2u);  // 4 kB chunks: the sample spans several
    EXPECT_TRUE(info.has_summary);
    EXPECT_TRUE(info.has_statistics);
    EXPECT_EQ(info.statistics_messages, 600u);
    ASSERT_EQ(times["/a"].size(), 500u);
    ASSERT_EQ(times["/b"].size(), 100u);
    EXPECT_TRUE(std::is_sorted(times["/a"].begin(), times["/a"].end()));
    EXPECT_EQ(info.t_start, 0u);
    EXPECT_EQ(info.t_end, 499000u);
  }
}

TEST(McapTest, ZstdChunksAreSmallerThanTheMessages) {
  const auto z = fs::file_size(write_sample(McapCompression::zstd, 1 << 20));
  const auto n = fs::file_size(write_sample(McapCompression::none, 1 << 20));
  EXPECT_LT(z * 2, n);
}

TEST(McapTest, CrcMatchesTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(0, reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0xCBF43926u);
}

TEST(McapTest, RefusesDamagedFilesNamingTheProblem) {
  const fs::path good = write_sample(McapCompression::zstd);
  const std::vector<std::uint8_t> b = slurp(good);
  const fs::path bad = temp_file("bad.mcap");
  auto expect_refused = [&](const std::vector<std::uint8_t>& data, const std::string& words) {
    spit(bad, data);
    try {
      read_mcap(bad.string());
      ADD_FAILURE() << "accepted a file that should mention: " << words;
    } catch (const McapError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
  };
  // not MCAP at all
  expect_refused({'h', 'e', 'l', 'l', 'o', '!', '!', '!', 0, 0}, "bad leading magic");
  // cut in the middle: the writer did not finish
  expect_refused(std::vector<std::uint8_t>(b.begin(), b.begin() + b.size() / 2), "truncated");
  // a flipped byte inside the first chunk's compressed records
  {
    std::vector<std::uint8_t> d = b;
    std::size_t at = 8;
    while (d[at] != 0x06) {  // skip to the first Chunk
      std::uint64_t len = 0;
      for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(d[at + 1 + i]) << (8 * i);
      at += 9 + len;
    }
    d[at + 9 + 60] ^= 0x5A;
    spit(bad, d);
    EXPECT_THROW(read_mcap(bad.string()), McapError);
  }
  // a flipped byte in the summary section (a Summary Offset's group length, which the framing
  // does not notice)
  {
    std::vector<std::uint8_t> d = b;
    const std::size_t footer = d.size() - 8 - 29;
    d[footer - 8] ^= 0x01;
    expect_refused(d, "summary CRC mismatch");
  }
  // a record length running past the end of the file
  {
    std::vector<std::uint8_t> d = b;
    d[8 + 1 + 7] = 0x7F;  // Header length's top byte
    expect_refused(d, "runs past the end");
  }
}

TEST(McapTest, SessionHandsChannelsAndMessagesToItsSinks) {
  const fs::path p = temp_file("session.mcap");
  {
    RecordSession session;
    session.add_sink(std::make_shared<McapSink>(p.string()));
    const ChannelId log = session.add_channel(log_channel());
    for (int i = 0; i < 10; ++i) session.write(log, 1000u * i, log_message(1000u * i, 2, "t", "x"));
    session.close();
    EXPECT_EQ(session.stats().messages, 10u);
    EXPECT_EQ(session.stats().dropped, 0u);
  }
  const McapFileInfo info = read_mcap(p.string());
  EXPECT_EQ(info.messages, 10u);
  ASSERT_EQ(info.channels.size(), 1u);
  EXPECT_EQ(info.channels.begin()->second.topic, "/events");
  EXPECT_EQ(info.schemas.begin()->second.name, "foxglove.Log");
}

// a sink that holds the writer thread in its first message until released
class StuckSink final : public Sink {
 public:
  void on_channel(ChannelId, const ChannelSpec&) override {}
  void on_message(ChannelId, std::uint64_t, std::span<const std::uint8_t>) override {
    std::unique_lock lock(m_);
    inside_ = true;
    cv_.notify_all();
    cv_.wait(lock, [&] { return released_; });
  }
  void wait_inside() {
    std::unique_lock lock(m_);
    cv_.wait(lock, [&] { return inside_; });
  }
  void release() {
    std::lock_guard lock(m_);
    released_ = true;
    cv_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  bool inside_ = false, released_ = false;
};

TEST(McapTest, FullQueueDropsInsteadOfBlocking) {
  RecordSession session(100);  // 100 bytes of queue
  auto sink = std::make_shared<StuckSink>();
  session.add_sink(sink);
  const ChannelId c = session.add_channel(log_channel());
  const std::string big(80, 'x');
  session.write(c, 0, big);  // taken by the writer thread, which then hangs in the sink
  sink->wait_inside();
  session.write(c, 1, big);  // queued: 80 of 100 bytes
  session.write(c, 2, big);  // does not fit: dropped, and write() returned all the same
  EXPECT_EQ(session.stats().dropped, 1u);
  sink->release();
  session.close();
  EXPECT_EQ(session.stats().messages, 2u);
  EXPECT_EQ(session.stats().dropped, 1u);
}

// the queue's high-water marks: the backlog that built while the writer thread was held (a slow
// disk), in messages and payload bytes, kept after it drained
TEST(McapTest, TheRecorderKeepsTheDeepestQueueItHad) {
  RecordSession session;
  auto sink = std::make_shared<StuckSink>();
  session.add_sink(sink);
  const ChannelId c = session.add_channel(log_channel());
  const std::string ten(10, 'x');
  session.write(c, 0, ten);  // taken by the writer thread, which then hangs in the sink
  sink->wait_inside();
  for (int i = 1; i <= 5; ++i) session.write(c, static_cast<std::uint64_t>(i), ten);
  EXPECT_EQ(session.stats().queue_high_water_messages, 5u);
  EXPECT_EQ(session.stats().queue_high_water_bytes, 50u);
  sink->release();
  session.flush();
  session.write(c, 6, ten);  // a shallower queue keeps the mark
  session.close();
  EXPECT_EQ(session.stats().messages, 7u);
  EXPECT_EQ(session.stats().queue_high_water_messages, 5u);
  EXPECT_EQ(session.stats().queue_high_water_bytes, 50u);
}

TEST(McapTest, ControlChannelsPublishAtTheConfiguredRate) {
  const fs::path p = temp_file("control.mcap");
  {
    RecordSession session;
    session.add_sink(std::make_shared<McapSink>(p.string()));
    ControlChannelOptions o;
    o.rate_hz = 100;
    ControlChannels cc(session, o);
    std::vector<trackpick::control::LogRecord> recs(2000);  // 2 s at 1 kHz
    for (std::size_t i = 0; i < recs.size(); ++i) {
      recs[i].t_ns = static_cast<std::int64_t>(i) * 1000000;
      recs[i].seq = i;
      recs[i].tool_pose[0] = 0.001 * static_cast<double>(i);  // 1 m/s along x
      recs[i].tool_pose[3] = 1;
    }
    cc.on_records(recs.data(), recs.size());
    session.close();
  }
  std::map<std::string, std::uint64_t> count;
  double speed = 0;
  read_mcap(p.string(), [&](const McapMessage& m) {
    ++count[m.channel->topic];
    const std::string s(m.data.begin(), m.data.end());
    if (m.channel->topic == "/control/status" && count[m.channel->topic] == 50) {
      const auto at = s.find("\"tool_speed\":");
      speed = std::stod(s.substr(at + 13));
    }
  });
  EXPECT_EQ(count["/joint_states"], 200u);
  EXPECT_EQ(count["/joint_commands"], 200u);
  EXPECT_EQ(count["/tool_pose"], 200u);
  EXPECT_EQ(count["/tf"], 200u);
  EXPECT_EQ(count["/control/status"], 200u);
  EXPECT_NEAR(speed, 1.0, 1e-6);
  RecordSession s2;
  ControlChannelOptions bad;
  bad.rate_hz = 2000;
  EXPECT_THROW(ControlChannels(s2, bad), trackpick::Error);
}

TEST(McapTest, TfCarriesTheArmsLinkFramesEndingAtTheMeasuredTool) {
  // with the arm given, /tf is the tree base -> link 1 .. link 7 -> tool from the measured joint
  // positions: composed, each link frame is the forward kinematics', and the tool is /tool_pose
  namespace rb = trackpick::robot;
  const auto arm = std::make_shared<const rb::RobotModel>(rb::load_robot(rb::default_robot_path()));
  const rb::ChainX chain(*arm);
  rb::ChainData<Eigen::Dynamic> fk(chain);
  Eigen::VectorXd q = arm->home;
  q[1] += 0.4;
  q[3] -= 0.7;
  q[6] += 1.1;
  rb::forward_kinematics(chain, fk, q);
  trackpick::control::LogRecord rec{};
  for (int i = 0; i < arm->dof(); ++i) rec.q[i] = q[i];
  const Eigen::Vector3d tool_p = fk.T_base_tool.translation();
  const Eigen::Quaterniond tool_q(fk.T_base_tool.rotation());
  const double pose[7] = {tool_p.x(), tool_p.y(), tool_p.z(), tool_q.w(),
                          tool_q.x(), tool_q.y(), tool_q.z()};
  std::copy(std::begin(pose), std::end(pose), rec.tool_pose);
  const fs::path p = temp_file("arm_tf.mcap");
  {
    RecordSession session;
    session.add_sink(std::make_shared<McapSink>(p.string()));
    ControlChannelOptions o;
    o.arm = arm;
    ControlChannels cc(session, o);
    cc.on_records(&rec, 1);
    session.close();
  }
  nlohmann::json tf;
  read_mcap(p.string(), [&](const McapMessage& m) {
    if (m.channel->topic == "/tf") tf = nlohmann::json::parse(m.data.begin(), m.data.end());
  });
  const auto& list = tf.at("transforms");
  ASSERT_EQ(list.size(), static_cast<std::size_t>(arm->dof()) + 1);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::string parent = "base";
  for (std::size_t i = 0; i < list.size(); ++i) {
    EXPECT_EQ(list[i].at("parent_frame_id").get<std::string>(), parent);
    parent = list[i].at("child_frame_id").get<std::string>();
    const auto& tr = list[i].at("translation");
    const auto& ro = list[i].at("rotation");
    T = T * (Eigen::Translation3d(tr.at("x"), tr.at("y"), tr.at("z")) *
             Eigen::Quaterniond(ro.at("w"), ro.at("x"), ro.at("y"), ro.at("z")).normalized());
    if (i + 1 < list.size()) {
      EXPECT_EQ(parent, arm->link_names[i + 1]);
      EXPECT_LT((T.translation() - fk.T_base_link[i + 1].translation()).norm(), 1e-5) << parent;
    }
  }
  EXPECT_EQ(parent, "tool");
  EXPECT_LT((T.translation() - tool_p).norm(), 1e-5);
  EXPECT_LT(Eigen::AngleAxisd(T.rotation().transpose() * fk.T_base_tool.rotation()).angle(), 1e-5);
}

TEST(McapTest, ControlChannelsTakeStampsAcrossTheWholeClockRange) {
  // stamps at both ends of the 64-bit clock (a corrupt log, found by fuzzing): the speed's time
  // difference and the sampling grid must not overflow (UBSan in the sanitizer job)
  const fs::path p = temp_file("control_range.mcap");
  {
    RecordSession session;
    session.add_sink(std::make_shared<McapSink>(p.string()));
    ControlChannels cc(session, ControlChannelOptions{});
    std::vector<trackpick::control::LogRecord> recs(3);
    recs[0].t_ns = std::numeric_limits<std::int64_t>::min();
    recs[1].t_ns = 0;
    recs[2].t_ns = std::numeric_limits<std::int64_t>::max();
    for (std::size_t i = 0; i < recs.size(); ++i) {
      recs[i].seq = i;
      recs[i].tool_pose[0] = static_cast<double>(i);
      recs[i].tool_pose[3] = 1;
    }
    cc.on_records(recs.data(), recs.size());
    session.close();
  }
  std::vector<double> speeds;
  read_mcap(p.string(), [&](const McapMessage& m) {
    if (m.channel->topic != "/control/status") return;
    const std::string s(m.data.begin(), m.data.end());
    speeds.push_back(std::stod(s.substr(s.find("\"tool_speed\":") + 13)));
  });
  ASSERT_EQ(speeds.size(), 3u);  // each record lies on a new sample slot
  EXPECT_EQ(speeds[0], 0.0);     // no predecessor
  for (const double v : speeds) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0);
  }
  // 1 m over 2^63 ns: the speed of the true difference, not of a wrapped one
  EXPECT_NEAR(speeds[1], 1.0 / (1e-9 * 9223372036854775808.0), 1e-15);
}

namespace {
// offset of the first record with opcode `op` (after the leading magic)
std::size_t first_record(const std::vector<std::uint8_t>& d, std::uint8_t op) {
  std::size_t at = 8;
  while (at + 9 <= d.size() && d[at] != op) {
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(d[at + 1 + i]) << (8 * i);
    at += 9 + len;
  }
  return at;
}
void put_u64(std::vector<std::uint8_t>& d, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i)
    d[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::string read_error(const fs::path& p) {
  try {
    (void)read_mcap(p.string());
  } catch (const McapError& e) {
    return e.what();
  }
  return "(accepted)";
}
}  // namespace

// found by the mcap fuzz harness's first review: a Message Index offset near 2^64 wrapped the
// bounds check `off + 23 <= chunk size` and read outside the chunk; a zstd Chunk claiming 4 GiB
// uncompressed allocated it before decompressing 40 bytes
TEST(McapTest, IndexOffsetsAndChunkSizesCannotReachOutsideTheFile) {
  const fs::path bad = temp_file("bad_index.mcap");
  {
    std::vector<std::uint8_t> d = slurp(write_sample(McapCompression::none));
    const std::size_t mi = first_record(d, 0x07);
    ASSERT_LT(mi, d.size());
    put_u64(d, mi + 9 + 2 + 4 + 8, ~std::uint64_t{0} - 15);  // first entry's offset
    spit(bad, d);
    const std::string e = read_error(bad);
    EXPECT_NE(e.find("does not point at its message"), std::string::npos) << e;
  }
  {
    std::vector<std::uint8_t> d = slurp(write_sample(McapCompression::zstd));
    const std::size_t chunk = first_record(d, 0x06);
    ASSERT_LT(chunk, d.size());
    std::uint64_t csize = 0;  // after start, end, usize, crc, "zstd"
    const std::size_t csize_at = chunk + 9 + 8 + 8 + 8 + 4 + 4 + 4;
    for (int i = 0; i < 8; ++i)
      csize |= static_cast<std::uint64_t>(d[csize_at + static_cast<std::size_t>(i)]) << (8 * i);
    put_u64(d, chunk + 9 + 16, csize * 32768 + 131073);
    spit(bad, d);
    const std::string e = read_error(bad);
    EXPECT_NE(e.find("Chunk uncompressed size implausible"), std::string::npos) << e;
  }
}

// `trackpick log to-mcap`: decode_record copies a whole LogRecord per record, so a log of
// another layout (here 32-byte records) was read past its records; it is now refused by name
TEST(McapTest, ControlLogToMcapConvertsThisBuildsLayoutAndRefusesAnother) {
  const fs::path log = temp_file("control.tplog");
  const fs::path out = temp_file("control.mcap");
  {
    trackpick::control::Logger logger(log.string());
    trackpick::control::LogRecord r;
    for (std::uint64_t s = 0; s < 50; ++s) {
      r.seq = s;
      r.t_ns = static_cast<std::int64_t>(s) * 1000000;
      ASSERT_TRUE(logger.push(r));
    }
    logger.stop();
  }
  const ControlLogToMcap done = control_log_to_mcap(log.string(), out.string(), 1000.0);
  EXPECT_EQ(done.log.records, 50u);
  EXPECT_GT(done.published, 0u);
  EXPECT_GT(read_mcap(out.string()).messages, 0u);

  // the header of a log with three fields in a 32-byte record, and one record
  std::vector<std::uint8_t> other = {'T', 'P', 'L', 'O', 'G', 0, 'v', '1'};
  auto u32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) other.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  u32(trackpick::control::kLogFormatVersion);
  u32(2);
  u32(32);
  u32(3);
  const std::array<std::array<std::uint32_t, 3>, 3> fields{{{2, 1, 0}, {3, 1, 8}, {1, 2, 16}}};
  const char* names[] = {"t_ns", "seq", "q"};
  for (std::size_t f = 0; f < fields.size(); ++f) {
    char name[24] = {};
    std::snprintf(name, sizeof name, "%s", names[f]);
    other.insert(other.end(), name, name + 24);
    for (const std::uint32_t v : fields[f]) u32(v);
  }
  other.resize(other.size() + 32, 0);
  spit(log, other);
  try {
    (void)control_log_to_mcap(log.string(), out.string(), 1000.0);
    ADD_FAILURE() << "converted a log of another layout";
  } catch (const trackpick::Error& e) {
    EXPECT_NE(std::string(e.what()).find("record layout differs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(log.string()), std::string::npos) << e.what();
  }
}
