// Grasp generation for a user's part: the candidates of a box, a plate and a non-convex channel lie
// within the gripper's opening range and the open fingers clear the part (checked here against the
// mesh independently of the generator's sampling); the best ones hold the part in the simulator
// through the lift and shake while a grasp off the part does not; a part too large for the hand in
// every pose is reported by name, and a taught grasp is never replaced.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/parts/grasp_gen.hpp"
#include "trackpick/parts/import.hpp"
#include "trackpick/sim/grasp_trial.hpp"

namespace trackpick::parts {
namespace {

namespace fs = std::filesystem;

model::TriMesh box(const Eigen::Vector3d& size) {
  model::PartType p;
  model::PartPiece b;
  b.size = size / 2;
  b.position = Eigen::Vector3d(0, 0, size.z() / 2);
  p.pieces = {b};
  return model::part_mesh(p);
}

// a U-channel (m): 90 x 40 mm base 8 mm thick, two walls 30 mm high; outline in xz along y
model::TriMesh channel() {
  const std::vector<Eigen::Vector2f> o = {{0, 0},  {90, 0}, {90, 30}, {82, 30},
                                          {82, 8}, {8, 8},  {8, 30},  {0, 30}};
  const float w = 40;
  model::TriMesh m;
  const int n = static_cast<int>(o.size());
  for (const auto& p : o) m.vertices.emplace_back(p.x() * 1e-3f, 0.0f, p.y() * 1e-3f);
  for (const auto& p : o) m.vertices.emplace_back(p.x() * 1e-3f, w * 1e-3f, p.y() * 1e-3f);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.emplace_back(i, n + j, j);
    m.triangles.emplace_back(i, n + i, n + j);
  }
  const int quads[3][4] = {{0, 1, 4, 5}, {5, 6, 7, 0}, {1, 2, 3, 4}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
    m.triangles.emplace_back(n + q[0], n + q[2], n + q[1]);
    m.triangles.emplace_back(n + q[0], n + q[3], n + q[2]);
  }
  return m;
}

hal::GripperMode hal_mode(grasp::GraspMode m) {
  switch (m) {
    case grasp::GraspMode::pinch:
      return hal::GripperMode::kPinch;
    case grasp::GraspMode::wide:
      return hal::GripperMode::kWide;
    case grasp::GraspMode::scissor:
      return hal::GripperMode::kScissor;
    case grasp::GraspMode::basic:
      break;
  }
  return hal::GripperMode::kBasic;
}

// points of the mesh: its vertices and a grid over each triangle (5 mm), in the part frame
std::vector<Eigen::Vector3d> mesh_points(const model::TriMesh& m) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = m.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = m.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    const int n = 1 + static_cast<int>(std::max((b - a).norm(), (c - a).norm()) / 0.005);
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) out.push_back(a + (b - a) * i / n + (c - a) * j / n);
  }
  return out;
}

struct Case {
  const char* name;
  model::TriMesh mesh;
};

TEST(GraspGen, CandidatesOfABoxAPlateAndAChannelAreWithinTheOpeningAndClearOfThePart) {
  const model::CellConfig cell = model::load_cell_config(model::default_data_dir() + "/cell.yaml");
  GraspGenOptions o;
  o.gripper = cell.gripper;
  o.geometry.tcp = 0.20;
  const Case cases[] = {{"box", box({0.060, 0.045, 0.035})},
                        {"plate", box({0.110, 0.070, 0.012})},
                        {"channel", channel()}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const ImportedPart imp = import_mesh(c.mesh, c.name, c.name, ImportOptions{});
    const auto poses = generate_grasps(imp.part, imp.mesh, o);
    ASSERT_EQ(poses.size(), imp.part.stable_poses.size());
    const std::vector<Eigen::Vector3d> pts = mesh_points(imp.mesh);
    int with_grasp = 0;
    for (const PoseCandidates& pc : poses) {
      SCOPED_TRACE("stable pose " + std::to_string(pc.stable_pose));
      with_grasp += !pc.candidates.empty();
      const auto& sp = imp.part.stable_poses[static_cast<std::size_t>(pc.stable_pose)];
      Pose T_rest_part = Pose::Identity();
      T_rest_part.linear() = sp.R_rest_part.toRotationMatrix();
      T_rest_part.translation().z() = sp.origin_height_m;
      double prev = std::numeric_limits<double>::infinity();
      for (const GraspCandidate& k : pc.candidates) {
        const grasp::Grasp& g = k.grasp;
        EXPECT_LE(k.score, prev);  // best first
        prev = k.score;
        EXPECT_EQ(g.part, c.name);
        EXPECT_TRUE(g.generated);
        EXPECT_GE(k.width_m, hal::kGripperMinWidthM);
        EXPECT_LE(g.opening_m, hal::kGripperMaxWidthM + 1e-9);
        EXPECT_GE(g.opening_m - k.width_m, 2 * o.min_clearance_m - 1e-9);
        EXPECT_NO_THROW(grasp::OperationDb{}.set(g));  // the database's own range checks
        // from above: the tool's approach axis points down in the resting frame
        const Pose T_rest_tool = T_rest_part * g.T_part_tool;
        EXPECT_GT(T_rest_tool.rotation().col(2).dot(-Eigen::Vector3d::UnitZ()), 0.999);
        // the open fingers, swept down the approach, hold no point of the part; every box stays
        // above the belt at the grasp
        const model::FingerBoxes boxes = model::finger_boxes(
            o.gripper, o.geometry,
            model::finger_targets(o.gripper, o.geometry, hal_mode(g.mode), g.opening_m));
        for (int step = 0; step <= 12; ++step) {
          const Pose T = T_rest_tool * Eigen::Translation3d(0, 0, -g.approach_m * step / 12);
          const Pose T_inv = T.inverse();
          for (const auto& b : boxes) {
            if (step == 0) {
              for (const double sx : {-1.0, 1.0}) {
                for (const double sy : {-1.0, 1.0}) {
                  for (const double sz : {-1.0, 1.0}) {
                    const Eigen::Vector3d corner(sx * b.half.x(), sy * b.half.y(), sz * b.half.z());
                    EXPECT_GT((T * b.T * corner).z(), 0.0) << b.name;
                  }
                }
              }
            }
            for (const auto& p : pts)
              ASSERT_FALSE(model::point_in_box(b, T_inv * (T_rest_part * p), 0.0))
                  << b.name << " at step " << step;
          }
        }
      }
    }
    // every pose of these simple solids is graspable
    EXPECT_EQ(with_grasp, static_cast<int>(poses.size()));
  }
}

TEST(GraspGen, APartWithNoFeasibleGraspIsReportedByNameAndTaughtGraspsAreKept) {
  GraspGenOptions o;
  const ImportedPart crate = import_mesh(box({0.200, 0.180, 0.170}), "crate", "crate", {});
  const auto poses = generate_grasps(crate.part, crate.mesh, o);
  int trials = 0;
  const GraspTrial count = [&](const grasp::Grasp&) {
    ++trials;
    return TrialVerdict{true, "", ""};
  };
  const auto kept = check_grasps(poses, count, nullptr);
  EXPECT_EQ(trials, 0);
  for (const PoseGrasp& g : kept) {
    EXPECT_FALSE(g.found);
    // too wide across, or too tall under the palm, wherever the hand is put
    EXPECT_TRUE(g.why_none.find("width outside the gripper's 20-155 mm") != std::string::npos ||
                g.why_none.find("the palm would touch the part's top") != std::string::npos)
        << g.why_none;
  }
  const std::string report = missing_grasps_report("crate", kept);
  EXPECT_EQ(report.rfind("crate: no feasible grasp in stable pose 0", 0), 0u) << report;
  // a box: pose 0 taught, never tried; the others tried until one holds (the first here) or
  // given up after max_trials of failures
  const ImportedPart b = import_mesh(box({0.060, 0.045, 0.035}), "box", "box", {});
  const auto bp = generate_grasps(b.part, b.mesh, o);
  trials = 0;
  const auto with_taught = check_grasps(bp, count, [](int k) { return k == 0; });
  EXPECT_TRUE(with_taught[0].taught);
  EXPECT_FALSE(with_taught[0].found);
  EXPECT_EQ(
      trials, static_cast<int>(bp.size()) - 1 + [&] {  // the 180 deg equivalents are tried too
        int n = 0;
        for (std::size_t k = 1; k < bp.size(); ++k)
          n += bp[k].candidates[0].grasp.symmetry_order == 2;
        return n;
      }());
  EXPECT_EQ(missing_grasps_report("box", with_taught), "");
  trials = 0;
  const GraspTrial never = [&](const grasp::Grasp&) {
    ++trials;
    return TrialVerdict{false, "dropped", ""};
  };
  const auto none = check_grasps(bp, never, nullptr, 2);
  EXPECT_EQ(trials, 2 * static_cast<int>(bp.size()));
  EXPECT_NE(
      missing_grasps_report("box", none).find("none of 2 simulated grasps held (last: dropped)"),
      std::string::npos);
}

// a reach check (the cell's arm, supplied by the caller) reorders each pose's candidates: the
// ones the arm reaches everywhere first, the rest after them, each group by score; its reason is
// kept with the candidate
TEST(GraspGen, CandidatesTheArmReachesEverywhereComeBeforeBetterScoredOnesItMisses) {
  const ImportedPart plate = import_mesh(box({0.110, 0.045, 0.012}), "plate", "plate", {});
  GraspGenOptions o;
  const auto plain = generate_grasps(plate.part, plate.mesh, o);
  // the test's arm "misses" the grasps in the mode of pose 0's best plain candidate somewhere
  const grasp::GraspMode missed = plain.at(0).candidates.at(0).grasp.mode;
  int calls = 0;
  o.reach = [&](const grasp::Grasp& g, std::string* why) {
    ++calls;
    if (g.mode != missed) return 1.0;
    if (why) *why = "not in this mode, for the test's arm";
    return 0.5;
  };
  const auto reached = generate_grasps(plate.part, plate.mesh, o);
  ASSERT_EQ(reached.size(), plain.size());
  EXPECT_GT(calls, 0);
  bool reordered = false;
  for (std::size_t k = 0; k < reached.size(); ++k) {
    const auto& c = reached[k].candidates;
    ASSERT_FALSE(c.empty()) << "pose " << k;
    EXPECT_LE(static_cast<int>(c.size()), o.keep);
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_EQ(c[i].reach, c[i].grasp.mode != missed ? 1.0 : 0.5);
      EXPECT_EQ(c[i].reach_why.empty(), c[i].reach == 1.0) << c[i].reach_why;
      if (i == 0) continue;
      // reach first, then the score
      EXPECT_GE(c[i - 1].reach, c[i].reach) << "pose " << k << " #" << i;
      if (c[i - 1].reach == c[i].reach) {
        EXPECT_GE(c[i - 1].score, c[i].score);
      }
    }
    reordered |= c[0].grasp.mode != missed && plain[k].candidates[0].grasp.mode == missed;
  }
  // pose 0's best plain candidate is missed: one in another mode leads there now
  EXPECT_TRUE(reordered);
  EXPECT_NE(reached[0].candidates[0].grasp.mode, missed);
}

// a grasp the arm misses with the full approach is tried with shorter ones (a lower pre-pick),
// never so short that the open fingertips at the pre-pick come within the clearance of the top
TEST(GraspGen, AMissedGraspGetsAShorterApproachWhileTheFingertipsClearThePartsTop) {
  const ImportedPart block = import_mesh(box({0.060, 0.045, 0.070}), "block", "block", {});
  GraspGenOptions o;
  // the test's arm reaches a pre-pick at most 0.1025 m above the resting plane
  const auto top_of_pre_pick = [&](const grasp::Grasp& g) {
    const auto& sp = block.part.stable_poses.at(static_cast<std::size_t>(g.stable_pose));
    Pose T_rest_part = Pose::Identity();
    T_rest_part.linear() = sp.R_rest_part.toRotationMatrix();
    T_rest_part.translation().z() = sp.origin_height_m;
    const Pose T_pre = T_rest_part * g.T_part_tool * Eigen::Translation3d(0, 0, -g.approach_m);
    return T_pre.translation().z();
  };
  o.reach = [&](const grasp::Grasp& g, std::string* why) {
    if (top_of_pre_pick(g) <= 0.1025) return 1.0;
    if (why) *why = "the pre-pick too high for the test's arm";
    return 0.0;
  };
  const auto poses = generate_grasps(block.part, block.mesh, o);
  int shortened = 0;
  for (const PoseCandidates& pc : poses) {
    const double top = [&] {
      const auto& sp = block.part.stable_poses.at(static_cast<std::size_t>(pc.stable_pose));
      double t = 0.0;
      for (const auto& v : block.mesh.vertices)
        t = std::max(t, (sp.R_rest_part * v.cast<double>()).z() + sp.origin_height_m);
      return t;
    }();
    for (const GraspCandidate& c : pc.candidates) {
      EXPECT_GE(c.grasp.approach_m, o.min_approach_m - 1e-9);
      EXPECT_LE(c.grasp.approach_m, o.approach_m + 1e-9);
      if (c.grasp.approach_m < o.approach_m - 1e-9) {
        ++shortened;
        // shortened only to reach it, and the fingertips at the pre-pick clear the top
        EXPECT_EQ(c.reach, 1.0);
        EXPECT_GE(c.height_m - o.gripper.pad_length_m / 2 + c.grasp.approach_m,
                  top + o.pre_pick_clearance_m - 1e-6);
      }
      EXPECT_EQ(c.reach == 1.0, top_of_pre_pick(c.grasp) <= 0.1025);
    }
  }
  EXPECT_GT(shortened, 0);
}

TEST(GraspTrial, GeneratedGraspsHoldAPlateAndAChannelAndAGraspBesideThePartDoesNot) {
  const std::string dir = trackpick::test::scratch_dir("grasp_trial").string();
  fs::create_directories(dir + "/parts");
  model::CellConfig cell = model::load_cell_config(model::default_data_dir() + "/cell.yaml");
  const ImportedPart plate = import_mesh(box({0.110, 0.070, 0.012}), "plate", "plate", {});
  const ImportedPart chan = import_mesh(channel(), "u_channel", "channel", {});
  model::write_parts({plate.part, chan.part}, dir + "/parts");
  model::write_stl(plate.mesh, dir + "/parts/" + plate.part.mesh_file, "plate");
  model::write_stl(chan.mesh, dir + "/parts/" + chan.part.mesh_file, "channel");
  cell.robot_file.clear();  // the carrier, at the shipped arm's tool depth
  cell.carrier.tool_depth_m = 0.20;
  cell.data_dir = dir;
  cell.parts_dir = "parts";
  GraspGenOptions o;
  o.gripper = cell.gripper;
  o.geometry.tcp = 0.20;
  auto trial = [&](const grasp::Grasp& g) {
    sim::TrialGrasp t;
    t.part_type = g.part;
    t.stable_pose = g.stable_pose;
    t.T_part_tool = g.T_part_tool;
    t.mode = hal_mode(g.mode);
    t.opening_m = g.opening_m;
    t.force_n = g.force_n;
    t.approach_m = g.approach_m;
    return sim::run_grasp_trial(cell, t);
  };
  for (const ImportedPart* p : {&plate, &chan}) {
    SCOPED_TRACE(p->part.name);
    const auto poses = generate_grasps(p->part, p->mesh, o);
    ASSERT_FALSE(poses[0].candidates.empty());
    const grasp::Grasp& best = poses[0].candidates[0].grasp;  // resting on its largest face
    const sim::TrialResult r = trial(best);
    EXPECT_TRUE(r.held) << r.why;
    EXPECT_LT(r.slip_m, 0.002);
    EXPECT_GT(r.peak_accel, 5.0);
    EXPECT_EQ(r.approach_contacts, 0);
    EXPECT_EQ(r.collisions, 0);
    EXPECT_NEAR(r.closed_opening_m, poses[0].candidates[0].width_m, 0.004);
    // the same grasp 10 cm to the side of the part: the fingers close on nothing
    grasp::Grasp beside = best;
    beside.T_part_tool =
        Eigen::Translation3d(0.0, 0.10 + p->part.extent.y() / 2, 0.0) * beside.T_part_tool;
    const sim::TrialResult miss = trial(beside);
    EXPECT_FALSE(miss.held);
    EXPECT_FALSE(miss.why.empty());
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace trackpick::parts
