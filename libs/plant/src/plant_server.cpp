#include "trackpick/plant/plant_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/drivers/arm_stream.hpp"
#include "trackpick/drivers/conveyor_registers.hpp"
#include "trackpick/drivers/register_bytes.hpp"
#include "trackpick/drivers/robotiq_3f_registers.hpp"
#include "trackpick/plant/frame_streams.hpp"
#include "trackpick/plant/modbus_server.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/sim_devices.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::plant {

namespace as = drivers::arm_stream;
namespace rq = drivers::robotiq;
namespace cnv = drivers::conveyor;

namespace {

constexpr std::int64_t kStepNs = 1'000'000;  // the physics step and the stream period

// the status registers a Robotiq 3F shows for the sim gripper's state under `c`
rq::Status gripper_registers(const hal::GripperStatus& s, const hal::GripperCommand& c) {
  rq::Status r;
  r.activated = c.activate;
  r.mode = s.mode;
  r.go = c.go;
  if (!c.activate)
    r.init = rq::InitStatus::kReset;
  else if (!s.activated)
    r.init = rq::InitStatus::kActivating;
  else
    r.init = s.mode_changing ? rq::InitStatus::kModeChanging : rq::InitStatus::kReady;
  r.motion = s.moving            ? rq::MotionStatus::kMoving
             : s.object_detected ? rq::MotionStatus::kStoppedAll
                                 : rq::MotionStatus::kReachedRequest;
  r.fault_code = s.fault ? 0x0D : 0x00;
  for (rq::FingerReading& f : r.fingers) {
    f.object = s.moving            ? rq::FingerStatus::kMoving
               : s.object_detected ? (c.position > s.position ? rq::FingerStatus::kContactClosing
                                                              : rq::FingerStatus::kContactOpening)
                                   : rq::FingerStatus::kAtRequest;
    f.position_request_echo = c.position;
    f.position = s.position;
  }
  return r;
}

std::array<std::uint16_t, rq::kRegisters> gripper_request_registers(const hal::GripperCommand& c) {
  std::array<std::uint8_t, rq::kRequestBytes> bytes{};
  rq::encode_request(c, bytes);
  std::array<std::uint16_t, rq::kRegisters> regs{};
  drivers::bytes_to_registers(bytes, regs);
  return regs;
}

}  // namespace

struct PlantServer::Impl {
  enum class Mode { kIdle, kFollowing, kStopped };

  model::CellConfig cfg;
  PlantOptions opt;
  robot::RobotModel model;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::SimJointGroup> joints;
  std::unique_ptr<ModbusRegisterServer> gripper_server, conveyor_server;
  std::unique_ptr<KinectStream> kinect;
  std::unique_ptr<WebcamStream> webcam;
  int fd = -1;  // the arm's UDP socket
  sockaddr_in client{};
  bool have_client = false;

  Mode mode = Mode::kIdle;
  bool watchdog_latched = false;
  as::Command command;  // the one being followed
  std::uint32_t seq = 0;
  int dof = 0;
  hal::GripperCommand gripper_cmd;
  std::uint16_t edge_count = 0;
  bool beam = false;
  std::uint64_t kinect_seq = 0, webcam_seq = 0;
  hal::RgbdFrame kinect_frame;
  hal::RgbFrame webcam_frame;
  std::int64_t next_idle_frame_ns = 0;
  double next_truth_s = 1.0;
  PlantCounts counts;
  // the stop and hold servo
  Eigen::VectorXd q, qd, tau, q_set, v_set, bias;

  void open_arm_socket(int port);
  void send_state();
  bool take_datagram(bool following);
  void take_command(const as::Command& c, bool following, bool& answered);
  void enter_stop(bool watchdog);
  void step();
  void stop_servo();
  void apply_requests();
  void update_registers();
  void stream_cameras();
  void render_still();
};

void PlantServer::Impl::open_arm_socket(int port) {
  fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw Error("plant: cannot open the arm's UDP socket");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
    throw Error("plant: cannot bind the arm's UDP port 127.0.0.1:" + std::to_string(port) + ": " +
                std::strerror(errno));
}

void PlantServer::Impl::send_state() {
  if (!have_client) return;
  world->arm_state(q, qd, tau);
  as::State s;
  s.dof = dof;
  s.flags = static_cast<std::uint8_t>((mode == Mode::kFollowing ? as::kFlagCommandsAccepted : 0) |
                                      (watchdog_latched ? as::kFlagWatchdogStop : 0));
  s.supported_modes = static_cast<std::uint8_t>(
      as::mode_bit(as::StreamMode::kStop) | as::mode_bit(as::StreamMode::kPosition) |
      as::mode_bit(as::StreamMode::kVelocity) | as::mode_bit(as::StreamMode::kTorque));
  s.sequence = ++seq;
  s.robot_time_ns = world->time_ns();
  for (int j = 0; j < dof; ++j) {
    const auto i = static_cast<std::size_t>(j);
    s.position[i] = q[j];
    s.velocity[i] = qd[j];
    s.torque[i] = tau[j];
  }
  std::array<std::uint8_t, as::kMaxStateBytes> buf{};
  const int n = as::encode_state(s, buf);
  (void)::sendto(fd, buf.data(), static_cast<std::size_t>(n), MSG_DONTWAIT,
                 reinterpret_cast<const sockaddr*>(&client), sizeof client);
}

// one datagram from the socket, if any; true when it was a command answering the newest state
// while following (the step may go on)
bool PlantServer::Impl::take_datagram(bool following) {
  std::array<std::uint8_t, as::kMaxCommandBytes + 1> buf{};
  sockaddr_in from{};
  socklen_t len = sizeof from;
  const ssize_t n = ::recvfrom(fd, buf.data(), buf.size(), MSG_DONTWAIT,
                               reinterpret_cast<sockaddr*>(&from), &len);
  if (n <= 0) return false;
  as::Command c;
  if (as::parse_command(std::span(buf.data(), static_cast<std::size_t>(n)), c) !=
          as::ParseResult::kOk ||
      c.dof != dof)
    return false;  // not ours, or malformed: a robot controller ignores it
  if (!have_client || from.sin_port != client.sin_port) {
    spdlog::info("plant: arm client at port {}", ntohs(from.sin_port));
    client = from;
    have_client = true;
  }
  bool answered = false;
  take_command(c, following, answered);
  return answered;
}

void PlantServer::Impl::take_command(const as::Command& c, bool following, bool& answered) {
  if (c.mode == as::StreamMode::kStop) {
    watchdog_latched = false;  // the acknowledgement
    if (mode == Mode::kFollowing) enter_stop(false);
    return;
  }
  if (watchdog_latched) return;                      // no motion until the stop is acknowledged
  if (following && c.state_sequence != seq) return;  // answers an older state: stale
  command = c;
  if (mode != Mode::kFollowing) spdlog::info("plant: following the client's commands");
  mode = Mode::kFollowing;
  answered = true;
}

void PlantServer::Impl::enter_stop(bool watchdog) {
  world->arm_state(q, qd, tau);
  q_set = q;
  v_set = qd;
  mode = Mode::kStopped;
  if (watchdog) {
    watchdog_latched = true;
    ++counts.watchdog_stops;
    spdlog::warn("plant: no command within {:.3f} s: controlled stop (watchdog)",
                 opt.command_timeout_s);
  }
}

// computed torque on the sim's mass matrix and bias forces towards a set-point that brakes at
// the stop deceleration and then holds
void PlantServer::Impl::stop_servo() {
  const double dt = world->timestep_s();
  const double a_max = opt.stop_deceleration_radps2;
  const double w = opt.hold_bandwidth_radps;
  world->arm_state(q, qd, tau);
  for (int j = 0; j < dof; ++j) {
    const double dv = std::min(std::abs(v_set[j]), a_max * dt);
    v_set[j] -= std::copysign(dv, v_set[j]);
    q_set[j] += v_set[j] * dt;
  }
  const Eigen::VectorXd a = w * w * (q_set - q) + 2.0 * w * (v_set - qd);
  world->arm_bias_torque(bias);
  (void)world->set_arm_torque(world->arm_mass_matrix() * a + bias);
}

void PlantServer::Impl::apply_requests() {
  if (gripper_server->writes() > 0) {
    std::array<std::uint16_t, rq::kRegisters> regs{};
    gripper_server->holding(regs);
    std::array<std::uint8_t, rq::kRequestBytes> bytes{};
    drivers::registers_to_bytes(regs, bytes);
    if (rq::parse_request(bytes, gripper_cmd) == rq::ParseResult::kOk)
      world->set_gripper_command(gripper_cmd);
  }
  if (conveyor_server->writes() > 0) {
    std::array<std::uint16_t, cnv::kRequestRegisters> regs{};
    conveyor_server->holding(regs);
    std::array<std::uint8_t, cnv::kRequestBytes> bytes{};
    drivers::registers_to_bytes(regs, bytes);
    cnv::Request r;
    if (cnv::parse_request(bytes, r) == cnv::ParseResult::kOk)
      world->set_belt_speed(r.run ? 1e-3 * r.speed_mmps : 0.0);
  }
}

void PlantServer::Impl::update_registers() {
  {
    std::array<std::uint8_t, rq::kStatusBytes> bytes{};
    rq::encode_status(gripper_registers(world->gripper_status(), gripper_cmd), bytes);
    std::array<std::uint16_t, rq::kRegisters> regs{};
    drivers::bytes_to_registers(bytes, regs);
    gripper_server->set_input(regs);
  }
  const bool b = world->beam_blocked();
  if (b != beam) ++edge_count;
  beam = b;
  cnv::Reply r;
  r.running = world->belt_speed_command() > 0.0;
  r.beam_blocked = b;
  r.speed_mmps = static_cast<std::uint16_t>(
      std::clamp(std::lround(std::abs(world->belt_speed()) * 1e3), 0L, 65535L));
  r.encoder_counts = static_cast<std::uint32_t>(world->encoder_counts());
  r.edge_count = edge_count;
  std::array<std::uint8_t, cnv::kReplyBytes> bytes{};
  cnv::encode_reply(r, bytes);
  std::array<std::uint16_t, cnv::kReplyRegisters> regs{};
  drivers::bytes_to_registers(bytes, regs);
  conveyor_server->set_input(regs);
}

void PlantServer::Impl::stream_cameras() {
  if (world->latest_rgbd(kinect_frame, kinect_seq)) {
    kinect_seq = kinect_frame.sequence;
    kinect->post(kinect_frame, world->time_s());
  }
  if (world->latest_rgb(sim::CameraId::kWebcam, webcam_frame, webcam_seq)) {
    webcam_seq = webcam_frame.sequence;
    webcam->post(webcam_frame.rgb);
  }
}

// the cell standing still before it starts: the cameras show the same view at their rate
void PlantServer::Impl::render_still() {
  const std::int64_t now = monotonic_ns();
  if (now < next_idle_frame_ns) return;
  next_idle_frame_ns = now + 33'333'333;
  if (kinect_frame.rgb.data.empty()) {  // one Kinect frame (its device timestamp is the time)
    hal::DepthImage raw;
    world->render(sim::CameraId::kKinect, &kinect_frame.rgb, &raw, &kinect_frame.depth);
    world->render(sim::CameraId::kWebcam, &webcam_frame.rgb, nullptr, nullptr);
    kinect->post(kinect_frame, world->time_s());
  }
  webcam->post(webcam_frame.rgb);  // the webcam reader needs a stream to open
}

void PlantServer::Impl::step() {
  apply_requests();
  if (mode == Mode::kFollowing) {
    hal::JointCommand& jc = joints->command();
    for (int j = 0; j < dof; ++j) {
      const auto i = static_cast<std::size_t>(j);
      jc.position[j] = command.value[i];
      jc.velocity[j] =
          command.mode == as::StreamMode::kPosition ? command.velocity_ff[i] : command.value[i];
      jc.torque[j] = command.value[i];
    }
    jc.mode = command.mode == as::StreamMode::kPosition   ? hal::CommandMode::kPosition
              : command.mode == as::StreamMode::kVelocity ? hal::CommandMode::kVelocity
                                                          : hal::CommandMode::kTorque;
    (void)joints->write(world->time_ns(), world->timestep_s());
    ++counts.commands;
  } else {
    stop_servo();
  }
  world->step();
  (void)joints->read(world->time_ns(), world->timestep_s());
  ++counts.steps;
  update_registers();
  stream_cameras();
}

PlantServer::PlantServer(model::CellConfig cell, const drivers::DevicesConfig& devices,
                         PlantOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (devices.arm != "udp_stream" || devices.gripper != "robotiq_modbus" ||
      devices.conveyor != "modbus_plc" || devices.kinect != "libfreenect" ||
      devices.webcam != "v4l2")
    throw ConfigError(cell.source, "devices",
                      "the plant serves every device: the devices: section must name udp_stream, "
                      "robotiq_modbus, modbus_plc, libfreenect and v4l2");
  if (options.seed != 0) cell.seed = options.seed;
  if (options.kinect_dir.empty()) throw Error("plant: no directory for the Kinect recording");
  if (!(options.command_timeout_s > 0)) throw Error("plant: the command time-out must be positive");
  m.cfg = std::move(cell);
  m.opt = std::move(options);
  if (m.cfg.robot_file.empty())
    throw ConfigError(m.cfg.source, "robot.file", "the plant needs an arm (robot.file is empty)");
  m.model = robot::load_robot((std::filesystem::path(m.cfg.data_dir) / m.cfg.robot_file).string());
  m.dof = m.model.dof();
  if (m.dof != devices.arm_udp.dof)
    throw ConfigError(m.cfg.source, "devices.arm.dof",
                      "the arm has " + std::to_string(m.dof) +
                          " joints, the devices: section says " +
                          std::to_string(devices.arm_udp.dof));
  m.world = std::make_unique<sim::World>(
      m.cfg, sim::arm_description(m.model, m.cfg.robot_rotor_inertia_kgm2), true);
  if (m.opt.parts > 0) m.world->set_spawn_limit(m.opt.parts);
  m.joints = std::make_unique<sim::SimJointGroup>(*m.world);
  if (m.joints->configure() != hal::Result::kOk || m.joints->activate() != hal::Result::kOk)
    throw Error("plant: cannot bring up the sim arm");
  m.q = m.qd = m.tau = Eigen::VectorXd::Zero(m.dof);  // (arm_state() fills, never sizes)
  m.world->arm_state(m.q, m.qd, m.tau);
  m.q_set = m.q;
  m.v_set = Eigen::VectorXd::Zero(m.dof);
  m.bias = Eigen::VectorXd::Zero(m.dof);
  m.world->set_camera_streaming(sim::CameraId::kKinect, true);
  m.world->set_camera_streaming(sim::CameraId::kWebcam, true);

  // power-on: the gripper activated and open in basic mode (the cell's boot sequence), the belt
  // as the cell file says
  m.gripper_cmd.activate = true;
  m.gripper_cmd.mode = hal::GripperMode::kBasic;
  m.gripper_cmd.position = 0;
  m.gripper_cmd.go = true;
  m.world->set_gripper_command(m.gripper_cmd);
  cnv::Request belt;
  belt.run = m.cfg.conveyor.start_running;
  belt.speed_mmps = cnv::speed_register(m.cfg.conveyor.initial_speed_mps);
  if (belt.run) m.world->set_belt_speed(m.cfg.conveyor.initial_speed_mps);
  std::array<std::uint8_t, cnv::kRequestBytes> belt_bytes{};
  cnv::encode_request(belt, belt_bytes);
  std::array<std::uint16_t, cnv::kRequestRegisters> belt_regs{};
  drivers::bytes_to_registers(belt_bytes, belt_regs);
  const auto grip_regs = gripper_request_registers(m.gripper_cmd);

  m.open_arm_socket(devices.arm_udp.port);
  m.gripper_server = std::make_unique<ModbusRegisterServer>(
      "gripper", devices.gripper_robotiq.link.port, grip_regs, rq::kRegisters);
  m.conveyor_server = std::make_unique<ModbusRegisterServer>(
      "conveyor", devices.conveyor_modbus.link.port, belt_regs, cnv::kReplyRegisters);
  m.update_registers();
  m.kinect = std::make_unique<KinectStream>(m.opt.kinect_dir);
  const model::CameraConfig& wc = m.cfg.camera("webcam");
  m.webcam =
      std::make_unique<WebcamStream>(devices.webcam_v4l2.source, wc.width, wc.height, wc.rate_hz);
  if (!m.opt.out_dir.empty()) std::filesystem::create_directories(m.opt.out_dir);
}

PlantServer::~PlantServer() {
  if (impl_->fd >= 0) ::close(impl_->fd);
}

PlantCounts PlantServer::counts() const {
  PlantCounts c = impl_->counts;
  c.kinect_frames = impl_->kinect->written();
  c.webcam_frames = impl_->webcam->written();
  c.time_s = impl_->world->time_s();
  return c;
}

void PlantServer::run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  std::int64_t next_ns = monotonic_ns();
  while (!stop.load(std::memory_order_relaxed)) {
    m.send_state();
    if (m.mode == Impl::Mode::kFollowing) {
      // lockstep: the step waits for the command answering this state
      const std::int64_t deadline =
          monotonic_ns() + static_cast<std::int64_t>(m.opt.command_timeout_s * 1e9);
      bool answered = false;
      while (!answered && m.mode == Impl::Mode::kFollowing) {
        const std::int64_t left = deadline - monotonic_ns();
        if (left <= 0) {
          m.enter_stop(true);
          break;
        }
        pollfd p{m.fd, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left / 1'000'000 + 1, 50))) > 0)
          answered = m.take_datagram(true);
        if (stop.load(std::memory_order_relaxed)) break;
      }
    } else {
      // not started or stopped: a 1 ms tick of real time, taking commands meanwhile
      while (monotonic_ns() < next_ns + kStepNs) {
        pollfd p{m.fd, POLLIN, 0};
        if (::poll(&p, 1, 1) > 0) (void)m.take_datagram(false);
        if (m.mode == Impl::Mode::kFollowing) break;
      }
    }
    if (m.mode == Impl::Mode::kIdle)
      m.render_still();
    else
      m.step();
    // never faster than the wall clock
    next_ns += kStepNs;
    const std::int64_t now = monotonic_ns();
    if (next_ns > now)
      std::this_thread::sleep_for(std::chrono::nanoseconds(next_ns - now));
    else if (now - next_ns > 20 * kStepNs)
      next_ns = now;  // behind (the client or the machine is slow): do not race to catch up
    if (m.world->time_s() >= m.next_truth_s) {
      m.next_truth_s += 1.0;
      write_truth();
    }
  }
  write_truth();
}

void PlantServer::write_truth() const {
  const Impl& m = *impl_;
  if (m.opt.out_dir.empty()) return;
  const sim::World& w = *m.world;
  nlohmann::json j;
  j["time_s"] = w.time_s();
  j["seed"] = m.cfg.seed;
  j["parts_fed"] = w.counters().spawned;
  j["parts_missed"] = w.counters().missed;
  j["collisions"] = w.collision_episodes();
  j["part_contacts"] = w.part_contact_episodes();
  nlohmann::json placements = nlohmann::json::array();
  for (const sim::PlacementEvent& e : w.placements()) {
    nlohmann::json p;
    p["part"] = e.part;
    p["type"] = w.part_types()[static_cast<std::size_t>(e.type)].name;
    p["platform"] = e.platform >= 0 && e.platform < static_cast<int>(m.cfg.platforms.size())
                        ? m.cfg.platforms[static_cast<std::size_t>(e.platform)].name
                        : std::string();
    p["time_s"] = e.time_s;
    placements.push_back(std::move(p));
  }
  j["placements"] = std::move(placements);
  const PlantCounts c = counts();
  j["steps"] = c.steps;
  j["commands"] = c.commands;
  j["watchdog_stops"] = c.watchdog_stops;
  j["kinect_frames"] = c.kinect_frames;
  j["webcam_frames"] = c.webcam_frames;
  const std::filesystem::path out = std::filesystem::path(m.opt.out_dir) / "truth.json";
  const std::filesystem::path tmp = out.string() + ".tmp";
  {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
    if (!f) throw Error("plant: cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, out);
}

}  // namespace trackpick::plant
