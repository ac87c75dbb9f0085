// The devices: section of a cell file, the driver factory, and the probe behind
// `trackpick devices check`, against the protocol peers on loopback.
#include "trackpick/drivers/devices.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "peer_process.hpp"

namespace trackpick::drivers {
namespace {

ConfigNode yaml(const std::string& text) { return ConfigNode::load_string(text, "cell.yaml"); }

TEST(DevicesConfig, ParsesBackendsAndSettings) {
  const DevicesConfig c = parse_devices(yaml(R"(
arm: {backend: udp_stream, host: 127.0.0.1, port: 30201, dof: 6, watchdog_s: 0.05}
gripper: {backend: robotiq_modbus, port: 1502, unit_id: 9, response_timeout_s: 0.1}
conveyor: {backend: modbus_plc, port: 1503, counts_per_metre: 12500, max_speed_mps: 0.4}
webcam: {backend: v4l2, source: /dev/video2}
)"));
  EXPECT_EQ(c.arm, "udp_stream");
  EXPECT_EQ(c.arm_udp.dof, 6);
  EXPECT_EQ(c.arm_udp.port, 30201);
  EXPECT_DOUBLE_EQ(c.arm_udp.watchdog_s, 0.05);
  EXPECT_EQ(c.gripper, "robotiq_modbus");
  EXPECT_EQ(c.gripper_robotiq.link.port, 1502);
  EXPECT_DOUBLE_EQ(c.gripper_robotiq.link.response_timeout_s, 0.1);
  EXPECT_EQ(c.conveyor_modbus.link.port, 1503);
  EXPECT_DOUBLE_EQ(c.conveyor_modbus.counts_per_metre, 12500);
  EXPECT_EQ(c.kinect, "sim");  // left out: simulated
  EXPECT_EQ(c.webcam_v4l2.source, "/dev/video2");
  const RealDevices d = make_devices(c);
  EXPECT_NE(d.arm, nullptr);
  EXPECT_NE(d.gripper, nullptr);
  EXPECT_NE(d.conveyor, nullptr);
  EXPECT_EQ(d.kinect, nullptr);
  EXPECT_NE(d.webcam, nullptr);
}

TEST(DevicesConfig, RefusesUnknownBackendsAndKeysByName) {
  try {
    (void)parse_devices(yaml("gripper: {backend: robotiq_rtu}\n"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("backend"), std::string::npos) << e.what();
  }
  try {
    (void)parse_devices(yaml("arm: {backend: udp_stream, prot: 1}\n"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("prot"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)parse_devices(yaml("arm: {backend: udp_stream, dof: 9}\n")), ConfigError);
}

TEST(DevicesProbe, ReportsEachDevicesStateAndFault) {
  test::PeerProcess gripper({test::peer_python(), test::peer_script("modbus_peer.py"), "gripper"});
  test::PeerProcess arm(
      {test::peer_python(), test::peer_script("arm_peer.py"), "--dof", "6", "--period-ms", "2"});
  test::PeerProcess gone({test::peer_python(), test::peer_script("modbus_peer.py"), "conveyor"});
  const int gone_port = gone.port();
  gone.kill();
  const DevicesConfig c =
      parse_devices(yaml("arm: {backend: udp_stream, dof: 6, port: " + std::to_string(arm.port()) +
                         ", connect_timeout_s: 5}\n"
                         "gripper: {backend: robotiq_modbus, port: " +
                         std::to_string(gripper.port()) + "}\n" +
                         "conveyor: {backend: modbus_plc, port: " + std::to_string(gone_port) +
                         "}\n" + "webcam: {backend: v4l2, source: /nonexistent/img_%04d.png}\n"));
  const std::vector<ProbeReport> r = probe_devices(c);
  ASSERT_EQ(r.size(), 5u);
  EXPECT_EQ(r[0].device, "arm");
  EXPECT_EQ(r[0].state, "inactive") << r[0].fault;
  EXPECT_EQ(r[1].device, "gripper");
  EXPECT_EQ(r[1].state, "inactive") << r[1].fault;
  EXPECT_EQ(r[2].device, "conveyor");
  EXPECT_EQ(r[2].state, "fault");
  EXPECT_NE(r[2].fault.find("cannot connect"), std::string::npos) << r[2].fault;
  EXPECT_EQ(r[3].state, "not probed (simulated)");
  EXPECT_EQ(r[4].state, "fault");
  EXPECT_NE(r[4].fault.find("cannot open"), std::string::npos) << r[4].fault;
}

}  // namespace
}  // namespace trackpick::drivers
