#pragma once
/// @file A Modbus TCP server (libmodbus) on 127.0.0.1 holding one register map: holding
/// registers the client writes (function 6/16) and input registers it reads (function 4), each
/// from address 0. One client at a time (a new connection replaces the old one, as a device's
/// single Modbus slot does). The owner reads the holding registers and sets the input
/// registers between the requests; every request is answered under the map's lock.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <thread>

struct _modbus;
struct _modbus_mapping_t;

namespace trackpick::plant {

class ModbusRegisterServer {
 public:
  /// Listen on 127.0.0.1:`port` and start the server thread; `holding` are the holding
  /// registers' values at power-on. @throws Error when the port cannot be bound.
  ModbusRegisterServer(std::string name, int port, std::span<const std::uint16_t> holding,
                       int input_count);
  ~ModbusRegisterServer();
  ModbusRegisterServer(const ModbusRegisterServer&) = delete;
  ModbusRegisterServer& operator=(const ModbusRegisterServer&) = delete;

  /// Copy the holding registers (as many as `out` holds).
  void holding(std::span<std::uint16_t> out) const;
  /// Set the input registers (as many as `in` holds).
  void set_input(std::span<const std::uint16_t> in);
  /// Requests answered so far that wrote registers.
  std::uint64_t writes() const noexcept { return writes_.load(std::memory_order_acquire); }
  int port() const noexcept { return port_; }

 private:
  void run();
  std::string name_;
  int port_;
  int holding_count_, input_count_;
  _modbus* ctx_ = nullptr;
  _modbus_mapping_t* map_ = nullptr;
  int listen_fd_ = -1;
  mutable std::mutex mutex_;  // guards map_
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> writes_{0};
  std::thread thread_;
};

}  // namespace trackpick::plant
