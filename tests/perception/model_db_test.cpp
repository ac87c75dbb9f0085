#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/descriptors.hpp"
#include "trackpick/perception/model_db.hpp"

using namespace trackpick;
using namespace trackpick::perception;

namespace {
std::string temp_dir(const std::string& name) {
  const auto p = trackpick::test::scratch_path("perception_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

// a small, quick DB: two parts, coarse views
struct SmallDb : ::testing::Test {
  static void SetUpTestSuite() {
    dir_ = new std::string(temp_dir("db"));
    write_stl(*dir_ + "/box.stl", make_box(0.08, 0.05, 0.03), MeshUnits::millimetres);
    write_stl(*dir_ + "/cylinder.STL", make_cylinder(0.025, 0.07, 32), MeshUnits::millimetres);
    params_ = new DbParams;
    params_->step_deg = 40;  // level-0 icosphere: 20 views
    db_ = new ModelDb(build_model_db(*dir_, *params_));
    save_model_db(*dir_ + "/db.bin", *db_);
  }
  static void TearDownTestSuite() {
    delete db_;
    delete params_;
    delete dir_;
  }
  static std::string* dir_;
  static DbParams* params_;
  static ModelDb* db_;
};
std::string* SmallDb::dir_ = nullptr;
DbParams* SmallDb::params_ = nullptr;
ModelDb* SmallDb::db_ = nullptr;

std::string read_all(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}
void write_all(const std::string& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}
void expect_refused(const std::string& path, const std::string& fragment) {
  try {
    (void)load_model_db(path);
    ADD_FAILURE() << "expected " << path << " to be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(ViewDirections, IcosphereSpacing) {
  double s = 0;
  EXPECT_EQ(view_directions(20.0, &s).size(), 80u);  // the "~80 views at ~20°"
  EXPECT_NEAR(s, 20.0, 3.0);
  EXPECT_EQ(view_directions(40.0).size(), 20u);
  EXPECT_EQ(view_directions(10.0).size(), 320u);
  EXPECT_THROW((void)view_directions(0.5), Error);
}

TEST_F(SmallDb, HoldsViewsDescriptorsAndStablePoses) {
  ASSERT_EQ(db_->models.size(), 2u);
  EXPECT_EQ(db_->models[0].name, "box");
  EXPECT_EQ(db_->models[1].name, "cylinder");  // .STL (upper case) is found too
  for (const auto& m : db_->models) {
    EXPECT_EQ(m.views.size(), 20u);
    EXPECT_FALSE(m.stable_poses.empty());
    for (const auto& v : m.views) {
      EXPECT_GT(v.num_points, 100u);
      ASSERT_EQ(v.descriptors.size(), 1u);
      EXPECT_EQ(v.descriptors[0].size(), 308u);
      EXPECT_EQ(v.roll_histogram.size(), static_cast<std::size_t>(2 * kRollBins));
      // the camera looks at the COM from radius 1 m
      EXPECT_NEAR((v.T_camera_part * m.mass.com).norm(), 1.0, 1e-6);
    }
  }
}

TEST_F(SmallDb, RoundTripIsExact) {
  const ModelDb back = load_model_db(*dir_ + "/db.bin", *params_);
  EXPECT_EQ(back.params, db_->params);
  EXPECT_EQ(back.realised_step_deg, db_->realised_step_deg);
  ASSERT_EQ(back.models.size(), db_->models.size());
  for (std::size_t i = 0; i < back.models.size(); ++i) {
    const ModelEntry &a = back.models[i], &b = db_->models[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
    EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
    EXPECT_EQ(a.mass.com, b.mass.com);
    EXPECT_EQ(a.mass.inertia, b.mass.inertia);
    ASSERT_EQ(a.stable_poses.size(), b.stable_poses.size());
    for (std::size_t s = 0; s < a.stable_poses.size(); ++s) {
      EXPECT_EQ(a.stable_poses[s].T_plane_part.matrix(), b.stable_poses[s].T_plane_part.matrix());
      EXPECT_EQ(a.stable_poses[s].probability, b.stable_poses[s].probability);
    }
    EXPECT_EQ(a.symmetry.discrete.size(), b.symmetry.discrete.size());
    EXPECT_EQ(a.symmetry.continuous, b.symmetry.continuous);
    ASSERT_EQ(a.views.size(), b.views.size());
    for (std::size_t v = 0; v < a.views.size(); ++v) {
      EXPECT_EQ(a.views[v].T_camera_part.matrix(), b.views[v].T_camera_part.matrix());
      EXPECT_TRUE(a.views[v] == b.views[v]);
    }
  }
  // building again gives the same bytes (deterministic)
  save_model_db(*dir_ + "/db2.bin", back);
  EXPECT_EQ(read_all(*dir_ + "/db.bin"), read_all(*dir_ + "/db2.bin"));
}

TEST_F(SmallDb, CorruptOrMismatchedFilesAreRefused) {
  const std::string good = read_all(*dir_ + "/db.bin");
  std::string bad = good;
  bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x5a);
  write_all(*dir_ + "/flipped.bin", bad);
  expect_refused(*dir_ + "/flipped.bin", "checksum");
  write_all(*dir_ + "/truncated.bin", good.substr(0, good.size() - 100));
  expect_refused(*dir_ + "/truncated.bin", "truncated");
  std::string ver = good;
  ver[8] = 99;
  write_all(*dir_ + "/version.bin", ver);
  expect_refused(*dir_ + "/version.bin", "format version 99");
  write_all(*dir_ + "/text.bin", "hello, not a DB at all, definitely not.");
  expect_refused(*dir_ + "/text.bin", "bad magic");
  expect_refused(*dir_ + "/none.bin", "cannot open");
  DbParams other = *params_;
  other.descriptor = DescriptorType::esf;
  other.radius_m = 0.8;
  try {
    (void)load_model_db(*dir_ + "/db.bin", other);
    ADD_FAILURE() << "mismatched parameters accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("other parameters"), std::string::npos) << m;
    EXPECT_NE(m.find("descriptor vfh vs esf"), std::string::npos) << m;
    EXPECT_NE(m.find("radius_m"), std::string::npos) << m;
  }
}

TEST(ModelDbBuild, EmptyFolderIsAnError) {
  const std::string dir = temp_dir("empty");
  EXPECT_THROW((void)build_model_db(dir, DbParams{}), Error);
  EXPECT_THROW((void)build_model_db(dir + "/nope", DbParams{}), Error);
}

TEST(Descriptors, EveryTypeGivesNormalizedSignatures) {
  std::vector<Eigen::Vector3f> pts, nrm;
  // a view-like cloud: the top and one side of a box, 1 m from the camera
  sample_surface(make_box(0.08, 0.05, 0.03), 0.002, 3u, pts, nrm);
  std::vector<Eigen::Vector3f> visible;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (nrm[i].z() < -0.5f || nrm[i].x() < -0.5f)
      visible.push_back(pts[i] + Eigen::Vector3f(0, 0, 1.0f));
  }
  const OrientedCloud c = prepare_cloud(visible, 0.003, 0.01);
  ASSERT_GT(c.points.size(), 200u);
  for (const auto& n : c.normals)
    EXPECT_LE(n.dot(Eigen::Vector3f(0, 0, 1)), 0.2f);  // facing the camera
  for (DescriptorType t :
       {DescriptorType::vfh, DescriptorType::cvfh, DescriptorType::our_cvfh, DescriptorType::esf}) {
    const auto d = compute_descriptors(c, t, 0.01);
    ASSERT_FALSE(d.empty()) << descriptor_name(t);
    double s = 0;
    for (float x : d[0]) s += x;
    EXPECT_NEAR(s, 1.0, 1e-4) << descriptor_name(t);
    EXPECT_EQ(parse_descriptor(descriptor_name(t)), t);
  }
}

TEST(Descriptors, RollHistogramRecoversAKnownRoll) {
  std::vector<Eigen::Vector3f> pts, nrm;
  sample_surface(make_l_bracket(0.09, 0.04, 0.06, 0.008), 0.002, 3u, pts, nrm);
  OrientedCloud a;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (nrm[i].z() > 0.5f)
      continue;  // the camera at the origin sees the faces not pointing along +z
    a.points.push_back(pts[i] + Eigen::Vector3f(0, 0, 1.0f));
    a.normals.push_back(nrm[i]);
  }
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const auto& p : a.points) c += p;
  c /= static_cast<float>(a.points.size());
  const double roll = 1.1;
  const Pose F = view_frame(c);
  const Eigen::Matrix3f Rw =
      (F.linear() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
       F.linear().transpose())
          .cast<float>();
  OrientedCloud b = a;
  for (auto& n : b.normals) n = Rw * n;
  for (auto& p : b.points) p = Rw * (p - c) + c;
  const auto rolls = best_rolls(roll_histogram(b, c), roll_histogram(a, c), 3);
  ASSERT_FALSE(rolls.empty());
  EXPECT_NEAR(rolls[0], roll, 0.05);
}
