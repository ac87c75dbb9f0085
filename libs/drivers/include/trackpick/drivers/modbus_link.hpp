#pragma once
/// @file Modbus TCP client link for cyclic devices (gripper, conveyor PLC): one poll thread owns
/// the socket (libmodbus), the real-time side exchanges register images with it through
/// lock-free mailboxes and reads a latched fault code. Nothing on the real-time side waits on the
/// network; every network call is bounded by the response time-out.
#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "trackpick/common/mailbox.hpp"

struct _modbus;  // libmodbus context (modbus_t)

namespace trackpick::drivers {

/// Why a link stopped. Latched by the poll thread, read by the real-time side.
enum class LinkFault : std::uint8_t {
  kNone,
  kConnectFailed,   ///< no TCP connection could be made (refused, unreachable, time-out)
  kTimeout,         ///< the device did not answer within the response time-out
  kDisconnected,    ///< the connection was closed or reset by the peer
  kMalformedReply,  ///< a reply that does not match the request (length, function, id)
  kExceptionReply,  ///< the device answered with a Modbus exception (illegal address, ...)
};

/// Fixed text naming a fault (a literal: safe to hand to Device::set_fault on the cyclic path).
const char* describe(LinkFault fault) noexcept;

/// The fault of a failed libmodbus exchange from its errno (time-out, malformed reply, Modbus
/// exception, else disconnected); never kNone. Pure: the poll thread's classification, also run
/// by the modbus_reply fuzz harness on replies made of arbitrary bytes.
LinkFault classify_modbus_error(int err) noexcept;

/// Which table the poll thread reads.
enum class ReadTable : std::uint8_t { kInputRegisters, kHoldingRegisters };

struct ModbusLinkConfig {
  std::string host = "127.0.0.1";  ///< IPv4 address of the device
  int port = 502;                  ///< TCP port
  int unit_id = 1;                 ///< Modbus unit (slave) id
  double response_timeout_s = 0.05;
  double period_s = 0.01;  ///< poll period of the thread [s]
  ReadTable read_table = ReadTable::kInputRegisters;
  int read_address = 0;
  int read_count = 8;
  int write_address = 0;
  int write_count = 8;
};

/// Registers exchanged in one poll, with the time the reply arrived (monotonic_ns()).
struct RegisterImage {
  static constexpr int kMaxRegisters = 16;
  std::array<std::uint16_t, kMaxRegisters> regs{};
  std::int64_t stamp_ns = 0;
  std::uint64_t sequence = 0;  ///< poll counter of the thread (0 = never read)
};

class ModbusLink {
 public:
  /// @throws Error on a bad host, port, unit id, time-out, period or register range.
  explicit ModbusLink(ModbusLinkConfig config);
  ~ModbusLink();
  ModbusLink(const ModbusLink&) = delete;
  ModbusLink& operator=(const ModbusLink&) = delete;

  const ModbusLinkConfig& config() const noexcept { return config_; }

  // --- setup side (blocking, each call bounded by the response time-out; not real-time) ---
  /// (Re)connect; clears the latched fault on success.
  LinkFault connect();
  void close();
  /// One read of the configured table into `out`.
  LinkFault read_now(RegisterImage& out);
  /// One write of `image` to the configured registers.
  LinkFault write_now(const RegisterImage& image);
  /// Start / stop the poll thread (stop joins; bounded by one exchange).
  void start();
  void stop();
  bool running() const noexcept { return thread_.joinable(); }
  /// libmodbus' text for the last error (not real-time safe).
  std::string last_error() const;

  // --- real-time side (lock-free, no allocation) ---
  /// Queue the registers to write; the thread writes them when they differ from the last write.
  void post(const RegisterImage& request) noexcept { requests_.write(request); }
  /// Newest reply not yet taken; false when none arrived since the last call.
  bool take_reply(RegisterImage& out) noexcept { return replies_.read(out); }
  LinkFault fault() const noexcept { return fault_.load(std::memory_order_acquire); }

 private:
  void run();
  LinkFault classify(int err) noexcept;

  ModbusLinkConfig config_;
  _modbus* ctx_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<LinkFault> fault_{LinkFault::kNone};
  std::atomic<int> last_errno_{0};
  Mailbox<RegisterImage> requests_;
  Mailbox<RegisterImage> replies_;
  std::uint64_t polls_ = 0;
};

}  // namespace trackpick::drivers
