#include "trackpick/drivers/modbus_conveyor.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/drivers/register_bytes.hpp"

namespace trackpick::drivers {

using hal::Result;

ModbusConveyor::ModbusConveyor(std::string name, ModbusConveyorConfig config)
    : hal::Conveyor(std::move(name)), config_(config), link_(std::move(config.link)) {
  if (!(config_.counts_per_metre > 0.0 && std::isfinite(config_.counts_per_metre)))
    throw Error("modbus conveyor: counts_per_metre must be positive");
  if (!(config_.max_speed_mps > 0.0 && config_.max_speed_mps <= 65.0))
    throw Error("modbus conveyor: max_speed_mps must be in (0, 65] (set-point in mm/s)");
  if (!(config_.stale_after_s > 0.0 && std::isfinite(config_.stale_after_s)))
    throw Error("modbus conveyor: stale_after_s must be positive");
}

ModbusConveyor::~ModbusConveyor() { link_.stop(); }

RegisterImage ModbusConveyor::image_of(const conveyor::Request& request) noexcept {
  RegisterImage image;
  std::array<std::uint8_t, conveyor::kRequestBytes> bytes{};
  conveyor::encode_request(request, bytes);
  bytes_to_registers(bytes, std::span(image.regs.data(), conveyor::kRequestRegisters));
  return image;
}

Result ModbusConveyor::take_reply(const RegisterImage& image, bool first) noexcept {
  std::array<std::uint8_t, conveyor::kReplyBytes> bytes{};
  registers_to_bytes(std::span(image.regs.data(), conveyor::kReplyRegisters), bytes);
  conveyor::Reply r;
  const conveyor::ParseResult p = conveyor::parse_reply(bytes, r);
  if (p != conveyor::ParseResult::kOk) return set_fault(conveyor::describe(p));
  if (!first) {
    counts_ += conveyor::counter_delta(reply_.encoder_counts, r.encoder_counts);
    // edges since the last poll, oldest first; the newest one left the beam as it is now
    const int n =
        std::min<int>(static_cast<std::uint16_t>(r.edge_count - reply_.edge_count), kEdgeCapacity);
    for (int k = 0; k < n; ++k) {
      const bool newest_parity = ((n - 1 - k) % 2) == 0;
      push_edge({image.stamp_ns, newest_parity ? r.beam_blocked : !r.beam_blocked});
    }
  }
  reply_ = r;
  last_reply_ns_ = image.stamp_ns;
  status_.stamp_ns = image.stamp_ns;
  status_.running = r.running;
  status_.speed_setpoint_mps = run_request_ ? speed_request_mps_ : 0.0;
  status_.encoder_counts = counts_;
  status_.counts_per_metre = config_.counts_per_metre;
  status_.beam_blocked = r.beam_blocked;
  if (r.drive_fault) return set_fault("conveyor: the drive reports a fault");
  return Result::kOk;
}

Result ModbusConveyor::probe() {
  if (link_.connect() != LinkFault::kNone) return set_fault(describe(LinkFault::kConnectFailed));
  RegisterImage image;
  const LinkFault f = link_.read_now(image);
  if (f != LinkFault::kNone) return set_fault(describe(f));
  return take_reply(image, true);
}

Result ModbusConveyor::send_now(const conveyor::Request& request) {
  const LinkFault f = link_.write_now(image_of(request));
  return f == LinkFault::kNone ? Result::kOk : set_fault(describe(f));
}

Result ModbusConveyor::on_configure() { return probe(); }

Result ModbusConveyor::on_activate() {
  run_request_ = false;
  if (send_now({}) != Result::kOk) return Result::kFault;
  RegisterImage image;
  const LinkFault f = link_.read_now(image);
  if (f != LinkFault::kNone) return set_fault(describe(f));
  counts_ = 0;
  if (take_reply(image, true) != Result::kOk) return Result::kFault;
  link_.post(image_of({}));
  link_.start();
  return Result::kOk;
}

Result ModbusConveyor::on_deactivate() {
  link_.stop();
  run_request_ = false;
  return send_now({});
}

Result ModbusConveyor::on_reset_fault() {
  link_.stop();
  if (link_.connect() != LinkFault::kNone) return set_fault(describe(LinkFault::kConnectFailed));
  conveyor::Request reset;
  reset.fault_reset = true;
  if (send_now(reset) != Result::kOk) return Result::kFault;
  if (send_now({}) != Result::kOk) return Result::kFault;
  RegisterImage image;
  const LinkFault f = link_.read_now(image);
  if (f != LinkFault::kNone) return set_fault(describe(f));
  return take_reply(image, true);
}

Result ModbusConveyor::read(hal::TimeNs /*time_ns*/, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  const LinkFault f = link_.fault();
  if (f != LinkFault::kNone) return set_fault(describe(f));
  RegisterImage image;
  if (link_.take_reply(image)) return take_reply(image, false);
  if (monotonic_ns() - last_reply_ns_ > static_cast<std::int64_t>(config_.stale_after_s * 1e9))
    return set_fault("conveyor: no reply within the stale time-out");
  return Result::kOk;
}

Result ModbusConveyor::write(hal::TimeNs time_ns, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  conveyor::Request request;
  request.run = run_request_;
  request.speed_mmps = conveyor::speed_register(drive_speed_mps(time_ns));
  link_.post(image_of(request));
  return Result::kOk;
}

}  // namespace trackpick::drivers
