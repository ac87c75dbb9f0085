#include "trackpick/drivers/modbus_link.hpp"

#include <modbus/modbus.h>

#include <arpa/inet.h>

#include <cerrno>
#include <chrono>
#include <cmath>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::drivers {

const char* describe(LinkFault fault) noexcept {
  switch (fault) {
    case LinkFault::kNone:
      return "no fault";
    case LinkFault::kConnectFailed:
      return "link: cannot connect to the device";
    case LinkFault::kTimeout:
      return "link: time-out, the device did not answer";
    case LinkFault::kDisconnected:
      return "link: disconnected by the device";
    case LinkFault::kMalformedReply:
      return "link: malformed reply (does not match the request)";
    case LinkFault::kExceptionReply:
      return "link: the device answered with a Modbus exception";
  }
  return "link: unknown fault";
}

namespace {

void split_seconds(double s, std::uint32_t& sec, std::uint32_t& usec) {
  const auto us = static_cast<std::uint64_t>(std::llround(s * 1e6));
  sec = static_cast<std::uint32_t>(us / 1'000'000);
  usec = static_cast<std::uint32_t>(us % 1'000'000);
}

}  // namespace

ModbusLink::ModbusLink(ModbusLinkConfig config) : config_(std::move(config)) {
  in_addr addr{};
  if (inet_pton(AF_INET, config_.host.c_str(), &addr) != 1)
    throw Error("modbus: host '" + config_.host + "' is not an IPv4 address");
  if (config_.port < 1 || config_.port > 65535)
    throw Error("modbus: port " + std::to_string(config_.port) + " out of 1..65535");
  if (config_.unit_id < 0 || config_.unit_id > 247)
    throw Error("modbus: unit id " + std::to_string(config_.unit_id) + " out of 0..247");
  if (!(config_.response_timeout_s > 0.0 && config_.response_timeout_s <= 10.0))
    throw Error("modbus: response_timeout_s must be in (0, 10]");
  if (!(config_.period_s > 0.0 && config_.period_s <= 1.0))
    throw Error("modbus: period_s must be in (0, 1]");
  const auto bad_range = [](int a, int n) {
    return a < 0 || a > 65535 || n < 0 || n > RegisterImage::kMaxRegisters;
  };
  if (bad_range(config_.read_address, config_.read_count) || config_.read_count == 0 ||
      bad_range(config_.write_address, config_.write_count))
    throw Error("modbus: register range out of bounds (at most 16 registers each way)");
  ctx_ = modbus_new_tcp(config_.host.c_str(), config_.port);
  if (ctx_ == nullptr) throw Error("modbus: cannot create a context: " + last_error());
  std::uint32_t sec = 0, usec = 0;
  split_seconds(config_.response_timeout_s, sec, usec);
  if (modbus_set_response_timeout(ctx_, sec, usec) != 0 ||
      modbus_set_byte_timeout(ctx_, sec, usec) != 0 || modbus_set_slave(ctx_, config_.unit_id) != 0)
    throw Error("modbus: bad link settings: " + last_error());
}

ModbusLink::~ModbusLink() {
  stop();
  if (ctx_ != nullptr) {
    modbus_close(ctx_);
    modbus_free(ctx_);
  }
}

std::string ModbusLink::last_error() const {
  const int e = last_errno_.load(std::memory_order_relaxed);
  return e == 0 ? std::string("no error") : std::string(modbus_strerror(e));
}

LinkFault ModbusLink::classify(int err) noexcept {
  last_errno_.store(err, std::memory_order_relaxed);
  return classify_modbus_error(err);
}

LinkFault classify_modbus_error(int err) noexcept {
  switch (err) {
    case ETIMEDOUT:
    case EAGAIN:
      return LinkFault::kTimeout;
    case EMBBADCRC:
    case EMBBADDATA:
    case EMBBADEXC:
    case EMBUNKEXC:
    case EMBMDATA:
    case EMBBADSLAVE:
      return LinkFault::kMalformedReply;
    default:
      break;
  }
  if (err > MODBUS_ENOBASE && err <= EMBXGTAR) return LinkFault::kExceptionReply;
  return LinkFault::kDisconnected;  // ECONNRESET, EPIPE, ENOTCONN, EBADF, ...
}

LinkFault ModbusLink::connect() {
  stop();
  modbus_close(ctx_);
  if (modbus_connect(ctx_) != 0) {
    (void)classify(errno);
    fault_.store(LinkFault::kConnectFailed, std::memory_order_release);
    return LinkFault::kConnectFailed;
  }
  // a reconnect starts from a clean slate: drop stale replies, forget the last write
  RegisterImage discard;
  while (replies_.read(discard)) {
  }
  fault_.store(LinkFault::kNone, std::memory_order_release);
  return LinkFault::kNone;
}

void ModbusLink::close() {
  stop();
  modbus_close(ctx_);
}

LinkFault ModbusLink::read_now(RegisterImage& out) {
  const int n =
      config_.read_table == ReadTable::kInputRegisters
          ? modbus_read_input_registers(ctx_, config_.read_address, config_.read_count,
                                        out.regs.data())
          : modbus_read_registers(ctx_, config_.read_address, config_.read_count, out.regs.data());
  if (n != config_.read_count) return classify(n < 0 ? errno : EMBBADDATA);
  out.stamp_ns = monotonic_ns();
  out.sequence = ++polls_;
  return LinkFault::kNone;
}

LinkFault ModbusLink::write_now(const RegisterImage& image) {
  if (config_.write_count == 0) return LinkFault::kNone;
  const int n =
      modbus_write_registers(ctx_, config_.write_address, config_.write_count, image.regs.data());
  if (n != config_.write_count) return classify(n < 0 ? errno : EMBBADDATA);
  return LinkFault::kNone;
}

void ModbusLink::start() {
  if (thread_.joinable()) return;
  stop_.store(false, std::memory_order_relaxed);
  thread_ = std::thread([this] { run(); });
}

void ModbusLink::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_relaxed);
  thread_.join();
}

void ModbusLink::run() {
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.period_s));
  RegisterImage request, written, reply;
  bool have_request = false, have_written = false;
  auto next = Clock::now();
  while (!stop_.load(std::memory_order_relaxed)) {
    if (requests_.read(request)) have_request = true;
    LinkFault f = LinkFault::kNone;
    if (have_request && (!have_written || request.regs != written.regs)) {
      f = write_now(request);
      if (f == LinkFault::kNone) {
        written = request;
        have_written = true;
      }
    }
    if (f == LinkFault::kNone) f = read_now(reply);
    if (f != LinkFault::kNone) {
      fault_.store(f, std::memory_order_release);  // latched until connect()
      return;
    }
    replies_.write(reply);
    next += period;
    const auto now = Clock::now();
    if (next < now) next = now;  // overran: no burst of catch-up polls
    std::this_thread::sleep_until(next);
  }
}

}  // namespace trackpick::drivers
