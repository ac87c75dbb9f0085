#pragma once
/// @file Robotiq 3-finger adaptive gripper semantics (thesis §4.1.3, Table 4-4): activation,
/// four operating modes, position/speed/force requests as 0-255 registers, status flags.
#include <cstdint>

#include "trackpick/hal/device.hpp"

namespace trackpick::hal {

/// Operating modes (thesis Fig. 4.9): basic (two fingers opposing one), pinch (fingertip grip,
/// fingers close together), wide (two fingers spread for large/round parts), scissor (the two
/// fingers close sideways, the single finger unused).
enum class GripperMode : std::uint8_t { kBasic, kPinch, kWide, kScissor };

/// Grip force range of Table 4-4 [N].
inline constexpr double kGripperMinForceN = 15.0;
inline constexpr double kGripperMaxForceN = 60.0;
/// Object width range of Table 4-4 [m] (20-155 mm).
inline constexpr double kGripperMinWidthM = 0.020;
inline constexpr double kGripperMaxWidthM = 0.155;

/// A gripper request, as on the Robotiq register map (0-255 each).
struct GripperCommand {
  bool activate = false;  ///< rACT: must be set (and activation completed) before moving
  GripperMode mode = GripperMode::kBasic;
  std::uint8_t position = 0;  ///< rPR: 0 = fully open, 255 = fully closed
  std::uint8_t speed = 255;   ///< rSP: 0 = slowest, 255 = fastest
  std::uint8_t force = 128;   ///< rFR: 0 = minimum force (15 N), 255 = maximum (60 N)
  bool go = false;            ///< rGTO: move to the requested position
};

/// Gripper status (gSTA, gIMC, gOBJ, gFLT in Robotiq terms).
struct GripperStatus {
  TimeNs stamp_ns = 0;
  bool activated = false;      ///< activation complete
  bool mode_changing = false;  ///< a mode change is in progress
  GripperMode mode = GripperMode::kBasic;
  bool moving = false;           ///< fingers are moving toward the request
  bool object_detected = false;  ///< fingers stopped on an object before reaching the request
  bool fault = false;
  std::uint8_t position = 0;  ///< measured position 0-255 (mean of the closing fingers)
  double opening_m = 0.0;     ///< measured pad opening [m]
};

/// Force register -> grip force [N] (linear over Table 4-4's 15-60 N).
double gripper_force_newton(std::uint8_t force) noexcept;
/// Speed register -> finger speed [m/s]. Assumed 22-110 mm/s (Robotiq 3F manual; the thesis
/// gives no speed).
double gripper_speed_mps(std::uint8_t speed) noexcept;
/// Position register -> pad opening [m]: 0 -> 155 mm, 255 -> 0 mm (Table 4-4 max width).
double gripper_opening_m(std::uint8_t position) noexcept;
/// Inverse of gripper_opening_m (clamped, rounded).
std::uint8_t gripper_position_for_opening(double opening_m) noexcept;

/// The gripper device. read/write are real-time safe.
class Gripper : public Device {
 public:
  using Device::Device;
  virtual Result read(TimeNs time_ns, double period_s) noexcept = 0;
  virtual Result write(TimeNs time_ns, double period_s) noexcept = 0;
  GripperCommand& command() noexcept { return command_; }
  const GripperStatus& status() const noexcept { return status_; }

 protected:
  GripperCommand command_;
  GripperStatus status_;
};

}  // namespace trackpick::hal
