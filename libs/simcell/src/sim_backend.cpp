#include "trackpick/simcell/sim_backend.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "trackpick/cell/cell_obstacles.hpp"
#include "trackpick/cell/lockstep_skill.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/hal/camera_faults.hpp"
#include "trackpick/hal/device_faults.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/record/camera_tap.hpp"
#include "trackpick/record/run_recording.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/image_io.hpp"
#include "trackpick/sim/sim_devices.hpp"

namespace trackpick::simcell {

namespace {

// the control log's records to several sinks, in order (a null one is skipped)
struct LogTee final : control::LogSink {
  std::vector<control::LogSink*> sinks;
  void on_records(const control::LogRecord* records, std::size_t n) noexcept override {
    for (control::LogSink* s : sinks)
      if (s) s->on_records(records, n);
  }
  void on_stop() noexcept override {
    for (control::LogSink* s : sinks)
      if (s) s->on_stop();
  }
};

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

cell::TruePart::Phase to_phase(sim::PartPhase p) {
  switch (p) {
    case sim::PartPhase::kParked:
      return cell::TruePart::Phase::parked;
    case sim::PartPhase::kOnBelt:
      return cell::TruePart::Phase::on_belt;
    case sim::PartPhase::kHeld:
      return cell::TruePart::Phase::held;
    case sim::PartPhase::kOnPlatform:
      return cell::TruePart::Phase::on_platform;
    case sim::PartPhase::kMissed:
      return cell::TruePart::Phase::missed;
  }
  return cell::TruePart::Phase::parked;
}

}  // namespace

control::ControlCoreConfig sim_core_config(const robot::RobotModel& model,
                                           const std::string& safety_yaml) {
  control::ControlCoreConfig c = control::load_core_config(model, safety_yaml);
  // Computed-torque PID at 200 rad/s bandwidth (critically damped, integral corner 2 rad/s) instead
  // of the default 50 rad/s. Why: the tool-down postures over the belt have joint 2 near 0, where
  // joints 1 and 3 are nearly coaxial and their counter-rotation has only ~0.009 kg m^2 of inertia;
  // the joints' static friction (0.4 N m, MuJoCo frictionloss vs. the tanh feed-forward) then moves
  // that mode by 0.5 deg at 50 rad/s. At 200 rad/s (kp dt^2 = 0.04, stable for the 1 ms lockstep)
  // the peak following error in full-speed JointMoves is 0.2 deg and 0.1 deg in CartesianMoves
  // (tests/cell/motion_test.cpp). Tuned for the simulated arm only: a real drive with encoder
  // noise and compliance needs its own tuning.
  control::set_controller_bandwidth(c.controller, cell::kSimArmBandwidthRadps,
                                    cell::kSimArmIntegralCornerRadps);
  return c;
}

struct SimBackend::Impl : control::LockstepPlant {
  model::CellConfig cfg;
  robot::RobotModel model;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::SimJointGroup> joints;
  std::unique_ptr<sim::SimGripper> gripper;
  std::unique_ptr<sim::SimConveyor> conveyor;
  std::unique_ptr<sim::SimRgbdCamera> kinect;
  std::unique_ptr<sim::SimRgbCamera> webcam;
  // fault injection (the cell file's faults: section): the cameras the cell sees, the extrinsic
  // error on top of whatever Kinect pose the cell uses
  std::unique_ptr<hal::FaultyRgbdCamera> faulty_kinect;
  std::unique_ptr<hal::FaultyRgbCamera> faulty_webcam;
  Pose T_kinect_error = Pose::Identity();
  // the timed device faults (issue #29): decorators of the gripper, conveyor and arm joints, and
  // the safety stop input (ControlCore::raise_fault(kExternalStop) at its time, once: what the
  // cell's safety relay raises, latched as a fault like any monitor's)
  std::unique_ptr<hal::FaultyGripper> faulty_gripper;
  std::unique_ptr<hal::FaultyConveyor> faulty_conveyor;
  std::unique_ptr<hal::FaultyJointGroup> faulty_joints;
  hal::Gripper* gripper_dev = nullptr;    // what the cell and the core see
  hal::Conveyor* conveyor_dev = nullptr;  // (the decorator, or the sim device)
  hal::JointGroup* joints_dev = nullptr;
  std::int64_t safety_stop_ns = -1;
  std::unique_ptr<control::HalJointIo> io;
  std::unique_ptr<control::StopSkill> stop;
  LogTee log_tee;  // the control log's records to the recording and the control observer
  std::unique_ptr<control::Logger> logger;
  std::unique_ptr<record::RunRecording> recording;  // run.mcap and the live view
  // with a recording, the cameras the cell sees: every frame it grabs is also recorded
  std::unique_ptr<record::RgbdCameraTap> kinect_tap;
  std::unique_ptr<record::RgbCameraTap> webcam_tap;
  double next_scene_s = 0;
  std::unique_ptr<control::ControlCore> core;
  std::unique_ptr<control::PassiveSkills> passive;
  std::unique_ptr<control::Executive> exec;
  Pose T_base_world = Pose::Identity();
  Pose T_base_kinect = Pose::Identity();    // true mounting
  Pose T_flange_webcam = Pose::Identity();  // true mounting
  cell::CameraExtrinsics extrinsics;        // what the cell works with
  bool cameras = false;
  double sim_spent_s = 0, wall_spent_s = 0;
  // peak tool speed bookkeeping (measured tool site)
  bool track_speed = false;
  Eigen::Vector3d last_tool = Eigen::Vector3d::Zero();
  double peak_speed = 0;
  bool finished = false;
  // overview video (--video)
  std::unique_ptr<sim::VideoWriter> video;
  std::string video_path;
  hal::RgbImage video_frame;
  double video_period_s = 0, next_video_s = 0;
  int video_frames = 0;
  std::string video_error;
  std::function<void(sim::World&)> before_step;  // SimBackendOptions::before_step

  void record_video() noexcept {
    if (!video || world->time_s() + 1e-9 < next_video_s) return;
    next_video_s += video_period_s;
    try {
      world->render(sim::CameraId::kOverview, &video_frame, nullptr, nullptr);
      video->write(video_frame);
      ++video_frames;
    } catch (const std::exception& e) {  // the run goes on without its video
      video_error = e.what();
      video.reset();
    }
  }

  // the parts in the scene at 10 Hz of simulated time (the recording's writer thread does the rest)
  void record_scene() noexcept {
    if (!recording || world->time_s() + 1e-9 < next_scene_s) return;
    next_scene_s += 0.1;
    try {
      std::vector<record::SceneItem> items;
      const auto& types = world->part_types();
      const auto& parts = world->parts();
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const sim::PartState& p = parts[i];
        if (p.phase == sim::PartPhase::kParked) continue;
        const model::PartType& type = types[static_cast<std::size_t>(p.type)];
        record::SceneItem it;
        it.id = "part_" + std::to_string(p.serial);  // the feed number: the summary's index
        it.label = type.name;
        // the part's bounding box around its frame (the mesh frame sits inside the box)
        it.T_base = T_base_world * p.T_world_part;
        it.size = type.extent;
        it.r = type.rgb.x();
        it.g = type.rgb.y();
        it.b = type.rgb.z();
        items.push_back(std::move(it));
      }
      recording->scene(static_cast<std::uint64_t>(world->time_ns()), items);
    } catch (const std::exception&) {  // out of memory: the scene misses a frame
    }
  }

  void advance(std::int64_t /*dt_ns*/) noexcept override {
    const std::int64_t t = world->time_ns();
    if (safety_stop_ns >= 0 && t >= safety_stop_ns) {
      safety_stop_ns = -1;
      core->raise_fault(control::kExternalStop);
    }
    (void)conveyor_dev->write(t, world->timestep_s());
    if (before_step) before_step(*world);
    world->step();
    (void)conveyor_dev->read(world->time_ns(), world->timestep_s());
    record_video();
    record_scene();
    if (track_speed) {
      const Eigen::Vector3d p = world->T_world_tool().translation();
      peak_speed = std::max(peak_speed, (p - last_tool).norm() / world->timestep_s());
      last_tool = p;
    }
  }

  void cycles(std::uint64_t n) {
    const double w0 = wall_s();
    exec->run_lockstep(n, this);
    wall_spent_s += wall_s() - w0;
    sim_spent_s += static_cast<double>(n) * world->timestep_s();
  }
};

SimBackend::SimBackend(model::CellConfig config, SimBackendOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (options.seed != 0) config.seed = options.seed;
  m.cfg = std::move(config);
  if (m.cfg.robot_file.empty())
    throw ConfigError(m.cfg.source, "robot.file",
                      "the sim backend needs an arm (robot.file is empty)");
  const std::string robot_path =
      (std::filesystem::path(m.cfg.data_dir) / m.cfg.robot_file).string();
  if (!std::filesystem::exists(robot_path))
    throw ConfigError(m.cfg.source, "robot.file", "robot file not found: " + robot_path);
  m.model = robot::load_robot(robot_path);
  if (m.model.dof() < control::kMinDof || m.model.dof() > control::kMaxDof)
    throw ConfigError(robot_path, "joints",
                      "the control core drives " + std::to_string(control::kMinDof) + " or " +
                          std::to_string(control::kMaxDof) + " joints, the model has " +
                          std::to_string(m.model.dof()));
  m.cameras = options.cameras;
  if (!options.video_path.empty() && !options.cameras)
    throw Error("sim backend: the overview video needs the cameras (rendering) on");
  m.world = std::make_unique<sim::World>(
      m.cfg, sim::arm_description(m.model, m.cfg.robot_rotor_inertia_kgm2), options.cameras);
  m.T_base_world = m.model.T_world_base.inverse();

  // devices
  m.joints = std::make_unique<sim::SimJointGroup>(*m.world);
  m.gripper = std::make_unique<sim::SimGripper>(*m.world);
  m.conveyor = std::make_unique<sim::SimConveyor>(*m.world);
  m.kinect = std::make_unique<sim::SimRgbdCamera>(*m.world);
  m.webcam = std::make_unique<sim::SimRgbCamera>(*m.world);
  auto bring_up = [](hal::Device& d, bool activate) {
    if (d.configure() != hal::Result::kOk)
      throw Error("sim backend: cannot configure device " + d.name());
    if (activate && d.activate() != hal::Result::kOk)
      throw Error("sim backend: cannot activate device " + d.name());
  };
  bring_up(*m.joints, true);
  m.joints->command().mode = hal::CommandMode::kTorque;
  bring_up(*m.gripper, true);
  // activate at start-up, open in basic mode (a cell's boot sequence): unpowered fingers would
  // slide under gravity as the wrist turns and snap back on the first command, kicking the wrist
  {
    hal::GripperCommand& g = m.gripper->command();
    g.activate = true;
    g.mode = hal::GripperMode::kBasic;
    g.position = 0;
    g.speed = 255;
    g.force = 128;
    g.go = true;
    (void)m.gripper->write(0, m.world->timestep_s());
  }
  bring_up(*m.conveyor, true);
  // the belt keeps what the cell file says until someone commands it
  if (m.cfg.conveyor.start_running) {
    (void)m.conveyor->set_speed(m.cfg.conveyor.initial_speed_mps);
    m.conveyor->start();
  }
  bring_up(*m.kinect, options.cameras);
  bring_up(*m.webcam, options.cameras);
  {
    const model::FaultConfig& f = m.cfg.faults;
    const std::uint64_t seed = model::fault_seed(f, m.cfg.seed);
    if (f.cameras()) {
      auto now = [w = m.world.get()] { return w->time_ns(); };
      m.faulty_kinect =
          std::make_unique<hal::FaultyRgbdCamera>(*m.kinect, model::camera_faults(f, seed, 0), now);
      m.faulty_webcam =
          std::make_unique<hal::FaultyRgbCamera>(*m.webcam, model::camera_faults(f, seed, 1), now);
    }
    m.gripper_dev = m.gripper.get();
    m.conveyor_dev = m.conveyor.get();
    m.joints_dev = m.joints.get();
    if (const hal::GripperFaults g = model::gripper_faults(f); g.any()) {
      m.faulty_gripper = std::make_unique<hal::FaultyGripper>(*m.gripper, g);
      m.gripper_dev = m.faulty_gripper.get();
    }
    if (const hal::ConveyorFaults c = model::conveyor_faults(f); c.any()) {
      m.faulty_conveyor = std::make_unique<hal::FaultyConveyor>(*m.conveyor, c);
      if (m.cfg.conveyor.start_running) {
        (void)m.faulty_conveyor->set_speed(m.cfg.conveyor.initial_speed_mps);
        m.faulty_conveyor->start();
      }
      m.conveyor_dev = m.faulty_conveyor.get();
    }
    if (const hal::JointLinkFaults j = model::arm_link_faults(f); j.any()) {
      m.faulty_joints = std::make_unique<hal::FaultyJointGroup>(*m.joints, j);
      m.joints_dev = m.faulty_joints.get();
    }
    if (f.safety_stop.on()) m.safety_stop_ns = std::llround(f.safety_stop.at_s * 1e9);
    if (f.belt_speed_change > 0) m.conveyor_dev->set_speed_faults(model::belt_faults(f, seed));
    m.T_kinect_error = model::extrinsic_error(f, seed);
  }

  // the true camera mountings
  m.T_base_kinect = m.T_base_world * m.world->T_world_camera(sim::CameraId::kKinect);
  m.T_flange_webcam =
      m.world->T_world_flange().inverse() * m.world->T_world_camera(sim::CameraId::kWebcam);
  {
    cell::CameraExtrinsics truth;
    truth.T_base_kinect = m.T_base_kinect;
    truth.T_flange_webcam = m.T_flange_webcam;
    truth.kinect_source = truth.webcam_source = "sim truth";
    m.extrinsics = cell::load_camera_extrinsics(m.cfg, truth);
  }

  // control core
  const std::string safety =
      options.safety_yaml.empty()
          ? (std::filesystem::path(m.cfg.data_dir) / "control" / "safety.yaml").string()
          : options.safety_yaml;
  control::ControlCoreConfig cc =
      options.core_config ? *options.core_config : sim_core_config(m.model, safety);
  cc.safety.obstacles = cell::cell_obstacles(m.cfg, m.model.T_world_base);
  control::HalJointIoConfig io_config;
  io_config.mode = control::parse_command_mode(m.cfg.robot_command_mode);
  m.io = std::make_unique<control::HalJointIo>(*m.joints_dev, io_config);
  m.stop = std::make_unique<control::StopSkill>(control::JointMotionLimits::from_model(m.model));
  if (!options.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.out_dir, ec);
    if (ec)
      throw Error("sim backend: cannot create the output directory " + options.out_dir + ": " +
                  ec.message());
    m.logger = std::make_unique<control::Logger>(
        (std::filesystem::path(options.out_dir) / "control.tplog").string());
  }
  if ((m.logger && options.record_rate_hz > 0) || options.live_port >= 0 ||
      options.control_observer || options.run_observer) {
    record::RunRecordingOptions ro;
    if (m.logger && options.record_rate_hz > 0)
      ro.mcap_path = (std::filesystem::path(options.out_dir) / "run.mcap").string();
    ro.control.rate_hz = options.record_rate_hz > 0 ? options.record_rate_hz : 100.0;
    for (const auto& j : m.model.joints) ro.control.joint_names.push_back(j.name);
    ro.control.arm = std::make_shared<const robot::RobotModel>(m.model);
    ro.live_port = options.live_port;
    ro.images.enabled = options.record_images_hz >= 0;
    ro.images.rate_hz = std::max(0.0, options.record_images_hz);
    m.recording = std::make_unique<record::RunRecording>(ro);
    m.recording->add_observer(options.run_observer);
    m.log_tee.sinks = {m.recording->control_sink(), options.control_observer};
    if (m.logger) m.logger->set_sink(&m.log_tee);
    // the frames the cell grabs, as it grabs them (the tap never grabs on its own: the cameras
    // render exactly as often as without the recording)
    record::RunRecording* rec = m.recording.get();
    hal::RgbdCamera& kinect_dev =
        m.faulty_kinect ? static_cast<hal::RgbdCamera&>(*m.faulty_kinect) : *m.kinect;
    hal::RgbCamera& webcam_dev =
        m.faulty_webcam ? static_cast<hal::RgbCamera&>(*m.faulty_webcam) : *m.webcam;
    m.kinect_tap = std::make_unique<record::RgbdCameraTap>(
        kinect_dev,
        [this, rec](const hal::RgbdFrame& f) { rec->kinect_frame(f, T_base_kinect()); });
    m.webcam_tap =
        std::make_unique<record::RgbCameraTap>(webcam_dev, [this, rec](const hal::RgbFrame& f) {
          rec->webcam_frame(f, impl_->model.T_flange_tool.inverse() * T_flange_webcam());
        });
  }
  m.core = std::make_unique<control::ControlCore>(m.model, cc, *m.io, *m.stop, m.logger.get());
  m.core->attach_gripper(m.gripper_dev);  // commands beside the active skill (tracking grasps)
  m.passive = std::make_unique<control::PassiveSkills>(m.model, *m.core);
  control::ExecutiveConfig ec;
  ec.request_realtime = false;  // lockstep: simulated time, no RT scheduling
  ec.lock_memory = false;
  m.exec = std::make_unique<control::Executive>(*m.core, m.passive.get(), m.logger.get(), ec);
  m.before_step = options.before_step;
  if (!options.video_path.empty()) {
    const model::CameraConfig* ov = nullptr;
    for (const auto& c : m.cfg.cameras)
      if (c.name == "overview") ov = &c;
    if (!ov)
      throw ConfigError(m.cfg.source, "cameras.overview", "the video needs an overview camera");
    m.video = std::make_unique<sim::VideoWriter>(options.video_path, ov->width, ov->height,
                                                 options.video_fps);
    m.video_path = options.video_path;
    m.video_period_s = 1.0 / options.video_fps;
    m.next_video_s = m.world->time_s();
  }
  // read the devices once so the first cycle sees the real state
  (void)m.conveyor_dev->read(m.world->time_ns(), m.world->timestep_s());
  m.last_tool = m.world->T_world_tool().translation();
}

SimBackend::~SimBackend() {
  try {
    finish();
  } catch (...) {  // a destructor must not throw; finish() reported nothing we can act on
  }
}

const robot::RobotModel& SimBackend::model() const { return impl_->model; }
control::ControlCore& SimBackend::core() { return *impl_->core; }
hal::Gripper& SimBackend::gripper() { return *impl_->gripper_dev; }
hal::Conveyor& SimBackend::conveyor() { return *impl_->conveyor_dev; }
hal::RgbdCamera& SimBackend::kinect() {
  if (impl_->kinect_tap) return *impl_->kinect_tap;
  if (impl_->faulty_kinect) return *impl_->faulty_kinect;
  return *impl_->kinect;
}
hal::RgbCamera& SimBackend::webcam() {
  if (impl_->webcam_tap) return *impl_->webcam_tap;
  if (impl_->faulty_webcam) return *impl_->faulty_webcam;
  return *impl_->webcam;
}
Pose SimBackend::T_base_kinect() const {
  // the one place the extrinsic fault is applied: on top of the calibration or the true mounting
  return (T_base_kinect_override_ ? *T_base_kinect_override_ : impl_->extrinsics.T_base_kinect) *
         impl_->T_kinect_error;
}
Pose SimBackend::T_flange_webcam() const {
  return T_flange_webcam_override_ ? *T_flange_webcam_override_ : impl_->extrinsics.T_flange_webcam;
}
const cell::CameraExtrinsics& SimBackend::extrinsics() const { return impl_->extrinsics; }
Pose SimBackend::true_T_base_kinect() const { return impl_->T_base_kinect; }
Pose SimBackend::true_T_flange_webcam() const { return impl_->T_flange_webcam; }
const model::FaultConfig& SimBackend::faults() const { return impl_->cfg.faults; }
hal::CameraFaultCounters SimBackend::kinect_fault_counters() const {
  return impl_->faulty_kinect ? impl_->faulty_kinect->counters() : hal::CameraFaultCounters{};
}
hal::CameraFaultCounters SimBackend::webcam_fault_counters() const {
  return impl_->faulty_webcam ? impl_->faulty_webcam->counters() : hal::CameraFaultCounters{};
}
double SimBackend::time_s() const { return impl_->world->time_s(); }

void SimBackend::advance(double seconds) {
  if (!(seconds > 0)) return;
  const auto n = static_cast<std::uint64_t>(std::llround(seconds / impl_->world->timestep_s()));
  impl_->cycles(n);
}

control::SkillStatus SimBackend::run_skill(control::ActiveSkill& skill, double timeout_s) {
  Impl& m = *impl_;
  m.peak_speed = 0;
  m.track_speed = true;
  m.last_tool = m.world->T_world_tool().translation();
  const auto limit = static_cast<std::uint64_t>(std::llround(timeout_s / m.world->timestep_s()));
  const control::SkillStatus status = cell::run_skill_cycles(
      *m.core, skill, limit, [&m] { m.cycles(1); }, last_peak_following_);
  last_peak_tool_speed_ = m.peak_speed;
  m.track_speed = false;
  return status;
}

std::vector<cell::TruePlacement> SimBackend::placements() const {
  const sim::World& w = *impl_->world;
  std::vector<cell::TruePlacement> out;
  out.reserve(w.placements().size());
  for (const auto& e : w.placements())
    out.push_back(
        {e.part, w.part_types()[static_cast<std::size_t>(e.type)].name, e.platform, e.time_s});
  return out;
}

int SimBackend::parts_fed() const { return impl_->world->counters().spawned; }
int SimBackend::parts_missed() const { return impl_->world->counters().missed; }
void SimBackend::set_feed_limit(int n) { impl_->world->set_spawn_limit(n); }

std::vector<cell::TruePart> SimBackend::parts() const {
  const sim::World& w = *impl_->world;
  std::vector<cell::TruePart> out;
  for (std::size_t i = 0; i < w.parts().size(); ++i) {
    const sim::PartState& p = w.parts()[i];
    if (p.phase == sim::PartPhase::kParked) continue;
    cell::TruePart t;
    t.id = static_cast<int>(i);
    t.type = w.part_types()[static_cast<std::size_t>(p.type)].name;
    t.phase = to_phase(p.phase);
    t.T_base_part = impl_->T_base_world * p.T_world_part;
    t.stable_pose = p.stable_pose;
    t.platform = p.platform;
    out.push_back(t);
  }
  return out;
}

void SimBackend::set_tool_wrench(const Eigen::Vector3d& force_base_N,
                                 const Eigen::Vector3d& torque_base_Nm) {
  const Eigen::Matrix3d R_world_base = impl_->T_base_world.linear().transpose();
  if (!impl_->world->set_tool_wrench(R_world_base * force_base_N, R_world_base * torque_base_Nm))
    throw Error("sim backend: the tool wrench must be finite");
}

int SimBackend::collisions() const { return impl_->world->collision_episodes(); }
int SimBackend::part_contacts() const { return impl_->world->part_contact_episodes(); }
void SimBackend::label_phase(const char* label) { impl_->world->set_contact_label(label); }

std::vector<cell::TruePartContact> SimBackend::part_contact_events(std::size_t from) const {
  const sim::World& w = *impl_->world;
  const auto& log = w.part_contact_log();
  std::vector<cell::TruePartContact> out;
  for (std::size_t i = from; i < log.size(); ++i) {
    const sim::PartContact& c = log[i];
    cell::TruePartContact t;
    t.t_s = c.t_s;
    t.part = c.part;
    t.part_type =
        w.part_types()[static_cast<std::size_t>(w.parts()[static_cast<std::size_t>(c.part)].type)]
            .name;
    t.arm_geom = w.geom_name(c.arm_geom);
    t.part_geom = w.geom_name(c.part_geom);
    t.gripper = sim::to_string(c.grip);
    t.phase = c.label;
    t.target = c.target;
    out.push_back(std::move(t));
  }
  return out;
}
sim::World& SimBackend::world() { return *impl_->world; }
const sim::World& SimBackend::world() const { return *impl_->world; }
const model::CellConfig& SimBackend::cell_config() const { return impl_->cfg; }
Pose SimBackend::T_base_world() const { return impl_->T_base_world; }
const std::vector<sim::ArmContact>& SimBackend::collision_events() const {
  return impl_->world->collision_log();
}
std::string SimBackend::control_log_path() const {
  return impl_->logger ? impl_->logger->path() : std::string();
}

const control::Logger* SimBackend::control_logger() const { return impl_->logger.get(); }

void SimBackend::finish() {
  if (impl_->finished) return;
  impl_->finished = true;
  if (impl_->logger) impl_->logger->stop();
  if (impl_->recording) {
    impl_->recording->close();
    const record::RecordStats s = impl_->recording->stats();
    const record::CameraFrameCounts k = impl_->recording->kinect_counts();
    const record::CameraFrameCounts w = impl_->recording->webcam_counts();
    spdlog::info(
        "recording: {} messages ({:.1f} MB of JSON), {} dropped; CPU: writer thread {:.2f} s, "
        "formatting on the logger thread {:.2f} s",
        s.messages, 1e-6 * static_cast<double>(s.bytes), s.dropped, s.writer_cpu_s,
        impl_->recording->control_cpu_s());
    spdlog::info("recording: kinect {} frames grabbed, {} recorded; webcam {} grabbed, {} recorded",
                 k.grabbed, k.recorded, w.grabbed, w.recorded);
  }
  if (impl_->video) {
    std::unique_ptr<sim::VideoWriter> v = std::move(impl_->video);
    v->close();
  }
}

cell::BackendArtifacts SimBackend::artifacts() const {
  cell::BackendArtifacts a;
  a.control_log = control_log_path();
  a.video = impl_->video_path;
  a.video_frames = impl_->video_frames;
  a.video_error = impl_->video_error;
  return a;
}

std::vector<cell::TrueCollision> SimBackend::collision_log() const {
  std::vector<cell::TrueCollision> out;
  for (const sim::ArmContact& c : impl_->world->collision_log())
    out.push_back({c.t_s, c.arm_body, c.other});
  return out;
}

std::uint64_t SimBackend::fault_seed() const {
  return model::fault_seed(impl_->cfg.faults, impl_->cfg.seed);
}

Pose SimBackend::kinect_extrinsic_error() const {
  return true_T_base_kinect().inverse() * T_base_kinect();
}
record::RunRecording* SimBackend::recording() { return impl_->recording.get(); }

int SimBackend::video_frames() const { return impl_->video_frames; }
std::string SimBackend::video_error() const { return impl_->video_error; }

double SimBackend::real_time_factor() const {
  return impl_->wall_spent_s > 0 ? impl_->sim_spent_s / impl_->wall_spent_s : 0.0;
}

cell::BackendFactory sim_backend_factory() {
  return [](const model::CellConfig& cell, const cell::BackendRequest& request) {
    SimBackendOptions o;
    o.seed = request.seed;
    o.out_dir = request.out_dir;
    o.video_path = request.video_path;
    o.record_rate_hz = request.record_rate_hz;
    o.live_port = request.live_port;
    o.record_images_hz = request.record_images_hz;
    o.control_observer = request.control_observer;
    o.run_observer = request.run_observer;
    return std::unique_ptr<cell::CellBackend>(std::make_unique<SimBackend>(cell, o));
  };
}

}  // namespace trackpick::simcell
