#pragma once
/// @file The `devices:` section of a cell file: which backend drives each device ("sim", the
/// simulated cell's own device, or a real driver with its address and settings), the factory
/// that builds the real drivers, and the probe behind `trackpick devices check`.
///
///   devices:
///     arm:      {backend: udp_stream, host: 127.0.0.1, port: 30200, dof: 6, watchdog_s: 0.02}
///     gripper:  {backend: robotiq_modbus, host: 127.0.0.1, port: 502, unit_id: 9}
///     conveyor: {backend: modbus_plc, host: 127.0.0.1, port: 1502, counts_per_metre: 20000}
///     kinect:   {backend: libfreenect, device_index: 0}
///     webcam:   {backend: v4l2, source: /dev/video0}
///
/// A device left out is "sim". Every key is checked; errors name the file and the key.
#include <memory>
#include <string>
#include <vector>

#include "trackpick/common/config.hpp"
#include "trackpick/drivers/kinect_camera.hpp"
#include "trackpick/drivers/modbus_conveyor.hpp"
#include "trackpick/drivers/robotiq_gripper.hpp"
#include "trackpick/drivers/udp_joint_group.hpp"
#include "trackpick/drivers/webcam.hpp"

namespace trackpick::drivers {

struct DevicesConfig {
  std::string arm = "sim", gripper = "sim", conveyor = "sim", kinect = "sim", webcam = "sim";
  UdpJointGroupConfig arm_udp;
  RobotiqGripperConfig gripper_robotiq;
  ModbusConveyorConfig conveyor_modbus;
  KinectCameraConfig kinect_freenect;
  WebcamConfig webcam_v4l2;
};

/// Parse a `devices:` map. @throws ConfigError naming the key on a bad entry.
DevicesConfig parse_devices(const ConfigNode& devices);

/// The real drivers a configuration names (null where the backend is "sim"); not configured.
struct RealDevices {
  std::unique_ptr<hal::JointGroup> arm;
  std::unique_ptr<hal::Gripper> gripper;
  std::unique_ptr<hal::Conveyor> conveyor;
  std::unique_ptr<hal::RgbdCamera> kinect;
  std::unique_ptr<hal::RgbCamera> webcam;
};
/// @throws Error on settings a driver refuses.
RealDevices make_devices(const DevicesConfig& config);

/// One line of `trackpick devices check`: the device, its backend, the state after configure()
/// ("inactive" when it answered) and the fault message when it did not.
struct ProbeReport {
  std::string device, backend, state, fault;
};
/// Configure every real device once (each bounded by its time-outs) and report; "sim" devices
/// are listed as not probed.
std::vector<ProbeReport> probe_devices(const DevicesConfig& config);

}  // namespace trackpick::drivers
