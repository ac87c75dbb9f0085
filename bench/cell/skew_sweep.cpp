// Measurements, not checks (issue #9's skew estimate on the arm's frames vs the dataset's): run
//   build/bench/cell/skew_sweep [--gtest_filter=...]   (TRACKPICK_SWEEP_TYPE=bracket,
//   TRACKPICK_TEST_FRAMES=DIR)
// The two sweeps are separate gtest cases because a second GL context beside the cell's is refused:
// run one per process (--gtest_filter=GraspCheckOnSim.* or GraspCheckSweep.*).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "grasp_check_fixture.hpp"
#include "trackpick/grasp/hog_features.hpp"
#include "trackpick/grasp/skew_estimator.hpp"
#include "trackpick/grasp/verifier_types.hpp"
#include "trackpick/sim/grasp_scene.hpp"
#include "trackpick/simcell/sim_grasp_renderer.hpp"

namespace trackpick::cell {
namespace {

using test::GraspCheckOnSim;
using test::kDeg;
using test::Shot;

// Hexbar grasps closed at a
// sweep of yaw errors; prints the true skew beside the checker's verdict and estimate, and with
// TRACKPICK_TEST_FRAMES=DIR saves the frames (`trackpick verify --type hexbar FRAME` estimates any
// of them), to compare the estimator on the arm's frames with the dataset's.
TEST_F(GraspCheckOnSim, HexbarSkewSweep) {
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
TEST(GraspCheckSweep, SceneFramesOfTheSweep) {
  const char* env = std::getenv("TRACKPICK_SWEEP_TYPE");
  const char* type = env ? env : "hexbar";
  const std::vector<double> errors = {-20.0, -14.0, -8.0, 0.0, 8.0, 14.0, 20.0};
  const model::CellConfig cell = test::quiet_cell();
  const grasp::OperationDb db =
      grasp::OperationDb::load(model::default_data_dir() + "/grasps.yaml");
  // the grasp scene's frame of the same grasp (part at the light sensor, the same yaw on the belt,
  // the same tool turn; the scene's misalignment is about the world vertical: the opposite sign)
  {
    sim::GraspScene scene(cell, simcell::scene_grasps(db));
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
        hog.compute(
            {img.data.data(), img.width, img.height, 3, static_cast<std::size_t>(img.width) * 3},
            d);
        std::printf(
            "SCENE %s equivalent %d yaw_error %+.1f skew %+.2f tilt %.2f offset %+.1f %+.1f mm "
            "estimate %+.2f\n",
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

}  // namespace
}  // namespace trackpick::cell
