// The DDS bridge against another vendor's DDS: a subscriber and a publisher on eProsima Fast DDS
// (tests/dds/peers/fastdds_peer.cpp, type support written from the IDL) in its own process, on
// the loopback interface only (data/dds/loopback.xml). Each test process takes its own domain.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "peer_process.hpp"
#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/dds/cell_bridge.hpp"

namespace {

using trackpick::dds::BridgeOptions;
using trackpick::dds::CellBridge;
using trackpick::dds::CellCommand;
using trackpick::test::PeerProcess;

// domains 1..100: their ports (7400 + 250 domain + ...) stay below Linux's ephemeral range
// (32768..60999), where a socket another process opened may hold one
int test_domain() { return 1 + static_cast<int>(::getpid() % 100); }

std::string loopback_config() {
  const char* data = std::getenv("TRACKPICK_DATA");
  std::ifstream in(std::filesystem::path(data ? data : "data") / "dds" / "loopback.xml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

BridgeOptions options(int domain) {
  BridgeOptions o;
  o.domain = static_cast<std::uint32_t>(domain);
  o.config = loopback_config();
  o.joint_state_rate_hz = 1000;
  o.joint_names = {"joint_a", "joint_b", "joint_c", "joint_d", "joint_e", "joint_f"};
  o.base_frame = "base_link";
  return o;
}

trackpick::control::LogRecord record(int k) {
  trackpick::control::LogRecord r;
  r.t_ns = 1'000'000'000LL + 10'000'000LL * k;  // 1 s + 10 ms k
  for (int i = 0; i < 6; ++i) {
    r.q[i] = 0.1 * (i + 1) + 0.001 * k;
    r.qd[i] = -0.01 * i;
    r.tau[i] = 2.5 * i - k;
  }
  r.q[6] = 99.0;  // the slot past the arm's joints stays out
  return r;
}

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

std::string peer_path() { return TRACKPICK_FASTDDS_PEER; }

// a 64 x 48 Kinect frame: every byte and every depth different
void test_frame(trackpick::hal::RgbImage& rgb, trackpick::hal::DepthImage& depth) {
  rgb.resize(64, 48);
  for (std::size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = static_cast<std::uint8_t>(i * 7);
  depth.resize(64, 48);
  for (std::size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = 0.5f + 0.001f * i;
}

TEST(DdsBridge, JointStatesReachAFastDdsSubscriberAsSensorMsgsJointState) {
  const int domain = test_domain();
  CellBridge bridge(options(domain));
  PeerProcess peer({peer_path(), std::to_string(domain)});
  // volatile: the samples before the match are not delivered; publish until one arrives
  std::string line;
  int k = 0;
  for (; k < 1000 && line.empty(); ++k) {
    const auto r = record(k);
    bridge.on_records(&r, 1);
    line = peer.wait_line("JOINTS", 0.01);
  }
  ASSERT_FALSE(line.empty()) << "no joint state reached the Fast DDS subscriber";
  const std::vector<std::string> w = words(line);
  ASSERT_EQ(w.size(), 6u + 3 * 6);
  EXPECT_EQ(w[3], "base_link");
  EXPECT_EQ(w[4], "6");
  EXPECT_EQ(w[5], "joint_a,joint_b,joint_c,joint_d,joint_e,joint_f");
  // the stamp names the record: its values are that record's, bit for bit through the text
  const long long t_ns = std::stoll(w[1]) * 1'000'000'000LL + std::stoll(w[2]);
  const int kr = static_cast<int>((t_ns - 1'000'000'000LL) / 10'000'000LL);
  ASSERT_GE(kr, 0);
  ASSERT_LT(kr, k);
  const auto r = record(kr);
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(std::stod(w[6 + i]), r.q[i]) << "position " << i;
    EXPECT_DOUBLE_EQ(std::stod(w[12 + i]), r.qd[i]) << "velocity " << i;
    EXPECT_DOUBLE_EQ(std::stod(w[18 + i]), r.tau[i]) << "effort " << i;
  }
  EXPECT_GT(bridge.joint_states_written(), 0u);
}

// rt/tf: the arm's link frames as a TF tree has them, each relative to its parent, the chain
// ending at the record's measured tool pose
TEST(DdsBridge, TheArmsLinkFramesReachAFastDdsSubscriberAsATfTree) {
  const int domain = test_domain();
  BridgeOptions o = options(domain);
  const char* data = std::getenv("TRACKPICK_DATA");
  o.arm = std::make_shared<const trackpick::robot::RobotModel>(trackpick::robot::load_robot(
      (std::filesystem::path(data ? data : "data") / "robot" / "iceira_arm_one.yaml").string()));
  o.joint_names.clear();
  for (const auto& j : o.arm->joints) o.joint_names.push_back(j.name);
  CellBridge bridge(o);
  PeerProcess peer({peer_path(), std::to_string(domain)});
  auto r = record(3);
  r.q[6] = 0.4;
  const Eigen::Quaterniond q_tool(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const double tool[7] = {0.31, -0.12, 0.44, q_tool.w(), q_tool.x(), q_tool.y(), q_tool.z()};
  std::copy(tool, tool + 7, r.tool_pose);
  std::string line;
  for (int k = 0; k < 500 && line.empty(); ++k) {
    bridge.on_records(&r, 1);
    r.t_ns += 10'000'000;
    line = peer.wait_line("TF", 0.02);
  }
  ASSERT_FALSE(line.empty()) << "no rt/tf message reached the Fast DDS subscriber";
  const std::vector<std::string> w = words(line);
  const std::size_t hops = static_cast<std::size_t>(o.arm->dof()) + 1;  // base .. flange, tool
  ASSERT_EQ(std::stoul(w[1]), hops);
  ASSERT_EQ(w.size(), 2 + hops * 11);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::string parent = "base_link";
  for (std::size_t i = 0; i < hops; ++i) {
    const std::size_t b = 2 + i * 11;
    EXPECT_EQ(w[b + 2], parent) << "hop " << i << " is not relative to the one before";
    parent = w[b + 3];
    const Eigen::Vector3d p(std::stod(w[b + 4]), std::stod(w[b + 5]), std::stod(w[b + 6]));
    const Eigen::Quaterniond q(std::stod(w[b + 10]), std::stod(w[b + 7]), std::stod(w[b + 8]),
                               std::stod(w[b + 9]));
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    T = T * Eigen::Translation3d(p) * q;
  }
  EXPECT_EQ(parent, "tool");
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(tool[0], tool[1], tool[2])).norm(), 0, 1e-9);
  EXPECT_NEAR(Eigen::Quaterniond(T.rotation()).angularDistance(q_tool), 0, 1e-9);
  EXPECT_GT(bridge.tf_written(), 0u);
}

TEST(DdsBridge, TheRateLimitKeepsOneJointStatePerPeriod) {
  BridgeOptions o = options(test_domain());
  o.joint_state_rate_hz = 50;  // one per 20 ms of the records' time
  CellBridge bridge(o);
  std::vector<trackpick::control::LogRecord> rs;
  for (int k = 0; k < 100; ++k) rs.push_back(record(k));  // 1 s of records 10 ms apart
  bridge.on_records(rs.data(), rs.size());
  EXPECT_EQ(bridge.joint_states_written(), 50u);
}

TEST(DdsBridge, DetectionsReachAFastDdsSubscriber) {
  const int domain = test_domain();
  CellBridge bridge(options(domain));
  PeerProcess peer({peer_path(), std::to_string(domain)});
  trackpick::record::DetectionRecord d;
  d.type = "hub";
  d.stable_pose = 1;
  d.confidence = 0.97;
  d.T_base_part.translate(Eigen::Vector3d(0.1, 0.4, 0.3));
  d.T_base_part.rotate(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  d.chosen = true;
  trackpick::record::DetectionRecord u;
  u.type = "unknown";
  std::string line;
  for (int k = 0; k < 500 && line.empty(); ++k) {
    bridge.on_detections(2'500'000'000ULL, "base", 7, 2, {d, u});
    line = peer.wait_line("DETECTIONS", 0.02);
  }
  ASSERT_FALSE(line.empty()) << "no detections reached the Fast DDS subscriber";
  const std::vector<std::string> w = words(line);
  ASSERT_EQ(w.size(), 6u + 2 * 11);
  EXPECT_EQ(w[1], "2");
  EXPECT_EQ(w[2], "500000000");
  EXPECT_EQ(w[3], "7");
  EXPECT_EQ(w[4], "2");
  EXPECT_EQ(w[5], "2");
  EXPECT_EQ(w[6], "hub");
  EXPECT_EQ(w[7], "1");
  EXPECT_DOUBLE_EQ(std::stod(w[8]), 0.97);
  EXPECT_DOUBLE_EQ(std::stod(w[9]), 0.1);
  EXPECT_DOUBLE_EQ(std::stod(w[10]), 0.4);
  EXPECT_DOUBLE_EQ(std::stod(w[11]), 0.3);
  EXPECT_NEAR(std::stod(w[14]), std::sin(0.25), 1e-12);  // qz
  EXPECT_NEAR(std::stod(w[15]), std::cos(0.25), 1e-12);  // qw
  EXPECT_EQ(w[16], "1");
  EXPECT_EQ(w[17], "unknown");
  EXPECT_EQ(w[27], "0");
}

unsigned long long checksum(const std::uint8_t* b, std::size_t n) {
  unsigned long long sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += b[i] * (i % 251 + 1);
  return sum;
}

TEST(DdsBridge, KinectImagesReachAFastDdsSubscriberAsSensorMsgsImage) {
  const int domain = test_domain();
  CellBridge bridge(options(domain));
  PeerProcess peer({peer_path(), std::to_string(domain)});
  trackpick::hal::RgbImage rgb;
  trackpick::hal::DepthImage depth;
  test_frame(rgb, depth);
  std::string rgb_line, depth_line;
  for (int k = 0; k < 500 && (rgb_line.empty() || depth_line.empty()); ++k) {
    bridge.on_camera_frame("kinect", 3'000'000'000ULL, "kinect", trackpick::hal::Intrinsics{}, rgb,
                           &depth);
    for (std::string l = peer.wait_line("IMAGE", 0.02); !l.empty();
         l = peer.wait_line("IMAGE", 0.001))
      (l.find("rt/kinect/rgb") != std::string::npos ? rgb_line : depth_line) = l;
  }
  ASSERT_FALSE(rgb_line.empty()) << "no RGB image reached the Fast DDS subscriber";
  ASSERT_FALSE(depth_line.empty()) << "no depth image reached the Fast DDS subscriber";
  const auto wr = words(rgb_line), wd = words(depth_line);
  ASSERT_EQ(wr.size(), 12u);
  ASSERT_EQ(wd.size(), 12u);
  EXPECT_EQ(wr[2] + " " + wr[3] + " " + wr[4], "3 0 kinect");
  EXPECT_EQ(wr[5] + " " + wr[6] + " " + wr[7] + " " + wr[9], "48 64 rgb8 192");
  EXPECT_EQ(std::stoull(wr[10]), rgb.data.size());
  EXPECT_EQ(std::stoull(wr[11]), checksum(rgb.data.data(), rgb.data.size()));
  EXPECT_EQ(wd[5] + " " + wd[6] + " " + wd[7] + " " + wd[8] + " " + wd[9], "48 64 32FC1 0 256");
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(depth.data.data());
  EXPECT_EQ(std::stoull(wd[11]), checksum(bytes, depth.data.size() * sizeof(float)));
}

TEST(DdsBridge, TheKinectsCloudAndCameraInfoReachAFastDdsSubscriber) {
  const int domain = test_domain();
  BridgeOptions o = options(domain);
  o.point_cloud_stride = 2;
  CellBridge bridge(o);
  PeerProcess peer({peer_path(), std::to_string(domain)});
  trackpick::hal::Intrinsics K;
  K.fx = 80;
  K.fy = 82;
  K.cx = 31.5;
  K.cy = 23.5;
  K.width = 64;
  K.height = 48;
  trackpick::hal::RgbImage rgb;
  trackpick::hal::DepthImage depth;
  test_frame(rgb, depth);
  depth.data[0] = 0.0f;  // an invalid pixel: NaN in the cloud, which is then not dense
  std::string cloud, info;
  for (int k = 0; k < 500 && (cloud.empty() || info.empty()); ++k) {
    bridge.on_camera_frame("kinect", 3'000'000'000ULL, "kinect", K, rgb, &depth);
    for (std::string l = peer.wait_line("C", 0.02); !l.empty(); l = peer.wait_line("C", 0.001))
      (l.rfind("CLOUD", 0) == 0 ? cloud : info) = l;
  }
  ASSERT_FALSE(cloud.empty()) << "no point cloud reached the Fast DDS subscriber";
  ASSERT_FALSE(info.empty()) << "no camera info reached the Fast DDS subscriber";
  EXPECT_GE(bridge.point_clouds_written(), 1u);
  const auto wc = words(cloud), wi = words(info);
  ASSERT_EQ(wc.size(), 15u) << cloud;
  EXPECT_EQ(wc[1] + " " + wc[2] + " " + wc[3] + " " + wc[4] + " " + wc[5], "3 0 kinect 24 32");
  EXPECT_EQ(wc[6], "x:0:7:1,y:4:7:1,z:8:7:1,rgb:12:7:1,");
  EXPECT_EQ(wc[7] + " " + wc[8] + " " + wc[9] + " " + wc[10], "16 512 0 12288");
  // row 3, column 5 of the cloud: pixel (10, 6), back-projected through K
  const float z = depth.data[6 * 64 + 10];
  EXPECT_NEAR(std::stod(wc[13]), z, 1e-6);
  EXPECT_NEAR(std::stod(wc[11]), (10 - K.cx) / K.fx * z, 1e-6);
  EXPECT_NEAR(std::stod(wc[12]), (6 - K.cy) / K.fy * z, 1e-6);
  const std::uint8_t* c = &rgb.data[(6 * 64 + 10) * 3];
  EXPECT_EQ(std::stoul(wc[14]), (std::uint32_t{c[0]} << 16) | (std::uint32_t{c[1]} << 8) | c[2]);
  ASSERT_EQ(wi.size(), 30u) << info;
  EXPECT_EQ(wi[1] + " " + wi[5] + " " + wi[6] + " " + wi[7] + " " + wi[8],
            "rt/kinect/camera_info 48 64 plumb_bob 5");
  EXPECT_EQ(std::stod(wi[9]), 80.0);   // k[0] fx
  EXPECT_EQ(std::stod(wi[11]), 31.5);  // k[2] cx
  EXPECT_EQ(std::stod(wi[13]), 82.0);  // k[4] fy
  EXPECT_EQ(std::stod(wi[24]), 23.5);  // p[6] cy
}

TEST(DdsBridge, ACommandFromFastDdsReachesTheHandler) {
  const int domain = test_domain();
  CellBridge bridge(options(domain));
  std::mutex m;
  std::vector<CellCommand> got;
  bridge.set_command_handler([&](const CellCommand& c) {
    std::lock_guard<std::mutex> lock(m);
    got.push_back(c);
  });
  PeerProcess peer({peer_path(), std::to_string(domain)});
  for (int k = 0; k < 100; ++k) {
    peer.send("send speed 0.125");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::lock_guard<std::mutex> lock(m);
    if (!got.empty()) break;
  }
  std::lock_guard<std::mutex> lock(m);
  ASSERT_FALSE(got.empty()) << "no command from the Fast DDS publisher";
  EXPECT_EQ(got.front().command, "speed");
  EXPECT_DOUBLE_EQ(got.front().value, 0.125);
  EXPECT_EQ(bridge.commands_taken(), got.size());
}

TEST(DdsBridge, BadOptionsAreRefusedWithTheReason) {
  BridgeOptions o = options(test_domain());
  o.domain = 240;
  try {
    CellBridge b(o);
    FAIL() << "domain 240 taken";
  } catch (const trackpick::Error& e) {
    EXPECT_NE(std::string(e.what()).find("domain 240"), std::string::npos) << e.what();
  }
  o = options(test_domain());
  o.joint_names.clear();
  EXPECT_THROW(CellBridge{o}, trackpick::Error);
  o = options(test_domain());
  o.config =
      "<CycloneDDS><Domain><General><NoSuchKey>1</NoSuchKey></General></Domain></CycloneDDS>";
  {
    BridgeOptions bad = options(test_domain());
    bad.point_cloud_stride = 0;
    EXPECT_THROW(CellBridge{bad}, trackpick::Error);
  }
  try {
    CellBridge b(o);
    FAIL() << "a malformed configuration taken";
  } catch (const trackpick::Error& e) {
    EXPECT_NE(std::string(e.what()).find("configuration"), std::string::npos) << e.what();
  }
}

// `trackpick run` of the static job, seed 1, on DDS domain `domain` (loopback), its output in
// dir/run.log
std::string run_on_dds(const std::string& args, int domain, const std::filesystem::path& dir) {
  const char* data = std::getenv("TRACKPICK_DATA");
  return std::string(TRACKPICK_CLI) +
         " run --scenario static --seed 1 --no-report --record-rate 0 " + args + " --out " +
         dir.string() + " --dds " + std::to_string(domain) + " --dds-config " +
         (std::filesystem::path(data) / "dds/loopback.xml").string() + " > " +
         (dir / "run.log").string() + " 2>&1";
}

// the whole job: `trackpick run --dds` publishes the arm's joints and the Kinect's images while
// it runs and obeys a stop command sent by the Fast DDS peer (it ends after the current part)
TEST(DdsBridge, TheRunPublishesItsJointsAndObeysAStopCommand) {
  const int domain = test_domain();
  PeerProcess peer({peer_path(), std::to_string(domain)});
  peer.send("stop-after 250");     // 5 s of the run's cell time at 50 Hz: after the first look
  peer.send("joints-every 1000");  // few lines: the pipe to the test does not fill meanwhile
  const auto dir = trackpick::test::scratch_dir("dds_run");
  const std::string cmd = run_on_dds("--parts 5", domain, dir);
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << cmd;
  EXPECT_EQ(WEXITSTATUS(status), 130) << cmd;  // stopped early, as after Ctrl-C
  // every line the peer printed: the topics' samples come on threads of their own, so a
  // cloud may be printed before the image of its frame
  const std::vector<std::string> lines = peer.read_lines(1.0);
  auto first = [&](const std::string& prefix) {
    for (const std::string& l : lines)
      if (l.rfind(prefix, 0) == 0) return l;
    return std::string();
  };
  const std::string line = first("JOINTS");
  ASSERT_FALSE(line.empty());
  EXPECT_EQ(words(line)[4], "7");  // the iCeiRA arm's seven joints
  const std::string tf = first("TF");
  ASSERT_FALSE(tf.empty());
  EXPECT_EQ(words(tf)[1], "8");  // base -> 7 links -> tool
  // the Kinect frame of the part's look, 640 x 480
  const std::string image = first("IMAGE rt/kinect/rgb");
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(words(image)[5] + " " + words(image)[6], "480 640");
  const std::string cloud = first("CLOUD");  // the same frame as a cloud
  ASSERT_FALSE(cloud.empty());
  EXPECT_EQ(words(cloud)[4] + " " + words(cloud)[5], "240 320");
  std::ifstream in(dir / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_TRUE(summary.at("interrupted").get<bool>());
  EXPECT_LT(summary.at("parts").size(), 5u);
  std::ifstream log(dir / "run.log");
  std::ostringstream l;
  l << log.rdbuf();
  EXPECT_NE(l.str().find("dds: stop command"), std::string::npos);
}

// the whole job begun paused (`--paused`): it holds until the Fast DDS peer sends `start`, caps
// its transfers at the peer's `speed`, and places both parts once started
TEST(DdsBridge, ARunBegunPausedWaitsForTheStartCommandAndTakesTheSpeedCommand) {
  const int domain = test_domain();
  PeerProcess peer({peer_path(), std::to_string(domain)});
  peer.send("send-after 0 speed 0.3");
  peer.send("send-after 400 start 0");  // at least 8 s of the run's cell time (50 Hz)
  peer.send("joints-every 1000");
  const auto dir = trackpick::test::scratch_dir("dds_paused");
  const std::string cmd = run_on_dds("--parts 2 --paused", domain, dir);
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << cmd;
  EXPECT_EQ(WEXITSTATUS(status), 0) << cmd;
  std::ifstream in(dir / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary.at("parts_placed_correct").get<int>(), 2);
  EXPECT_EQ(summary.at("pauses").get<int>(), 1);
  // held from the flow's first step (after the way to the initial point, 2.7 s) until the start
  EXPECT_GE(summary.at("paused_s").get<double>(), 4.0);
  std::ifstream log(dir / "run.log");
  std::ostringstream l;
  l << log.rdbuf();
  EXPECT_NE(l.str().find("dds: speed command: transfers capped at 0.300 m/s"), std::string::npos)
      << l.str();
  EXPECT_NE(l.str().find("dds: start command"), std::string::npos);
  // the first part came after the start (the belt held meanwhile; unpaused it comes at 3.2 s)
  ASSERT_FALSE(summary.at("parts").empty());
  EXPECT_GE(summary.at("parts")[0].at("arrival_s").get<double>(), 8.0);
}

TEST(DdsBridge, APausedRunWithoutDdsIsRefused) {
  const auto dir = trackpick::test::scratch_dir("dds_paused_alone");
  const std::string cmd = std::string(TRACKPICK_CLI) +
                          " run --scenario static --parts 1 --paused --out " + dir.string() +
                          " > " + (dir / "run.log").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_NE(WEXITSTATUS(status), 0);
  std::ifstream log(dir / "run.log");
  std::ostringstream l;
  l << log.rdbuf();
  EXPECT_NE(l.str().find("--paused needs --dds"), std::string::npos) << l.str();
  EXPECT_FALSE(std::filesystem::exists(dir / "summary.json"));
}

}  // namespace
