#include "trackpick/drivers/devices.hpp"

namespace trackpick::drivers {

namespace {

void parse_link(const ConfigNode& n, ModbusLinkConfig& link) {
  link.host = n.get_string("host", link.host);
  link.port = static_cast<int>(n.get_int("port", 1, 65535, link.port));
  link.unit_id = static_cast<int>(n.get_int("unit_id", 0, 247, link.unit_id));
  link.response_timeout_s = n.get_double("response_timeout_s", 1e-3, 10.0, link.response_timeout_s);
  link.period_s = n.get_double("period_s", 1e-3, 1.0, link.period_s);
}

}  // namespace

DevicesConfig parse_devices(const ConfigNode& devices) {
  DevicesConfig c;
  devices.allow_only({"arm", "gripper", "conveyor", "kinect", "webcam"});
  if (devices.has("arm")) {
    const ConfigNode n = devices.at("arm");
    c.arm = n.at("backend").as_choice({"sim", "udp_stream"});
    if (c.arm == "udp_stream") {
      n.allow_only({"backend", "host", "port", "dof", "watchdog_s", "connect_timeout_s",
                    "max_position_step_rad"});
      auto& a = c.arm_udp;
      a.host = n.get_string("host", a.host);
      a.port = static_cast<int>(n.get_int("port", 1, 65535, a.port));
      a.dof = static_cast<int>(n.get_int("dof", 1, 7, a.dof));
      a.watchdog_s = n.get_double("watchdog_s", 1e-3, 10.0, a.watchdog_s);
      a.connect_timeout_s = n.get_double("connect_timeout_s", 1e-3, 60.0, a.connect_timeout_s);
      a.max_position_step_rad =
          n.get_double("max_position_step_rad", 1e-6, 10.0, a.max_position_step_rad);
    }
  }
  if (devices.has("gripper")) {
    const ConfigNode n = devices.at("gripper");
    c.gripper = n.at("backend").as_choice({"sim", "robotiq_modbus"});
    if (c.gripper == "robotiq_modbus") {
      n.allow_only({"backend", "host", "port", "unit_id", "response_timeout_s", "period_s",
                    "stale_after_s"});
      parse_link(n, c.gripper_robotiq.link);
      c.gripper_robotiq.stale_after_s =
          n.get_double("stale_after_s", 1e-3, 60.0, c.gripper_robotiq.stale_after_s);
    }
  }
  if (devices.has("conveyor")) {
    const ConfigNode n = devices.at("conveyor");
    c.conveyor = n.at("backend").as_choice({"sim", "modbus_plc"});
    if (c.conveyor == "modbus_plc") {
      n.allow_only({"backend", "host", "port", "unit_id", "response_timeout_s", "period_s",
                    "stale_after_s", "counts_per_metre", "max_speed_mps"});
      auto& m = c.conveyor_modbus;
      parse_link(n, m.link);
      m.stale_after_s = n.get_double("stale_after_s", 1e-3, 60.0, m.stale_after_s);
      m.counts_per_metre = n.get_double("counts_per_metre", 1.0, 1e9, m.counts_per_metre);
      m.max_speed_mps = n.get_double("max_speed_mps", 1e-3, 65.0, m.max_speed_mps);
    }
  }
  if (devices.has("kinect")) {
    const ConfigNode n = devices.at("kinect");
    c.kinect = n.at("backend").as_choice({"sim", "libfreenect"});
    if (c.kinect == "libfreenect") {
      n.allow_only({"backend", "device_index", "frame_timeout_s"});
      auto& k = c.kinect_freenect;
      k.device_index = static_cast<int>(n.get_int("device_index", 0, 15, k.device_index));
      k.frame_timeout_s = n.get_double("frame_timeout_s", 1e-3, 60.0, k.frame_timeout_s);
    }
  }
  if (devices.has("webcam")) {
    const ConfigNode n = devices.at("webcam");
    c.webcam = n.at("backend").as_choice({"sim", "v4l2"});
    if (c.webcam == "v4l2") {
      n.allow_only({"backend", "source", "frame_timeout_s", "playback_hz"});
      auto& w = c.webcam_v4l2;
      w.source = n.get_string("source", w.source);
      w.frame_timeout_s = n.get_double("frame_timeout_s", 1e-3, 60.0, w.frame_timeout_s);
      w.playback_hz = n.get_double("playback_hz", 1e-3, 1000.0, w.playback_hz);
    }
  }
  return c;
}

RealDevices make_devices(const DevicesConfig& c) {
  RealDevices d;
  if (c.arm == "udp_stream") d.arm = std::make_unique<UdpJointGroup>("arm", c.arm_udp);
  if (c.gripper == "robotiq_modbus")
    d.gripper = std::make_unique<RobotiqGripper>("gripper", c.gripper_robotiq);
  if (c.conveyor == "modbus_plc")
    d.conveyor = std::make_unique<ModbusConveyor>("conveyor", c.conveyor_modbus);
  if (c.kinect == "libfreenect")
    d.kinect = std::make_unique<KinectCamera>("kinect", c.kinect_freenect);
  if (c.webcam == "v4l2") d.webcam = std::make_unique<Webcam>("webcam", c.webcam_v4l2);
  return d;
}

std::vector<ProbeReport> probe_devices(const DevicesConfig& c) {
  RealDevices d = make_devices(c);
  std::vector<ProbeReport> out;
  const auto probe = [&](const char* device, const std::string& backend, hal::Device* dev) {
    ProbeReport r{device, backend, "not probed (simulated)", ""};
    if (dev != nullptr) {
      (void)dev->configure();
      r.state = std::string(hal::to_string(dev->state()));
      r.fault = dev->fault_message();
    }
    out.push_back(std::move(r));
  };
  probe("arm", c.arm, d.arm.get());
  probe("gripper", c.gripper, d.gripper.get());
  probe("conveyor", c.conveyor, d.conveyor.get());
  probe("kinect", c.kinect, d.kinect.get());
  probe("webcam", c.webcam, d.webcam.get());
  return out;
}

}  // namespace trackpick::drivers
