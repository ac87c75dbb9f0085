#pragma once
/// @file Conveyor, encoder and light barrier behind a PLC / drive on Modbus TCP
/// (conveyor_registers.hpp), as hal::Conveyor.
///
/// Lifecycle: configure() connects and reads the PLC once; activate() takes the encoder's
/// reading as the zero of ConveyorStatus::encoder_counts and starts the poll thread with the
/// belt stopped; read()/write() are real-time safe (register images through mailboxes);
/// deactivate() stops the thread and writes run = 0, speed = 0; reset_fault() reconnects,
/// pulses the drive's fault reset and fails while the drive still reports a fault.
/// Light-barrier edges are seen through the PLC's edge counter: every change between two polls
/// becomes an edge, stamped with the poll's reply time (resolution: the poll period).
#include <string>

#include "trackpick/drivers/conveyor_registers.hpp"
#include "trackpick/drivers/modbus_link.hpp"
#include "trackpick/hal/conveyor.hpp"

namespace trackpick::drivers {

struct ModbusConveyorConfig {
  ModbusLinkConfig link = default_link();
  double counts_per_metre = 20000.0;  ///< encoder scale [counts/m]
  double max_speed_mps = 0.5;
  double stale_after_s = 0.5;  ///< no reply for this long is a fault [s]

  static ModbusLinkConfig default_link() {
    ModbusLinkConfig c;
    c.unit_id = 1;
    c.period_s = 0.005;
    c.read_table = ReadTable::kInputRegisters;
    c.read_address = 0;
    c.read_count = conveyor::kReplyRegisters;
    c.write_address = 0;
    c.write_count = conveyor::kRequestRegisters;
    return c;
  }
};

class ModbusConveyor final : public hal::Conveyor {
 public:
  /// @throws Error on bad settings.
  ModbusConveyor(std::string name, ModbusConveyorConfig config);
  ~ModbusConveyor() override;

  double max_speed_mps() const noexcept override { return config_.max_speed_mps; }
  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;

  /// The last decoded PLC reply (measured speed, raw counters).
  const conveyor::Reply& device_reply() const noexcept { return reply_; }
  LinkFault link_fault() const noexcept { return link_.fault(); }

 protected:
  hal::Result on_configure() override;
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  hal::Result on_reset_fault() override;

 private:
  hal::Result probe();
  hal::Result send_now(const conveyor::Request& request);
  hal::Result take_reply(const RegisterImage& image, bool first) noexcept;
  static RegisterImage image_of(const conveyor::Request& request) noexcept;

  ModbusConveyorConfig config_;
  ModbusLink link_;
  conveyor::Reply reply_;
  std::int64_t counts_ = 0;  // unwrapped since activation
  std::int64_t last_reply_ns_ = 0;
};

}  // namespace trackpick::drivers
