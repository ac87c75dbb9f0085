#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "support/seed.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/evaluation.hpp"
#include "trackpick/perception/hal_frame.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/perception/scene_source.hpp"

using namespace trackpick;
using namespace trackpick::perception;

namespace {
struct Recognition : ::testing::Test {
  static void SetUpTestSuite() {
    db_ = new ModelDb;
    db_->params = DbParams{};
    view_directions(db_->params.step_deg, &db_->realised_step_deg);
    for (const auto& [name, mesh] : test_parts()) db_->models.push_back(build_model_entry(name, mesh, db_->params));
    rec_ = new Recognizer(*db_, RecognizerConfig{});
  }
  static void TearDownTestSuite() {
    delete rec_;
    delete db_;
  }
  static std::vector<ModelEntry> scene_parts() {
    std::vector<ModelEntry> m = db_->models;
    for (auto& e : m) e.views.clear();
    return m;
  }
  static ModelDb* db_;
  static Recognizer* rec_;
};
ModelDb* Recognition::db_ = nullptr;
Recognizer* Recognition::rec_ = nullptr;

RgbdFrame belt_only_frame(bool noise) {
  const TriangleMesh belt = transformed(make_box(2.0, 2.0, 0.02), Pose(Eigen::Translation3d(0, 0, -0.01)));
  RgbdFrame f;
  f.T_base_camera = default_synthetic_camera();
  RasterDepthRenderer r;
  r.render({{&belt, Pose::Identity()}}, f.intrinsics, f.T_base_camera, f.depth);
  if (noise) apply_kinect_noise(f.depth, f.intrinsics, KinectNoiseModel{}, 5);
  return f;
}
}  // namespace

TEST_F(Recognition, EmptyFrameGivesNoDetections) {
  RgbdFrame f;  // 0×0 depth
  const RecognitionResult r = rec_->recognize(f);
  EXPECT_TRUE(r.detections.empty());
}

TEST_F(Recognition, AllInvalidDepthGivesNoDetections) {
  RgbdFrame f;
  f.depth.resize(f.intrinsics.width, f.intrinsics.height);  // all zero = invalid
  EXPECT_TRUE(rec_->recognize(f).detections.empty());
  for (float& z : f.depth.z_m) z = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(rec_->recognize(f).detections.empty());
}

TEST_F(Recognition, BeltWithoutPartsGivesNoDetections) {
  const RgbdFrame f = belt_only_frame(true);
  const RecognitionResult r = rec_->recognize(f);
  EXPECT_TRUE(r.plane_found);
  EXPECT_TRUE(r.detections.empty());
}

TEST_F(Recognition, RecognizesTypeAndPoseInSyntheticScenes) {
  SyntheticSceneConfig cfg;
  SyntheticSceneSource source(scene_parts(), cfg, test::test_seed(7));
  const std::size_t n = test::test_scale(6);
  const EvaluationReport rep = evaluate_recognition(*rec_, source, n);
  ASSERT_GE(rep.overall.parts, n);
  // measured 11/13 on this seed with the belt prior (the misses are L-brackets reported
  // "unknown"). Never a wrong type:
  EXPECT_GE(rep.overall.type_accuracy, 0.8) << rep.json();
  EXPECT_EQ(rep.overall.wrong_type, 0u) << rep.json();
  EXPECT_LT(rep.overall.translation_error_mm.p50, 4.0) << rep.json();
  EXPECT_LT(rep.overall.rotation_error_deg.p50, 3.0) << rep.json();
  EXPECT_EQ(rep.overall.false_positives, 0u) << rep.json();
}

TEST_F(Recognition, PartNotInTheDbIsUnknown) {
  // a sphere-like blob (icosahedral cylinder stack) the DB does not contain
  ModelEntry odd;
  odd.name = "wedge";
  odd.mesh = make_box(0.12, 0.12, 0.012);  // a flat plate: no DB part has this shape
  odd.mass = mass_properties(odd.mesh);
  odd.stable_poses = compute_stable_poses(odd.mesh);
  SyntheticSceneConfig cfg;
  cfg.min_parts = cfg.max_parts = 1;
  SyntheticSceneSource source({odd}, cfg, test::test_seed(3));
  int unknown = 0, total = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const LabelledScene s = source.scene(i);
    for (const auto& d : rec_->recognize(s.frame).detections) {
      ++total;
      unknown += d.type == "unknown";
    }
  }
  EXPECT_GE(total, 3);
  EXPECT_EQ(unknown, total);
}

TEST_F(Recognition, MismatchedIntrinsicsAreRefused) {
  RgbdFrame f = belt_only_frame(false);
  f.intrinsics.width = 320;
  EXPECT_THROW((void)rec_->recognize(f), Error);
}

TEST_F(Recognition, HalFrameKeepsDepthIntrinsicsAndExtrinsics) {
  hal::RgbdFrame in;
  in.intrinsics = {4, 3, 500.0, 501.0, 1.5, 1.0};
  in.depth.resize(4, 3);
  in.depth.data[5] = 1.25f;
  in.stamp_ns = 2'000'000'000;
  const Pose T = Pose(Eigen::Translation3d(0.1, 0.2, 0.9)) * Pose(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX()));
  const RgbdFrame f = from_hal(in, T);
  EXPECT_EQ(f.depth.width, 4);
  EXPECT_EQ(f.depth.height, 3);
  EXPECT_FLOAT_EQ(f.depth.at(1, 1), 1.25f);
  EXPECT_DOUBLE_EQ(f.intrinsics.fy, 501.0);
  EXPECT_EQ(f.intrinsics.width, 4);
  EXPECT_DOUBLE_EQ(f.stamp_s, 2.0);
  EXPECT_TRUE(f.T_base_camera.isApprox(T));
}

TEST_F(Recognition, BeltConfigBoxesTheBeltTop) {
  const Pose T_base_belt = Pose(Eigen::Translation3d(0.0, 0.42, 0.30));
  const RecognizerConfig c = belt_recognizer_config(T_base_belt, -0.5, 0.5, 0.14);
  EXPECT_NEAR(c.area_min.y(), 0.28, 1e-12);
  EXPECT_NEAR(c.area_max.y(), 0.56, 1e-12);
  EXPECT_LT(c.area_min.z(), 0.30);  // the belt plane itself is inside (RANSAC needs it)
  EXPECT_NEAR(c.area_max.z(), 0.50, 1e-12);
  EXPECT_TRUE(c.belt_normal_base.isApprox(Eigen::Vector3d::UnitZ()));
}
