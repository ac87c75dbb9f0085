// The eye-in-hand interception task on a scripted fake backend (no MuJoCo): its transitions,
// including each failure path, with the real planners, strategies, belt Kalman filter, webcam
// policy and control core; the wrist webcam's pipeline replaced by a script.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <vector>

#include "fake_backend.hpp"
#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/eye_in_hand_intercept.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/cell/track_planning.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
using tc::FailureCause;
using State = tc::EyeInHandIntercept::State;
using trackpick::Pose;

namespace {

// The webcam pipeline replaced by a script: a part riding on the belt (its travel from the
// conveyor's encoder), measured at 30 Hz where it truly is while `visible`, and the conveyor
// edge seen `yaw_offset_rad` off the belt direction of the cell file.
class ScriptedWebcam final : public tc::WristPartSensor {
 public:
  ScriptedWebcam(tc::test::FakeBackend& b, Eigen::Vector3d p0, Eigen::Vector3d dir)
      : b_(b), p0_(std::move(p0)), dir_(std::move(dir)) {}
  bool can_activate = true;
  bool visible = true;
  double yaw_offset_rad = 0;
  bool active = false;
  int looks = 0;
  trackpick::tracking::CameraIntrinsics K;

  trackpick::tracking::CameraIntrinsics intrinsics() const override { return K; }
  bool activate_sensor() override {
    if (!can_activate) return false;
    active = true;
    return true;
  }
  void deactivate_sensor() override { active = false; }
  bool next_frame(double t_min, double& t_frame) override {
    const double t = b_.time_s();
    if (!active || t < next_t_) return false;
    next_t_ = t + 1.0 / 30.0;
    if (t < t_min) return false;
    t_frame = t;
    return true;
  }
  tc::WristSighting look(const tc::WristView&) override {
    ++looks;
    tc::WristSighting s;
    if (visible) {
      s.located = s.measured = true;
      s.p_base_part = part_now();
    }
    s.edge = true;
    s.belt_yaw_rad = std::atan2(dir_.y(), dir_.x()) + yaw_offset_rad;
    return s;
  }
  Eigen::Vector3d part_now() const { return p0_ + b_.fake_conveyor().travel_m() * dir_; }

 private:
  tc::test::FakeBackend& b_;
  Eigen::Vector3d p0_, dir_;
  double next_t_ = 0;
};

trackpick::tracking::CameraIntrinsics webcam_intrinsics() {
  trackpick::tracking::CameraIntrinsics K;
  K.fx = K.fy = 600;
  K.cx = 320;
  K.cy = 240;
  K.width = 640;
  K.height = 480;
  return K;
}

struct Rig {
  explicit Rig(const std::string& strategy = "rendezvous", double belt_speed = 0.05)
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell)),
        backend(&seq.initial_q),
        kin(backend.model()),
        pick_place(backend, db, seq, cell, {}) {
    const Pose T_base_world = backend.model().T_world_base.inverse();
    tc::RunOptions o;
    o.belt_speed_mps = belt_speed;
    const tc::CellSettings settings = tc::load_cell_settings(cell);
    const tc::StaticCellConfig sc = tc::run_static_config(
        cell, trackpick::robot::data_path("cell.yaml"), T_base_world, o, settings);
    config = tc::run_tracking_config(cell, T_base_world, sc, strategy, 1.4, settings);
    eih = settings.eye_in_hand;
    // a box 4 × 4 × 2 cm on the belt at the light sensor, its origin at its centre; its grasp
    // 3 cm above the belt with the tool as it points at the initial point (down)
    const Eigen::Vector3d p = sc.pick_point_base;
    T_part.translation() = p + Eigen::Vector3d(0, 0, 0.01);
    for (double x : {-0.02, 0.02})
      for (double y : {-0.02, 0.02})
        for (double z : {-0.01, 0.01}) points.emplace_back(x, y, z);
    grasp.part = "box";  // no mesh of it in the cell's parts: the fingers always clear
    grasp.opening_m = 0.08;
    grasp.force_n = 30;
    choice.grasp = &grasp;
    choice.T_tool = Pose::Identity();
    choice.T_tool.linear() = kin.tool_at(seq.initial_q).linear();
    choice.T_tool.translation() = p + Eigen::Vector3d(0, 0, 0.03);
    webcam = std::make_unique<ScriptedWebcam>(backend, T_part.translation(), config.belt.direction);
    webcam->K = webcam_intrinsics();
    backend.fake_gripper().object_width_m = 0.04;
  }
  // the window as the cell finds it: where the grasp stays reachable along the belt
  double reachable_exit() {
    return tc::reachable_window(kin, backend.model(), choice.T_tool, config.belt.direction,
                                config.belt.s_of(T_part.translation()), config.belt.s_exit,
                                config.reach_step_m, config.hover_height_m, config.lift_height_m,
                                tc::measured_q(backend.core().state()))
        .s_exit;
  }
  tc::EyeInHandIntercept make(double s_exit) {
    tc::EyeInHandJob j;
    j.T_base_part = T_part;
    j.choice = choice;
    j.s_exit = s_exit;
    j.part_points = points;
    return tc::EyeInHandIntercept(tc::EyeInHandEnv{backend, kin, config, eih, pick_place,
                                                   [this](double t_own) {
                                                     ++arrival_polls;
                                                     t_own_edges = t_own;
                                                   }},
                                  *webcam, std::move(j));
  }
  // run the task to its end as the runtime does, recording every state it was in
  tc::InterceptOutcome run(tc::EyeInHandIntercept& task) {
    for (double wait = task.tick(); !task.finished(); wait = task.tick()) {
      states.insert(task.state());
      backend.advance(wait);
    }
    states.insert(task.state());
    return task.outcome();
  }
  bool visited(State s) const { return states.count(s) > 0; }
  bool core_idle() { return backend.core().core_state() == trackpick::control::CoreState::idle; }
  bool closed_fingers() { return backend.fake_gripper().command().position == 255; }

  trackpick::model::CellConfig cell;
  tc::SequenceConfig seq;
  tc::test::FakeBackend backend;
  trackpick::control::ArmKinematics kin;
  trackpick::grasp::OperationDb db;
  tc::PickPlace pick_place;
  tc::TrackingCellConfig config;
  tc::EyeInHandConfig eih;
  Pose T_part = Pose::Identity();
  std::vector<Eigen::Vector3d> points;
  trackpick::grasp::Grasp grasp;
  trackpick::grasp::GraspChoice choice;
  std::unique_ptr<ScriptedWebcam> webcam;
  std::set<State> states;
  int arrival_polls = 0;
  double t_own_edges = 0;
};

}  // namespace

TEST(EyeInHandIntercept, FollowsThePartWithWebcamUpdatesThenGraspsItWithTheBeltVelocity) {
  Rig rig;
  rig.backend.fake_gripper().object_present = true;
  rig.webcam->yaw_offset_rad = 2.0 * M_PI / 180.0;  // the belt 2° off the cell file's direction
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
  EXPECT_EQ(task.state(), State::done);
  for (State s : {State::open_hand, State::move_started, State::to_part, State::track, State::end})
    EXPECT_TRUE(rig.visited(s)) << static_cast<int>(s);
  EXPECT_FALSE(rig.visited(State::brake));
  EXPECT_TRUE(io.lifted) << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_TRUE(io.object_detected);
  EXPECT_EQ(io.cause, FailureCause::none) << io.failure;
  // the policy's three webcam updates at least before the descent, each fused
  EXPECT_GE(io.webcam_updates, rig.eih.policy.min_updates);
  EXPECT_EQ(io.fused, io.webcam_updates);
  // the moving calibration took the belt edge's 2°
  EXPECT_NEAR(io.belt_yaw_correction_deg, 2.0, 1e-6);
  // velocity matched at the close: within 1 cm/s of the belt's 5 cm/s
  ASSERT_GE(close_speed_error, 0) << "the fingers never closed";
  EXPECT_LT(close_speed_error, 0.01);
  // the grasp made is handed to the check; the webcam off, the core let go, the belt stopped
  ASSERT_NE(task.grasp_context(), nullptr);
  EXPECT_EQ(task.grasp_context()->type, "box");
  EXPECT_FALSE(rig.webcam->active);
  EXPECT_TRUE(rig.core_idle());
  EXPECT_FALSE(rig.backend.conveyor().status().running);
  const auto tool = tc::measured_tool_state(rig.backend, rig.kin);
  EXPECT_GT(tool.T_base_tool.translation().z(), rig.choice.T_tool.translation().z() + 0.03);
  EXPECT_GT(io.belt_travel_lifting_m, 0);
  // the light sensor was read all along; the part's own edges are those before its tail passed
  EXPECT_GT(rig.arrival_polls, 10);
  EXPECT_GT(rig.t_own_edges, 0);
}

TEST(EyeInHandIntercept, TheMoveOverheadIsRestartedWithTheRefinedLead) {
  Rig rig;
  rig.backend.fake_gripper().object_present = true;
  auto task = rig.make(rig.reachable_exit());
  // where the tool is when the move ends (the first track period)
  Eigen::Vector3d tool_at_arrival = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d part_at_arrival = Eigen::Vector3d::Constant(NAN);
  for (double wait = task.tick(); !task.finished(); wait = task.tick()) {
    if (task.state() == State::track && !tool_at_arrival.allFinite()) {
      tool_at_arrival = tc::measured_tool_state(rig.backend, rig.kin).T_base_tool.translation();
      part_at_arrival = rig.webcam->part_now();
    }
    rig.backend.advance(wait);
  }
  // the first lead (the slowest joint or the tool at its limit) is not the move's own duration:
  // the move is planned again from it, so the arm arrives where the part then is
  EXPECT_GE(task.overhead_moves(), 2);
  EXPECT_LE(task.overhead_moves(), 3);
  ASSERT_TRUE(tool_at_arrival.allFinite()) << "the arm never got over the part";
  // over the part (horizontally within the view tolerance plus the follow's own offset)
  EXPECT_LT((tool_at_arrival - part_at_arrival).head<2>().norm(), 0.06);
  EXPECT_TRUE(task.outcome().lifted) << task.outcome().failure;
}

TEST(EyeInHandIntercept, TheThesisStrategyGraspsTooThroughTheRegistry) {
  Rig rig("thesis");
  rig.backend.fake_gripper().object_present = true;
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_TRUE(io.lifted && io.object_detected) << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_GE(io.webcam_updates, rig.eih.policy.min_updates);
  EXPECT_TRUE(rig.core_idle());
}

TEST(EyeInHandIntercept, AGraspOnNothingIsClosedOnNothing) {
  Rig rig;
  rig.backend.fake_gripper().object_present = false;
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_TRUE(io.lifted);
  EXPECT_FALSE(io.object_detected);
  EXPECT_EQ(io.cause, FailureCause::closed_on_nothing) << io.failure;
  EXPECT_EQ(task.grasp_context(), nullptr);  // nothing to check
}

TEST(EyeInHandIntercept, APartTheWebcamLosesIsMissedWithoutAClose) {
  Rig rig;
  rig.webcam->visible = false;  // the webcam never finds the part
  const double s0 = rig.config.belt.s_of(rig.T_part.translation());
  auto task = rig.make(std::min(rig.reachable_exit(), s0 + 0.25));
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_FALSE(io.lifted);
  EXPECT_EQ(io.cause, FailureCause::window_too_short)
      << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_NE(io.failure.find("0 of 3 webcam updates"), std::string::npos) << io.failure;
  EXPECT_EQ(io.webcam_updates, 0);
  EXPECT_GT(rig.webcam->looks, 0);  // it looked
  EXPECT_FALSE(rig.closed_fingers());
  EXPECT_TRUE(rig.core_idle());
  EXPECT_FALSE(rig.webcam->active);
}

TEST(EyeInHandIntercept, AGraspOutOfReachIsGivenUpWithoutMoving) {
  Rig rig;
  // the part 1.5 m away from the base: no follow pose over it
  rig.choice.T_tool.translation() += Eigen::Vector3d(0, 1.5, 0);
  rig.T_part.translation() += Eigen::Vector3d(0, 1.5, 0);
  const auto q0 = tc::measured_q(rig.backend.core().state());
  auto task = rig.make(rig.config.belt.s_exit);
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::unreachable) << io.failure;
  // given up at once (the core held: nothing to wait for), before any move
  EXPECT_FALSE(rig.visited(State::move_started));
  EXPECT_LT((tc::measured_q(rig.backend.core().state()) - q0).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_TRUE(rig.core_idle());
  EXPECT_FALSE(rig.backend.conveyor().status().running);  // stopped again
  EXPECT_FALSE(rig.webcam->active);
}

TEST(EyeInHandIntercept, AWindowTooShortForTheWebcamTrackingIsGivenUpBeforeTheArmMoves) {
  Rig rig;
  // the window ends 4 cm downstream of the part: not the updates and the descent at 5 cm/s
  const double s0 = rig.config.belt.s_of(rig.T_part.translation());
  const auto q0 = tc::measured_q(rig.backend.core().state());
  auto task = rig.make(s0 + 0.04);
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::window_too_short)
      << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_TRUE(tc::is_missed(io.cause));
  EXPECT_NE(io.failure.find("too short for the webcam tracking"), std::string::npos) << io.failure;
  EXPECT_FALSE(rig.visited(State::move_started));
  EXPECT_FALSE(rig.backend.conveyor().status().running);  // the give-up stopped it again
  EXPECT_LT((tc::measured_q(rig.backend.core().state()) - q0).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_FALSE(rig.closed_fingers());
  EXPECT_TRUE(rig.core_idle());
}

TEST(EyeInHandIntercept, ASafetyStopWhileTrackingStopsTheBeltAndEndsTheTask) {
  Rig rig;
  rig.backend.fake_gripper().object_present = true;
  // once the arm follows the part, a hard push on the tool: the safety monitor stops the arm
  bool tracking = false;
  rig.backend.on_cycle = [&](tc::test::FakeBackend& b) {
    if (tracking) b.arm().tool_wrench_ << 0, 0, -400, 0, 0, 0;
  };
  auto task = rig.make(rig.reachable_exit());
  for (double wait = task.tick(); !task.finished(); wait = task.tick()) {
    rig.states.insert(task.state());
    tracking = tracking || task.state() == State::track;
    rig.backend.advance(wait);
  }
  const tc::InterceptOutcome& io = task.outcome();
  EXPECT_TRUE(rig.states.count(State::brake));
  EXPECT_EQ(io.cause, FailureCause::safety_stop) << io.failure;
  EXPECT_FALSE(io.lifted);
  EXPECT_FALSE(rig.backend.conveyor().status().running);
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::fault);
}

TEST(EyeInHandIntercept, AnInterceptionThatTakesTooLongWhileTrackingTimesOut) {
  Rig rig;
  rig.backend.fake_gripper().object_present = true;
  rig.webcam->visible = false;  // the follow goes on without updates...
  // ... past the time-out, well before the window runs out
  rig.config.track_timeout_s = 2.5;
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  ASSERT_TRUE(rig.visited(State::track)) << io.failure;
  EXPECT_EQ(io.cause, FailureCause::timed_out) << tc::to_string(io.cause) << ": " << io.failure;
  EXPECT_FALSE(rig.closed_fingers());
  EXPECT_TRUE(rig.core_idle());
}

TEST(EyeInHandIntercept, ATimeOutOnTheWayOverReleasesTheMoveBeforeTheTaskEnds) {
  Rig rig;
  rig.config.track_timeout_s = 0.3;  // well under the move overhead
  auto task = rig.make(rig.reachable_exit());
  const tc::InterceptOutcome io = rig.run(task);
  EXPECT_EQ(io.cause, FailureCause::motion_failed) << io.failure;
  EXPECT_TRUE(rig.visited(State::release));
  EXPECT_FALSE(rig.visited(State::track));
  // the core let go of the move (it lives in the task): idle, the arm at rest
  EXPECT_TRUE(rig.core_idle());
  EXPECT_LT(tc::measured_tool_state(rig.backend, rig.kin).v.norm(), 0.01);
  EXPECT_FALSE(rig.webcam->active);
}

TEST(EyeInHandIntercept, AWebcamThatCannotBeActivatedIsADeviceFailure) {
  Rig rig;
  rig.webcam->can_activate = false;
  auto task = rig.make(rig.reachable_exit());
  EXPECT_EQ(rig.run(task).cause, FailureCause::device_unavailable);
  EXPECT_FALSE(rig.visited(State::move_started));
}

TEST(EyeInHandIntercept, AWebcamWithoutIntrinsicsOrAPartWithoutMeshIsRefused) {
  Rig rig;
  rig.webcam->K = {};
  auto task = rig.make(rig.reachable_exit());
  EXPECT_EQ(rig.run(task).cause, FailureCause::device_unavailable);
  Rig rig2;
  rig2.points.clear();
  auto task2 = rig2.make(rig2.reachable_exit());
  EXPECT_EQ(rig2.run(task2).cause, FailureCause::no_grasp);
}
