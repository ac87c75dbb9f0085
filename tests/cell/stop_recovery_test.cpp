// The line's recovery after a safety stop (StopRecovery) as a task of the cell runtime, without
// MuJoCo (fake_backend.hpp): the cell's safety stop input tripped while a held part is placed,
// the belt running.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "fake_backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/cell/stop_recovery.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
using trackpick::control::CoreState;

namespace {

struct StopRig {
  StopRig()
      : cell(trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"))),
        seq(tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell)),
        backend(&seq.initial_q),
        pp(backend, db, seq, cell, {}) {
    grasp.part = "block";
    grasp.opening_m = 0.08;
    grasp.force_n = 30;
  }
  // the hand closed on a part, the belt running, then a safety stop during a place (its cause
  // gone at once unless `keep_pushing`)
  void stop_while_placing(bool keep_pushing) {
    backend.fake_gripper().object_present = true;
    trackpick::control::GripperAction close(backend.gripper(), 4.0);
    ASSERT_TRUE(close.set_request(true, trackpick::hal::GripperMode::kBasic, 30));
    ASSERT_EQ(backend.run_skill(close, 4.0), trackpick::control::SkillStatus::done);
    ASSERT_EQ(backend.conveyor().set_speed(0.1), trackpick::hal::Result::kOk);
    backend.conveyor().start();
    trackpick::control::ArmKinematics kin(backend.model());
    tc::PickPlace::PlacePlan plan;
    plan.T_place = kin.tool_at(seq.initial_q);
    plan.T_place.translation() += Eigen::Vector3d(0.05, 0.0, -0.05);
    plan.T_pre_place = plan.T_place;
    plan.T_pre_place.translation().z() += 0.05;
    // the cell's safety stop input trips 0.1 s into the place (and stays tripped when
    // `keep_pushing`)
    const std::uint64_t c0 = backend.cycles();
    backend.on_cycle = [this, c0, keep_pushing](tc::test::FakeBackend& b) {
      if (b.cycles() > c0 + 100 && (keep_pushing || !stopped)) {
        b.core().raise_fault(trackpick::control::kExternalStop);
        stopped = true;
      }
    };
    tc::PickOutcome out;
    auto task = pp.place_task(grasp, plan, out);
    tc::CellRuntime(backend).run(*task);
    ASSERT_EQ(out.failure, tc::PickFailure::safety_stop) << out.reason;
    ASSERT_EQ(backend.core().core_state(), CoreState::fault);
    opening_held = backend.fake_gripper().opening();
  }
  bool at_initial() {
    return (tc::measured_q(backend.core().state()) - seq.initial_q).cwiseAbs().maxCoeff() < 2e-3;
  }

  trackpick::model::CellConfig cell;
  tc::SequenceConfig seq;
  tc::test::FakeBackend backend;
  trackpick::grasp::OperationDb db;
  tc::PickPlace pp;
  trackpick::grasp::Grasp grasp;
  tc::RunSummary summary;
  double opening_held = 0;
  bool stopped = false;  // the stop input tripped
};

}  // namespace

TEST(StopRecovery, StopsTheBeltResetsTheCoreOpensTheHandAndGoesHome) {
  StopRig rig;
  rig.stop_while_placing(false);
  ASSERT_TRUE(rig.backend.conveyor().status().running);
  ASSERT_LT(rig.opening_held, 0.05);  // closed on the part
  tc::StopRecovery task(rig.backend, rig.pp, 0.03, rig.summary, rig.grasp, 4.0);
  // the first tick stops the belt and asks for time: nothing blocks
  const double t0 = rig.backend.time_s();
  EXPECT_GT(task.tick(), 0.0);
  EXPECT_EQ(rig.backend.time_s(), t0);
  EXPECT_FALSE(task.finished());
  // the hand opens before the arm leaves where it stopped
  const trackpick::control::JointVector q_stop = tc::measured_q(rig.backend.core().state());
  double opening_when_arm_moved = -1;
  rig.backend.on_cycle = [&](tc::test::FakeBackend& b) {
    if (opening_when_arm_moved < 0 &&
        (tc::measured_q(b.core().state()) - q_stop).cwiseAbs().maxCoeff() > 1e-3)
      opening_when_arm_moved = b.fake_gripper().opening();
  };
  tc::CellRuntime(rig.backend).run(task);
  EXPECT_TRUE(task.outcome().success) << task.outcome().reason;
  EXPECT_FALSE(rig.backend.conveyor().status().running);
  EXPECT_EQ(rig.backend.core().core_state(), CoreState::idle);
  EXPECT_NEAR(rig.backend.fake_gripper().opening(), rig.grasp.opening_m, 1e-3);
  EXPECT_NEAR(opening_when_arm_moved, rig.grasp.opening_m, 1e-3);
  EXPECT_EQ(rig.summary.safety_stops, 1);
  EXPECT_TRUE(rig.at_initial());
}

TEST(StopRecovery, AStopWhoseCauseStaysLeavesTheHandClosedAndFails) {
  StopRig rig;
  rig.stop_while_placing(true);
  tc::StopRecovery task(rig.backend, rig.pp, 0.03, rig.summary, rig.grasp, 4.0);
  tc::CellRuntime(rig.backend).run(task);
  EXPECT_FALSE(task.outcome().success);
  EXPECT_NE(task.outcome().reason.find("does not clear"), std::string::npos)
      << task.outcome().reason;
  EXPECT_FALSE(rig.backend.conveyor().status().running);
  EXPECT_EQ(rig.backend.core().core_state(), CoreState::fault);
  EXPECT_NEAR(rig.backend.fake_gripper().opening(), rig.opening_held, 1e-6);  // never opened
  EXPECT_EQ(rig.summary.safety_stops, 1);
  EXPECT_FALSE(rig.at_initial());
}

TEST(StopRecovery, WithTheStopsFaultsGivenOnlyTheArmRecovers) {
  StopRig rig;
  rig.stop_while_placing(false);
  const std::uint32_t faults = rig.backend.core().faults();
  ASSERT_NE(faults, 0u);
  tc::StopRecovery task(rig.backend, rig.pp, 0.03, rig.summary, faults);
  tc::CellRuntime(rig.backend).run(task);
  EXPECT_TRUE(task.outcome().success) << task.outcome().reason;
  EXPECT_EQ(rig.backend.core().core_state(), CoreState::idle);
  EXPECT_TRUE(rig.at_initial());
  EXPECT_EQ(rig.summary.safety_stops, 1);
  // neither the belt nor the hand are its business
  EXPECT_TRUE(rig.backend.conveyor().status().running);
  EXPECT_NEAR(rig.backend.fake_gripper().opening(), rig.opening_held, 1e-6);
}
