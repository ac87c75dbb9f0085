// The grasp check as a task of the cell runtime (GraspChecker::check_task: settle, a fresh webcam
// frame, the verdict) and in the pick sequence, without MuJoCo: the fake backend's webcam
// delivers the frames the test scripts (fake_backend.hpp); the shipped verifier classifies them.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "fake_backend.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/grasp_verifier.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/run_summary.hpp"
#include "trackpick/control/types.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace tc = trackpick::cell;
namespace hal = trackpick::hal;

namespace {

// a 640 x 480 mid-grey frame stamped now
hal::FrameResult grey_frame(const tc::test::FakeBackend& b, hal::RgbFrame& f) {
  f.rgb.width = 640;
  f.rgb.height = 480;
  f.rgb.data.assign(static_cast<std::size_t>(640 * 480 * 3), 128);
  f.stamp_ns = static_cast<hal::TimeNs>(std::llround(b.time_s() * 1e9));
  return hal::FrameResult::kNewFrame;
}

struct CheckRig {
  CheckRig() : checker(tc::make_grasp_checker(backend, config())) {
    // a grasp the shipped verifier has a classifier for: the first taught one it knows
    const trackpick::grasp::GraspVerifier v = tc::load_grasp_verifier();
    const auto db = trackpick::grasp::OperationDb::load(trackpick::robot::data_path("grasps.yaml"));
    for (const auto& g : db.grasps())
      if (ctx.type.empty() && v.model().knows(g.part, g.stable_pose)) {
        ctx.type = g.part;
        ctx.stable_pose = g.stable_pose;
      }
  }
  static tc::GraspCheckConfig config() {
    tc::GraspCheckConfig gc;
    gc.settle_s = 0.2;
    gc.frame_timeout_s = 0.5;
    return gc;
  }
  tc::PostPickCheck run() {
    tc::PostPickCheck c;
    const std::unique_ptr<tc::CellTask> task = checker.check_task(ctx, c);
    t0 = backend.time_s();
    first_wait = task->tick();
    time_after_first_tick = backend.time_s();
    if (!task->finished()) {
      backend.advance(first_wait);  // as the runtime does before the next tick
      tc::CellRuntime(backend).run(*task);
    }
    t1 = backend.time_s();
    return c;
  }

  tc::test::FakeBackend backend;
  tc::GraspChecker checker;
  tc::PostPickContext ctx;
  double t0 = 0, t1 = 0, first_wait = 0, time_after_first_tick = 0;
};

constexpr double kFramePeriodS = 1.0 / 30.0 / 2;  // the fake webcam's poll period

}  // namespace

TEST(GraspCheckTask, WithoutAWebcamFrameTheVerdictIsNoFrameAfterTheSettleAndTheTimeOut) {
  CheckRig rig;
  ASSERT_FALSE(rig.ctx.type.empty());
  const tc::PostPickCheck c = rig.run();
  EXPECT_EQ(c.verdict, "no webcam frame");
  EXPECT_EQ(c.action, tc::PostPickCheck::Action::place);  // placed unverified
  // the settle asked of the runtime, no time passed in the tick
  EXPECT_DOUBLE_EQ(rig.first_wait, 0.2);
  EXPECT_EQ(rig.time_after_first_tick, rig.t0);
  EXPECT_GE(rig.t1 - rig.t0, 0.2 + 0.5 - 1e-9);
  EXPECT_LE(rig.t1 - rig.t0, 0.2 + 0.5 + kFramePeriodS + 2e-3);
  EXPECT_FALSE(rig.backend.webcam().active());  // it looks only when asked
  // the record counts it as a failure of its own
  tc::PickOutcome out;
  out.check = c;
  tc::PartRecord rec;
  tc::RunSummary summary;
  tc::record_grasp_check(out, rec, summary);
  EXPECT_EQ(summary.failures[tc::FailureCause::no_webcam_frame], 1);
  EXPECT_EQ(rec.verification, "no webcam frame");
}

TEST(GraspCheckTask, AFrameArrivingAfterTheSettleIsClassified) {
  CheckRig rig;
  ASSERT_FALSE(rig.ctx.type.empty());
  double first_grab_s = -1;
  const double t_frame = rig.backend.time_s() + 0.2 + 0.1;  // 0.1 s after the settle
  rig.backend.fake_webcam().script = [&](hal::RgbFrame& f) {
    if (first_grab_s < 0) first_grab_s = rig.backend.time_s();
    if (rig.backend.time_s() < t_frame) return hal::FrameResult::kNoNewFrame;
    return grey_frame(rig.backend, f);
  };
  const tc::PostPickCheck c = rig.run();
  EXPECT_NE(c.verdict, "no webcam frame");
  EXPECT_NE(c.verdict, "not verified");
  EXPECT_NE(c.verdict, "bad webcam frame");
  EXPECT_FALSE(c.verdict.empty());
  EXPECT_GE(first_grab_s, rig.t0 + 0.2 - 1e-9);  // not looked at while the part swings
  EXPECT_GE(rig.t1, t_frame - 1e-9);
  EXPECT_LE(rig.t1, t_frame + kFramePeriodS + 2e-3);
  EXPECT_FALSE(rig.backend.webcam().active());
}

TEST(GraspCheckTask, FramesTakenBeforeTheLookAreSkippedUntilTheTimeOut) {
  CheckRig rig;
  ASSERT_FALSE(rig.ctx.type.empty());
  const double t_old = rig.backend.time_s();
  rig.backend.fake_webcam().script = [&](hal::RgbFrame& f) {
    const hal::FrameResult r = grey_frame(rig.backend, f);
    f.stamp_ns = static_cast<hal::TimeNs>(std::llround(t_old * 1e9));  // the same old frame
    return r;
  };
  const tc::PostPickCheck c = rig.run();
  EXPECT_EQ(c.verdict, "no webcam frame");
  EXPECT_GT(rig.backend.fake_webcam().grabs, 10);
  EXPECT_GE(rig.t1 - rig.t0, 0.2 + 0.5 - 1e-9);
}

TEST(GraspCheckTask, AWebcamFaultIsResetAndTheNextFrameCounts) {
  CheckRig rig;
  ASSERT_FALSE(rig.ctx.type.empty());
  int faults = 0;
  rig.backend.fake_webcam().script = [&](hal::RgbFrame& f) {
    if (faults < 2) {
      ++faults;
      return hal::FrameResult::kFault;
    }
    return grey_frame(rig.backend, f);
  };
  const tc::PostPickCheck c = rig.run();
  EXPECT_EQ(faults, 2);
  EXPECT_NE(c.verdict, "no webcam frame");
  EXPECT_LE(rig.t1 - rig.t0, 0.2 + 3 * kFramePeriodS + 2e-3);
}

TEST(GraspCheckTask, AGraspTheVerifierNeverSawIsNotLookedAt) {
  CheckRig rig;
  rig.ctx.type = "no such part";
  rig.ctx.stable_pose = 0;
  const tc::PostPickCheck c = rig.run();
  EXPECT_EQ(c.verdict, "not verified");
  EXPECT_EQ(rig.t1, rig.t0);  // no time passed
  EXPECT_EQ(rig.backend.fake_webcam().grabs, 0);
}

// the static fetch's pick with the check installed: the check's settle and frame wait pass as
// cell time inside the sequence's task, the arm holding the part; without a frame the part is
// placed unverified
TEST(GraspCheckTask, InThePickSequenceTheArmWaitsForTheCheckThenPlacesUnverified) {
  CheckRig rig;
  ASSERT_FALSE(rig.ctx.type.empty());
  const auto cell = trackpick::model::load_cell_config(trackpick::robot::data_path("cell.yaml"));
  const tc::SequenceConfig seq =
      tc::load_sequence_config(trackpick::robot::data_path("cell.yaml"), cell);
  const auto db = trackpick::grasp::OperationDb::load(trackpick::robot::data_path("grasps.yaml"));
  tc::test::FakeBackend backend(&seq.initial_q);
  tc::PickPlace pp(backend, db, seq, cell, tc::part_stable_up(cell));
  tc::GraspChecker checker = tc::make_grasp_checker(backend, CheckRig::config());
  int checks = 0;
  double t_check = -1, t_moved = -1;
  trackpick::control::JointVector q_check = trackpick::control::JointVector::Zero();
  pp.set_post_pick_task([&](const tc::PostPickContext& ctx, tc::PostPickCheck& check) {
    ++checks;
    t_check = backend.time_s();
    q_check = tc::measured_q(backend.core().state());
    tc::PostPickContext known = ctx;  // as a grasp the verifier knows
    known.type = rig.ctx.type;
    known.stable_pose = rig.ctx.stable_pose;
    return checker.check_task(known, check);
  });
  backend.on_cycle = [&](tc::test::FakeBackend& b) {
    if (t_check >= 0 && t_moved < 0 &&
        (tc::measured_q(b.core().state()) - q_check).cwiseAbs().maxCoeff() > 1e-4)
      t_moved = b.time_s();
  };
  const auto& c = cell.conveyor;
  const trackpick::Pose T_world_part(
      Eigen::Translation3d(c.center_xy.x() + c.light_sensor_x_m, c.center_xy.y(), c.top_height_m) *
      Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  const trackpick::Pose T_base_part = backend.model().T_world_base.inverse() * T_world_part;
  const trackpick::grasp::Grasp* g = db.find("hub", 0);
  ASSERT_NE(g, nullptr);
  backend.fake_gripper().object_present = true;
  backend.fake_gripper().object_width_m = 0.5 * g->opening_m;
  tc::PickOutcome out;
  auto task = pp.pick_task("hub", T_base_part, 0, out);
  tc::CellRuntime(backend).run(*task);
  ASSERT_EQ(checks, 1);
  EXPECT_TRUE(out.success) << out.reason;
  EXPECT_EQ(out.reached, tc::PickStep::done);
  EXPECT_EQ(out.check.verdict, "no webcam frame");
  EXPECT_FALSE(out.check.corrected);
  // the transfer began once the check was over: the settle and the frame's time-out
  ASSERT_GT(t_moved, t_check);
  EXPECT_GE(t_moved - t_check, 0.2 + 0.5 - 1e-9);
  EXPECT_LE(t_moved - t_check, 0.2 + 0.5 + kFramePeriodS + 0.05);  // + the move's start
}
