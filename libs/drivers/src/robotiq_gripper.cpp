#include "trackpick/drivers/robotiq_gripper.hpp"

#include <cmath>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::drivers {

using hal::Result;

RobotiqGripper::RobotiqGripper(std::string name, RobotiqGripperConfig config)
    : hal::Gripper(std::move(name)), config_(config), link_(std::move(config.link)) {
  if (!(config_.stale_after_s > 0.0 && std::isfinite(config_.stale_after_s)))
    throw Error("robotiq gripper: stale_after_s must be positive");
}

RobotiqGripper::~RobotiqGripper() { link_.stop(); }

Result RobotiqGripper::take_status(const RegisterImage& image) noexcept {
  std::array<std::uint8_t, robotiq::kStatusBytes> bytes{};
  registers_to_bytes(std::span(image.regs.data(), robotiq::kRegisters), bytes);
  robotiq::Status s;
  const robotiq::ParseResult p = robotiq::parse_status(bytes, s);
  if (p != robotiq::ParseResult::kOk) return set_fault(robotiq::describe(p));
  device_status_ = s;
  status_ = robotiq::to_hal(s);
  status_.stamp_ns = image.stamp_ns;
  last_reply_ns_ = image.stamp_ns;
  if (robotiq::fault_is_blocking(s.fault_code))
    return set_fault(robotiq::describe_fault(s.fault_code));
  return Result::kOk;
}

Result RobotiqGripper::probe() {
  if (link_.connect() != LinkFault::kNone) return set_fault(describe(LinkFault::kConnectFailed));
  RegisterImage image;
  const LinkFault f = link_.read_now(image);
  if (f != LinkFault::kNone) return set_fault(describe(f));
  return take_status(image);
}

Result RobotiqGripper::on_configure() { return probe(); }

Result RobotiqGripper::on_activate() {
  // the first request is the current command (rACT as the caller set it)
  RegisterImage request;
  std::array<std::uint8_t, robotiq::kRequestBytes> bytes{};
  robotiq::encode_request(command_, bytes);
  bytes_to_registers(bytes, std::span(request.regs.data(), robotiq::kRegisters));
  link_.post(request);
  last_reply_ns_ = monotonic_ns();
  link_.start();
  return Result::kOk;
}

Result RobotiqGripper::on_deactivate() {
  link_.stop();
  hal::GripperCommand stop = command_;
  stop.go = false;
  RegisterImage request;
  std::array<std::uint8_t, robotiq::kRequestBytes> bytes{};
  robotiq::encode_request(stop, bytes);
  bytes_to_registers(bytes, std::span(request.regs.data(), robotiq::kRegisters));
  const LinkFault f = link_.write_now(request);
  if (f != LinkFault::kNone) return set_fault(describe(f));
  return Result::kOk;
}

Result RobotiqGripper::on_reset_fault() {
  link_.stop();
  const Result r = probe();
  return r;
}

Result RobotiqGripper::read(hal::TimeNs /*time_ns*/, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  const LinkFault f = link_.fault();
  if (f != LinkFault::kNone) {
    status_.fault = true;
    return set_fault(describe(f));
  }
  RegisterImage image;
  if (link_.take_reply(image)) return take_status(image);
  if (monotonic_ns() - last_reply_ns_ > static_cast<std::int64_t>(config_.stale_after_s * 1e9)) {
    status_.fault = true;
    return set_fault("gripper: no status within the stale time-out");
  }
  return Result::kOk;
}

Result RobotiqGripper::write(hal::TimeNs /*time_ns*/, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (static_cast<unsigned>(command_.mode) > 3) return Result::kInvalidValue;
  RegisterImage request;
  std::array<std::uint8_t, robotiq::kRequestBytes> bytes{};
  robotiq::encode_request(command_, bytes);
  bytes_to_registers(bytes, std::span(request.regs.data(), robotiq::kRegisters));
  link_.post(request);
  return Result::kOk;
}

}  // namespace trackpick::drivers
