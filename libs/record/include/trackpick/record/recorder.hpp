#pragma once
/// @file The recording interface the cell publishes into, and the session that fans every
/// message out to its sinks (MCAP file, Foxglove WebSocket live server, both) on its own writer
/// thread.
///
/// Threads: add_channel() and write() may be called from any non-real-time thread (the control
/// logger thread, the cell thread); they take a short lock, copy the bytes into a bounded queue
/// and return. The sinks run on the session's writer thread only. A full queue drops the
/// message and counts it: a producer never waits for the disk or the network. The 1 kHz control
/// loop never calls them: its data reaches the recording through the control logger's
/// lock-free ring (control/logger.hpp, record/control_channels.hpp).
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "trackpick/record/mcap.hpp"

namespace trackpick::record {

using ChannelId = std::uint16_t;

/// A topic and what its messages are.
struct ChannelSpec {
  std::string topic;                           ///< "/joint_states"
  std::string schema_name;                     ///< "foxglove.FrameTransforms"
  std::string schema_encoding = "jsonschema";  ///< of `schema`
  std::string schema;                          ///< the schema text
  std::string message_encoding = "json";
};

/// What the cell publishes into.
class Recorder {
 public:
  virtual ~Recorder() = default;
  /// Register a topic; returns its id (0, 1, ... in call order).
  virtual ChannelId add_channel(const ChannelSpec& spec) = 0;
  /// Publish one message stamped `t_ns` (simulated time since the start of the run [ns]).
  virtual void write(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) = 0;
  /// The same for a text (JSON) message.
  void write(ChannelId id, std::uint64_t t_ns, std::string_view text) {
    write(id, t_ns,
          std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                        text.size()));
  }
};

/// Where a session's messages go. Called on the session's writer thread only.
class Sink {
 public:
  virtual ~Sink() = default;
  virtual void on_channel(ChannelId id, const ChannelSpec& spec) = 0;
  virtual void on_message(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) = 0;
  /// End of the recording: flush and close.
  virtual void close() {}
};

/// An MCAP file sink (record/mcap.hpp).
class McapSink final : public Sink {
 public:
  explicit McapSink(const std::string& path, McapWriterOptions options = {});
  void on_channel(ChannelId id, const ChannelSpec& spec) override;
  void on_message(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) override;
  void close() override;
  const McapWriter& writer() const { return writer_; }

 private:
  McapWriter writer_;
  std::vector<std::uint16_t> channel_of_;  ///< session id -> MCAP channel id
};

struct RecordStats {
  std::uint64_t messages = 0;  ///< handed to the sinks
  std::uint64_t dropped = 0;   ///< refused because the queue was full
  std::uint64_t bytes = 0;     ///< payload bytes handed to the sinks
  double writer_cpu_s = 0;     ///< CPU time of the writer thread (sinks: encode, compress, send)
  /// The deepest the queue was between two hand-overs to the writer thread (payload bytes, of
  /// the session's queue_bytes, and messages).
  std::uint64_t queue_high_water_bytes = 0;
  std::uint64_t queue_high_water_messages = 0;
};

/// A Recorder that queues messages and hands them to its sinks on its writer thread.
class RecordSession final : public Recorder {
 public:
  /// `queue_bytes`: payload bytes the queue holds before it drops (64 MiB: seconds of images).
  explicit RecordSession(std::size_t queue_bytes = 64u << 20);
  ~RecordSession() override;
  RecordSession(const RecordSession&) = delete;
  RecordSession& operator=(const RecordSession&) = delete;

  /// Add a sink (before or while recording: it is told the channels registered so far first).
  void add_sink(std::shared_ptr<Sink> sink);
  ChannelId add_channel(const ChannelSpec& spec) override;
  using Recorder::write;
  void write(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) override;
  /// A message whose bytes are made on the writer thread: `encode` fills `out` with them (the
  /// image channels: JPEG, depth conversion, base64 and JSON cost milliseconds a frame, which the
  /// producer does not wait for). `held_bytes` (what `encode` holds, e.g. the copied frame)
  /// counts against the queue's bound; a full queue drops the message (false) and counts it.
  using Encoder = std::function<void(std::vector<std::uint8_t>& out)>;
  bool write_encoded(ChannelId id, std::uint64_t t_ns, std::size_t held_bytes, Encoder encode);
  /// Hand everything queued to the sinks, stop the writer thread, close the sinks (idempotent).
  /// @throws Error when a sink failed (e.g. the disk is full), naming it.
  void close();
  /// Wait until everything queued so far has been handed to the sinks (tests, converters).
  void flush();

  RecordStats stats() const;
  std::vector<ChannelSpec> channels() const;

 private:
  struct Item {
    enum Kind : std::uint8_t { channel, message, sink } kind = message;
    ChannelId id = 0;
    std::uint64_t t_ns = 0;
    std::vector<std::uint8_t> data;
    Encoder encode;  ///< makes `data` on the writer thread (write_encoded)
    std::size_t held = 0;
    std::shared_ptr<Sink> new_sink;
  };
  void thread_main();

  std::size_t queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool busy_ = false;
  bool stop_ = false;
  bool closed_ = false;
  std::vector<ChannelSpec> channels_;
  std::vector<std::shared_ptr<Sink>> sinks_;  ///< writer thread only
  RecordStats stats_;
  std::string error_;
  std::thread thread_;
};

}  // namespace trackpick::record
