// C++17 translation unit: websocketpp 0.8 does not compile as C++20.
#include "trackpick/record/live_server.hpp"

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "trackpick/common/error.hpp"

namespace trackpick::record {
namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using nlohmann::json;
constexpr const char* kSubprotocol = "foxglove.websocket.v1";

struct Client {
  std::map<std::uint32_t, std::uint16_t> subscriptions;  // subscription id -> channel id
};

}  // namespace

struct LiveServer::Impl {
  LiveServerOptions options;
  Server server;
  std::thread thread;
  mutable std::mutex mutex;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::map<std::uint16_t, json> channels;
  std::uint64_t sent = 0, dropped = 0;
  std::uint16_t port = 0;
  bool stopped = false;

  void send_text(const Hdl& h, const std::string& text) {
    websocketpp::lib::error_code ec;
    server.send(h, text, websocketpp::frame::opcode::text, ec);  // a closed client: ignored
  }
  void status(const Hdl& h, int level, const std::string& message) {
    send_text(h, json{{"op", "status"}, {"level", level}, {"message", message}}.dump());
  }

  void on_open(const Hdl& h) {
    json advertise = {{"op", "advertise"}, {"channels", json::array()}};
    {
      std::lock_guard lock(mutex);
      clients[h] = Client{};
      for (const auto& [id, c] : channels) advertise["channels"].push_back(c);
    }
    send_text(h, json{{"op", "serverInfo"},
                      {"name", options.name},
                      {"capabilities", json::array()},
                      {"supportedEncodings", json::array()},
                      {"metadata", json::object()},
                      {"sessionId", std::to_string(reinterpret_cast<std::uintptr_t>(this))}}
                     .dump());
    if (!advertise["channels"].empty()) send_text(h, advertise.dump());
  }

  void on_close(const Hdl& h) {
    std::lock_guard lock(mutex);
    clients.erase(h);
  }

  void on_message(const Hdl& h, Server::message_ptr msg) {
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      status(h, 1, "client binary messages are not supported by this server");
      return;
    }
    json j = json::parse(msg->get_payload(), nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      status(h, 2, "malformed message: not a JSON object with an \"op\"");
      return;
    }
    const std::string op = j["op"];
    std::string problem;
    {
      std::lock_guard lock(mutex);
      auto it = clients.find(h);
      if (it == clients.end()) return;
      if (op == "subscribe" && j.contains("subscriptions") && j["subscriptions"].is_array()) {
        for (const json& s : j["subscriptions"]) {
          if (!s.is_object() || !s.contains("id") || !s.contains("channelId") ||
              !s["id"].is_number_unsigned() || !s["channelId"].is_number_unsigned()) {
            problem = "malformed subscription";
            continue;
          }
          const auto channel = s["channelId"].get<std::uint32_t>();
          if (!channels.count(static_cast<std::uint16_t>(channel)) || channel > 0xFFFF) {
            problem = "subscription to unknown channel " + std::to_string(channel);
            continue;
          }
          it->second.subscriptions[s["id"].get<std::uint32_t>()] =
              static_cast<std::uint16_t>(channel);
        }
      } else if (op == "unsubscribe" && j.contains("subscriptionIds") &&
                 j["subscriptionIds"].is_array()) {
        for (const json& s : j["subscriptionIds"])
          if (s.is_number_unsigned()) it->second.subscriptions.erase(s.get<std::uint32_t>());
      } else {
        problem = "unsupported operation \"" + op + "\"";
      }
    }
    if (!problem.empty()) status(h, 1, problem);
  }
};

LiveServer::LiveServer(LiveServerOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = std::move(options);
  m.server.clear_access_channels(websocketpp::log::alevel::all);
  m.server.clear_error_channels(websocketpp::log::elevel::all);
  websocketpp::lib::error_code ec;
  m.server.init_asio(ec);
  if (ec) throw Error("live view: " + ec.message());
  m.server.set_reuse_addr(true);
  m.server.set_validate_handler([&m](Hdl h) {
    Server::connection_ptr con = m.server.get_con_from_hdl(h);
    const auto& wanted = con->get_requested_subprotocols();
    if (std::find(wanted.begin(), wanted.end(), kSubprotocol) == wanted.end()) {
      con->set_status(websocketpp::http::status_code::bad_request);
      return false;
    }
    con->select_subprotocol(kSubprotocol);
    return true;
  });
  m.server.set_open_handler([&m](Hdl h) { m.on_open(h); });
  m.server.set_close_handler([&m](Hdl h) { m.on_close(h); });
  m.server.set_fail_handler([&m](Hdl h) { m.on_close(h); });
  m.server.set_message_handler([&m](Hdl h, Server::message_ptr msg) { m.on_message(h, msg); });
  const std::string where = m.options.host + ":" + std::to_string(m.options.port);
  const auto address = websocketpp::lib::asio::ip::make_address(m.options.host, ec);
  if (ec) throw Error("live view: bad listen address " + m.options.host);
  m.server.listen(websocketpp::lib::asio::ip::tcp::endpoint(address, m.options.port), ec);
  if (ec) throw Error("live view: cannot listen on " + where + ": " + ec.message());
  m.port = m.server.get_local_endpoint(ec).port();
  if (ec) throw Error("live view: " + ec.message());
  m.server.start_accept(ec);
  if (ec) throw Error("live view: cannot accept on " + where + ": " + ec.message());
  m.thread = std::thread([&m] { m.server.run(); });
}

LiveServer::~LiveServer() { stop(); }

std::uint16_t LiveServer::port() const { return impl_->port; }

void LiveServer::advertise(std::uint16_t id, const std::string& topic, const std::string& encoding,
                           const std::string& schema_name, const std::string& schema,
                           const std::string& schema_encoding) {
  json c = {{"id", id},
            {"topic", topic},
            {"encoding", encoding},
            {"schemaName", schema_name},
            {"schema", schema},
            {"schemaEncoding", schema_encoding}};
  std::vector<Hdl> to;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopped) return;
    impl_->channels[id] = c;
    for (const auto& [h, client] : impl_->clients) to.push_back(h);
  }
  const std::string text = json{{"op", "advertise"}, {"channels", json::array({c})}}.dump();
  for (const Hdl& h : to) impl_->send_text(h, text);
}

void LiveServer::publish(std::uint16_t id, std::uint64_t t_ns, const std::uint8_t* data,
                         std::size_t size) {
  std::vector<std::pair<Hdl, std::uint32_t>> to;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopped) return;
    for (const auto& [h, client] : impl_->clients)
      for (const auto& [sub, channel] : client.subscriptions)
        if (channel == id) to.emplace_back(h, sub);
  }
  if (to.empty()) return;
  std::string frame(1 + 4 + 8 + size, '\0');
  frame[0] = 0x01;  // Message Data
  for (int i = 0; i < 8; ++i) frame[5 + i] = static_cast<char>((t_ns >> (8 * i)) & 0xFF);
  if (size > 0) std::memcpy(frame.data() + 13, data, size);
  std::uint64_t sent = 0, dropped = 0;
  for (const auto& [h, sub] : to) {
    websocketpp::lib::error_code ec;
    Server::connection_ptr con = impl_->server.get_con_from_hdl(h, ec);
    if (ec || !con) continue;
    if (con->get_buffered_amount() > impl_->options.client_buffer_bytes) {
      ++dropped;
      continue;
    }
    for (int i = 0; i < 4; ++i) frame[1 + i] = static_cast<char>((sub >> (8 * i)) & 0xFF);
    con->send(frame, websocketpp::frame::opcode::binary);
    ++sent;
  }
  std::lock_guard lock(impl_->mutex);
  impl_->sent += sent;
  impl_->dropped += dropped;
}

void LiveServer::stop() {
  if (!impl_) return;
  std::vector<Hdl> to;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopped) return;
    impl_->stopped = true;
    for (const auto& [h, client] : impl_->clients) to.push_back(h);
  }
  websocketpp::lib::error_code ec;
  impl_->server.stop_listening(ec);
  for (const Hdl& h : to) impl_->server.close(h, websocketpp::close::status::going_away, "", ec);
  // the closing handshakes, a second at most (a client that does not answer is cut off)
  for (int i = 0; i < 100; ++i) {
    {
      std::lock_guard lock(impl_->mutex);
      if (impl_->clients.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

LiveServerStats LiveServer::stats() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->clients.size(), impl_->sent, impl_->dropped};
}

}  // namespace trackpick::record
