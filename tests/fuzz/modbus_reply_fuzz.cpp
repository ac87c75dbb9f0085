// Modbus TCP replies as the device drivers (libs/drivers) receive them. The first input byte
// picks what the rest is:
//  0 a whole reply ADU (MBAP header + PDU) to a read of input registers, 1 of holding registers,
//    2 to a write of multiple registers: exchanged exactly as ModbusLink's poll thread does
//    (libmodbus' modbus_read_input_registers / modbus_read_registers / modbus_write_registers on
//    a socket whose peer holds these bytes, then closes), the outcome classified by
//    classify_modbus_error. libmodbus frames and checks the reply (transaction id, function,
//    byte count, exception); a reply either yields exactly the registers asked for or a named
//    fault. The second byte sets the register count (1..16) and, in its top bit, whether the
//    harness writes the expected transaction id into the reply (so the search gets past it).
//  3 the conveyor PLC's input registers, 4 its holding registers (conveyor_registers.hpp),
//  5 the Robotiq 3F status, 6 its request (robotiq_3f_registers.hpp): the drivers' own parsers
//    of the register bytes; a reply that parses encodes back to the same bytes (conveyor).
#include <modbus/modbus.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <span>
#include <vector>

#include "fuzz_support.hpp"
#include "trackpick/drivers/conveyor_registers.hpp"
#include "trackpick/drivers/modbus_link.hpp"
#include "trackpick/drivers/robotiq_3f_registers.hpp"

namespace td = trackpick::drivers;

namespace {

void exchange(int kind, int count, bool fix_tid, std::span<const std::uint8_t> reply_in) {
  std::vector<std::uint8_t> reply(reply_in.begin(), reply_in.end());
  // libmodbus numbers the requests of a context from 1: the first reply must carry id 1
  if (fix_tid && reply.size() >= 2) {
    reply[0] = 0;
    reply[1] = 1;
  }
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    trackpick::fuzz::finding("socketpair failed");
  // the reply waits in the socket, then the peer closes: libmodbus never waits on the clock
  if (!reply.empty() &&
      ::send(sv[1], reply.data(), reply.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(reply.size()))
    trackpick::fuzz::finding("socketpair send short");
  ::shutdown(sv[1], SHUT_WR);
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", 1502);
  if (ctx == nullptr) trackpick::fuzz::finding("modbus_new_tcp failed");
  modbus_set_response_timeout(ctx, 0, 100000);
  modbus_set_byte_timeout(ctx, 0, 100000);
  modbus_set_slave(ctx, 1);
  modbus_set_socket(ctx, sv[0]);
  std::array<std::uint16_t, td::RegisterImage::kMaxRegisters + 8> regs{};
  constexpr std::uint16_t kCanary = 0xA55A;
  regs.fill(kCanary);
  errno = 0;
  int n = 0;
  if (kind == 0)
    n = modbus_read_input_registers(ctx, 0, count, regs.data());
  else if (kind == 1)
    n = modbus_read_registers(ctx, 0, count, regs.data());
  else
    n = modbus_write_registers(ctx, 0, count, regs.data());
  const int err = errno;
  modbus_close(ctx);  // closes sv[0]
  modbus_free(ctx);
  ::close(sv[1]);
  // the poll thread's rule: anything but exactly `count` registers is a fault
  if (n != count) {
    const td::LinkFault f = td::classify_modbus_error(n < 0 ? err : EMBBADDATA);
    if (f == td::LinkFault::kNone)
      trackpick::fuzz::finding("a failed exchange classified as kNone");
    if (td::describe(f) == nullptr) trackpick::fuzz::finding("describe returned null");
  }
  for (std::size_t i = static_cast<std::size_t>(count); i < regs.size(); ++i)
    if (regs[i] != kCanary)
      trackpick::fuzz::finding("libmodbus wrote past the registers asked for");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const int kind = data[0] % 7;
  if (kind <= 2) {
    const int count = 1 + (data[1] & 0x0F);
    exchange(kind, count, (data[1] & 0x80) != 0, std::span(data + 2, size - 2));
    return 0;
  }
  const std::span<const std::uint8_t> d(data + 1, size - 1);
  switch (kind) {
    case 3: {
      td::conveyor::Reply r;
      if (td::conveyor::parse_reply(d, r) != td::conveyor::ParseResult::kOk) return 0;
      std::array<std::uint8_t, td::conveyor::kReplyBytes> back{};
      td::conveyor::encode_reply(r, back);
      if (d.size() != back.size() || std::memcmp(back.data(), d.data(), back.size()) != 0)
        trackpick::fuzz::finding("a parsed conveyor reply does not encode back to its bytes");
      break;
    }
    case 4: {
      td::conveyor::Request r;
      if (td::conveyor::parse_request(d, r) != td::conveyor::ParseResult::kOk) return 0;
      std::array<std::uint8_t, td::conveyor::kRequestBytes> back{};
      td::conveyor::encode_request(r, back);
      if (d.size() != back.size() || std::memcmp(back.data(), d.data(), back.size()) != 0)
        trackpick::fuzz::finding("a parsed conveyor request does not encode back to its bytes");
      break;
    }
    case 5: {
      td::robotiq::Status s;
      if (td::robotiq::parse_status(d, s) != td::robotiq::ParseResult::kOk) return 0;
      if (td::robotiq::describe_fault(s.fault_code) == nullptr)
        trackpick::fuzz::finding("describe_fault returned null");
      (void)td::robotiq::fault_is_blocking(s.fault_code);
      (void)td::robotiq::to_hal(s);
      break;
    }
    default: {
      trackpick::hal::GripperCommand c;
      (void)td::robotiq::parse_request(d, c);
      break;
    }
  }
  return 0;
}
