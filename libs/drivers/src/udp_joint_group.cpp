#include "trackpick/drivers/udp_joint_group.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::drivers {

using arm_stream::StreamMode;
using hal::CommandMode;
using hal::Result;

namespace {
StreamMode wire_mode(CommandMode m) noexcept {
  switch (m) {
    case CommandMode::kPosition:
      return StreamMode::kPosition;
    case CommandMode::kVelocity:
      return StreamMode::kVelocity;
    case CommandMode::kTorque:
      return StreamMode::kTorque;
  }
  return StreamMode::kStop;
}
}  // namespace

UdpJointGroup::UdpJointGroup(std::string name, UdpJointGroupConfig config)
    : hal::JointGroup(std::move(name)), config_(std::move(config)) {
  in_addr addr{};
  if (inet_pton(AF_INET, config_.host.c_str(), &addr) != 1)
    throw Error("udp arm: host '" + config_.host + "' is not an IPv4 address");
  if (config_.port < 1 || config_.port > 65535)
    throw Error("udp arm: port " + std::to_string(config_.port) + " out of 1..65535");
  if (config_.dof < 1 || config_.dof > arm_stream::kMaxJoints)
    throw Error("udp arm: dof " + std::to_string(config_.dof) + " out of 1..7");
  if (!(config_.watchdog_s > 0.0 && config_.watchdog_s <= 10.0))
    throw Error("udp arm: watchdog_s must be in (0, 10]");
  if (!(config_.connect_timeout_s > 0.0 && config_.connect_timeout_s <= 60.0))
    throw Error("udp arm: connect_timeout_s must be in (0, 60]");
  if (!(config_.max_position_step_rad > 0.0 && std::isfinite(config_.max_position_step_rad)))
    throw Error("udp arm: max_position_step_rad must be positive");
}

UdpJointGroup::~UdpJointGroup() {
  if (fd_ >= 0 && active()) (void)send_command(StreamMode::kStop);
  close_socket();
}

void UdpJointGroup::close_socket() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool UdpJointGroup::supports(CommandMode mode) const noexcept {
  return have_state_ && (latest_.supported_modes & arm_stream::mode_bit(wire_mode(mode))) != 0;
}

Result UdpJointGroup::fault_and_stop(const char* message) noexcept {
  (void)send_command(StreamMode::kStop);  // best effort: the robot also stops on its watchdog
  return set_fault(message);
}

Result UdpJointGroup::send_command(StreamMode mode) noexcept {
  if (fd_ < 0) return Result::kFault;
  out_.dof = config_.dof;
  out_.mode = mode;
  out_.sequence = ++command_sequence_;
  out_.state_sequence = latest_.sequence;
  if (mode == StreamMode::kStop) {
    out_.value.fill(0.0);
    out_.velocity_ff.fill(0.0);
  }
  std::array<std::uint8_t, arm_stream::kMaxCommandBytes> buf{};
  const int n = arm_stream::encode_command(out_, buf);
  const ssize_t sent = ::send(fd_, buf.data(), static_cast<std::size_t>(n), MSG_DONTWAIT);
  if (sent == n) return Result::kOk;
  if (sent < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    ++unsent_;
    return Result::kOk;
  }
  return Result::kFault;  // ECONNREFUSED: nothing listens on the robot's port
}

Result UdpJointGroup::drain(bool& got) noexcept {
  got = false;
  std::array<std::uint8_t, arm_stream::kMaxStateBytes + 1> buf{};
  for (int i = 0; i < 1024; ++i) {  // bounded: a flood cannot hold the cycle
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return Result::kOk;
      if (errno == EINTR) continue;
      if (errno == ECONNREFUSED)
        return fault_and_stop("arm: disconnected, the robot controller's port is unreachable");
      return fault_and_stop("arm: socket error while receiving the state");
    }
    arm_stream::State s;
    const arm_stream::ParseResult p =
        arm_stream::parse_state(std::span(buf.data(), static_cast<std::size_t>(n)), s);
    if (p != arm_stream::ParseResult::kOk) return fault_and_stop(arm_stream::describe(p));
    if (s.dof != config_.dof)
      return fault_and_stop("arm: the robot streams another joint count than configured");
    if (have_state_ && !arm_stream::newer(s.sequence, latest_.sequence)) {
      ++stale_;
      continue;
    }
    if (have_state_) lost_ += s.sequence - latest_.sequence - 1;
    latest_ = s;
    have_state_ = true;
    got = true;
  }
  return Result::kOk;
}

Result UdpJointGroup::open_and_hello() {
  close_socket();
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return set_fault("arm: cannot open a UDP socket");
  sockaddr_in robot{};
  robot.sin_family = AF_INET;
  robot.sin_port = htons(static_cast<std::uint16_t>(config_.port));
  (void)inet_pton(AF_INET, config_.host.c_str(), &robot.sin_addr);
  // connected: only the robot's datagrams arrive, and an unreachable port is reported
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&robot), sizeof robot) != 0)
    return set_fault("arm: cannot reach the robot controller's address");
  have_state_ = false;
  if (send_command(StreamMode::kStop) != Result::kOk)
    return set_fault("arm: disconnected, the robot controller's port is unreachable");
  return wait_for_state();
}

Result UdpJointGroup::wait_for_state() {
  const std::int64_t deadline =
      monotonic_ns() + static_cast<std::int64_t>(config_.connect_timeout_s * 1e9);
  std::int64_t next_hello = monotonic_ns();
  for (;;) {
    const std::int64_t now = monotonic_ns();
    if (now >= deadline) return set_fault("arm: time-out, no state from the robot controller");
    if (!have_state_ && now >= next_hello) {  // repeat the hello until the robot answers
      if (send_command(StreamMode::kStop) != Result::kOk)
        return set_fault("arm: disconnected, the robot controller's port is unreachable");
      next_hello = now + 50'000'000;
    }
    pollfd p{fd_, POLLIN, 0};
    (void)::poll(&p, 1, 10);
    bool got = false;
    if (drain(got) != Result::kOk) return Result::kFault;
    if (got) {
      last_state_ns_ = monotonic_ns();
      return Result::kOk;
    }
  }
}

bool UdpJointGroup::wait_readable(double timeout_s) const noexcept {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::ceil(std::max(0.0, timeout_s) * 1e3));
  return ::poll(&p, 1, ms) > 0 && (p.revents & (POLLIN | POLLERR)) != 0;
}

Result UdpJointGroup::on_configure() {
  allocate(config_.dof);
  const Result r = open_and_hello();
  if (r != Result::kOk) return r;
  for (int j = 0; j < config_.dof; ++j) {
    const auto i = static_cast<std::size_t>(j);
    state_.position[j] = latest_.position[i];
    state_.velocity[j] = latest_.velocity[i];
    state_.torque[j] = latest_.torque[i];
  }
  return Result::kOk;
}

Result UdpJointGroup::on_activate() {
  const Result r = wait_for_state();
  if (r != Result::kOk) return r;
  if ((latest_.flags & arm_stream::kFlagWatchdogStop) != 0)
    return set_fault("arm: the robot still reports a watchdog stop (reset the fault first)");
  for (int j = 0; j < config_.dof; ++j) {
    const auto i = static_cast<std::size_t>(j);
    state_.position[j] = latest_.position[i];
    state_.velocity[j] = latest_.velocity[i];
    state_.torque[j] = latest_.torque[i];
  }
  command_.position = state_.position;  // hold where the arm is
  command_.velocity.setZero();
  command_.torque.setZero();
  return Result::kOk;
}

Result UdpJointGroup::on_deactivate() {
  if (send_command(StreamMode::kStop) != Result::kOk)
    return set_fault("arm: disconnected, the robot controller's port is unreachable");
  return Result::kOk;
}

Result UdpJointGroup::on_reset_fault() {
  Result r = open_and_hello();  // the hello is a kStop: it acknowledges a watchdog stop
  for (int i = 0; r == Result::kOk && (latest_.flags & arm_stream::kFlagWatchdogStop) != 0; ++i) {
    if (i > 100) return set_fault("arm: the robot keeps reporting a watchdog stop");
    if (send_command(StreamMode::kStop) != Result::kOk)
      return set_fault("arm: disconnected, the robot controller's port is unreachable");
    r = wait_for_state();
  }
  return r;
}

Result UdpJointGroup::read(hal::TimeNs /*time_ns*/, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  bool got = false;
  if (drain(got) != Result::kOk) return Result::kFault;
  const std::int64_t now = monotonic_ns();
  if (!got) {
    if (now - last_state_ns_ > static_cast<std::int64_t>(config_.watchdog_s * 1e9))
      return fault_and_stop("arm: time-out, no state within the watchdog");
    return Result::kOk;
  }
  last_state_ns_ = now;
  for (int j = 0; j < config_.dof; ++j) {
    const auto i = static_cast<std::size_t>(j);
    state_.position[j] = latest_.position[i];
    state_.velocity[j] = latest_.velocity[i];
    state_.torque[j] = latest_.torque[i];
  }
  state_.stamp_ns = now;
  ++state_.sequence;
  if ((latest_.flags & arm_stream::kFlagWatchdogStop) != 0)
    return fault_and_stop("arm: the robot stopped on its watchdog (commands missed)");
  if ((latest_.flags & arm_stream::kFlagProtectiveStop) != 0)
    return fault_and_stop("arm: the robot reports a protective stop");
  return Result::kOk;
}

Result UdpJointGroup::write(hal::TimeNs /*time_ns*/, double /*period_s*/) noexcept {
  if (state() == hal::State::kFault) return Result::kFault;
  if (!active()) return Result::kInvalidState;
  if (!supports(command_.mode)) return Result::kInvalidValue;
  const Eigen::VectorXd* values = nullptr;
  switch (command_.mode) {
    case CommandMode::kPosition:
      values = &command_.position;
      break;
    case CommandMode::kVelocity:
      values = &command_.velocity;
      break;
    case CommandMode::kTorque:
      values = &command_.torque;
      break;
  }
  if (values->size() != config_.dof || !values->allFinite()) return Result::kInvalidValue;
  const bool position = command_.mode == CommandMode::kPosition;
  if (position && (command_.velocity.size() != config_.dof || !command_.velocity.allFinite()))
    return Result::kInvalidValue;
  for (int j = 0; j < config_.dof; ++j) {
    if (position && std::abs((*values)[j] - state_.position[j]) > config_.max_position_step_rad)
      return Result::kInvalidValue;
    const auto i = static_cast<std::size_t>(j);
    out_.value[i] = (*values)[j];
    out_.velocity_ff[i] = position ? command_.velocity[j] : 0.0;
  }
  if (send_command(wire_mode(command_.mode)) != Result::kOk)
    return fault_and_stop("arm: disconnected, the robot controller's port is unreachable");
  return Result::kOk;
}

}  // namespace trackpick::drivers
