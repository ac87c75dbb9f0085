#pragma once
/// @file A recording sink that serves the session's channels live (record/live_server.hpp).
#include <memory>

#include "trackpick/record/live_server.hpp"
#include "trackpick/record/recorder.hpp"

namespace trackpick::record {

class LiveSink final : public Sink {
 public:
  explicit LiveSink(std::shared_ptr<LiveServer> server) : server_(std::move(server)) {}
  void on_channel(ChannelId id, const ChannelSpec& spec) override {
    server_->advertise(id, spec.topic, spec.message_encoding, spec.schema_name, spec.schema,
                       spec.schema_encoding);
  }
  void on_message(ChannelId id, std::uint64_t t_ns, std::span<const std::uint8_t> data) override {
    server_->publish(id, t_ns, data.data(), data.size());
  }
  void close() override { server_->stop(); }
  LiveServer& server() { return *server_; }

 private:
  std::shared_ptr<LiveServer> server_;
};

}  // namespace trackpick::record
