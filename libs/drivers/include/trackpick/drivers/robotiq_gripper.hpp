#pragma once
/// @file Robotiq 3-finger gripper over Modbus TCP behind hal::Gripper.
///
/// Lifecycle: configure() connects and reads the status once (a gripper that cannot be reached
/// or answers garbage fails here, with the cause in fault_message()); activate() starts the
/// poll thread; read()/write() are real-time safe and only exchange register images with that
/// thread; deactivate() stops the thread and writes one request with rGTO = 0 (fingers stop
/// where they are); reset_fault() reconnects. Link time-outs, disconnects, malformed replies and
/// blocking gripper fault codes latch hal::State::kFault with a named cause.
#include <memory>
#include <string>

#include "trackpick/drivers/modbus_link.hpp"
#include "trackpick/drivers/robotiq_3f_registers.hpp"
#include "trackpick/hal/gripper.hpp"

namespace trackpick::drivers {

struct RobotiqGripperConfig {
  ModbusLinkConfig link = default_link();
  /// A status older than this (no reply arrived) is a fault even if the link reports none [s].
  double stale_after_s = 0.5;

  static ModbusLinkConfig default_link() {
    ModbusLinkConfig c;
    c.unit_id = 9;  // the gripper's factory unit id
    c.period_s = 0.01;
    c.read_table = ReadTable::kInputRegisters;
    c.read_address = 0;
    c.read_count = robotiq::kRegisters;
    c.write_address = 0;
    c.write_count = robotiq::kRegisters;
    return c;
  }
};

class RobotiqGripper final : public hal::Gripper {
 public:
  /// @throws Error on bad settings (see ModbusLink).
  RobotiqGripper(std::string name, RobotiqGripperConfig config);
  ~RobotiqGripper() override;

  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;

  /// The last decoded status, every field of the register map.
  const robotiq::Status& device_status() const noexcept { return device_status_; }
  /// The link's latched fault (kNone while it runs).
  LinkFault link_fault() const noexcept { return link_.fault(); }

 protected:
  hal::Result on_configure() override;
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  hal::Result on_reset_fault() override;

 private:
  hal::Result probe();
  hal::Result take_status(const RegisterImage& image) noexcept;

  RobotiqGripperConfig config_;
  ModbusLink link_;
  robotiq::Status device_status_;
  std::int64_t last_reply_ns_ = 0;
};

}  // namespace trackpick::drivers
