#include "trackpick/record/recorder.hpp"

#include <algorithm>

#include <time.h>

namespace trackpick::record {

McapSink::McapSink(const std::string& path, McapWriterOptions options)
    : writer_(path, std::move(options)) {}

void McapSink::on_channel(ChannelId id, const ChannelSpec& spec) {
  const std::uint16_t schema =
      spec.schema_name.empty()
          ? std::uint16_t{0}
          : writer_.add_schema(spec.schema_name, spec.schema_encoding, spec.schema);
  if (channel_of_.size() <= id) channel_of_.resize(id + 1u, 0xFFFF);
  channel_of_[id] = writer_.add_channel(schema, spec.topic, spec.message_encoding);
}

void McapSink::on_message(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) {
  if (id >= channel_of_.size() || channel_of_[id] == 0xFFFF)
    throw McapError("mcap " + writer_.path() + ": message on unregistered channel " +
                    std::to_string(id));
  writer_.write(channel_of_[id], t_ns, data);
}

void McapSink::close() { writer_.close(); }

RecordSession::RecordSession(std::size_t queue_bytes) : queue_limit_(queue_bytes) {
  thread_ = std::thread([this] { thread_main(); });
}

RecordSession::~RecordSession() {
  try {
    close();
  } catch (...) {
    // destructor: the error was reported by close() to whoever called it
  }
}

void RecordSession::add_sink(std::shared_ptr<Sink> sink) {
  std::lock_guard lock(mutex_);
  Item it;
  it.kind = Item::sink;
  it.new_sink = std::move(sink);
  queue_.push_back(std::move(it));
  wake_.notify_one();
}

ChannelId RecordSession::add_channel(const ChannelSpec& spec) {
  std::lock_guard lock(mutex_);
  if (channels_.size() >= 0xFFFF) throw Error("recording: too many channels");
  const auto id = static_cast<ChannelId>(channels_.size());
  channels_.push_back(spec);
  Item it;
  it.kind = Item::channel;
  it.id = id;
  queue_.push_back(std::move(it));
  wake_.notify_one();
  return id;
}

void RecordSession::write(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) {
  std::lock_guard lock(mutex_);
  if (closed_ || id >= channels_.size() || queued_bytes_ + data.size() > queue_limit_) {
    ++stats_.dropped;
    return;
  }
  Item it;
  it.id = id;
  it.t_ns = t_ns;
  it.data.assign(data.begin(), data.end());
  queued_bytes_ += data.size();
  queue_.push_back(std::move(it));
  stats_.queue_high_water_bytes =
      std::max<std::uint64_t>(stats_.queue_high_water_bytes, queued_bytes_);
  stats_.queue_high_water_messages =
      std::max<std::uint64_t>(stats_.queue_high_water_messages, queue_.size());
  if (queue_.size() == 1) wake_.notify_one();
}

bool RecordSession::write_encoded(ChannelId id, std::uint64_t t_ns, std::size_t held_bytes,
                                  Encoder encode) {
  std::lock_guard lock(mutex_);
  if (closed_ || !encode || id >= channels_.size() || queued_bytes_ + held_bytes > queue_limit_) {
    ++stats_.dropped;
    return false;
  }
  Item it;
  it.id = id;
  it.t_ns = t_ns;
  it.encode = std::move(encode);
  it.held = held_bytes;
  queued_bytes_ += held_bytes;
  queue_.push_back(std::move(it));
  stats_.queue_high_water_bytes =
      std::max<std::uint64_t>(stats_.queue_high_water_bytes, queued_bytes_);
  stats_.queue_high_water_messages =
      std::max<std::uint64_t>(stats_.queue_high_water_messages, queue_.size());
  if (queue_.size() == 1) wake_.notify_one();
  return true;
}

void RecordSession::thread_main() {
  std::deque<Item> batch;
  std::vector<ChannelSpec> specs;  // the writer thread's copy of the channels
  std::vector<bool> announced;     // channels the sinks were told of
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      busy_ = false;
      idle_.notify_all();
      wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty() && stop_) break;
      batch.swap(queue_);
      queued_bytes_ = 0;
      busy_ = true;
      specs.resize(channels_.size());
      for (const Item& it : batch)
        if (it.kind == Item::channel) specs[it.id] = channels_[it.id];
    }
    std::uint64_t n = 0, bytes = 0;
    std::string error;
    for (Item& it : batch) {
      try {
        if (it.kind == Item::sink) {
          for (ChannelId c = 0; c < announced.size(); ++c)
            if (announced[c]) it.new_sink->on_channel(c, specs[c]);
          sinks_.push_back(std::move(it.new_sink));
        } else if (it.kind == Item::channel) {
          if (announced.size() <= it.id) announced.resize(it.id + 1u, false);
          announced[it.id] = true;
          for (auto& s : sinks_) s->on_channel(it.id, specs[it.id]);
        } else {
          if (it.encode) {
            it.encode(it.data);
            it.encode = nullptr;  // frees what it held
          }
          for (auto& s : sinks_) s->on_message(it.id, it.t_ns, it.data);
          ++n;
          bytes += it.data.size();
        }
      } catch (const std::exception& e) {
        if (error.empty()) error = e.what();
      }
    }
    batch.clear();
    std::lock_guard lock(mutex_);
    stats_.messages += n;
    stats_.bytes += bytes;
    if (error_.empty()) error_ = error;
  }
  std::string error;
  for (auto& s : sinks_) {
    try {
      s->close();
    } catch (const std::exception& e) {
      if (error.empty()) error = e.what();
    }
  }
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  std::lock_guard lock(mutex_);
  stats_.writer_cpu_s = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  if (error_.empty()) error_ = error;
}

void RecordSession::flush() {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [&] { return queue_.empty() && !busy_; });
}

void RecordSession::close() {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
    closed_ = true;
    stop_ = true;
    wake_.notify_one();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mutex_);
  if (!error_.empty()) throw Error("recording: " + error_);
}

RecordStats RecordSession::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::vector<ChannelSpec> RecordSession::channels() const {
  std::lock_guard lock(mutex_);
  return channels_;
}

}  // namespace trackpick::record
