#include "trackpick/robot/model.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "trackpick/common/error.hpp"
#include "trackpick/robot/data_path.hpp"

using namespace trackpick;
using namespace trackpick::robot;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(RobotModel, LoadsIceiraArmOneFromTables) {
  const RobotModel m = load_robot(default_robot_path());
  ASSERT_EQ(m.dof(), 7);
  EXPECT_EQ(m.name, "iceira_arm_one");
  // table 4-2 limits
  const double lo[7] = {-180, -90, -180, -45, -180, -100, -360};
  const double hi[7] = {180, 120, 180, 180, 180, 100, 360};
  const double alpha[7] = {-90, 90, -90, 90, -90, 90, 0};
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(m.joints[i].lower, lo[i] * kDeg, 1e-12) << i;
    EXPECT_NEAR(m.joints[i].upper, hi[i] * kDeg, 1e-12) << i;
    EXPECT_NEAR(m.dh[i].alpha, alpha[i] * kDeg, 1e-12) << i;
    EXPECT_EQ(m.joints[i].type, JointType::revolute);
  }
  // table 4-2 pattern: joint 3 has a, joint 4 has -a
  EXPECT_GT(m.dh[2].a, 0);
  EXPECT_DOUBLE_EQ(m.dh[3].a, -m.dh[2].a);
  // table 4-3: torque = gear ratio x motor nominal torque
  EXPECT_NEAR(m.joints[0].max_torque, 483 * 0.354, 1e-9);
  EXPECT_NEAR(m.joints[6].max_torque, 504 * 0.0288, 1e-9);
  EXPECT_NEAR(m.joints[0].max_velocity, 5680 * 2 * std::numbers::pi / 60 / 483, 1e-9);
  // table 4-1: ~18 kg arm (16 kg moving links + 2 kg base, assumed split); table 4-4: 2.3 kg
  // gripper
  double links = 0;
  for (const auto& l : m.links) links += l.mass;
  EXPECT_NEAR(links, 16.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.tool.mass, 2.3);
  EXPECT_DOUBLE_EQ(m.max_tool_speed, 0.5);  // table 4-1
  EXPECT_DOUBLE_EQ(m.max_payload, 2.7);     // §4.1: 5 kg - 2.3 kg gripper
  // ~900 mm envelope: straight shoulder-to-flange length
  EXPECT_NEAR(m.dh[2].d + m.dh[4].d + m.dh[6].d, 0.90, 1e-9);
  EXPECT_TRUE(m.within_limits(m.home));
}

namespace {
const char* kMiniYaml = R"(name: mini
motor_rated_speed_rpm: 5000
home_deg: [0, 0]
joints:
  - name: a
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.1, a: 0.2, alpha_deg: 90}
    lower_deg: -90
    upper_deg: 90
    gear_ratio: 100
    motor_nominal_torque_mNm: 100
    max_acceleration: 1
    max_jerk: 10
    link: {mass: 1, com: [0, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}
  - name: b
    type: continuous
    dh: {theta_offset_deg: 0, d: 0, a: 0.3, alpha_deg: 0}
    max_velocity: 2
    max_torque: 5
    max_acceleration: 1
    max_jerk: 10
    link: {mass: 1, com: [0, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}
tool: {xyz: [0, 0, 0.1], rpy_deg: [0, 0, 0], mass: 0.5, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}
}  // namespace

TEST(RobotModel, YamlMiniArmAndContinuousJoint) {
  const RobotModel m = load_robot_yaml_string(kMiniYaml, "mini.yaml");
  ASSERT_EQ(m.dof(), 2);
  EXPECT_EQ(m.joints[1].type, JointType::continuous);
  EXPECT_FALSE(m.joints[1].bounded());
  EXPECT_NEAR(m.joints[0].max_velocity, 5000 * 2 * std::numbers::pi / 60 / 100, 1e-12);
  EXPECT_NEAR(m.joints[0].max_torque, 10.0, 1e-12);
}

TEST(RobotModel, MalformedYamlNamesFileAndField) {
  auto load = [](const std::string& text) {
    return error_of([&] { (void)load_robot_yaml_string(text, "bad.yaml"); });
  };
  std::string e = load("name: [unclosed");
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed"), std::string::npos) << e;
  e = load(replace(
      kMiniYaml,
      "    max_jerk: 10\n    link: {mass: 1, com: [0, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, "
      "0]}\n  - name: b",
      "    link: {mass: 1, com: [0, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}\n  - name: b"));
  EXPECT_NE(e.find("joints[0].max_jerk"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  e = load(replace(kMiniYaml, "d: 0.1,", "d: .nan,"));
  EXPECT_NE(e.find("joints[0].dh.d"), std::string::npos) << e;
  e = load(replace(kMiniYaml, "upper_deg: 90", "upper_deg: -95"));
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("joints[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("above upper"), std::string::npos) << e;
  e = load(replace(kMiniYaml, "mass: 0.5", "mass: -1"));
  EXPECT_NE(e.find("tool.mass"), std::string::npos) << e;
  e = load(replace(kMiniYaml, "home_deg: [0, 0]", "home_deg: [100, 0]"));
  EXPECT_NE(e.find("home"), std::string::npos) << e;
  e = load(replace(kMiniYaml, "type: continuous", "type: spherical"));
  EXPECT_NE(e.find("joints[1].type"), std::string::npos) << e;
  e = load(replace(kMiniYaml, "max_jerk: 10", "max_jerk: 10\n    colour: red"));
  EXPECT_NE(e.find("colour"), std::string::npos) << e;
  e = error_of([] { (void)load_robot("/nonexistent/robot.yaml"); });
  EXPECT_NE(e.find("/nonexistent/robot.yaml"), std::string::npos) << e;
  e = error_of([] { (void)load_robot("robot.txt"); });
  EXPECT_FALSE(e.empty());
}

namespace {
const char* kMiniUrdf = R"(<?xml version="1.0"?>
<robot name="mini">
  <link name="world"/>
  <link name="l1"><inertial><origin xyz="0 0 0.05"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tip"><visual><geometry><mesh filename="package://mini/meshes/tip.stl"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="world"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit effort="10" velocity="2"/></joint>
  <joint name="fix" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>)";
}  // namespace

TEST(RobotModel, UrdfChainFoldsFixedJoints) {
  const RobotModel m = load_robot_urdf_string(kMiniUrdf, "mini.urdf");
  ASSERT_EQ(m.dof(), 2);
  EXPECT_EQ(m.joints[1].type, JointType::continuous);
  EXPECT_NEAR(m.T_flange_tool.translation().x(), 0.3, 1e-12);
  EXPECT_NEAR(m.links[1].mass, 2.0, 1e-12);
  EXPECT_NEAR(m.joints[0].upper, 1.0, 1e-12);
  EXPECT_TRUE(m.dh.empty());
}

TEST(RobotModel, BadUrdfNamesFileAndField) {
  auto load = [](const std::string& text) {
    return error_of([&] { (void)load_robot_urdf_string(text, "bad.urdf"); });
  };
  std::string e = load("<robot name='x'><link name='a'>");
  EXPECT_NE(e.find("bad.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed URDF"), std::string::npos) << e;
  e = load(replace(kMiniUrdf, R"(type="continuous")", R"(type="floating")"));
  EXPECT_NE(e.find("j2"), std::string::npos) << e;
  e = load(replace(kMiniUrdf, R"(lower="-1" upper="1")", R"(lower="1" upper="-1")"));
  EXPECT_NE(e.find("j1"), std::string::npos) << e;
  EXPECT_NE(e.find("limit"), std::string::npos) << e;
  // urdfdom's own diagnosis is passed on
  e = load(replace(kMiniUrdf, R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)", ""));
  EXPECT_NE(e.find("j1"), std::string::npos) << e;
  EXPECT_NE(e.find("limits"), std::string::npos) << e;
  e = error_of([] { (void)load_robot_urdf_string(kMiniUrdf, "mini.urdf", "nope"); });
  EXPECT_NE(e.find("nope"), std::string::npos) << e;
}

TEST(RobotModel, UrdfJointLoopIsRefusedNamingTheLink) {
  // found by the robot_urdf fuzz harness: a joint whose child is its own parent made a link
  // cycle that leaked and that a walk from a tip on it would never leave
  const std::string loop = replace(kMiniUrdf, R"(<parent link="l1"/><child link="l2"/>)",
                                   R"(<parent link="l2"/><child link="l2"/>)");
  std::string e = error_of([&] { (void)load_robot_urdf_string(loop, "loop.urdf"); });
  EXPECT_NE(e.find("loop.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("link 'l2'"), std::string::npos) << e;
  EXPECT_NE(e.find("not reached from the root link 'world'"), std::string::npos) << e;
  e = error_of([&] { (void)load_robot_urdf_string(loop, "loop.urdf", "tip"); });
  EXPECT_NE(e.find("link 'l2'"), std::string::npos) << e;
}

// tests/fuzz/regression/robot_urdf/heap_overflow.urdf: mangled UTF-8 in the XML declaration
// (ASan reported a heap-buffer-overflow under urdfdom's TinyXML 2.6.2 once). A URDF now reaches
// urdfdom only as valid UTF-8 that tinyxml2 parsed and printed back.
TEST(RobotUrdf, MalformedXmlIsRefusedBeforeUrdfdom) {
  auto load = [](const std::string& text) {
    return error_of([&] { (void)load_robot_urdf_string(text, "bad.urdf"); });
  };
  std::string e = load("<?xml ve\x8f\x8f rsion='1.0'?>\n<robot name='\xba'/>");
  EXPECT_NE(e.find("bad.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("not UTF-8 text (byte 8 is 0x8f)"), std::string::npos) << e;
  e = load(std::string(kMiniUrdf).substr(0, 60) + std::string(1, '\0') + "x");
  EXPECT_NE(e.find("not UTF-8 text (byte 60 is 0x00)"), std::string::npos) << e;
  e = load("<robot name='x'><link name='a'></robot>");  // mismatched tags: tinyxml2 says so
  EXPECT_NE(e.find("malformed URDF: Error=XML_ERROR_MISMATCHED_ELEMENT"), std::string::npos) << e;
  // what tinyxml2 prints back is the same robot: comments, a DOCTYPE, entities and UTF-8 names
  std::string ok = replace(kMiniUrdf, R"(<robot name="mini">)",
                           "<!DOCTYPE robot>\n<!-- a comment -->\n<robot name=\"mini &amp; "
                           "M\xc3\xbcller\">");
  const RobotModel m = load_robot_urdf_string(ok, "ok.urdf");
  EXPECT_EQ(m.name, "mini & M\xc3\xbcller");
  EXPECT_EQ(m.dof(), 2);
}

// tests/fuzz/regression/robot_urdf/percent_format.urdf: urdfdom passes the text of a value it
// cannot parse to console_bridge as a printf format; "%n" there wrote through a null pointer
// (SEGV under ASan, found by CI's fuzz gate). A '%' anywhere is refused before urdfdom.
TEST(RobotUrdf, APercentSignIsRefusedBeforeUrdfdomFormatsIt) {
  const std::string bad = replace(kMiniUrdf, R"(<robot name="mini">)", R"(<robot name="mini%n">)");
  ASSERT_NE(bad, kMiniUrdf);
  const std::string e = error_of([&] { (void)load_robot_urdf_string(bad, "fmt.urdf"); });
  EXPECT_NE(e.find("fmt.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("a '%' at byte"), std::string::npos) << e;
}
