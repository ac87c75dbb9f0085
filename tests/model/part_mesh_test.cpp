// A user's part from its mesh: mass properties against closed forms, the closed-solid check,
// stable-pose drop probabilities, the handling check against the gripper and the arm, and the
// all-or-nothing write into the parts folder.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/part_check.hpp"
#include "trackpick/model/parts.hpp"

namespace trackpick::model {
namespace {

namespace fs = std::filesystem;

PartType primitive(PartPiece::Kind kind, const Eigen::Vector3d& size, const Eigen::Vector3d& pos,
                   const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  PartType p;
  p.name = "probe";
  PartPiece piece;
  piece.kind = kind;
  piece.size = size;
  piece.position = pos;
  piece.rotation = q;
  p.pieces = {piece};
  return p;
}

TriMesh box_mesh(double a, double b, double c, const Eigen::Vector3d& at = Eigen::Vector3d::Zero(),
                 const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return part_mesh(primitive(PartPiece::Kind::kBox, {a / 2, b / 2, c / 2}, at, q));
}

TEST(MeshMass, ABoxMatchesTheClosedForm) {
  const double a = 0.09, b = 0.05, c = 0.02;
  // turned and moved: the moments about the COM in the box's own axes do not change
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d at(0.3, -0.1, 0.05);
  const TriMesh m = box_mesh(a, b, c, at, q);
  check_closed_mesh(m, "box");
  const MeshMass mm = mesh_mass_properties(m);
  EXPECT_NEAR(mm.volume_m3, a * b * c, 1e-6 * a * b * c);  // float vertices
  EXPECT_LT((mm.com - at).norm(), 1e-6);
  const double V = a * b * c;
  const Eigen::Vector3d expected(V * (b * b + c * c) / 12, V * (a * a + c * c) / 12,
                                 V * (a * a + b * b) / 12);
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::Matrix3d local = R.transpose() * mm.inertia_per_density * R;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(local(i, i), expected[i], 1e-4 * expected[i]) << i;
  EXPECT_LT(std::abs(local(0, 1)) + std::abs(local(0, 2)) + std::abs(local(1, 2)),
            1e-4 * expected.minCoeff());
}

TEST(MeshMass, ACylinderMatchesTheClosedFormAndAFlippedMeshToo) {
  const double r = 0.03, h = 0.08;
  const TriMesh m =
      part_mesh(primitive(PartPiece::Kind::kCylinder, {r, h / 2, 0}, {0, 0, h / 2}), 512);
  check_closed_mesh(m, "cylinder");
  const MeshMass mm = mesh_mass_properties(m);
  const double V = M_PI * r * r * h;
  EXPECT_NEAR(mm.volume_m3, V, 1e-4 * V);  // a 512-gon's area is within 3e-5 of the circle's
  EXPECT_NEAR(mm.com.z(), h / 2, 1e-9);
  EXPECT_NEAR(mm.inertia_per_density(2, 2), V * r * r / 2, 2e-4 * V * r * r / 2);
  const double ixx = V * (3 * r * r + h * h) / 12;
  EXPECT_NEAR(mm.inertia_per_density(0, 0), ixx, 2e-4 * ixx);
  EXPECT_NEAR(mm.inertia_per_density(1, 1), ixx, 2e-4 * ixx);
  // inward-facing triangles: the same solid
  TriMesh flipped = m;
  for (auto& t : flipped.triangles) std::swap(t[1], t[2]);
  const MeshMass mf = mesh_mass_properties(flipped);
  EXPECT_NEAR(mf.volume_m3, mm.volume_m3, 1e-15);
  EXPECT_NEAR(mf.inertia_per_density(0, 0), mm.inertia_per_density(0, 0), 1e-15);
}

// an STL triangle soup: three vertices of its own per triangle
TriMesh soup(const TriMesh& m) {
  TriMesh s;
  for (const auto& t : m.triangles) {
    const int b = static_cast<int>(s.vertices.size());
    for (int k = 0; k < 3; ++k) s.vertices.push_back(m.vertices[static_cast<std::size_t>(t[k])]);
    s.triangles.emplace_back(b, b + 1, b + 2);
  }
  return s;
}

void expect_refused(const TriMesh& m, const std::string& words) {
  try {
    check_closed_mesh(m, "part.stl");
    ADD_FAILURE() << "accepted; expected '" << words << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("part.stl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(ClosedMesh, ASoupIsWeldedAndOpenFlippedOrNonManifoldMeshesAreRefusedByName) {
  const TriMesh box = soup(box_mesh(0.05, 0.04, 0.03));
  check_closed_mesh(box, "box");  // welded: closed
  TriMesh open = box;
  open.triangles.pop_back();
  expect_refused(open, "open mesh");
  TriMesh flipped = box;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  expect_refused(flipped, "inconsistently oriented");
  TriMesh twice = box_mesh(0.05, 0.04, 0.03);
  const TriMesh other = box_mesh(0.05, 0.04, 0.03, {0.05, 0.0, 0.0});  // shares a face's edges
  for (const auto& v : other.vertices) twice.vertices.push_back(v);
  const int n = static_cast<int>(box_mesh(0.05, 0.04, 0.03).vertices.size());
  for (const auto& t : other.triangles) twice.triangles.emplace_back(t[0] + n, t[1] + n, t[2] + n);
  expect_refused(twice, "non-manifold");
}

// the solid angle of a w x l rectangle seen from a point at distance d over its centre
double rect_solid_angle(double w, double l, double d) {
  const double x = w / 2, y = l / 2;
  return 4.0 * std::asin(x * y / std::sqrt((x * x + d * d) * (y * y + d * d)));
}

TEST(StablePoses, ABoxLandsOnEachFacePairByItsSolidAngle) {
  const double a = 0.12, b = 0.07, c = 0.03;
  const TriMesh m = box_mesh(a, b, c, {0, 0, c / 2});
  std::vector<Eigen::Vector3d> pts;
  for (const auto& v : m.vertices) pts.push_back(v.cast<double>());
  const auto poses = compute_stable_poses(pts, {0, 0, c / 2}, "box");
  ASSERT_EQ(poses.size(), 6u);
  // faces a x b (at c/2 from the centre), a x c (b/2), b x c (a/2)
  const std::map<int, double> expected = {
      {static_cast<int>(std::lround(c * 1e4)), rect_solid_angle(a, b, c / 2) / (4 * M_PI)},
      {static_cast<int>(std::lround(b * 1e4)), rect_solid_angle(a, c, b / 2) / (4 * M_PI)},
      {static_cast<int>(std::lround(a * 1e4)), rect_solid_angle(b, c, a / 2) / (4 * M_PI)}};
  double sum = 0;
  for (const auto& s : poses) {
    const int key = static_cast<int>(std::lround(2 * s.com_height_m * 1e4));
    ASSERT_TRUE(expected.count(key)) << s.com_height_m;
    EXPECT_NEAR(s.drop_probability, expected.at(key), 1e-6) << s.com_height_m;  // float vertices
    sum += s.drop_probability;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // flat is likelier than on edge, on edge than on end
  EXPECT_GT(expected.at(static_cast<int>(std::lround(c * 1e4))),
            expected.at(static_cast<int>(std::lround(b * 1e4))));
}

TEST(StablePoses, AFaceThatTipsOverGivesItsShareToTheFaceItRollsOnto) {
  // the bracket leans on hull faces that tip: every direction of fall ends on a stable face
  for (const auto& p : design_parts()) {
    double sum = 0;
    for (const auto& s : p.stable_poses) {
      EXPECT_GT(s.drop_probability, 0.0) << p.name;
      sum += s.drop_probability;
    }
    EXPECT_NEAR(sum, 1.0, 1e-9) << p.name;
  }
  // the hexbar: six equal sides, two equal ends, each side likelier than an end
  const auto hex = design_parts()[2].stable_poses;
  EXPECT_NEAR(hex[0].drop_probability, hex[5].drop_probability, 1e-6);
  EXPECT_GT(hex[0].drop_probability, hex[7].drop_probability);
}

PartType box_part(double a, double b, double c, double density) {
  PartType p = primitive(PartPiece::Kind::kBox, {a / 2, b / 2, c / 2}, {0, 0, c / 2});
  p.density_kg_m3 = density;
  compute_mass_properties(p);
  p.stable_poses = compute_stable_poses(p);
  return p;
}

bool mentions(const std::vector<std::string>& why, const std::string& words) {
  for (const auto& w : why)
    if (w.find(words) != std::string::npos) return true;
  return false;
}

TEST(Handling, ThePartsTheGripperAndTheArmCannotHoldAreRefusedWithTheReason) {
  CellConfig cell;
  const HandlingLimits limits = handling_limits(cell, 2.7);
  for (const auto& p : design_parts()) EXPECT_TRUE(handling_problems(p, limits).empty()) << p.name;
  // 1.2 kg of steel, 100 x 60 x 25 mm: within the payload and the grip
  EXPECT_TRUE(handling_problems(box_part(0.10, 0.06, 0.025, 7850), limits).empty());
  // 3.2 kg: over the 2.7 kg payload, and more than 60 N of friction grip holds
  const auto heavy = handling_problems(box_part(0.10, 0.10, 0.04, 7850), limits);
  EXPECT_TRUE(mentions(heavy, "payload of 2.700 kg")) << heavy.front();
  EXPECT_TRUE(mentions(heavy, "by friction"));
  // 200 mm in every direction: wider than the 155 mm opening
  const auto big = handling_problems(box_part(0.20, 0.20, 0.20, 200), limits);
  ASSERT_FALSE(big.empty());
  EXPECT_TRUE(mentions(big, "too large for the gripper: 200.0 mm")) << big.front();
  // a 12 mm cube: less than the 20 mm the fingers hold
  const auto small = handling_problems(box_part(0.012, 0.012, 0.012, 2700), limits);
  ASSERT_FALSE(small.empty());
  EXPECT_TRUE(mentions(small, "too small")) << small.front();
  // the grip force: the grasps' usual 40 N for the thesis parts and a 1.2 kg block; more for
  // 1.8 kg, so that friction holds the weight twice over; at most the gripper's 60 N
  for (const auto& p : design_parts()) EXPECT_EQ(grip_force_n(p, limits), 40.0) << p.name;
  EXPECT_EQ(grip_force_n(box_part(0.10, 0.06, 0.025, 7850), limits), 40.0);
  const PartType mid = box_part(0.10, 0.06, 0.038, 7850);
  ASSERT_GT(mid.mass_kg, 1.7);
  const double f = grip_force_n(mid, limits);
  EXPECT_GT(f, 40.0);
  EXPECT_LT(f, limits.max_force_n);
  EXPECT_NEAR(2.0 * limits.pad_friction * f, limits.hold_factor * mid.mass_kg * 9.81, 1e-9);
  EXPECT_TRUE(handling_problems(mid, limits).empty());
  EXPECT_EQ(grip_force_n(box_part(0.10, 0.10, 0.04, 7850), limits), limits.max_force_n);
  // a plate 170 x 120 x 8 mm: graspable across its width, lying flat
  const auto grips = pose_grips(box_part(0.17, 0.12, 0.008, 2700), limits);
  EXPECT_TRUE(grips[0].graspable);
  EXPECT_NEAR(grips[0].min_width_m, 0.12, 1e-6);
}

std::map<std::string, std::string> folder(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    out[e.path().filename().string()] =
        std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  return out;
}

PartType mesh_part(const TriMesh& mesh) {
  PartType p;
  p.name = "slab";
  p.mesh_file = "slab.stl";
  p.density_kg_m3 = 2700;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& v : mesh.vertices) pts.push_back(v.cast<double>());
  PartPiece piece;
  piece.kind = PartPiece::Kind::kMesh;
  piece.vertices = pts;
  p.pieces = {piece};
  const MeshMass mm = mesh_mass_properties(mesh);
  p.mass_kg = mm.volume_m3 * p.density_kg_m3;
  p.com = mm.com;
  p.inertia = p.density_kg_m3 * mm.inertia_per_density;
  p.extent = {0.08, 0.05, 0.02};
  p.stable_poses = compute_stable_poses(pts, p.com, "slab");
  return p;
}

TEST(AddPart, AFailureAtAnyStageLeavesTheFolderAsItWas) {
  const std::string dir = trackpick::test::scratch_path("add_part").string();
  fs::remove_all(dir);
  write_parts(design_parts(), dir);
  const auto before = folder(dir);
  const TriMesh mesh = box_mesh(0.08, 0.05, 0.02, {0, 0, 0.01});
  const PartType part = mesh_part(mesh);
  for (const std::string stage : {"mesh written", "mesh in place", "parts file in place"}) {
    SCOPED_TRACE(stage);
    EXPECT_THROW(add_part(dir, part, mesh,
                          [&](const std::string& at) {
                            if (at == stage) throw Error("injected failure at " + at);
                          }),
                 Error);
    EXPECT_EQ(folder(dir), before);
  }
  add_part(dir, part, mesh);
  const auto loaded = load_parts(dir);
  ASSERT_EQ(loaded.size(), 4u);
  EXPECT_EQ(loaded[3].name, "slab");
  EXPECT_TRUE(has_mesh_pieces(loaded[3]));
  EXPECT_NEAR(loaded[3].mass_kg, part.mass_kg, 1e-5);
  EXPECT_NEAR(loaded[3].inertia(0, 0), part.inertia(0, 0), 1e-6 * part.inertia(0, 0) + 1e-12);
  EXPECT_EQ(read_stl(dir + "/slab.stl").triangles.size(), mesh.triangles.size());
  // the comments and the other parts are kept; a second add of the name is refused
  EXPECT_EQ(folder(dir).at("parts.yaml").rfind(before.at("parts.yaml"), 0), 0u);
  EXPECT_THROW(add_part(dir, part, mesh), Error);
  // `sim parts` rewrites the built-in parts and keeps this one: the loader reads it back
  write_parts(load_parts(dir), dir);
  EXPECT_EQ(load_parts(dir).size(), 4u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace trackpick::model
