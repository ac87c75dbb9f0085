// The part registry and the place sequence as a task of the cell runtime, without MuJoCo
// (fake_backend.hpp).
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "fake_backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/part_registry.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
using tc::PartState;
using trackpick::Pose;

namespace {

// polls the fake light sensor every control cycle into a registry (as the tracking cell's watch)
class Watch final : public tc::CellTask {
 public:
  Watch(tc::test::FakeBackend& b, tc::PartRegistry& r) : b_(b), r_(r) {}

 private:
  tc::Step step() override {
    trackpick::hal::LightEdge e;
    while (b_.conveyor().pop_edge(e))
      if (e.blocked)
        (void)r_.arrive(static_cast<double>(e.stamp_ns) * 1e-9,
                        b_.conveyor().status().encoder_counts);
    return tc::Step::wait(tc::SkillRun::poll_period_s());
  }
  tc::test::FakeBackend& b_;
  tc::PartRegistry& r_;
};

// a held part and a place 5 cm aside and 5 cm lower than the initial point
struct PlaceRig {
  PlaceRig()
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell)),
        backend(&seq.initial_q) {}
  void make() {
    pp = std::make_unique<tc::PickPlace>(
        backend, db, seq, cell,
        std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>>{});
    trackpick::control::ArmKinematics kin(backend.model());
    plan.T_place = kin.tool_at(seq.initial_q);
    plan.T_place.translation() += Eigen::Vector3d(0.05, 0.0, -0.05);
    plan.T_pre_place = plan.T_place;
    plan.T_pre_place.translation().z() += 0.05;
    grasp.part = "block";
    grasp.opening_m = 0.08;
    grasp.force_n = 30;
  }
  void hold() {  // the fingers closed on a part
    backend.fake_gripper().object_present = true;
    trackpick::control::GripperAction close(backend.gripper(), 4.0);
    ASSERT_TRUE(close.set_request(true, trackpick::hal::GripperMode::kBasic, 30));
    ASSERT_EQ(backend.run_skill(close, 4.0), trackpick::control::SkillStatus::done);
  }
  tc::PickOutcome place() {
    tc::PickOutcome out;
    auto task = pp->place_task(grasp, plan, out);
    tc::CellRuntime(backend).run(*task);
    EXPECT_TRUE(task->finished());
    return out;
  }

  trackpick::model::CellConfig cell;
  tc::SequenceConfig seq;
  tc::test::FakeBackend backend;
  trackpick::grasp::OperationDb db;
  std::unique_ptr<tc::PickPlace> pp;
  tc::PickPlace::PlacePlan plan;
  trackpick::grasp::Grasp grasp;
};

}  // namespace

TEST(PartRegistry, KeepsEveryStateChangeOfEachPartWithItsTime) {
  tc::PartRegistry r;
  const int a = r.arrive(1.0, 100);
  const int b = r.arrive(1.5, 150);
  EXPECT_NE(a, b);
  EXPECT_EQ(r.in_flight(), 2);
  r.recognized(a, "block", Pose::Identity(), 120, 2.0);
  r.set_state(a, PartState::planned, 2.1);
  r.set_state(a, PartState::planned, 2.2);  // a repeat is kept once
  r.set_state(a, PartState::approach, 2.3);
  r.finish(a, PartState::placed, tc::PartOutcome::placed_correct, tc::FailureCause::none, "", 9.0);
  const tc::PartEntry& e = r.at(a);
  EXPECT_EQ(e.type, "block");
  EXPECT_EQ(e.pose_counts, 120);
  EXPECT_EQ(e.arrival_counts, 100);
  ASSERT_EQ(e.timeline.size(), 5u);
  EXPECT_EQ(e.timeline[0].state, PartState::arrived);
  EXPECT_EQ(e.timeline[1].state, PartState::recognized);
  EXPECT_EQ(e.timeline[2].t_s, 2.1);
  EXPECT_EQ(e.timeline[4].state, PartState::placed);
  EXPECT_TRUE(e.finished());
  EXPECT_EQ(r.in_flight(), 1);
  EXPECT_EQ(r.at(b).state, PartState::arrived);  // the other part untouched
}

// The parts still on the belt: recognized, not in the hand or taken off, not past the belt's end;
// each carried along the belt from its stamp to now.
TEST(PartRegistry, PartsOnTheBeltAreCarriedAlongItAndExcludeThoseTakenOff) {
  tc::PartRegistry reg;
  trackpick::tracking::BeltFrame belt;
  belt.direction = Eigen::Vector3d::UnitY();
  const double cpm = 1000.0;
  const int passed = reg.arrive(1.0, 0);
  reg.recognized(passed, "hub", Pose(Eigen::Translation3d(0.2, 0.1, 0.3)), 100, 1.1);
  reg.finish(passed, PartState::passed, tc::PartOutcome::passed, tc::FailureCause::unreachable, "",
             1.2);
  const int held = reg.arrive(2.0, 200);
  reg.recognized(held, "bracket", Pose(Eigen::Translation3d(0.0, 0.0, 0.3)), 300, 2.1);
  reg.set_state(held, PartState::lift, 3.0);
  const int placed = reg.arrive(3.0, 400);
  reg.recognized(placed, "hub", Pose::Identity(), 400, 3.1);
  reg.finish(placed, PartState::placed, tc::PartOutcome::placed_correct, tc::FailureCause::none, "",
             4.0);
  const int waiting = reg.arrive(4.0, 500);
  reg.recognized(waiting, "hexbar", Pose(Eigen::Translation3d(0.0, -0.3, 0.3)), 500, 4.1);
  (void)reg.arrive(5.0, 600);  // not recognized yet: no pose
  const int off = reg.arrive(0.5, 0);
  reg.recognized(off, "hub", Pose(Eigen::Translation3d(0.0, 0.45, 0.3)), 0, 0.6);
  reg.finish(off, PartState::passed, tc::PartOutcome::passed, tc::FailureCause::unreachable, "",
             0.7);
  const std::vector<tc::PartOnBelt> kept = tc::parts_on_belt(reg, -1, belt, 700, cpm, 1.0);
  ASSERT_EQ(kept.size(), 2u);  // the held, placed, unrecognized and carried-off ones left out
  EXPECT_EQ(kept[0].id, passed);
  EXPECT_NEAR(kept[0].T_base_part.translation().y(), 0.1 + 0.6, 1e-12);  // 600 counts on
  EXPECT_NEAR(kept[0].T_base_part.translation().x(), 0.2, 1e-12);
  // with the end farther: the first one too, still beside the others
  EXPECT_EQ(tc::parts_on_belt(reg, -1, belt, 700, cpm, 2.0).size(), 3u);
  EXPECT_EQ(kept[1].id, waiting);
  EXPECT_NEAR(kept[1].T_base_part.translation().y(), -0.3 + 0.2, 1e-12);
  // the part asked about is never among them; no encoder scale: none
  EXPECT_EQ(tc::parts_on_belt(reg, waiting, belt, 700, cpm, 1.0).size(), 1u);
  EXPECT_TRUE(tc::parts_on_belt(reg, -1, belt, 700, 0.0, 0.5).empty());
}

TEST(PartRegistry, RefusesChangesAfterTheEndAndUnknownParts) {
  tc::PartRegistry r;
  const int a = r.arrive(0.0, 0);
  EXPECT_THROW(r.set_state(a, PartState::arrived, 1.0), trackpick::Error);
  EXPECT_THROW(
      r.finish(a, PartState::track, tc::PartOutcome::missed, tc::FailureCause::part_lost, "", 1.0),
      trackpick::Error);
  r.finish(a, PartState::missed, tc::PartOutcome::missed, tc::FailureCause::passed_exit, "gone",
           2.0);
  EXPECT_EQ(r.at(a).cause, tc::FailureCause::passed_exit);
  try {
    r.set_state(a, PartState::place, 3.0);
    FAIL() << "no error";
  } catch (const trackpick::Error& ex) {
    const std::string m = ex.what();
    EXPECT_NE(m.find("missed"), std::string::npos) << m;
    EXPECT_NE(m.find("place"), std::string::npos) << m;
  }
  EXPECT_THROW((void)r.at(a + 7), trackpick::Error);
  const int b = r.arrive(3.0, 30);
  r.forget(b);  // an edge that was no part
  EXPECT_FALSE(r.contains(b));
  EXPECT_GT(r.arrive(4.0, 40), b);  // ids are not reused
}

TEST(PartRegistry, TellsItsObserverEveryChangeOnceWithTheFieldsSet) {
  tc::PartRegistry r;
  struct Seen {
    int id;
    PartState state;
    std::string type;
    tc::PartOutcome outcome;
    bool forgotten;
    int in_flight;
  };
  std::vector<Seen> seen;
  r.set_observer([&](const tc::PartRegistry& reg, const tc::PartEntry& e, bool forgotten) {
    seen.push_back({e.id, e.state, e.type, e.outcome, forgotten, reg.in_flight()});
  });
  const int a = r.arrive(1.0, 100);
  const int b = r.arrive(1.5, 150);
  r.recognized(a, "block", Pose::Identity(), 120, 2.0);
  r.set_state(a, PartState::planned, 2.1);
  r.set_state(a, PartState::planned, 2.2);  // a repeat: no change, nothing told
  r.finish(a, PartState::placed, tc::PartOutcome::placed_correct, tc::FailureCause::none, "", 9.0);
  r.forget(b);
  ASSERT_EQ(seen.size(), 6u);
  EXPECT_EQ(seen[0].id, a);
  EXPECT_EQ(seen[1].id, b);
  EXPECT_EQ(seen[2].state, PartState::recognized);
  EXPECT_EQ(seen[2].type, "block");  // told after the type is set
  EXPECT_EQ(seen[3].state, PartState::planned);
  EXPECT_EQ(seen[4].state, PartState::placed);
  EXPECT_EQ(seen[4].outcome, tc::PartOutcome::placed_correct);  // told after the outcome
  EXPECT_EQ(seen[4].in_flight, 1);
  EXPECT_EQ(seen[5].id, b);
  EXPECT_TRUE(seen[5].forgotten);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_FALSE(seen[i].forgotten);
  // what was told of part a is its timeline
  const auto& tl = r.at(a).timeline;
  std::vector<PartState> told;
  for (const Seen& x : seen)
    if (x.id == a) told.push_back(x.state);
  ASSERT_EQ(told.size(), tl.size());
  for (std::size_t i = 0; i < tl.size(); ++i) EXPECT_EQ(told[i], tl[i].state);
}

TEST(PlaceTask, PlacesTheHeldPartAndComesBackToTheInitialPoint) {
  PlaceRig rig;
  rig.make();
  rig.hold();
  const tc::PickOutcome out = rig.place();
  EXPECT_TRUE(out.success) << out.reason;
  EXPECT_EQ(out.reached, tc::PickStep::done);
  EXPECT_GT(out.place_duration_s, 0.0);
  EXPECT_GT(rig.backend.fake_gripper().opening(), 0.07);  // released
  EXPECT_LT((tc::measured_q(rig.backend.core().state()) - rig.seq.initial_q).cwiseAbs().maxCoeff(),
            2e-3);
}

TEST(PlaceTask, APartNoLongerInTheHandIsLostAfterTheTransfer) {
  PlaceRig rig;
  rig.make();
  const tc::PickOutcome out = rig.place();  // nothing held
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, tc::PickFailure::object_lost) << out.reason;
  EXPECT_EQ(out.reached, tc::PickStep::pre_place);
}

TEST(PlaceTask, AGripperThatStopsAnsweringFailsTheRelease) {
  PlaceRig rig;
  rig.make();
  rig.hold();
  tc::PickOutcome out;
  auto task = rig.pp->place_task(rig.grasp, rig.plan, out);
  tc::CellRuntime runtime(rig.backend);
  // tick until the place line began, then cut the gripper off
  class Until final : public tc::CellTask {
   public:
    Until(tc::PickOutcome& o, tc::test::FakeBackend& b) : o_(o), b_(b) {}

   private:
    tc::Step step() override {
      if (o_.reached == tc::PickStep::place) {
        b_.fake_gripper().fail_writes = true;
        return tc::Step::done();
      }
      return tc::Step::wait(0.001);
    }
    tc::PickOutcome& o_;
    tc::test::FakeBackend& b_;
  } until(out, rig.backend);
  runtime.run({task.get()}, {&until});
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, tc::PickFailure::gripper_failed) << out.reason;
  EXPECT_NE(out.reason.find("place open"), std::string::npos) << out.reason;
}

TEST(PlaceTask, ASafetyStopDuringTheTransferEndsItWithTheStopsFlags) {
  PlaceRig rig;
  rig.make();
  rig.hold();
  const std::uint64_t c0 = rig.backend.cycles();
  rig.backend.on_cycle = [c0](tc::test::FakeBackend& b) {
    if (b.cycles() > c0 + 100) b.arm().tool_wrench_ << 0, 0, -400, 0, 0, 0;
  };
  const tc::PickOutcome out = rig.place();
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, tc::PickFailure::safety_stop) << out.reason;
  EXPECT_NE(out.safety_flags, 0u);
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::fault);
}

TEST(PlaceTask, ASecondPartArrivingWhileTheFirstIsPlacedGetsItsRecordAtOnce) {
  PlaceRig rig;
  rig.make();
  rig.hold();
  tc::PartRegistry reg;
  const int first = reg.arrive(rig.backend.time_s(), 0);
  reg.set_state(first, PartState::place, rig.backend.time_s());
  // the light sensor fires 0.5 s into the place
  const double t_edge = rig.backend.time_s() + 0.5;
  bool pushed = false;
  rig.backend.on_cycle = [&](tc::test::FakeBackend& b) {
    if (!pushed && b.time_s() >= t_edge) {
      b.fake_conveyor().arrival(static_cast<trackpick::hal::TimeNs>(b.time_s() * 1e9));
      pushed = true;
    }
  };
  tc::PickOutcome out;
  auto task = rig.pp->place_task(rig.grasp, rig.plan, out);
  Watch watch(rig.backend, reg);
  tc::CellRuntime(rig.backend).run({task.get()}, {&watch});
  ASSERT_TRUE(out.success) << out.reason;
  reg.finish(first, PartState::placed, tc::PartOutcome::placed_correct, tc::FailureCause::none, "",
             rig.backend.time_s());
  ASSERT_EQ(reg.parts().size(), 2u);
  const tc::PartEntry& second = reg.parts().back();
  EXPECT_EQ(second.state, PartState::arrived);
  EXPECT_NEAR(second.arrival_s, t_edge, 2e-3);
  // recorded while the first was still being placed (it ended well after)
  EXPECT_LT(second.timeline.front().t_s, reg.at(first).timeline.back().t_s - 0.5);
  EXPECT_EQ(reg.in_flight(), 1);
}

namespace {

// the static fetch's pick and place: a hub in stable pose 0 stopped under the light sensor, the
// shipped grasps and place spots
tc::SequenceConfig sequence_with(tc::SequenceConfig seq, bool open_while_moving) {
  seq.open_while_moving = open_while_moving;
  return seq;
}

struct PickRig {
  explicit PickRig(bool open_while_moving = true)
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(sequence_with(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell),
                          open_while_moving)),
        db(trackpick::grasp::OperationDb::load(trackpick::robot::data_path("grasps.yaml"))),
        backend(&seq.initial_q),
        pp(backend, db, seq, cell, tc::part_stable_up(cell)) {
    const auto& c = cell.conveyor;
    const Pose T_world_part(Eigen::Translation3d(c.center_xy.x() + c.light_sensor_x_m,
                                                 c.center_xy.y(), c.top_height_m) *
                            Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
    T_base_part = backend.model().T_world_base.inverse() * T_world_part;
    const trackpick::grasp::Grasp* g = db.find("hub", 0);
    if (g) backend.fake_gripper().object_width_m = 0.5 * g->opening_m;
  }
  tc::PickOutcome fetch() {
    tc::PickOutcome out;
    auto task = pp.pick_task("hub", T_base_part, 0, out);
    tc::CellRuntime(backend).run(*task);
    EXPECT_TRUE(task->finished());
    return out;
  }
  bool at_initial() {
    return (tc::measured_q(backend.core().state()) - seq.initial_q).cwiseAbs().maxCoeff() < 2e-3;
  }

  trackpick::model::CellConfig cell;
  tc::SequenceConfig seq;
  trackpick::grasp::OperationDb db;
  tc::test::FakeBackend backend;
  tc::PickPlace pp;
  Pose T_base_part = Pose::Identity();
};

}  // namespace

TEST(PickTask, PicksThePartAndPlacesItWithoutBlocking) {
  PickRig rig;
  ASSERT_NE(rig.db.find("hub", 0), nullptr);
  rig.backend.fake_gripper().object_present = true;
  const double t0 = rig.backend.time_s();
  const tc::PickOutcome out = rig.fetch();
  EXPECT_TRUE(out.success) << tc::to_string(out.failure) << ": " << out.reason;
  EXPECT_EQ(out.reached, tc::PickStep::done);
  EXPECT_TRUE(out.object_detected);
  EXPECT_EQ(out.stable_pose, 0);
  EXPECT_GT(out.pick_duration_s, 0.0);
  EXPECT_NEAR(out.total_duration_s, rig.backend.time_s() - t0, 0.01);
  EXPECT_GT(rig.backend.fake_gripper().opening(), rig.backend.fake_gripper().object_width_m);
  EXPECT_TRUE(rig.at_initial());
}

TEST(PickTask, AGripperClosingOnNothingEndsAfterThePostPickWithTheHandOpen) {
  PickRig rig;
  rig.backend.fake_gripper().object_present = false;
  const tc::PickOutcome out = rig.fetch();
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, tc::PickFailure::no_object) << out.reason;
  EXPECT_EQ(out.reached, tc::PickStep::post_pick);
  EXPECT_FALSE(out.object_detected);
  // reopened for the retry, the arm above the grasp (not yet home)
  EXPECT_NEAR(rig.backend.fake_gripper().opening(), out.opening_m, 2e-3);
  EXPECT_FALSE(rig.at_initial());
}

// the pre-pick open fails: opened at the initial point, the arm never moves; opened on the way
// (the core's gripper channel), the arm stops at the pre-pick, where the opening is confirmed,
// and never goes down to the part
TEST(PickTask, AGripperThatDoesNotAnswerFailsThePrePickOpen) {
  for (const bool on_the_way : {false, true}) {
    SCOPED_TRACE(on_the_way ? "opened on the way" : "opened at the initial point");
    PickRig rig(on_the_way);
    rig.backend.fake_gripper().fail_writes = true;
    const tc::PickOutcome out = rig.fetch();
    EXPECT_FALSE(out.success);
    EXPECT_EQ(out.failure, tc::PickFailure::gripper_failed) << out.reason;
    EXPECT_EQ(out.reached, tc::PickStep::pre_pick);
    EXPECT_NE(out.reason.find("pre-pick open"), std::string::npos) << out.reason;
    if (!on_the_way) {
      EXPECT_TRUE(rig.at_initial());
      continue;
    }
    EXPECT_FALSE(rig.at_initial());
    trackpick::control::ArmKinematics kin(rig.backend.model());
    const trackpick::grasp::Grasp* g = rig.db.find("hub", 0);
    ASSERT_NE(g, nullptr);
    const double tool_z = kin.tool_at(tc::measured_q(rig.backend.core().state())).translation().z();
    // the hub's grasp is lower than the pre-pick by the approach: the tool stayed above it
    EXPECT_GT(tool_z, rig.T_base_part.translation().z() + 0.5 * g->approach_m) << tool_z;
  }
}

TEST(PickTask, APartWithoutAGraspEndsAtOnce) {
  PickRig rig;
  tc::PickOutcome out;
  auto task = rig.pp.pick_task("no such part", rig.T_base_part, -1, out);
  EXPECT_EQ(task->tick(), 0.0);
  EXPECT_TRUE(task->finished());
  EXPECT_EQ(out.failure, tc::PickFailure::no_grasp);
  EXPECT_NE(out.reason.find("no such part"), std::string::npos) << out.reason;
}

TEST(PlaceTask, AMotionOverItsTimeOutIsStoppedAndEndsTheSequence) {
  PlaceRig rig;
  rig.make();
  rig.hold();
  tc::PickOutcome out;
  auto task = rig.pp->place_task(rig.grasp, rig.plan, out, 0.05);  // the transfer takes ~1 s
  tc::CellRuntime(rig.backend).run(*task);
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, tc::PickFailure::motion_failed) << out.reason;
  EXPECT_NE(out.reason.find("timed out"), std::string::npos) << out.reason;
  EXPECT_EQ(out.reached, tc::PickStep::pre_place);
  // stopped: the arm at rest short of the pre-place, the core not faulted
  EXPECT_NE(rig.backend.core().core_state(), trackpick::control::CoreState::fault);
  EXPECT_LT(rig.backend.arm().qd().cwiseAbs().maxCoeff(), 1e-3);
  trackpick::control::ArmKinematics kin(rig.backend.model());
  const Pose T_now = kin.tool_at(tc::measured_q(rig.backend.core().state()));
  EXPECT_GT((T_now.translation() - rig.plan.T_pre_place.translation()).norm(), 0.01);
}

namespace {

// a stop made by pushing the tool down hard during a transfer, the push going on
void stop_during_place(PlaceRig& rig) {
  rig.make();
  rig.hold();
  const std::uint64_t c0 = rig.backend.cycles();
  rig.backend.on_cycle = [c0](tc::test::FakeBackend& b) {
    if (b.cycles() > c0 + 100) b.arm().tool_wrench_ << 0, 0, -400, 0, 0, 0;
  };
  const tc::PickOutcome out = rig.place();
  ASSERT_EQ(out.failure, tc::PickFailure::safety_stop) << out.reason;
  ASSERT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::fault);
}

}  // namespace

TEST(RecoveryTask, FromAnArmStoppedAwayFromHomeLiftsTheToolThenGoesHome) {
  PlaceRig rig;
  rig.make();
  {  // the arm stopped (no fault) away from the initial point, its wrist bent less
    trackpick::control::JointMove mv(
        trackpick::control::JointMotionLimits::from_model(rig.backend.model()));
    trackpick::control::JointVector q = rig.seq.initial_q;
    q[5] -= 0.3;
    ASSERT_TRUE(mv.set_target(q, 0.5));
    ASSERT_EQ(rig.backend.run_skill(mv, 10.0), trackpick::control::SkillStatus::done);
  }
  trackpick::control::ArmKinematics kin(rig.backend.model());
  const double z_stop = kin.tool_at(tc::measured_q(rig.backend.core().state())).translation().z();
  double t_high = -1;           // when the tool was first 2.5 cm above where it stopped
  std::vector<double> dq_home;  // distance to the initial point along the way
  rig.backend.on_cycle = [&](tc::test::FakeBackend& b) {
    const trackpick::control::JointVector q = tc::measured_q(b.core().state());
    if (t_high < 0 && kin.tool_at(q).translation().z() > z_stop + 0.025) {
      t_high = b.time_s();
      dq_home.push_back((q - rig.seq.initial_q).cwiseAbs().maxCoeff());
    }
  };
  tc::PickOutcome out;
  auto task = rig.pp->recover_task(0.03, out);
  const double t0 = rig.backend.time_s();
  EXPECT_GT(task->tick(), 0.0);  // the lift started: cell time must pass, nothing blocked
  EXPECT_EQ(rig.backend.time_s(), t0);
  tc::CellRuntime(rig.backend).run(*task);
  EXPECT_TRUE(out.success) << out.reason;
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::idle);
  ASSERT_GT(t_high, t0);  // straight up first, while still away from home ...
  ASSERT_EQ(dq_home.size(), 1u);
  EXPECT_GT(dq_home[0], 0.01);
  EXPECT_LT((tc::measured_q(rig.backend.core().state()) - rig.seq.initial_q).cwiseAbs().maxCoeff(),
            2e-3);  // ... then home
}

TEST(RecoveryTask, AStopWhoseCauseStaysFailsWithTheReason) {
  PlaceRig rig;
  stop_during_place(rig);
  tc::PickOutcome out;
  auto task = rig.pp->recover_task(0.08, out);
  tc::CellRuntime(rig.backend).run(*task);
  EXPECT_FALSE(out.success);
  EXPECT_NE(out.reason.find("does not clear"), std::string::npos) << out.reason;
  EXPECT_EQ(rig.backend.core().core_state(), trackpick::control::CoreState::fault);
  EXPECT_GT((tc::measured_q(rig.backend.core().state()) - rig.seq.initial_q).cwiseAbs().maxCoeff(),
            2e-3);  // not home
}
