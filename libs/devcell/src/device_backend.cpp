#include "trackpick/devcell/device_backend.hpp"

#include <cmath>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "trackpick/cell/camera_extrinsics.hpp"
#include "trackpick/cell/cell_obstacles.hpp"
#include "trackpick/cell/lockstep_skill.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/executive.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/devcell/cell_clock.hpp"
#include "trackpick/drivers/udp_joint_group.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::devcell {

hal::Intrinsics nominal_intrinsics(const model::CameraConfig& c) {
  hal::Intrinsics K;
  K.width = c.width;
  K.height = c.height;
  K.fy = 0.5 * c.height / std::tan(0.5 * c.fovy_deg * M_PI / 180.0);
  K.fx = K.fy;
  K.cx = 0.5 * (c.width - 1);
  K.cy = 0.5 * (c.height - 1);
  return K;
}

Pose nominal_mounting(const model::CameraConfig& c) {
  const Eigen::Vector3d z = (c.look_at - c.position).normalized();
  Eigen::Vector3d x = z.cross(c.up);
  if (x.norm() < 1e-6) x = z.unitOrthogonal();
  x.normalize();
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = c.position;
  return T;
}

struct DeviceBackend::Impl : control::LockstepPlant {
  model::CellConfig cfg;
  drivers::DevicesConfig devices;
  robot::RobotModel model;
  drivers::RealDevices real;
  drivers::UdpJointGroup* arm = nullptr;
  CellClock clock;
  std::unique_ptr<CellTimeConveyor> conveyor;
  std::unique_ptr<CellTimeRgbdCamera> kinect;
  std::unique_ptr<CellTimeRgbCamera> webcam;
  cell::CameraExtrinsics extrinsics;
  std::unique_ptr<control::HalJointIo> io;
  std::unique_ptr<control::StopSkill> stop;
  std::unique_ptr<control::Logger> logger;
  std::unique_ptr<control::ControlCore> core;
  std::unique_ptr<control::PassiveSkills> passive;
  std::unique_ptr<control::Executive> exec;
  const char* fault_device = nullptr;  // the first device found in fault (latched)
  const hal::Device* fault_source = nullptr;
  bool finished = false;

  // after each control cycle: the conveyor's cycle, then wait for the robot's next state
  // (it answers our command; read by the next cycle)
  void advance(std::int64_t /*dt_ns*/) noexcept override {
    const std::int64_t t = clock.now_ns();
    (void)conveyor->write(t, 1e-3);
    (void)conveyor->read(t, 1e-3);
    if (arm->state() == hal::State::kActive) {
      const hal::JointState& s = arm->state_measured();
      clock.record(s.stamp_ns, arm->robot_state().robot_time_ns);
    }
    check_devices();
    if (fault_device == nullptr) (void)arm->wait_readable(devices.arm_udp.watchdog_s);
  }

  void check_devices() noexcept {
    if (fault_device != nullptr) return;
    const std::pair<const char*, const hal::Device*> all[] = {{"arm", arm},
                                                              {"gripper", real.gripper.get()},
                                                              {"conveyor", conveyor.get()},
                                                              {"kinect", kinect.get()},
                                                              {"webcam", webcam.get()}};
    for (const auto& [name, d] : all)
      if (d->state() == hal::State::kFault) {
        fault_device = name;
        fault_source = d;
        return;
      }
  }

  void throw_if_faulted() const {
    if (fault_device == nullptr) return;
    throw Error(std::string("real devices: ") + fault_device +
                " fault: " + fault_source->fault_message());
  }

  void cycles(std::uint64_t n) {
    for (std::uint64_t i = 0; i < n; ++i) {
      exec->run_lockstep(1, this);
      throw_if_faulted();
    }
  }

  void bring_up(hal::Device& d, const char* name) {
    if (d.configure() != hal::Result::kOk || d.activate() != hal::Result::kOk)
      throw Error(std::string("real devices: ") + name + ": " + d.fault_message());
    spdlog::info("real devices: {} active", name);
  }
};

DeviceBackend::DeviceBackend(model::CellConfig config, drivers::DevicesConfig devices,
                             const cell::BackendRequest& request)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = std::move(config);
  if (devices.arm != "udp_stream" || devices.gripper != "robotiq_modbus" ||
      devices.conveyor != "modbus_plc" || devices.kinect != "libfreenect" ||
      devices.webcam != "v4l2")
    throw ConfigError(m.cfg.source, "devices",
                      "a cell on real devices needs every device real (a simulated device needs "
                      "the simulated cell: leave the devices: section out)");
  if (m.cfg.robot_file.empty())
    throw ConfigError(m.cfg.source, "robot.file", "the cell needs an arm (robot.file is empty)");
  m.model = robot::load_robot((std::filesystem::path(m.cfg.data_dir) / m.cfg.robot_file).string());
  if (m.model.dof() != devices.arm_udp.dof)
    throw ConfigError(m.cfg.source, "devices.arm.dof",
                      "the robot model has " + std::to_string(m.model.dof()) +
                          " joints, the devices: section " + std::to_string(devices.arm_udp.dof));
  // the cameras as the cell file describes them (the drivers' defaults are the stock lenses)
  devices.kinect_freenect.intrinsics = nominal_intrinsics(m.cfg.camera("kinect"));
  devices.webcam_v4l2.intrinsics = nominal_intrinsics(m.cfg.camera("webcam"));
  m.devices = devices;
  m.real = drivers::make_devices(m.devices);
  m.arm = static_cast<drivers::UdpJointGroup*>(m.real.arm.get());

  m.bring_up(*m.arm, "arm");
  m.clock.record(m.arm->state_measured().stamp_ns, m.arm->robot_state().robot_time_ns);
  m.bring_up(*m.real.gripper, "gripper");
  {  // the boot sequence: activated, open in basic mode
    hal::GripperCommand& g = m.real.gripper->command();
    g.activate = true;
    g.mode = hal::GripperMode::kBasic;
    g.position = 0;
    g.speed = 255;
    g.force = 128;
    g.go = true;
    (void)m.real.gripper->write(0, 1e-3);
  }
  m.bring_up(*m.real.conveyor, "conveyor");
  m.conveyor = std::make_unique<CellTimeConveyor>(*m.real.conveyor, m.clock);
  if (m.cfg.conveyor.start_running) {
    (void)m.conveyor->set_speed(m.cfg.conveyor.initial_speed_mps);
    m.conveyor->start();
  }
  m.bring_up(*m.real.kinect, "kinect");
  m.kinect = std::make_unique<CellTimeRgbdCamera>(*m.real.kinect, m.clock);
  m.bring_up(*m.real.webcam, "webcam");
  m.webcam = std::make_unique<CellTimeRgbCamera>(*m.real.webcam, m.clock);

  {  // the mountings: the calibration files when the cell file names them, else the drawing's
    cell::CameraExtrinsics nominal;
    nominal.T_base_kinect =
        m.model.T_world_base.inverse() * nominal_mounting(m.cfg.camera("kinect"));
    nominal.T_flange_webcam = nominal_mounting(m.cfg.camera("webcam"));
    m.extrinsics = cell::load_camera_extrinsics(m.cfg, nominal);
  }

  // the control core: the tuning of the simulated arm (the plant server's; a real arm needs its
  // own), the cell's obstacles
  const std::string safety =
      (std::filesystem::path(m.cfg.data_dir) / "control" / "safety.yaml").string();
  control::ControlCoreConfig cc = control::load_core_config(m.model, safety);
  control::set_controller_bandwidth(cc.controller, cell::kSimArmBandwidthRadps,
                                    cell::kSimArmIntegralCornerRadps);
  cc.safety.obstacles = cell::cell_obstacles(m.cfg, m.model.T_world_base);
  control::HalJointIoConfig io_config;
  io_config.mode = control::parse_command_mode(m.cfg.robot_command_mode);
  m.io = std::make_unique<control::HalJointIo>(*m.arm, io_config);
  m.stop = std::make_unique<control::StopSkill>(control::JointMotionLimits::from_model(m.model));
  if (!request.out_dir.empty()) {
    std::filesystem::create_directories(request.out_dir);
    m.logger = std::make_unique<control::Logger>(
        (std::filesystem::path(request.out_dir) / "control.tplog").string());
  }
  m.core = std::make_unique<control::ControlCore>(m.model, cc, *m.io, *m.stop, m.logger.get());
  m.core->attach_gripper(m.real.gripper.get());
  m.passive = std::make_unique<control::PassiveSkills>(m.model, *m.core);
  control::ExecutiveConfig ec;
  ec.request_realtime = false;  // lockstep with the robot's states
  ec.lock_memory = false;
  m.exec = std::make_unique<control::Executive>(*m.core, m.passive.get(), m.logger.get(), ec);
  (void)m.conveyor->read(m.clock.now_ns(), 1e-3);
}

DeviceBackend::~DeviceBackend() {
  try {
    finish();
  } catch (...) {  // a destructor must not throw
  }
}

const robot::RobotModel& DeviceBackend::model() const { return impl_->model; }
control::ControlCore& DeviceBackend::core() { return *impl_->core; }
hal::Gripper& DeviceBackend::gripper() { return *impl_->real.gripper; }
hal::Conveyor& DeviceBackend::conveyor() { return *impl_->conveyor; }
hal::RgbdCamera& DeviceBackend::kinect() { return *impl_->kinect; }
hal::RgbCamera& DeviceBackend::webcam() { return *impl_->webcam; }
Pose DeviceBackend::T_base_kinect() const { return impl_->extrinsics.T_base_kinect; }
Pose DeviceBackend::T_flange_webcam() const { return impl_->extrinsics.T_flange_webcam; }
double DeviceBackend::time_s() const { return 1e-9 * static_cast<double>(impl_->clock.now_ns()); }

void DeviceBackend::advance(double seconds) {
  if (!(seconds > 0)) return;
  impl_->cycles(static_cast<std::uint64_t>(std::llround(seconds / 1e-3)));
}

control::SkillStatus DeviceBackend::run_skill(control::ActiveSkill& skill, double timeout_s) {
  Impl& m = *impl_;
  return cell::run_skill_cycles(
      *m.core, skill, static_cast<std::uint64_t>(std::llround(timeout_s / 1e-3)),
      [&m] { m.cycles(1); }, peak_following_);
}

void DeviceBackend::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  m.finished = true;
  if (m.logger) m.logger->stop();
  // the arm first: a stop command, the robot brakes under its own control
  hal::Device* order[] = {m.arm, m.conveyor.get(), m.real.gripper.get(), m.real.kinect.get(),
                          m.real.webcam.get()};
  for (hal::Device* d : order)
    if (d != nullptr && d->active()) (void)d->deactivate();
}

cell::BackendArtifacts DeviceBackend::artifacts() const {
  cell::BackendArtifacts a;
  if (impl_->logger) a.control_log = impl_->logger->path();
  return a;
}

const control::Logger* DeviceBackend::control_logger() const { return impl_->logger.get(); }

std::optional<drivers::DevicesConfig> real_devices_of(const std::string& cell_file) {
  const ConfigNode root = ConfigNode::load_file(cell_file);
  if (!root.has("devices")) return std::nullopt;
  drivers::DevicesConfig d = drivers::parse_devices(root.at("devices"));
  const bool any = d.arm != "sim" || d.gripper != "sim" || d.conveyor != "sim" ||
                   d.kinect != "sim" || d.webcam != "sim";
  if (!any) return std::nullopt;
  return d;
}

cell::BackendFactory device_backend_factory(drivers::DevicesConfig devices) {
  return [devices](const model::CellConfig& cell, const cell::BackendRequest& request) {
    return std::unique_ptr<cell::CellBackend>(
        std::make_unique<DeviceBackend>(cell, devices, request));
  };
}

}  // namespace trackpick::devcell
