#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/mesh.hpp"

using namespace trackpick;
using namespace trackpick::perception;

namespace {
std::string temp_dir(const std::string& name) {
  const auto p = trackpick::test::scratch_path("perception_" + name);
  std::filesystem::create_directories(p);
  return p.string();
}

// load_mesh's error text, "(accepted)" when it returns; a load that does not return within 20 s
// fails the test and ends the process (the hung thread cannot be stopped)
std::string mesh_error_within_deadline(const std::string& path) {
  auto result = std::async(std::launch::async, [path] {
    try {
      (void)load_mesh(path, MeshUnits::millimetres);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  });
  if (result.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
    ADD_FAILURE() << "load_mesh(" << path << ") did not return within 20 s";
    std::fflush(nullptr);
    std::_Exit(1);
  }
  return result.get();
}
}  // namespace

TEST(Mesh, BoxMassProperties) {
  const MassProperties mp = mass_properties(make_box(0.08, 0.05, 0.03));
  EXPECT_NEAR(mp.volume_m3, 0.08 * 0.05 * 0.03, 1e-6 * 0.08 * 0.05 * 0.03);  // float vertices
  EXPECT_LT(mp.com.norm(), 1e-9);
  const double m = mp.volume_m3;
  EXPECT_NEAR(mp.inertia(0, 0), m * (0.05 * 0.05 + 0.03 * 0.03) / 12, 1e-5 * mp.inertia(0, 0));
  EXPECT_NEAR(mp.inertia(2, 2), m * (0.08 * 0.08 + 0.05 * 0.05) / 12, 1e-5 * mp.inertia(2, 2));
}

TEST(Mesh, LBracketComInsideTheCorner) {
  const MassProperties mp = mass_properties(make_l_bracket(0.09, 0.04, 0.06, 0.008));
  const double v_base = 0.09 * 0.04 * 0.008, v_up = 0.008 * 0.04 * 0.052;
  EXPECT_NEAR(mp.volume_m3, v_base + v_up, 1e-6 * (v_base + v_up));
  EXPECT_NEAR(mp.com.x(), (v_base * 0.045 + v_up * 0.004) / (v_base + v_up), 1e-7);
}

TEST(Mesh, StlRoundTripInMillimetres) {
  const std::string dir = temp_dir("stl");
  const TriangleMesh box = make_box(0.08, 0.05, 0.03);
  write_stl(dir + "/box.stl", box, MeshUnits::millimetres);
  const TriangleMesh back = load_mesh(dir + "/box.stl", MeshUnits::millimetres);
  EXPECT_EQ(back.triangles.size(), box.triangles.size());
  EXPECT_NEAR(mass_properties(back).volume_m3, mass_properties(box).volume_m3, 1e-10);
}

TEST(Mesh, WrongUnitsAndBadFilesAreRefused) {
  const std::string dir = temp_dir("units");
  write_stl(dir + "/box.stl", make_box(0.08, 0.05, 0.03), MeshUnits::millimetres);
  try {
    (void)load_mesh(dir + "/box.stl", MeshUnits::metres);  // 80 "m" across
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wrong units"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)load_mesh(dir + "/missing.stl", MeshUnits::millimetres), Error);
  EXPECT_THROW((void)parse_units("inch"), Error);
}

TEST(Mesh, SurfaceSamplesLieOnTheSurface) {
  std::vector<Eigen::Vector3f> p, n;
  sample_surface(make_box(0.08, 0.05, 0.03), 0.002, 1u, p, n);
  ASSERT_GT(p.size(), 1000u);
  for (const auto& q : p) {
    const Eigen::Vector3f d = q.cwiseAbs() - Eigen::Vector3f(0.04f, 0.025f, 0.015f);
    EXPECT_NEAR(d.maxCoeff(), 0.0f, 1e-6f);
  }
}

// tests/fuzz/regression/mesh/assimp_hang.bin: assimp 5.2's PLY reader reads a file whose header
// has no end_header again and again and never returns (also without a sanitizer); the header is
// now checked before assimp sees the file
TEST(Mesh, APlyHeaderWithoutEndHeaderIsRefusedInsteadOfHanging) {
  const std::string path = temp_dir("ply") + "/no_end_header.ply";
  std::ofstream(path) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                         "property float y\nproperty float z\n0 0 0\n1 0 0\n0 1 0\n";
  const std::string what = mesh_error_within_deadline(path);
  EXPECT_NE(what.find("end_header"), std::string::npos) << what;
  EXPECT_NE(what.find(path), std::string::npos) << what;
}

TEST(Mesh, APlyHeaderIsCheckedBeforeAssimpReadsIt) {
  const std::string dir = temp_dir("ply_header");
  const std::string props = "property float x\nproperty float y\nproperty float z\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string body = "0 0 0\n10 0 0\n0 10 0\n3 0 1 2\n";
  auto error_of = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name, std::ios::binary) << text;
    return mesh_error_within_deadline(dir + "/" + name);
  };
  // the valid one loads
  EXPECT_EQ(error_of("ok.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + props + face + body),
            "(accepted)");
  // a count the rest of the file cannot hold: refused before assimp allocates for it
  EXPECT_NE(error_of("huge.ply",
                     "ply\nformat ascii 1.0\nelement vertex 4000000000\n" + props + face + body)
                .find("more than the"),
            std::string::npos);
  EXPECT_NE(error_of("kw.ply",
                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x y\n" + face + body)
                .find("expected 'property"),
            std::string::npos);
  EXPECT_NE(error_of("fmt.ply", "ply\nformat text 1.0\n" + face + body).find("format"),
            std::string::npos);
  // a type assimp would find by content alone is refused by its name
  EXPECT_NE(error_of("mesh.xyzq", "ply\nformat ascii 1.0\n").find("unknown mesh file type"),
            std::string::npos);
}
