#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "support/seed.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/evaluation.hpp"
#include "trackpick/perception/hal_frame.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/perception/scene_source.hpp"
#include "trackpick/perception/stable_poses.hpp"

using namespace trackpick;
using namespace trackpick::perception;

namespace {
struct Recognition : ::testing::Test {
  static void SetUpTestSuite() {
    db_ = new ModelDb;
    db_->params = DbParams{};
    view_directions(db_->params.step_deg, &db_->realised_step_deg);
    for (const auto& [name, mesh] : test_parts())
      db_->models.push_back(build_model_entry(name, mesh, db_->params));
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
  const TriangleMesh belt =
      transformed(make_box(2.0, 2.0, 0.02), Pose(Eigen::Translation3d(0, 0, -0.01)));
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
  in.intrinsics = {500.0, 501.0, 1.5, 1.0, 4, 3};
  in.depth.resize(4, 3);
  in.depth.data[5] = 1.25f;
  in.stamp_ns = 2'000'000'000;
  const Pose T = Pose(Eigen::Translation3d(0.1, 0.2, 0.9)) *
                 Pose(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX()));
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

// A band of invalid depth across a part (grazing surfaces, a thin web) splits it into two clusters:
// it is still one part, reported once, not once per fragment (issue #6: hub fragments twice).
TEST_F(Recognition, APartSplitByAnInvalidBandIsReportedOnce) {
  SyntheticSceneConfig cfg;
  cfg.min_parts = cfg.max_parts = 1;
  cfg.area_min = {-0.05, -0.05};
  cfg.area_max = {0.05, 0.05};
  SyntheticSceneSource source(scene_parts(), cfg, test::test_seed(11));
  RecognizerConfig no_merge;
  no_merge.fragment_on_surface = 2.0;  // never merge: shows that the band really splits the part
  Recognizer split(*db_, no_merge);
  int tried = 0, split_scenes = 0;
  for (std::size_t i = 0; i < 16 && split_scenes < 3; ++i) {
    LabelledScene s = source.scene(i);
    ASSERT_EQ(s.parts.size(), 1u);
    const RecognitionResult whole = rec_->recognize(s.frame);
    if (whole.detections.size() != 1 || whole.detections[0].type != s.parts[0].type) continue;
    ++tried;
    // an invalid band 10 px wide (~1.9 cm at 1 m, over the clustering distance) beside the COM
    const ModelEntry* e = nullptr;
    for (const auto& m : db_->models)
      if (m.name == s.parts[0].type) e = &m;
    ASSERT_NE(e, nullptr);
    const Eigen::Vector3d com_c =
        s.frame.T_base_camera.inverse() * (s.parts[0].T_base_part * e->mass.com);
    const int u0 = static_cast<int>(std::lround(project(s.frame.intrinsics, com_c).x()));
    for (int v = 0; v < s.frame.depth.height; ++v)
      for (int u = std::max(0, u0 + 2); u < std::min(s.frame.depth.width, u0 + 12); ++u)
        s.frame.depth.at(u, v) = 0.0f;
    const RecognitionResult fragments = split.recognize(s.frame);
    int known = 0;
    for (const auto& f : fragments.detections) known += f.model_index >= 0;
    // one side too small to be a cluster, or no fragment big enough to be recognized
    if (fragments.detections.size() < 2 || known == 0) continue;
    ++split_scenes;
    const RecognitionResult merged = rec_->recognize(s.frame, true);
    std::string what;
    for (const auto& f : merged.detections)
      what +=
          " [" + f.type + " conf " + std::to_string(f.confidence) + " pts " +
          std::to_string(f.cluster_points) + " com " +
          std::to_string(
              1e3 * ((f.T_base_part * e->mass.com) - s.parts[0].T_base_part * e->mass.com).norm()) +
          " mm]";
    ASSERT_EQ(merged.detections.size(), 1u) << s.parts[0].type << " in scene " << i << what;
    const Detection& d = merged.detections[0];
    EXPECT_EQ(d.type, s.parts[0].type);
    // the merged detection covers both fragments, and its centroid lies between them
    int all = 0;
    for (const auto& f : fragments.detections) all += f.cluster_points;
    EXPECT_EQ(d.cluster_points, all);
    ASSERT_EQ(merged.clusters_base.size(), 1u);
    EXPECT_EQ(static_cast<int>(merged.clusters_base[0].size()), all);
    EXPECT_LT((d.T_base_part * e->mass.com - s.parts[0].T_base_part * e->mass.com).norm(), 0.005);
  }
  EXPECT_GE(tried, 3);
  EXPECT_GE(split_scenes, 2);
}

// A bracket lying flat with its upright toward an oblique camera (the cell's Kinect looks at the
// belt from ~45°) hides most of its base plate: the cluster is the upright, and the far end of the
// plate is a separate small cluster. The same upright points fit the bracket turned round (plate
// toward the camera), which the rendering contradicts; the recognizer must find the true side.
TEST_F(Recognition, ABracketWhosePlateHidesBehindItsUprightIsFoundTheRightWayRound) {
  const ModelEntry* e = nullptr;
  for (const auto& m : db_->models)
    if (m.name == "l_bracket") e = &m;
  ASSERT_NE(e, nullptr);
  const TriangleMesh belt =
      transformed(make_box(2.0, 2.0, 0.02), Pose(Eigen::Translation3d(0, 0, -0.01)));
  RgbdFrame f;
  f.T_base_camera =
      look_at(Eigen::Vector3d(0.0, -0.75, 0.75), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  RasterDepthRenderer r;
  int found = 0, cases = 0;
  for (const double yaw_deg : {90.0, 75.0, 105.0}) {
    SCOPED_TRACE("yaw " + std::to_string(yaw_deg));
    // flat on its base plate (the mesh's own frame), the plate pointing away from the camera (+y)
    const Pose T_base_part =
        Pose(Eigen::Translation3d(0.01, -0.01, 0.0)) *
        Pose(Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()));
    r.render({{&belt, Pose::Identity()}, {&e->mesh, T_base_part}}, f.intrinsics, f.T_base_camera,
             f.depth);
    apply_kinect_noise(f.depth, f.intrinsics, KinectNoiseModel{},
                       17 + static_cast<std::uint64_t>(yaw_deg));
    const RecognitionResult res = rec_->recognize(f);
    ++cases;
    const Eigen::Vector3d com = T_base_part * e->mass.com;
    for (const Detection& d : res.detections) {
      if (d.type != "l_bracket") continue;
      const Eigen::Vector3d x_true = T_base_part.linear().col(0),
                            x_seen = d.T_base_part.linear().col(0);
      const double yaw_err = std::abs(
          std::remainder(std::atan2(x_seen.y(), x_seen.x()) - std::atan2(x_true.y(), x_true.x()),
                         2 * std::numbers::pi));
      const double t_err = (d.T_base_part * e->mass.com - com).norm();
      EXPECT_LT(yaw_err, 5.0 * std::numbers::pi / 180)
          << "turned round: t err " << t_err * 1e3 << " mm";
      EXPECT_LT(t_err, 0.005);
      found += yaw_err < 5.0 * std::numbers::pi / 180 && t_err < 0.005;
    }
  }
  EXPECT_EQ(found, cases);
}

// A part seen as two clusters neither of which is recognized alone (the cell's bracket, its plate
// and upright split along the bend) is recognized as their union: one detection of the right type
// and pose, not two "unknown" ones the cell would let pass.
TEST_F(Recognition, APartSplitIntoTwoUnrecognizedClustersIsRecognizedAsTheirUnion) {
  SyntheticSceneConfig cfg;
  cfg.min_parts = cfg.max_parts = 1;
  cfg.area_min = {-0.05, -0.05};
  cfg.area_max = {0.05, 0.05};
  SyntheticSceneSource source(scene_parts(), cfg, test::test_seed(23));
  RecognizerConfig no_union;
  no_union.union_gap_m = 0.0;  // never join: shows that neither fragment is recognized alone
  Recognizer apart(*db_, no_union);
  int split_scenes = 0;
  for (std::size_t i = 0; i < 40 && split_scenes < 3; ++i) {
    LabelledScene s = source.scene(i);
    ASSERT_EQ(s.parts.size(), 1u);
    const ModelEntry* e = nullptr;
    for (const auto& m : db_->models)
      if (m.name == s.parts[0].type) e = &m;
    ASSERT_NE(e, nullptr);
    // an invalid band 10 px wide (~1.9 cm at 1 m, over the clustering distance) through the COM
    const Eigen::Vector3d com = s.parts[0].T_base_part * e->mass.com;
    const Eigen::Vector3d com_c = s.frame.T_base_camera.inverse() * com;
    const int u0 = static_cast<int>(std::lround(project(s.frame.intrinsics, com_c).x()));
    for (int v = 0; v < s.frame.depth.height; ++v)
      for (int u = std::max(0, u0 - 5); u < std::min(s.frame.depth.width, u0 + 5); ++u)
        s.frame.depth.at(u, v) = 0.0f;
    const RecognitionResult fragments = apart.recognize(s.frame);
    int known = 0;
    for (const auto& f : fragments.detections) known += f.model_index >= 0;
    if (fragments.detections.size() != 2 || known > 0) continue;
    ++split_scenes;
    const RecognitionResult joined = rec_->recognize(s.frame, true);
    std::string what;
    for (const auto& f : joined.detections)
      what.append(" [")
          .append(f.type)
          .append(" conf ")
          .append(std::to_string(f.confidence))
          .append(" com err ")
          .append(std::to_string(1e3 * (f.T_base_part * e->mass.com - com).norm()))
          .append(" mm]");
    ASSERT_EQ(joined.detections.size(), 1u) << s.parts[0].type << " in scene " << i << what;
    const Detection& d = joined.detections[0];
    EXPECT_EQ(d.type, s.parts[0].type) << "scene " << i << what;
    EXPECT_GE(d.confidence, RecognizerConfig{}.min_confidence);
    // the union covers both fragments
    const int all = fragments.detections[0].cluster_points + fragments.detections[1].cluster_points;
    EXPECT_EQ(d.cluster_points, all);
    ASSERT_EQ(joined.clusters_base.size(), 1u);
    EXPECT_EQ(static_cast<int>(joined.clusters_base[0].size()), all);
    EXPECT_LT((d.T_base_part * e->mass.com - com).norm(), 0.005) << "scene " << i << what;
    EXPECT_LT(symmetric_rotation_error(e->symmetry, d.T_base_part.linear(),
                                       s.parts[0].T_base_part.linear()),
              5.0 * std::numbers::pi / 180)
        << "scene " << i << what;
  }
  EXPECT_GE(split_scenes, 2);
}

// An 11 mm pin (d11 x 26 mm: 1 cm² seen standing) and a U-channel lying on its back (its walls and
// its 8 mm floor behind a 32 mm depth step) beside a plate of the channel's outline: with fixed
// thresholds the pin fell under the cluster and voxel counts and the channel split into walls
// and floor, the floor taken for the plate.
TEST(RecognitionOfSmallAndNonConvexParts, ATenMillimetrePinAndAChannelOnItsBackAreRecognized) {
  TriangleMesh channel = make_box(0.1, 0.06, 0.008);
  for (const double x : {-0.046, 0.046}) {
    const TriangleMesh wall =
        transformed(make_box(0.008, 0.06, 0.032), Pose(Eigen::Translation3d(x, 0.0, 0.02)));
    const int base = static_cast<int>(channel.vertices.size());
    channel.vertices.insert(channel.vertices.end(), wall.vertices.begin(), wall.vertices.end());
    for (const auto& t : wall.triangles)
      channel.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  ModelDb db;
  db.params = DbParams{};
  view_directions(db.params.step_deg, &db.realised_step_deg);
  db.models.push_back(build_model_entry("pin", make_cylinder(0.0055, 0.026, 48), db.params));
  db.models.push_back(build_model_entry("channel", channel, db.params));
  db.models.push_back(build_model_entry("plate", make_box(0.1, 0.06, 0.01), db.params));
  std::vector<ModelEntry> scene = {db.models[0], db.models[1]};
  for (auto& e : scene) e.views.clear();
  Recognizer rec(db, RecognizerConfig{});
  SyntheticSceneConfig cfg;
  cfg.min_parts = 1;
  cfg.max_parts = 2;
  SyntheticSceneSource source(scene, cfg, test::test_seed(5));
  const EvaluationReport rep = evaluate_recognition(rec, source, test::test_scale(10));
  const RecognitionMetrics& pin = rep.per_type.at("pin");
  const RecognitionMetrics& ch = rep.per_type.at("channel");
  ASSERT_GE(pin.parts, 3u) << rep.json();
  ASSERT_GE(ch.parts, 3u) << rep.json();
  EXPECT_GE(pin.type_accuracy, 0.8) << rep.json();
  EXPECT_GE(ch.type_accuracy, 0.8) << rep.json();
  EXPECT_EQ(rep.overall.wrong_type, 0u) << rep.json();
  EXPECT_EQ(rep.overall.false_positives, 0u) << rep.json();
  EXPECT_LT(rep.overall.translation_error_mm.p50, 3.0) << rep.json();
}
