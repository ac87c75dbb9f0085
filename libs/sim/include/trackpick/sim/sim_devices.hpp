#pragma once
/// @file The HAL devices backed by the simulated cell (the embedded default backend). Each
/// device wraps a World; the world is stepped by whoever owns it (lockstep). read/write of the
/// joint group, gripper and conveyor are real-time safe (no allocation, locks or exceptions).
/// Fault plans inject faults, dropped samples/frames and latency for tests.
#include "trackpick/hal/camera.hpp"
#include "trackpick/hal/conveyor.hpp"
#include "trackpick/hal/fault.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/hal/joint_group.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {

/// The arm (or carrier) joints. Torque commands go to the joints as they are (the drives' current
/// loops); position and velocity commands run the drive's own servo as a position-controlled
/// industrial arm has it: per joint a PD on the position error (velocity commands integrated into
/// the set-point) with the velocity command as feed-forward, plus the arm's gravity and bias
/// torques, at a bandwidth of kServoBandwidth on the joint's inertia at configure time; the
/// torque clamped to the joint's limit. That decoupled servo suits an industrial arm (the UR5e);
/// it does not hold the iCeiRA arm, whose joints 1 and 3 are nearly coaxial at joint 2 near 0
/// (their counter-rotation has ~0.009 kg m^2 against ~0.5 kg m^2 on each joint: the PD tuned
/// on the joint's own inertia is unstable at 1 ms there); run that arm in torque mode.
class SimJointGroup final : public hal::JointGroup {
 public:
  /// Bandwidth of the position/velocity servo [rad/s] (assumed; kp dt^2 = 0.0225 at 1 ms).
  static constexpr double kServoBandwidth = 150.0;
  explicit SimJointGroup(World& world) : JointGroup("sim_arm"), world_(world) {}
  int dof() const noexcept override { return world_.arm_dof(); }
  bool supports(hal::CommandMode) const noexcept override { return true; }
  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;
  void set_fault_plan(const hal::FaultPlan& p) { faults_.set_plan(p); }

 private:
  hal::Result on_configure() override;
  hal::Result on_deactivate() override;
  World& world_;
  hal::FaultInjector faults_;
  Eigen::VectorXd limits_, zero_;
  // the servo of the position/velocity modes (sized in on_configure)
  Eigen::VectorXd kp_, kd_, q_set_, q_, qd_, tau_meas_, tau_;
  bool set_point_valid_ = false;  // q_set_ follows velocity commands from the measured q
  hal::CommandMode last_mode_ = hal::CommandMode::kTorque;
};

/// The Robotiq 3-finger gripper.
class SimGripper final : public hal::Gripper {
 public:
  explicit SimGripper(World& world) : Gripper("sim_gripper"), world_(world) {}
  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;
  void set_fault_plan(const hal::FaultPlan& p) { faults_.set_plan(p); }

 private:
  hal::Result on_deactivate() override;
  World& world_;
  hal::FaultInjector faults_;
};

/// The conveyor, its encoder and light sensor.
class SimConveyor final : public hal::Conveyor {
 public:
  explicit SimConveyor(World& world) : Conveyor("sim_conveyor"), world_(world) {}
  double max_speed_mps() const noexcept override { return world_.config().conveyor.max_speed_mps; }
  hal::Result read(hal::TimeNs time_ns, double period_s) noexcept override;
  hal::Result write(hal::TimeNs time_ns, double period_s) noexcept override;
  void set_fault_plan(const hal::FaultPlan& p) { faults_.set_plan(p); }

 private:
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  World& world_;
  hal::FaultInjector faults_;
  std::int64_t counts_at_activation_ = 0;
};

/// The Kinect (RGB-D). Activation starts 30 Hz rendering inside World::step().
class SimRgbdCamera final : public hal::RgbdCamera {
 public:
  explicit SimRgbdCamera(World& world) : RgbdCamera("sim_kinect"), world_(world) {}
  hal::Intrinsics intrinsics() const noexcept override {
    return world_.intrinsics(CameraId::kKinect);
  }
  double rate_hz() const noexcept override { return world_.config().camera("kinect").rate_hz; }
  /// Dropped frames are skipped; with latency a frame is returned only once the simulated time
  /// passed stamp + latency (latency below one frame period).
  hal::FrameResult grab(hal::RgbdFrame& out) override;
  void set_fault_plan(const hal::FaultPlan& p) { faults_.set_plan(p); }
  std::uint64_t dropped() const { return dropped_; }

 private:
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  World& world_;
  hal::FaultInjector faults_;
  hal::RgbdFrame pending_;
  std::uint64_t last_seq_ = 0;
  std::uint64_t dropped_ = 0;
  bool has_pending_ = false;
};

/// The webcam on the flange (RGB).
class SimRgbCamera final : public hal::RgbCamera {
 public:
  explicit SimRgbCamera(World& world) : RgbCamera("sim_webcam"), world_(world) {}
  hal::Intrinsics intrinsics() const noexcept override {
    return world_.intrinsics(CameraId::kWebcam);
  }
  double rate_hz() const noexcept override { return world_.config().camera("webcam").rate_hz; }
  hal::FrameResult grab(hal::RgbFrame& out) override;
  void set_fault_plan(const hal::FaultPlan& p) { faults_.set_plan(p); }

 private:
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  World& world_;
  hal::FaultInjector faults_;
  hal::RgbFrame pending_;
  std::uint64_t last_seq_ = 0;
  bool has_pending_ = false;
};

}  // namespace trackpick::sim
