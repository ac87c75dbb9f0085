#pragma once
// A cell backend without a simulator, for the tests of the cell's tasks and planners: the control
// core in lockstep over the rigid-arm plant of the control tests (the robot model's dynamics), a
// gripper whose fingers move at a fixed speed and stop on an object when the test puts one
// between them, a conveyor whose encoder integrates the belt's speed, and cameras that deliver
// nothing unless a test scripts their frames (the tasks' part sensors are scripted by the tests).
// No MuJoCo, no rendering.
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "rigid_arm.hpp"
#include "trackpick/cell/backend.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/control/executive.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/hal/camera.hpp"
#include "trackpick/hal/conveyor.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell::test {

// Fingers move at 0.1 m/s towards the requested opening; with an object of `object_width_m`
// between the pads (object_present) a closing stops there with object_detected.
class FakeGripper final : public hal::Gripper {
 public:
  FakeGripper() : hal::Gripper("fake gripper") {}
  bool object_present = false;
  double object_width_m = 0.04;
  bool fail_writes = false;  // the device stops answering
  // the fingers move on by themselves between commands (as the device does)
  hal::Result read(hal::TimeNs t, double dt) noexcept override {
    status_.stamp_ns = t;
    if (fail_writes) return set_fault("fake gripper: no answer");
    const hal::GripperCommand& c = latched_;
    if (!status_.activated || !c.go) return hal::Result::kOk;
    const double goal = hal::gripper_opening_m(c.position);
    double next = opening_;
    const double step = 0.1 * dt;
    if (goal < opening_) next = std::max(goal, opening_ - step);
    if (goal > opening_) next = std::min(goal, opening_ + step);
    status_.object_detected = false;
    if (object_present && goal < object_width_m && next <= object_width_m) {
      next = std::max(next, object_width_m);
      status_.object_detected = true;
    }
    status_.moving = std::abs(next - opening_) > 1e-12;
    opening_ = next;
    status_.opening_m = opening_;
    status_.position = hal::gripper_position_for_opening(opening_);
    return hal::Result::kOk;
  }
  hal::Result write(hal::TimeNs, double) noexcept override {
    if (fail_writes) return set_fault("fake gripper: no answer");
    latched_ = command_;
    if (latched_.activate) status_.activated = true;
    status_.mode = latched_.mode;
    return hal::Result::kOk;
  }
  double opening() const { return opening_; }

 private:
  double opening_ = 0.155;
  hal::GripperCommand latched_;
};

// The encoder integrates the commanded drive speed (no slip); no light-sensor edges unless the
// test pushes one.
class FakeConveyor final : public hal::Conveyor {
 public:
  FakeConveyor() : hal::Conveyor("fake conveyor") { status_.counts_per_metre = 10000; }
  double max_speed_mps() const noexcept override { return 0.5; }
  hal::Result read(hal::TimeNs t, double dt) noexcept override {
    travel_m_ += drive_speed_mps(t) * dt;
    status_.stamp_ns = t;
    status_.running = run_request_;
    status_.speed_setpoint_mps = speed_request_mps_;
    status_.encoder_counts = std::llround(travel_m_ * status_.counts_per_metre);
    return hal::Result::kOk;
  }
  hal::Result write(hal::TimeNs, double) noexcept override { return hal::Result::kOk; }
  void arrival(hal::TimeNs t) noexcept { push_edge({t, true}); }
  double travel_m() const { return travel_m_; }

 private:
  double travel_m_ = 0;
};

// A camera that delivers nothing unless the test scripts it: `script` (when set) answers every
// grab (it fills the frame, stamps it and says what grab() returns: a new frame, none, a fault).
template <class Camera, class Frame>
class ScriptedCamera final : public Camera {
 public:
  explicit ScriptedCamera(const char* name) : Camera(name) {}
  std::function<hal::FrameResult(Frame&)> script;
  int grabs = 0;  // grab() calls so far
  hal::Intrinsics intrinsics() const noexcept override { return {}; }
  double rate_hz() const noexcept override { return 30.0; }
  hal::FrameResult grab(Frame& out) override {
    ++grabs;
    return script ? script(out) : hal::FrameResult::kNoNewFrame;
  }
};
using FakeRgbdCamera = ScriptedCamera<hal::RgbdCamera, hal::RgbdFrame>;
using FakeRgbCamera = ScriptedCamera<hal::RgbCamera, hal::RgbFrame>;

class FakeBackend final : public CellBackend, private control::LockstepPlant {
 public:
  explicit FakeBackend(const control::JointVector* q0 = nullptr)
      : model_(robot::load_robot(robot::default_robot_path())),
        arm_(model_),
        stop_(control::JointMotionLimits::from_model(model_)) {
    if (q0) arm_.set_state(*q0);
    const control::ControlCoreConfig cc =
        control::load_core_config(model_, robot::data_path("control/safety.yaml"));
    core_ = std::make_unique<control::ControlCore>(model_, cc, arm_, stop_);
    core_->attach_gripper(&gripper_);
    passive_ = std::make_unique<control::PassiveSkills>(model_, *core_);
    control::ExecutiveConfig ec;
    ec.request_realtime = false;
    ec.lock_memory = false;
    exec_ = std::make_unique<control::Executive>(*core_, passive_.get(), nullptr, ec);
    (void)gripper_.configure();
    (void)gripper_.activate();
    (void)conveyor_.configure();
    (void)conveyor_.activate();
    (void)kinect_.configure();
    (void)webcam_.configure();
    advance(0.01);  // the core's first cycles: it holds where the arm stands
  }

  const robot::RobotModel& model() const override { return model_; }
  control::ControlCore& core() override { return *core_; }
  hal::Gripper& gripper() override { return gripper_; }
  hal::Conveyor& conveyor() override { return conveyor_; }
  hal::RgbdCamera& kinect() override { return kinect_; }
  hal::RgbCamera& webcam() override { return webcam_; }
  Pose T_base_kinect() const override { return Pose::Identity(); }
  Pose T_flange_webcam() const override { return Pose::Identity(); }
  double time_s() const override { return 1e-9 * static_cast<double>(t_ns_); }
  void advance(double seconds) override {
    const auto n = static_cast<std::uint64_t>(std::llround(seconds / 1e-3));
    if (n > 0) exec_->run_lockstep(n, this);
  }
  control::SkillStatus run_skill(control::ActiveSkill& skill, double timeout_s) override {
    const std::uint64_t f0 = core_->skills_finished();
    if (!core_->start(skill)) return control::SkillStatus::failed;
    for (double t = 0; t < timeout_s; t += 1e-3) {
      advance(1e-3);
      const control::RobotState s = core_->state();
      if (s.skills_finished > f0) return s.last_skill_status;
    }
    core_->request_stop();
    advance(1.0);
    return control::SkillStatus::running;
  }

  FakeGripper& fake_gripper() { return gripper_; }
  FakeConveyor& fake_conveyor() { return conveyor_; }
  FakeRgbdCamera& fake_kinect() { return kinect_; }
  FakeRgbCamera& fake_webcam() { return webcam_; }
  control::test::RigidArm& arm() { return arm_; }
  std::uint64_t cycles() const { return cycles_; }
  // called after every cycle (the test's script: a push, a part between the fingers...)
  std::function<void(FakeBackend&)> on_cycle;

 private:
  void advance(std::int64_t dt_ns) noexcept override {
    (void)conveyor_.write(t_ns_, 1e-9 * static_cast<double>(dt_ns));
    arm_.advance(dt_ns);
    t_ns_ += dt_ns;
    ++cycles_;
    (void)conveyor_.read(t_ns_, 1e-9 * static_cast<double>(dt_ns));
    if (on_cycle) on_cycle(*this);
  }

  robot::RobotModel model_;
  control::test::RigidArm arm_;
  control::StopSkill stop_;
  std::unique_ptr<control::ControlCore> core_;
  std::unique_ptr<control::PassiveSkills> passive_;
  std::unique_ptr<control::Executive> exec_;
  FakeGripper gripper_;
  FakeConveyor conveyor_;
  FakeRgbdCamera kinect_{"fake kinect"};
  FakeRgbCamera webcam_{"fake webcam"};
  std::int64_t t_ns_ = 0;
  std::uint64_t cycles_ = 0;
};

}  // namespace trackpick::cell::test
