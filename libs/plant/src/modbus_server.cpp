#include "trackpick/plant/modbus_server.hpp"

#include <modbus/modbus.h>
#include <sys/select.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

#include "trackpick/common/error.hpp"

namespace trackpick::plant {

ModbusRegisterServer::ModbusRegisterServer(std::string name, int port,
                                           std::span<const std::uint16_t> holding, int input_count)
    : name_(std::move(name)),
      port_(port),
      holding_count_(static_cast<int>(holding.size())),
      input_count_(input_count) {
  ctx_ = modbus_new_tcp("127.0.0.1", port);
  if (ctx_ == nullptr) throw Error(name_ + " server: cannot create the Modbus context");
  map_ = modbus_mapping_new(0, 0, holding_count_, input_count_);
  if (map_ == nullptr) {
    modbus_free(ctx_);
    throw Error(name_ + " server: cannot allocate the register map");
  }
  std::copy(holding.begin(), holding.end(), map_->tab_registers);
  listen_fd_ = modbus_tcp_listen(ctx_, 1);
  if (listen_fd_ < 0) {
    const std::string why = modbus_strerror(errno);
    modbus_mapping_free(map_);
    modbus_free(ctx_);
    throw Error(name_ + " server: cannot listen on 127.0.0.1:" + std::to_string(port) + ": " + why);
  }
  thread_ = std::thread([this] { run(); });
}

ModbusRegisterServer::~ModbusRegisterServer() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  if (listen_fd_ >= 0) ::close(listen_fd_);
  modbus_close(ctx_);
  modbus_mapping_free(map_);
  modbus_free(ctx_);
}

void ModbusRegisterServer::holding(std::span<std::uint16_t> out) const {
  std::lock_guard lock(mutex_);
  const auto n = std::min<std::size_t>(out.size(), static_cast<std::size_t>(holding_count_));
  std::copy_n(map_->tab_registers, n, out.begin());
}

void ModbusRegisterServer::set_input(std::span<const std::uint16_t> in) {
  std::lock_guard lock(mutex_);
  const auto n = std::min<std::size_t>(in.size(), static_cast<std::size_t>(input_count_));
  std::copy_n(in.begin(), n, map_->tab_input_registers);
}

void ModbusRegisterServer::run() {
  int client = -1;
  std::array<std::uint8_t, MODBUS_TCP_MAX_ADU_LENGTH> query{};
  while (!stop_.load(std::memory_order_relaxed)) {
    fd_set fds;
    FD_ZERO(&fds);
    FD_SET(listen_fd_, &fds);
    if (client >= 0) FD_SET(client, &fds);
    timeval tv{0, 50'000};  // look at the stop flag every 50 ms
    const int n = ::select(std::max(listen_fd_, client) + 1, &fds, nullptr, nullptr, &tv);
    if (n <= 0) continue;
    if (FD_ISSET(listen_fd_, &fds)) {
      int s = listen_fd_;
      const int fresh = modbus_tcp_accept(ctx_, &s);
      if (fresh >= 0) {
        if (client >= 0 && client != fresh) ::close(client);
        client = fresh;
        spdlog::info("plant: {} client connected", name_);
      }
      continue;
    }
    if (client < 0 || !FD_ISSET(client, &fds)) continue;
    modbus_set_socket(ctx_, client);
    const int len = modbus_receive(ctx_, query.data());
    if (len > 0) {
      std::lock_guard lock(mutex_);
      (void)modbus_reply(ctx_, query.data(), len, map_);
      const std::uint8_t function = query[static_cast<std::size_t>(modbus_get_header_length(ctx_))];
      if (function == 0x06 || function == 0x10 || function == 0x17)
        writes_.fetch_add(1, std::memory_order_release);
    } else if (len < 0) {  // the client closed or sent garbage: wait for the next one
      ::close(client);
      client = -1;
      spdlog::info("plant: {} client disconnected", name_);
    }
  }
  if (client >= 0) ::close(client);
  modbus_set_socket(ctx_, -1);  // closed above: modbus_close() must not close it again
}

}  // namespace trackpick::plant
