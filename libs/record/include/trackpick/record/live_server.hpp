#pragma once
/// @file Live view: a Foxglove WebSocket protocol server (subprotocol `foxglove.websocket.v1`,
/// https://github.com/foxglove/ws-protocol) on its own network thread. Foxglove, Lichtblick
/// or any client of the protocol connects, is told the server's info and the advertised
/// channels, subscribes and receives each message as a binary Message Data frame.
///
/// publish() never blocks on the network: it hands the frame to each subscribed client's send
/// queue unless that client already has `client_buffer_bytes` waiting, in which case the
/// message is dropped for that client and counted (a slow client loses messages, the producer
/// never waits). This header is C++17 (the server is built on websocketpp).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace trackpick::record {

struct LiveServerOptions {
  std::string host = "127.0.0.1";  ///< listen address (loopback: the view is local)
  std::uint16_t port = 8765;       ///< 0: a free port, see LiveServer::port()
  std::string name = "trackpick";
  std::size_t client_buffer_bytes = 8u << 20;  ///< per-client send queue bound
};

struct LiveServerStats {
  std::size_t clients = 0;
  std::uint64_t sent = 0;     ///< Message Data frames queued to clients
  std::uint64_t dropped = 0;  ///< frames dropped because a client's queue was full
};

class LiveServer {
 public:
  /// Bind and start serving. @throws trackpick::Error naming the address on failure.
  explicit LiveServer(LiveServerOptions options = {});
  ~LiveServer();
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;

  /// The port listened on (the free one chosen for port 0).
  std::uint16_t port() const;
  /// Advertise a channel to connected and future clients.
  void advertise(std::uint16_t id, const std::string& topic, const std::string& encoding,
                 const std::string& schema_name, const std::string& schema,
                 const std::string& schema_encoding);
  /// Send one message to the clients subscribed to channel `id`.
  void publish(std::uint16_t id, std::uint64_t t_ns, const std::uint8_t* data, std::size_t size);
  /// Close the connections and stop the network thread (idempotent).
  void stop();
  LiveServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::record
