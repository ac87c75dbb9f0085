// The eye-to-hand interception task on a scripted fake backend (no MuJoCo): its transitions,
// including each failure path, with the real planners, strategies, part queue and control core.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "fake_backend.hpp"
#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/eye_to_hand_intercept.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
using tc::FailureCause;
using trackpick::Pose;

namespace {

// The Kinect pipeline replaced by a script: a part riding on the belt (its travel from the
// conveyor's encoder), seen at 30 Hz while `visible`.
class ScriptedSensor final : public tc::BeltPartSensor {
 public:
  ScriptedSensor(tc::test::FakeBackend& b, Eigen::Vector3d p0, Eigen::Vector3d dir)
      : b_(b), p0_(std::move(p0)), dir_(std::move(dir)) {}
  bool can_activate = true;
  bool visible = true;
  int activations = 0;
  bool active = false;
  bool activate_sensor() override {
    if (!can_activate) return false;
    ++activations;
    active = true;
    return true;
  }
  void deactivate_sensor() override { active = false; }
  bool next_frame(double t_min, double& t_frame,
                  std::vector<trackpick::tracking::Detection>& dets) override {
    const double t = b_.time_s();
    if (!active || t < next_t_) return false;
    next_t_ = t + 1.0 / 30.0;
    if (t < t_min) return false;
    t_frame = t;
    dets.clear();
    if (visible) {
      trackpick::tracking::Detection d;
      d.p_base = part_now();
      d.t = t;
      dets.push_back(d);
    }
    return true;
  }
  Eigen::Vector3d part_now() const { return p0_ + b_.fake_conveyor().travel_m() * dir_; }

 private:
  tc::test::FakeBackend& b_;
  Eigen::Vector3d p0_, dir_;
  double next_t_ = 0;
};

struct Rig {
  explicit Rig(const std::string& strategy = "rendezvous", double belt_speed = 0.10)
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell)),
        backend(&seq.initial_q),
        kin(backend.model()) {
    const Pose T_base_world = backend.model().T_world_base.inverse();
    tc::RunOptions o;
    o.belt_speed_mps = belt_speed;
    const tc::CellSettings settings = tc::load_cell_settings(cell);
    const tc::StaticCellConfig sc = tc::run_static_config(
        cell, trackpick::robot::data_path("cell.yaml"), T_base_world, o, settings);
    config = tc::run_tracking_config(cell, T_base_world, sc, strategy, 1.4, settings);
    // a part 1 cm high at the light sensor, its grasp 3 cm above the belt with the tool as it
    // points at the initial point (down)
    const Eigen::Vector3d p = sc.pick_point_base;
    T_part.translation() = p + Eigen::Vector3d(0, 0, 0.01);
    grasp.part = "block";
    grasp.opening_m = 0.08;
    grasp.force_n = 30;
    choice.grasp = &grasp;
    choice.T_tool = Pose::Identity();
    choice.T_tool.linear() = kin.tool_at(seq.initial_q).linear();
    choice.T_tool.translation() = p + Eigen::Vector3d(0, 0, 0.03);
    sensor = std::make_unique<ScriptedSensor>(backend, T_part.translation(), config.belt.direction);
    backend.fake_gripper().object_width_m = 0.04;
  }
  tc::InterceptJob job(double s_exit) const {
    tc::InterceptJob j;
    j.T_base_part = T_part;
    j.choice = choice;
    j.s_exit = s_exit;
    j.hover_m = config.hover_height_m;
    return j;
  }
  // the window as the cell finds it: where the grasp stays reachable along the belt
  double reachable_exit() {
    return tc::reachable_window(kin, backend.model(), choice.T_tool, config.belt.direction,
                                config.belt.s_of(T_part.translation()), config.belt.s_exit,
                                config.reach_step_m, config.hover_height_m, config.lift_height_m,
                                tc::measured_q(backend.core().state()))
        .s_exit;
  }
  // run the task to its end; the tool speed and the part's velocity when the fingers closed
  tc::InterceptOutcome run(tc::EyeToHandIntercept& task) {
    tc::CellRuntime(backend).run(task);
    return task.outcome();
  }
  tc::EyeToHandIntercept make(double s_exit) {
    return tc::EyeToHandIntercept(
        tc::TrackEnv{backend, kin, config, 1.0, [this] { ++arrival_polls; }}, *sensor, job(s_exit));
  }

  trackpick::model::CellConfig cell;
  tc::SequenceConfig seq;
  tc::test::FakeBackend backend;
  trackpick::control::ArmKinematics kin;
  tc::TrackingCellConfig config;
  Pose T_part = Pose::Identity();
  trackpick::grasp::Grasp grasp;
  trackpick::grasp::GraspChoice choice;
  std::unique_ptr<ScriptedSensor> sensor;
  int arrival_polls = 0;
};

bool core_idle(tc::test::FakeBackend& b) {
  return b.core().core_state() == trackpick::control::CoreState::idle;
}

}  // namespace

TEST(EyeToHandIntercept, GraspsAPartMovingWithTheBeltAndLiftsIt) {
  Rig rig;
  rig.backend.fake_gripper().object_present = true;
  // the tool's velocity when the fingers begin to close, against the belt's
  double close_speed_error = -1;
  rig.backend.on_cycle = [&](tc::test::FakeBackend& b) {
    if (close_speed_error < 0 && b.fake_gripper().command().position == 255) {
      const auto tool = tc::measured_tool_state(b, rig.kin);
      close_speed_error =
          (tool.v - rig.config.base.belt_speed_mps * rig.config.belt.direction).norm();
    }
  };
  const double s_exit = rig.reachable_exit();
  ASSERT_GT(s_exit, rig.config.belt.s_of(rig.T_part.translation()) + 0.1);
  auto task = rig.make(s_exit);
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(task.state(), tc::EyeToHandIntercept::State::done);
  EXPECT_TRUE(io.lifted) << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_TRUE(io.object_detected);
  EXPECT_EQ(io.cause, FailureCause::none) << io.failure;
  EXPECT_GT(io.frames, 10);  // the sensor was read all along
  EXPECT_GT(rig.arrival_polls, 10);
  // velocity matched at the close: within 2 cm/s of the belt's 10 cm/s
  ASSERT_GE(close_speed_error, 0) << "the fingers never closed";
  EXPECT_LT(close_speed_error, 0.02);
  // the tool above the grasp by the lift, the core let go of the tracking skill, the belt stopped
  const auto tool = tc::measured_tool_state(rig.backend, rig.kin);
  EXPECT_GT(tool.T_base_tool.translation().z(), rig.choice.T_tool.translation().z() + 0.03);
  EXPECT_TRUE(core_idle(rig.backend));
  EXPECT_FALSE(rig.backend.conveyor().status().running);
  EXPECT_GT(io.belt_travel_lifting_m, 0);
}

TEST(EyeToHandIntercept, TheThesisStrategyGraspsTooThroughTheRegistry) {
  Rig rig("thesis");
  rig.backend.fake_gripper().object_present = true;
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_TRUE(io.lifted && io.object_detected) << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_TRUE(core_idle(rig.backend));
}

TEST(EyeToHandIntercept, AGraspOnNothingIsClosedOnNothing) {
  Rig rig;
  rig.backend.fake_gripper().object_present = false;
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_TRUE(io.lifted);
  EXPECT_FALSE(io.object_detected);
  EXPECT_EQ(io.cause, FailureCause::closed_on_nothing) << io.failure;
}

TEST(EyeToHandIntercept, APartTheKinectDoesNotSeeIsLostBeforeTheArmMoves) {
  Rig rig;
  rig.sensor->visible = false;
  const auto q0 = tc::measured_q(rig.backend.core().state());
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::part_lost) << io.failure;
  EXPECT_FALSE(rig.sensor->active);  // switched off again
  EXPECT_LT((tc::measured_q(rig.backend.core().state()) - q0).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_FALSE(rig.backend.conveyor().status().running);
}

TEST(EyeToHandIntercept, AKinectThatCannotBeActivatedIsADeviceFailure) {
  Rig rig;
  rig.sensor->can_activate = false;
  auto task = rig.make(rig.reachable_exit());
  EXPECT_EQ(rig.run(task).cause, FailureCause::device_unavailable);
}

TEST(EyeToHandIntercept, AGripperThatStopsAnsweringFailsTheOpen) {
  Rig rig;
  rig.backend.fake_gripper().fail_writes = true;
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::gripper_failed) << io.failure;
  EXPECT_NE(io.failure.find("gripper open"), std::string::npos) << io.failure;
}

TEST(EyeToHandIntercept, AGraspOutOfReachIsRefusedWithoutMoving) {
  Rig rig;
  // the grasp 1.5 m away from the base: no hover solution
  rig.choice.T_tool.translation() += Eigen::Vector3d(0, 1.5, 0);
  rig.T_part.translation() += Eigen::Vector3d(0, 1.5, 0);
  rig.sensor = std::make_unique<ScriptedSensor>(rig.backend, rig.T_part.translation(),
                                                rig.config.belt.direction);
  auto task = rig.make(rig.config.belt.s_exit);
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::unreachable) << io.failure;
  EXPECT_TRUE(core_idle(rig.backend));
}

TEST(EyeToHandIntercept, AWindowTooShortForTheRendezvousRetreatsAndMisses) {
  Rig rig;
  // the window ends 8 cm downstream of the part: the arm reaches over it, but the descent and
  // the 0.7 s close do not fit in the 0.8 s the part takes to its end
  const double s0 = rig.config.belt.s_of(rig.T_part.translation());
  auto task = rig.make(s0 + 0.08);
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_FALSE(io.lifted);
  EXPECT_TRUE(io.cause == FailureCause::window_too_short || io.cause == FailureCause::passed_exit)
      << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_TRUE(tc::is_missed(io.cause));
  EXPECT_TRUE(core_idle(rig.backend));
  // the fingers never closed on the part
  EXPECT_NE(rig.backend.fake_gripper().command().position, 255);
}

TEST(EyeToHandIntercept, ASafetyStopWhileTrackingStopsTheBeltAndEndsTheTask) {
  Rig rig;
  rig.backend.fake_gripper().object_present = true;
  // once the arm tracks (the belt runs), a hard push on the tool: the safety monitor stops the arm
  rig.backend.on_cycle = [](tc::test::FakeBackend& b) {
    if (b.fake_conveyor().travel_m() > 0.02) b.arm().tool_wrench_ << 0, 0, -400, 0, 0, 0;
  };
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::safety_stop) << io.failure;
  EXPECT_FALSE(rig.backend.conveyor().status().running);
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::fault);
}

TEST(EyeToHandIntercept, AnInterceptionThatTakesTooLongTimesOut) {
  Rig rig;
  rig.config.track_timeout_s = 0.3;  // well under the rendezvous' time to the part
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::timed_out) << io.failure;
  EXPECT_TRUE(core_idle(rig.backend));
}

TEST(EyeToHandIntercept, ThePartLostWhileTrackingIsMissedAsPassedItsExit) {
  Rig rig;
  rig.config.queue.max_coast_s = 0.3;  // a track without measurements this long is lost
  rig.backend.on_cycle = [&](tc::test::FakeBackend& b) {
    if (b.fake_conveyor().travel_m() > 0.01) rig.sensor->visible = false;
  };
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_FALSE(io.lifted);
  EXPECT_EQ(io.cause, FailureCause::passed_exit) << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_TRUE(core_idle(rig.backend));
}
