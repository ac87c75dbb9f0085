// The grasp check in the cell (issue #9) on the simulated cell, with the shipped verifier model:
// a normal grasp is classified correct and placed as planned; a grasp that closes turned about the
// tool axis (how real skew arises: a yaw error at closing) holds the part skewed, is classified
// skewed on the side the physics left it, and is corrected: the part lands on its platform at the
// planned yaw. The truth (held part vs tool, placed part) comes from the sim, never from the check.
// A webcam that delivers no frame gives the verdict "no webcam frame", not a crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "grasp_check_fixture.hpp"
#include "trackpick/grasp/skew_estimator.hpp"
#include "trackpick/sim/sim_devices.hpp"
#include "trackpick/simcell/sim_grasp_renderer.hpp"

namespace trackpick::cell {
namespace {

using test::GraspCheckOnSim;
using test::kDeg;
using test::Shot;

TEST_F(GraspCheckOnSim, NormalGraspIsCorrectAndASkewedOneIsCorrected) {
  for (const char* type : {"hexbar", "bracket"}) {
    SCOPED_TRACE(type);
    // a normal grasp: held as planned, classified correct, placed as planned
    const Shot ok = pick(type, 0, 0.5, 0.0);
    EXPECT_TRUE(ok.out.success) << ok.out.reason;
    EXPECT_LT(std::abs(ok.true_skew_deg), 2.0);
    EXPECT_EQ(ok.out.check.verdict, "correct");
    EXPECT_FALSE(ok.out.check.corrected);
    EXPECT_EQ(ok.platform, platform_of(type));
    EXPECT_LT(std::abs(ok.placed_yaw_error_deg), 2.5);

    // closing turned by 14 deg about the tool axis: the part stays skewed in the fingers
    const Shot sk = pick(type, 0, 0.5, 14.0);
    EXPECT_GE(std::abs(sk.true_skew_deg), 5.0) << "the injected yaw error did not skew the hold";
    const std::string side = sk.true_skew_deg > 0 ? "skewed_cw" : "skewed_ccw";
    EXPECT_EQ(sk.out.check.verdict, side);
    EXPECT_TRUE(sk.out.check.corrected);
    if (sk.out.failure == PickFailure::regrasp) {
      // re-grasp: the part was put back on the belt
      EXPECT_EQ(sk.phase_after, TruePart::Phase::on_belt);
      std::string reason;
      EXPECT_TRUE(pp_->go_initial(&reason)) << reason;
    } else {
      EXPECT_TRUE(sk.out.success) << sk.out.reason;
      // measured: bracket held -14.3 deg, estimated -15.0 (placed 0.9 deg off); hexbar held
      // -13.3 deg, estimated -18.3 (placed 6.0 deg off: the estimator's error on this frame is
      // larger than its 1.75 deg LOO RMSE on the dataset, see docs/verifier.md)
      EXPECT_NEAR(sk.out.check.skew_estimate_rad / kDeg, sk.true_skew_deg, 6.0);
      EXPECT_EQ(sk.platform, platform_of(type));
      // the yaw correction takes out most of the skew on the platform
      EXPECT_LT(std::abs(sk.placed_yaw_error_deg), 0.5 * std::abs(sk.true_skew_deg))
          << "skew held " << sk.true_skew_deg;
    }
  }
  // each verified grasp is a revision of its grasp (type x stable pose): the correct one adds
  // the (zero) revision it was made with, the skewed one the turn that would have held it straight
  const auto& rev = checker_->revisions();
  EXPECT_EQ(rev.average({"hexbar", 0}).count, 2);
  EXPECT_EQ(rev.average({"bracket", 0}).count, 2);
  EXPECT_EQ(rev.average({"hub", 0}).count, 0);
  EXPECT_EQ(backend_->collisions(), 0);
}

// thesis §6.3.2: the revision recorded for a (type, stable pose) corrects the next grasp of it. A
// systematic yaw error (a calibration error of 14 deg at every grasp) skews the first grasp; the
// second is made with the averaged revision and holds the part nearly straight.
TEST_F(GraspCheckOnSim, ARecordedRevisionStraightensTheNextGraspOfTheSamePose) {
  const Shot first = pick("hexbar", 0, 0.5, 14.0, true);
  ASSERT_GE(std::abs(first.true_skew_deg), 5.0);
  ASSERT_TRUE(std::isfinite(first.out.check.skew_estimate_rad)) << first.out.check.verdict;
  EXPECT_NEAR(first.out.check.revision_yaw_rad, 0.0, 1e-9);  // nothing recorded yet
  if (first.out.failure == PickFailure::regrasp) {
    std::string reason;
    ASSERT_TRUE(pp_->go_initial(&reason)) << reason;
  }
  const tracking::RevisionAverage avg = checker_->revisions().average({"hexbar", 0});
  ASSERT_EQ(avg.count, 1);
  const Shot second = pick("hexbar", 0, 0.5, 14.0, true);
  // the grasp was turned by the recorded revision (the first skew estimate, opposite sign to the
  // tool's turn that left the part skewed)
  EXPECT_NEAR(std::abs(second.out.check.revision_yaw_rad),
              std::abs(first.out.check.skew_estimate_rad), 0.5 * kDeg);
  // the part now sits much straighter relative to the taught grasp's plan ... (true skew here is
  // vs the taught grasp: the revision's turn plus what the fingers left)
  EXPECT_TRUE(second.out.success) << second.out.reason;
  EXPECT_EQ(second.platform, platform_of("hexbar"));
  EXPECT_LT(std::abs(second.placed_yaw_error_deg), 0.5 * std::abs(first.true_skew_deg));
  // a revised grasp that holds straight is "correct"; one the estimate got partly wrong is still
  // far less skewed than the first
  if (second.out.check.verdict != "correct") {
    EXPECT_LT(std::abs(second.out.check.skew_estimate_rad),
              std::abs(first.out.check.skew_estimate_rad));
  }
  EXPECT_EQ(checker_->revisions().average({"hexbar", 0}).count, 2);
  EXPECT_EQ(backend_->collisions(), 0);
}

TEST_F(GraspCheckOnSim, MissingWebcamFrameIsAVerdictNotACrash) {
  auto* cam = dynamic_cast<sim::SimRgbCamera*>(&backend_->webcam());
  ASSERT_NE(cam, nullptr);
  hal::FaultPlan drop_all;
  drop_all.drop_probability = 1.0;
  cam->set_fault_plan(drop_all);
  PostPickContext ctx;
  ctx.type = "hexbar";
  ctx.stable_pose = 0;
  const double t0 = backend_->time_s();
  const PostPickCheck c = (*checker_)(ctx);
  EXPECT_EQ(c.verdict, "no webcam frame");
  EXPECT_EQ(c.action, PostPickCheck::Action::place);
  EXPECT_EQ(c.place_yaw_correction_rad, 0.0);
  EXPECT_GE(backend_->time_s() - t0, 1.0);    // waited the frame timeout
  EXPECT_FALSE(backend_->webcam().active());  // the webcam is off again

  PickOutcome out;
  out.check = c;
  PartRecord rec;
  RunSummary sum;
  record_grasp_check(out, rec, sum);
  EXPECT_EQ(rec.verification, "no webcam frame");
  EXPECT_EQ(sum.failures[FailureCause::no_webcam_frame], 1);
  EXPECT_EQ(sum.verified_correct + sum.verified_skewed + sum.corrected, 0);
}

// the shipped verifier has a classifier for every (type, stable pose) the operation database
// grasps, and a skew estimator for every one that can be skewed (not the round hub)
TEST(GraspCheckPoses, TheShippedModelKnowsEveryTaughtGrasp) {
  const grasp::GraspVerifier v = load_grasp_verifier();
  const grasp::SkewEstimator skew =
      grasp::SkewEstimator::load(grasp::skew_estimator_path(default_grasp_verifier_path()));
  const grasp::OperationDb db =
      grasp::OperationDb::load(model::default_data_dir() + "/grasps.yaml");
  for (const grasp::Grasp& g : db.grasps()) {
    SCOPED_TRACE(g.part + " pose " + std::to_string(g.stable_pose));
    EXPECT_TRUE(v.model().knows(g.part, g.stable_pose));
    if (g.symmetry_order != 0) {
      EXPECT_NE(skew.find(g.part, g.stable_pose), nullptr);
    }
  }
  EXPECT_FALSE(v.model().knows("hexbar", 99));
}

// a model trained on one pose class per type (the scene's default grasps) knows that class only
TEST(GraspCheckPoses, TheDefaultSceneGraspsCoverOnePoseClassPerType) {
  const auto poses = simcell::verified_stable_poses(test::quiet_cell());
  auto has = [&](const std::string& type, int pose) {
    for (const auto& [t, list] : poses)
      if (t == type) return std::find(list.begin(), list.end(), pose) != list.end();
    return false;
  };
  EXPECT_TRUE(has("bracket", 0));
  EXPECT_FALSE(has("bracket", 1));  // on its upright back: another view in the hand
  EXPECT_TRUE(has("hexbar", 0));
  EXPECT_TRUE(has("hexbar", 2));  // lying on another face: the same (hexagonal) view
  EXPECT_TRUE(has("hub", 0));
}

}  // namespace
}  // namespace trackpick::cell
