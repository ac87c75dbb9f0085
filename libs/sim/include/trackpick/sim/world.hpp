#pragma once
/// @file The simulated cell: one MuJoCo world generated from a model::CellConfig (arm or gantry
/// carrier, 3-finger gripper, friction-driven belt with encoder and light sensor, parts with a
/// seeded spawner, two platforms, Kinect/webcam/overview cameras rendered offscreen).
/// Lockstep: step() advances exactly one physics step (1 ms by default). Deterministic: the
/// same config and seed give bit-identical states and frames. No MuJoCo type leaks from here.
#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackpick/common/pose.hpp"
#include "trackpick/hal/camera.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/sim/arm_description.hpp"

namespace trackpick::sim {

/// Where a part is.
enum class PartPhase : std::uint8_t { kParked, kOnBelt, kHeld, kOnPlatform, kMissed };

/// State of one pooled part body.
struct PartState {
  int type = 0;  ///< index into parts()
  PartPhase phase = PartPhase::kParked;
  int stable_pose = -1;  ///< stable pose it was spawned in
  int platform = -1;     ///< platform it rests on (kOnPlatform), else -1
  int serial = 0;        ///< feed number (1, 2, ...) of its current trip; 0 when parked
  double spawn_time_s = 0.0;
  Pose T_world_part = Pose::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< linear, world [m/s]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
};

/// Counters the cell keeps.
/// A part that came to rest on a platform.
struct PlacementEvent {
  int part = -1;      ///< pooled part index
  int type = 0;       ///< index into part_types()
  int platform = -1;  ///< index into the config's platforms
  double time_s = 0.0;
  Pose T_world_part = Pose::Identity();  ///< where it came to rest
};

struct WorldCounters {
  int spawned = 0;
  int missed = 0;       ///< parts that fell off the belt end or the belt sides to the floor
  int placed = 0;       ///< parts resting on a platform
  int light_edges = 0;  ///< rising edges of the light sensor
  int warnings = 0;     ///< MuJoCo numeric warnings (counted, not fatal)
};

/// A contact episode of the arm or gripper with something it must not touch: the floor, the belt,
/// the conveyor frame (rails, legs), a platform, or a part other than the grasped one.
struct ArmContact {
  double t_s = 0;        ///< simulated time the contact began [s]
  std::string arm_body;  ///< arm/gripper body ("link4", "palm", "finger_a", ...)
  std::string other;     ///< the other geom or body ("belt", "platform_a", "floor", "part3", ...)
};

/// What the gripper was doing when a part contact began.
enum class GripState : std::uint8_t {
  kOpen,       ///< no close request: open, pre-shaping or opening
  kClosing,    ///< a close request (position 255), no object reported yet
  kHolding,    ///< the gripper reports an object
  kReleasing,  ///< within the release grace after a close request ended
};
const char* to_string(GripState g) noexcept;

/// An unplanned contact episode of the arm or gripper with a part: an arm link touching any
/// part; a finger or the palm touching a part other than the one being grasped, or touching that
/// one while no close request is on (a finger sweeping into it on the approach or the descent,
/// the palm pushing it). Plain data (no allocation when recorded); names via World::geom_name.
struct PartContact {
  double t_s = 0;       ///< simulated time the contact began [s]
  int part = -1;        ///< pooled part slot
  int arm_geom = -1;    ///< arm/gripper geom id
  int part_geom = -1;   ///< the part's geom id
  bool target = false;  ///< the part nearest the tool centre (the one being grasped)
  GripState grip = GripState::kOpen;
  const char* label = "";  ///< the cell's phase label at the time (set_contact_label)
};

/// Camera ids.
enum class CameraId : std::uint8_t { kKinect = 0, kWebcam = 1, kOverview = 2 };

/// Where a camera's render time goes, summed over its frames since profiling was enabled: wall
/// time and process CPU time (all threads: llvmpipe rasterizes on worker threads) [ms]. With
/// profiling on, the raster is waited for (glFinish) before the read-back, so the two separate;
/// off, no timer runs.
struct RenderPhase {
  double wall_ms = 0;
  double cpu_ms = 0;
};
struct RenderProfile {
  int frames = 0;
  RenderPhase scene;     ///< mjv_updateScene
  RenderPhase raster;    ///< mjr_render + glFinish
  RenderPhase readback;  ///< mjr_readPixels
  RenderPhase convert;   ///< row flip (RGB), z-buffer to metric depth
  RenderPhase model;     ///< Kinect depth model
};

class World {
 public:
  /// Build the world. `arm` empty -> a Cartesian gantry carrier (x, y, z, yaw; torque driven)
  /// holds the gripper. `render`: create the offscreen GL context (EGL surfaceless, else
  /// OSMesa); @throws Error naming what failed when no GL context can be made.
  World(const model::CellConfig& config, const std::optional<ArmDescription>& arm,
        bool render = true);
  /// Build from config alone: loads the parts and the robot file named in it.
  static std::unique_ptr<World> create(const model::CellConfig& config, bool render = true);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // --- time
  /// One physics step plus sensors, spawner and cameras due at the new time. Not RT-safe
  /// when a camera renders (rendering and the depth model run inside).
  void step();
  double time_s() const noexcept;
  std::int64_t time_ns() const noexcept;
  std::int64_t step_count() const noexcept;
  double timestep_s() const noexcept;

  // --- arm / carrier joints (joint-side torque control)
  int arm_dof() const noexcept;
  bool has_arm() const noexcept;
  /// Joint torques [N m] (prismatic carrier axes: [N]) applied from the next step; clamped to
  /// the torque limits. @return false when the size is wrong or a value is not finite.
  bool set_arm_torque(const Eigen::VectorXd& tau) noexcept;
  void arm_state(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& tau) const noexcept;
  Eigen::VectorXd arm_torque_limits() const;
  /// Set the joint positions and zero velocities (setup / tests).
  void set_arm_configuration(const Eigen::VectorXd& q);
  Pose T_world_flange() const noexcept;
  Pose T_world_tool() const noexcept;
  /// World pose of the geom called `name` at the current state. @return false when no such geom.
  bool geom_pose(const std::string& name, Pose& T_world_geom) const;
  /// Joint positions that put the tool at `T_world_tool` (damped least squares on MuJoCo's site
  /// Jacobian, from `q` as the start; joint limits respected). Setup/tools only (allocates).
  /// @return false when the residual stays above 1 mm / 0.01 rad.
  bool solve_tool_pose(const Pose& T_world_tool, Eigen::VectorXd& q) const;
  /// Joint-space inertia of the arm joints at the current state [kg m^2] (MuJoCo's, with the
  /// gripper and anything held; diagnostics and model checks).
  Eigen::MatrixXd arm_mass_matrix() const;
  /// Gravity + bias torques at the current state (for a PD holding the arm in tests).
  void arm_bias_torque(Eigen::VectorXd& tau) const noexcept;

  // --- external disturbance (simulation only: an operator's push, disturbance tests)
  /// Force [N] and torque [N m], world frame, acting at the tool centre point (the tool site on
  /// the gripper's palm body) from the next step on, until changed; zeros remove it. Applied
  /// through MuJoCo's xfrc_applied on the palm body (the force moved from the tool point to the
  /// body's centre of mass each step). Real-time safe.
  /// @return false (and nothing changed) when a value is not finite.
  bool set_tool_wrench(const Eigen::Vector3d& force_world_N,
                       const Eigen::Vector3d& torque_world_Nm) noexcept;
  /// The wrench of set_tool_wrench(): force [N] then torque [N m], world frame.
  Vector6d tool_wrench() const noexcept;

  // --- conveyor
  void set_belt_speed(double speed_mps) noexcept;  ///< command (clamped to 0..max)
  double belt_speed_command() const noexcept;
  double belt_speed() const noexcept;     ///< measured belt velocity [m/s]
  double belt_travel_m() const noexcept;  ///< integrated belt travel [m]
  std::int64_t encoder_counts() const noexcept;
  bool beam_blocked() const noexcept;  ///< debounced light sensor output
  /// Light sensor edges since the last call (timestamps [ns], blocked flag); RT-safe.
  int pop_light_edges(std::int64_t* stamps_ns, bool* blocked, int capacity) noexcept;

  // --- gripper (Robotiq semantics; the sim backend maps the HAL onto this)
  void set_gripper_command(const hal::GripperCommand& cmd) noexcept;
  const hal::GripperStatus& gripper_status() const noexcept;
  /// Finger pad positions: closing travel of fingers A, B, C [m] and B/C spread [m].
  Eigen::VectorXd gripper_joints() const;

  // --- parts
  const std::vector<model::PartType>& part_types() const noexcept;
  int part_type_index(const std::string& name) const;  ///< -1 when unknown
  const std::vector<PartState>& parts() const noexcept;
  const WorldCounters& counters() const noexcept;
  void set_spawner_enabled(bool on) noexcept;
  /// Stop the spawner after `n` parts fed in total (0: no limit).
  void set_spawn_limit(int n) noexcept;
  /// Every placement so far, in order (parts taken off a platform stay recorded here).
  const std::vector<PlacementEvent>& placements() const noexcept;
  /// Put a pooled part of `type` on the belt at `x_m` along the belt (from its centre), lateral
  /// offset, yaw, in stable pose `pose_index`. Returns the part index or -1 if none is free.
  int spawn_part(int type, double x_m, double lateral_m, double yaw_rad, int pose_index);
  /// Put a part at an arbitrary pose at rest (tests, teaching).
  void place_part(int part, const Pose& T_world_part);
  /// Take part `part` out of the scene (parked, free for the feeder again): a part handed on to
  /// the next section of a line (docs/line.md). @throws Error on a bad index.
  void park_part(int part);
  /// Park every part resting on a platform (an operator emptying the trays), so the pool can
  /// feed them again; they stay counted as placed. @return how many were parked.
  int clear_platforms() noexcept;
  Pose T_world_belt() const noexcept;  ///< belt frame: centre of the top surface, x along travel

  /// Centre of the green calibration ball on the palm (world) [m]; radius 12 mm.
  Eigen::Vector3d marker_position() const noexcept;

  // --- contacts
  /// Contact episodes of the arm/gripper (ArmContact) since construction: a (arm body, other)
  /// pair counts once when it starts touching and again only after it separated. The grasped
  /// part is exempt: the part nearest the tool centre within 15 cm may touch the fingers and the
  /// palm (it is being grasped, held or released). Updated every step.
  int collision_episodes() const noexcept;
  const std::vector<ArmContact>& collision_log() const noexcept;
  /// Unplanned part contact episodes (PartContact) since construction, counted every step: a
  /// (arm geom, part) pair counts once when it starts touching and again only after it was apart
  /// for more than 0.1 s (a sliding pad chatters on and off).
  /// The grasped part may touch the fingers and the palm from a close request on, while it is
  /// held, and for 1 s after the request ended (the release). Arm-link and other-part contacts
  /// are also in collision_episodes() (by body); the target part's are only here. The log keeps
  /// the first kPartContactLogCapacity episodes; the count goes on.
  static constexpr std::size_t kPartContactLogCapacity = 4096;
  int part_contact_episodes() const noexcept;
  const std::vector<PartContact>& part_contact_log() const noexcept;
  /// A label recorded with the part contacts that begin from now on (the cell's phase); it must
  /// outlive the world (a string literal). nullptr clears it.
  void set_contact_label(const char* label) noexcept;
  /// A geom's name ("pad_a", "link5", ...; "geomN" when it has none).
  std::string geom_name(int geom) const;

  // --- cameras
  hal::Intrinsics intrinsics(CameraId id) const noexcept;
  /// Optical frame (x right, y down, z forward) in the world, at the current state.
  Pose T_world_camera(CameraId id) const noexcept;
  /// Render now. `depth_raw`: metric depth along the optical axis before the sensor model;
  /// `depth_sensor`: after the Kinect model (noise/quantization/invalid). Any may be null.
  void render(CameraId id, hal::RgbImage* rgb, hal::DepthImage* depth_raw,
              hal::DepthImage* depth_sensor);
  /// Enable periodic rendering inside step() at each camera's rate (lockstep).
  void set_camera_streaming(CameraId id, bool on) noexcept;
  /// Latest streamed frames (copied out); false when none yet. `since_sequence` filters old ones.
  bool latest_rgbd(hal::RgbdFrame& out, std::uint64_t since_sequence) const;
  bool latest_rgb(CameraId id, hal::RgbFrame& out, std::uint64_t since_sequence) const;
  /// Which GL backend rendered ("egl", "osmesa" or "none").
  std::string gl_backend() const;
  /// Time the phases of every render (resets the sums). Off by default.
  void set_render_profiling(bool on) noexcept;
  RenderProfile render_profile(CameraId id) const noexcept;

  // --- diagnostics
  /// The generated MJCF text.
  const std::string& mjcf() const noexcept;
  /// FNV-1a hash of the full physics state (qpos, qvel, act, time) for determinism checks.
  std::uint64_t state_hash() const noexcept;
  const model::CellConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::sim
