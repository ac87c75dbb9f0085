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
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "sim_test_cell.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/grasp_verifier.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/sim_backend.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/sim/sim_devices.hpp"
#include "trackpick/sim/grasp_scene.hpp"
#include "trackpick/grasp/hog_features.hpp"
#include "trackpick/grasp/skew_estimator.hpp"
#include "trackpick/grasp/verifier_types.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

Pose measured_tool(SimBackend& b) {
  const control::RobotState s = b.core().state();
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
  T.linear() = Eigen::Quaterniond(s.tool_quaternion[0], s.tool_quaternion[1], s.tool_quaternion[2],
                                  s.tool_quaternion[3])
                   .normalized()
                   .toRotationMatrix();
  return T;
}

TruePart true_part(const SimBackend& b, int id) {
  for (const TruePart& p : b.parts())
    if (p.id == id) return p;
  return {};
}

// yaw of R_a R_b^T about the vertical, folded into (-90, 90] deg (the hexbar and the bracket's
// grasp are 2-fold symmetric about the vertical in these poses)
double yaw_between_deg(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb, int fold) {
  const Eigen::Matrix3d R = Ra * Rb.transpose();
  const double y = std::atan2(R(1, 0), R(0, 0)) / kDeg;
  const double period = 360.0 / fold;
  return std::remainder(y, period);
}

struct Shot {
  PickOutcome out;
  double true_skew_deg = NAN;  // held part about the tool axis vs the plan (+ = the checker's sign)
  double true_tilt_deg = NAN;  // held part's remaining rotation off the tool axis vs the plan
  Eigen::Vector3d true_offset_m = Eigen::Vector3d::Constant(NAN);  // held vs planned, tool frame
  double placed_yaw_error_deg = NAN;  // placed part vs the planned placement, about the vertical
  int platform = -1;
  int slot = -1;
  TruePart::Phase phase_after = TruePart::Phase::parked;
};

class GraspCheckOnSim : public ::testing::Test {
 protected:
  void SetUp() override {
    const sim::CellConfig cell = test::quiet_cell();
    backend_ = std::make_unique<SimBackend>(cell, test::options(true));
    (void)backend_->kinect().deactivate();  // only the webcam is needed
    db_ = std::make_unique<grasp::OperationDb>(
        grasp::OperationDb::load(sim::default_data_dir() + "/grasps.yaml"));
    seq_ = load_sequence_config(test::cell_file(), backend_->cell_config());
    pp_ = std::make_unique<PickPlace>(*backend_, *db_, seq_, backend_->cell_config(),
                                      part_stable_up(backend_->cell_config()));
    GraspCheckConfig gc;
    if (const char* dir = std::getenv("TRACKPICK_TEST_FRAMES")) gc.frame_dir = dir;  // to look at the frames
    checker_ = std::make_unique<GraspChecker>(make_grasp_checker(*backend_, gc));
    std::string reason;
    ASSERT_TRUE(pp_->go_initial(&reason)) << reason;
  }

  Shot pick(const char* type, int pose, double yaw, double yaw_error_deg, bool revise = false) {
    Shot s;
    SimBackend& b = *backend_;
    b.world().clear_platforms();
    const int slot = b.world().spawn_part(
        b.world().part_type_index(type), b.cell_config().conveyor.light_sensor_x_m, 0.0, yaw, pose);
    EXPECT_GE(slot, 0);
    s.slot = slot;
    b.advance(1.0);
    const TruePart before = true_part(b, slot);
    EXPECT_EQ(before.phase, TruePart::Phase::on_belt);
    pp_->set_grasp_yaw_error([yaw_error_deg](const std::string&) { return yaw_error_deg * kDeg; });
    if (revise)
      pp_->set_grasp_revision([this](const PostPickContext& ctx) { return checker_->revise(ctx); });
    else
      pp_->set_grasp_revision({});
    // the truth of the hold, taken where the checker looks
    pp_->set_post_pick_hook([&](const PostPickContext& ctx) {
      PostPickCheck c = (*checker_)(ctx);
      // vs the taught grasp: what the place plan assumes
      const Pose T_tool_part_planned = ctx.T_base_tool_taught.inverse() * ctx.T_base_part;
      const Pose T_tool_part_held = measured_tool(b).inverse() * true_part(b, slot).T_base_part;
      const Eigen::Matrix3d R =
          T_tool_part_held.linear() * T_tool_part_planned.linear().transpose();
      s.true_skew_deg = std::atan2(R(1, 0), R(0, 0)) / kDeg;
      s.true_tilt_deg = std::acos(std::clamp(R(2, 2), -1.0, 1.0)) / kDeg;
      s.true_offset_m = T_tool_part_held.translation() - T_tool_part_planned.translation();
      return c;
    });
    s.out = pp_->run(type, before.T_base_part, pose);
    b.advance(0.5);
    const TruePart after = true_part(b, slot);
    s.platform = after.platform;
    s.phase_after = after.phase;
    if (after.phase != TruePart::Phase::on_platform) {  // out of the way of the next shot
      Pose park = Pose::Identity();
      park.translation() = Eigen::Vector3d(-3.0 - 0.3 * slot, -3.0, 0.05);
      b.world().place_part(slot, park);
    }
    if (after.phase == TruePart::Phase::on_platform)
      s.placed_yaw_error_deg =
          yaw_between_deg(after.T_base_part.linear(), s.out.T_base_part_placed.linear(), 2);
    std::printf(
        "%s pose %d yaw error %+.1f deg: true skew %+.2f deg (vs the taught grasp), revision "
        "%+.2f deg, verdict %s, estimate %+.2f deg, %s%s, corrected %d, "
        "check %.1f ms, placed yaw error %+.2f deg, platform %d\n",
        type, pose, yaw_error_deg, s.true_skew_deg, s.out.check.revision_yaw_rad / kDeg,
        s.out.check.verdict.c_str(),
        s.out.check.skew_estimate_rad / kDeg, s.out.success ? "placed" : to_string(s.out.failure),
        s.out.reason.empty() ? "" : (": " + s.out.reason).c_str(), s.out.check.corrected,
        s.out.check.calculation_ms, s.placed_yaw_error_deg, s.platform);
    return s;
  }

  int platform_of(const char* type) const {
    const PlaceSpot* spot = seq_.spot(type);
    for (std::size_t k = 0; k < backend_->cell_config().platforms.size(); ++k)
      if (spot && backend_->cell_config().platforms[k].name == spot->platform)
        return static_cast<int>(k);
    return -1;
  }

  std::unique_ptr<SimBackend> backend_;
  std::unique_ptr<grasp::OperationDb> db_;
  SequenceConfig seq_;
  std::unique_ptr<PickPlace> pp_;
  std::unique_ptr<GraspChecker> checker_;
};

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
  EXPECT_NEAR(std::abs(second.out.check.revision_yaw_rad), std::abs(first.out.check.skew_estimate_rad),
              0.5 * kDeg);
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

// A measurement, not a check (run with --gtest_also_run_disabled_tests): hexbar grasps closed at a
// sweep of yaw errors; prints the true skew beside the checker's verdict and estimate, and with
// TRACKPICK_TEST_FRAMES=DIR saves the frames (`trackpick verify --type hexbar FRAME` estimates any
// of them), to compare the estimator on the arm's frames with the dataset's.
TEST_F(GraspCheckOnSim, DISABLED_HexbarSkewSweep) {
  const char* env = std::getenv("TRACKPICK_SWEEP_TYPE");
  const char* type = env ? env : "hexbar";
  const std::vector<double> errors = {-20.0, -14.0, -8.0, 0.0, 8.0, 14.0, 20.0};
  for (const double err : errors) {
    const Shot s = pick(type, 0, 0.5, err);
    std::printf(
        "SWEEP %s yaw_error %+.1f true_skew %+.2f tilt %.2f offset %+.1f %+.1f %+.1f mm verdict %s "
        "estimate %+.2f\n",
        type, err, s.true_skew_deg, s.true_tilt_deg, 1e3 * s.true_offset_m.x(),
        1e3 * s.true_offset_m.y(), 1e3 * s.true_offset_m.z(), s.out.check.verdict.c_str(),
        s.out.check.skew_estimate_rad / kDeg);
    if (s.out.failure == PickFailure::regrasp) {
      std::string reason;
      ASSERT_TRUE(pp_->go_initial(&reason)) << reason;
    }
  }
}

// The grasp scene's frames of the sweep's grasps (its own test: a second GL context beside the
// cell's is refused): part at the light sensor, the same yaw on the belt and tool turn.
TEST(GraspCheckSweep, DISABLED_SceneFramesOfTheSweep) {
  const char* env = std::getenv("TRACKPICK_SWEEP_TYPE");
  const char* type = env ? env : "hexbar";
  const std::vector<double> errors = {-20.0, -14.0, -8.0, 0.0, 8.0, 14.0, 20.0};
  const sim::CellConfig cell = test::quiet_cell();
  const grasp::OperationDb db = grasp::OperationDb::load(sim::default_data_dir() + "/grasps.yaml");
  // the grasp scene's frame of the same grasp (part at the light sensor, the same yaw on the belt,
  // the same tool turn; the scene's misalignment is about the world vertical: the opposite sign)
  {
    std::vector<sim::SceneGrasp> grasps;
    for (const grasp::Grasp& gr : db.grasps()) {
      sim::SceneGrasp sg;
      sg.part_type = gr.part;
      sg.stable_pose = gr.stable_pose;
      sg.T_part_tool = gr.T_part_tool;
      sg.mode = gr.mode == grasp::GraspMode::scissor ? hal::GripperMode::kScissor
                                                     : hal::GripperMode::kPinch;
      sg.symmetry_order = gr.symmetry_order;
      grasps.push_back(sg);
    }
    sim::GraspScene scene(cell, grasps);
    const grasp::GraspVerifier v = load_grasp_verifier();
    const grasp::SkewEstimator skew =
        grasp::SkewEstimator::load(grasp::skew_estimator_path(default_grasp_verifier_path()));
    const grasp::HogExtractor hog(v.model().hog_layout());
    std::vector<float> d;
    hal::RgbImage img;
    for (const int k : {0, 1})
      for (const double err : errors) {
        sim::GraspShot shot;
        shot.part_type = type;
        shot.stable_pose = 0;
        shot.equivalent = k;
        shot.belt_x_m = cell.conveyor.light_sensor_x_m;
        shot.part_yaw_rad = 0.5;
        shot.lateral_m = 0.0;
        shot.lift_m = db.find(type, 0)->approach_m;
        shot.yaw_misalignment_rad = -err * kDeg;
        shot.seed = 1;
        const sim::GraspTruth t = scene.shoot(shot, img);
        hog.compute({img.data.data(), img.width, img.height, 3, static_cast<std::size_t>(img.width) * 3}, d);
        std::printf("SCENE %s equivalent %d yaw_error %+.1f skew %+.2f tilt %.2f offset %+.1f %+.1f mm estimate %+.2f\n",
                    type, k, err, t.skew_rad / kDeg, t.tilt_rad / kDeg, 1e3 * t.offset_x_m,
                    1e3 * t.offset_y_m, skew.estimate_deg(d, type, 0));
        if (const char* dir = std::getenv("TRACKPICK_TEST_FRAMES")) {
          grasp::Image8 out(img.width, img.height, 3);
          std::memcpy(out.pixels.data(), img.data.data(), img.data.size());
          grasp::save_image(fmt::format("{}/scene_k{}_{:+03.0f}.png", dir, k, err), out);
        }
      }
  }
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
  EXPECT_EQ(sum.failures["no webcam frame"], 1);
  EXPECT_EQ(sum.verified_correct + sum.verified_skewed + sum.corrected, 0);
}

// the shipped verifier has a classifier for every (type, stable pose) the operation database
// grasps, and a skew estimator for every one that can be skewed (not the round hub)
TEST(GraspCheckPoses, TheShippedModelKnowsEveryTaughtGrasp) {
  const grasp::GraspVerifier v = load_grasp_verifier();
  const grasp::SkewEstimator skew =
      grasp::SkewEstimator::load(grasp::skew_estimator_path(default_grasp_verifier_path()));
  const grasp::OperationDb db = grasp::OperationDb::load(sim::default_data_dir() + "/grasps.yaml");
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
  const auto poses = verified_stable_poses(test::quiet_cell());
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
