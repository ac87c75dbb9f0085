#pragma once
/// @file The cell over the real drivers as a cell::CellBackend: the arm, gripper, conveyor,
/// Kinect and webcam the cell file's devices: section names (drivers/devices.hpp), each brought
/// up through its lifecycle, and the control core (ControlCore + PassiveSkills + Logger) run
/// in lockstep with the robot controller's state stream: one control cycle per state datagram
/// (the cycle answers each state with its command), in the calling thread, as the simulated
/// cell steps its physics. Cell time is the robot's time of the newest state; camera frames
/// and conveyor events are stamped on it (cell_clock.hpp). There is no ground truth: a real
/// cell trusts its sequence (the plant server writes its own truth).
///
/// A device fault (link lost, time-out, malformed reply, a watchdog stop of the arm) ends the
/// run: advance() and run_skill() throw an Error that names the device and its fault.
#include <memory>
#include <optional>
#include <string>

#include "trackpick/cell/backend.hpp"
#include "trackpick/drivers/devices.hpp"
#include "trackpick/model/cell_config.hpp"

namespace trackpick::devcell {

/// The nominal intrinsics of a camera of the cell file (square pixels, principal point at the
/// image centre, from fovy_deg and the size): what the cell works with until calibrated.
hal::Intrinsics nominal_intrinsics(const model::CameraConfig& camera);
/// The optical frame (x right, y down, z forward) of a camera of the cell file from its
/// position, look_at and up, in its mount's frame (world or flange).
Pose nominal_mounting(const model::CameraConfig& camera);

class DeviceBackend final : public cell::CellBackend {
 public:
  /// Build and bring up every device (each bounded by its driver's time-outs) and the core.
  /// @throws Error naming the device and its fault, or a device the section leaves simulated.
  DeviceBackend(model::CellConfig cell, drivers::DevicesConfig devices,
                const cell::BackendRequest& request);
  ~DeviceBackend() override;
  DeviceBackend(const DeviceBackend&) = delete;
  DeviceBackend& operator=(const DeviceBackend&) = delete;

  const robot::RobotModel& model() const override;
  control::ControlCore& core() override;
  hal::Gripper& gripper() override;
  hal::Conveyor& conveyor() override;
  hal::RgbdCamera& kinect() override;
  hal::RgbCamera& webcam() override;
  Pose T_base_kinect() const override;
  Pose T_flange_webcam() const override;
  double time_s() const override;
  /// Control cycles, one per state of the robot, until `seconds` more of cell time passed.
  /// @throws Error when a device faulted.
  void advance(double seconds) override;
  /// @throws Error when a device faulted.
  control::SkillStatus run_skill(control::ActiveSkill& skill, double timeout_s) override;
  cell::SkillPeaks last_skill_peaks() const override { return {peak_following_, 0.0}; }
  void finish() override;
  cell::BackendArtifacts artifacts() const override;
  const control::Logger* control_logger() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double peak_following_ = 0;
};

/// The devices: section of `cell_file` when it names a real backend for any device, else
/// nothing (the simulated cell runs the file). @throws ConfigError on a bad section.
std::optional<drivers::DevicesConfig> real_devices_of(const std::string& cell_file);

/// The factory run_cell() takes: a DeviceBackend on `devices`.
cell::BackendFactory device_backend_factory(drivers::DevicesConfig devices);

}  // namespace trackpick::devcell
