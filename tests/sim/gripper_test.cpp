#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "sim_test_util.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {
namespace {

// Drives the gantry carrier (x, y, z, yaw from home) with a PD along min-jerk segments.
struct Rig {
  World w;
  HoldController hold;
  Eigen::Vector3d home;
  double peak_accel = 0.0;
  int steps_without_detection = 0;  // steps in which the gripper did not report the object
  Eigen::Vector3d last_v = Eigen::Vector3d::Zero();
  explicit Rig(const model::CellConfig& c)
      : w(c, std::nullopt, false), hold(w), home(c.carrier.home) {}
  Eigen::Vector3d tool() const { return w.T_world_tool().translation(); }
  void step_once() {
    hold.apply();
    const Eigen::Vector3d p0 = tool();
    w.step();
    steps_without_detection += !w.gripper_status().object_detected;
    const Eigen::Vector3d v = (tool() - p0) / w.timestep_s();
    peak_accel = std::max(peak_accel, ((v - last_v) / w.timestep_s()).norm());
    last_v = v;
  }
  void wait(double s) {
    for (int i = 0; i < static_cast<int>(s / w.timestep_s()); ++i) step_once();
  }
  // move the tool centre to `target` (world) in `T` seconds
  void move_to(const Eigen::Vector3d& target, double T, double yaw = 0.0) {
    const Eigen::VectorXd q0 = hold.target();
    Eigen::VectorXd q1 = q0;
    q1.head<3>() = target - home;
    q1[3] = yaw;
    const int n = static_cast<int>(T / w.timestep_s());
    for (int i = 1; i <= n; ++i) {
      hold.set_target(q0 + (q1 - q0) * test::min_jerk(static_cast<double>(i) / n));
      step_once();
    }
  }
  void grip(std::uint8_t pos, hal::GripperMode mode = hal::GripperMode::kBasic,
            std::uint8_t force = 128) {
    hal::GripperCommand c;
    c.activate = true;
    c.mode = mode;
    c.position = pos;
    c.speed = 255;
    c.force = force;
    c.go = true;
    w.set_gripper_command(c);
  }
};

// Taught grasps, one per part and stable-pose class (the thesis teaches one grasp per group of
// stable poses, §7.1): grasp centre and closing axis in the part frame.
struct Taught {
  const char* part;
  int pose_class;
  Eigen::Vector3d point;
  Eigen::Vector3d axis;
  hal::GripperMode mode;  // basic/pinch close along the tool x axis, scissor along tool y
};
using M = hal::GripperMode;
const Taught kTaught[] = {
    {"bracket",
     0,
     {-0.039, 0.0, 0.041},
     Eigen::Vector3d::UnitY(),
     M::kScissor},  // flat: the upright's 60 mm sides
    {"bracket",
     1,
     {0.0, 0.0, 0.006},
     Eigen::Vector3d::UnitY(),
     M::kScissor},  // on the upright's back: the base plate's sides
    {"bracket",
     2,
     {-0.010, 0.0, 0.006},
     Eigen::Vector3d::UnitY(),
     M::kScissor},  // leaning on its hull face
    {"bracket",
     3,
     {-0.039, 0.0, 0.035},
     Eigen::Vector3d::UnitZ(),
     M::kScissor},  // on its side: the upright end to end (70 mm)
    {"hub",
     0,
     {0.0, 0.0, 0.033},
     Eigen::Vector3d::UnitX(),
     M::kPinch},  // upright: around the hub (44 mm)
    {"hub",
     1,
     {0.0, 0.0, 0.005},
     Eigen::Vector3d::UnitX(),
     M::kBasic},  // inverted: the flange rim (84 mm)
    {"hexbar",
     0,
     {0.0, 0.0, 0.018},
     Eigen::Vector3d::UnitX(),
     M::kPinch},  // lying: end faces (80 mm)
    {"hexbar",
     1,
     {0.0, 0.0, 0.018},
     Eigen::Vector3d::UnitZ(),
     M::kPinch},  // standing: across flats (36 mm)
};

TEST(Gripper, GraspsLiftsAndHoldsEveryPartInEveryStablePoseClassThroughAFastMove) {
  const model::CellConfig cfg = test::quiet_cell();
  const auto parts = model::load_parts(model::default_data_dir() + "/parts");
  int cases = 0;
  for (const Taught& g : kTaught) {
    SCOPED_TRACE(std::string(g.part) + " pose class " + std::to_string(g.pose_class));
    Rig rig(cfg);
    const int t = rig.w.part_type_index(g.part);
    ASSERT_GE(t, 0);
    int pose = -1;
    const auto& type = parts[static_cast<std::size_t>(t)];
    for (std::size_t k = 0; k < type.stable_poses.size() && pose < 0; ++k)
      if (type.stable_poses[k].pose_class == g.pose_class) pose = static_cast<int>(k);
    ASSERT_GE(pose, 0);
    const int s = rig.w.spawn_part(t, 0.0, 0.0, 0.3, pose);
    ASSERT_GE(s, 0);
    rig.grip(0, g.mode);
    rig.wait(0.9);  // activation, mode change; the part settles
    const auto& part = rig.w.parts()[static_cast<std::size_t>(s)];
    const Eigen::Vector3d p = part.T_world_part * g.point;
    const Eigen::Vector3d a = part.T_world_part.rotation() * g.axis;
    // the fingers close along the tool x axis = world x rotated by the carrier yaw
    double yaw = std::atan2(a.y(), a.x()) - (g.mode == M::kScissor ? M_PI / 2 : 0.0);
    if (yaw > M_PI / 2) yaw -= M_PI;
    if (yaw < -M_PI / 2) yaw += M_PI;
    const double belt = cfg.conveyor.top_height_m;
    const double grasp_z = std::max(p.z(), belt + 0.023);  // pads (40 mm) stay off the belt
    rig.move_to({p.x(), p.y(), belt + 0.17}, 0.8, yaw);
    rig.move_to({p.x(), p.y(), grasp_z}, 0.8, yaw);
    rig.grip(255, g.mode);
    rig.wait(1.2);
    EXPECT_TRUE(rig.w.gripper_status().object_detected)
        << "opening " << rig.w.gripper_status().opening_m;
    const double z0 = part.T_world_part.translation().z();
    rig.move_to({p.x(), p.y(), grasp_z + 0.15}, 0.8, yaw);
    rig.wait(0.2);
    EXPECT_GT(part.T_world_part.translation().z() - z0, 0.13);
    EXPECT_EQ(part.phase, PartPhase::kHeld);
    const Pose before = rig.w.T_world_tool().inverse() * part.T_world_part;
    rig.peak_accel = 0.0;
    rig.steps_without_detection = 0;
    const Eigen::Vector3d up = rig.tool();
    rig.move_to(up + Eigen::Vector3d(0.30, -0.15, 0.0), 0.5, yaw);  // peak ~1.2 m/s, ~7 m/s^2
    rig.move_to(up, 0.5, yaw);
    rig.wait(0.2);
    EXPECT_GT(rig.peak_accel, 5.0);
    const Pose after = rig.w.T_world_tool().inverse() * part.T_world_part;
    const double slip = (after.translation() - before.translation()).norm();
    EXPECT_LT(slip, 0.002);
    EXPECT_LT(Eigen::AngleAxisd(after.rotation() * before.rotation().transpose()).angle(), 0.035);
    EXPECT_TRUE(rig.w.gripper_status().object_detected);
    // the status is latched: the part working in the grasp during the move never clears it
    EXPECT_EQ(rig.steps_without_detection, 0);
    EXPECT_EQ(rig.w.counters().warnings, 0);
    std::printf("%-8s class %d: slip %.3f mm through a %.1f m/s^2 move, opening %.1f mm\n", g.part,
                g.pose_class, slip * 1e3, rig.peak_accel, rig.w.gripper_status().opening_m * 1e3);
    ++cases;
  }
  EXPECT_EQ(cases, 8);              // bracket 4 classes, hub 2, hexbar 2
  for (const auto& type : parts) {  // every class of every part has a taught grasp
    for (const auto& sp : type.stable_poses) {
      bool taught = false;
      for (const Taught& g : kTaught)
        taught |= type.name == g.part && sp.pose_class == g.pose_class;
      EXPECT_TRUE(taught) << type.name << " class " << sp.pose_class;
    }
  }
}

TEST(Gripper, AnObjectTakenOutOfTheClosedHandIsReportedLost) {
  const model::CellConfig cfg = test::quiet_cell();
  Rig rig(cfg);
  const int t = rig.w.part_type_index("hexbar");
  ASSERT_GE(t, 0);
  const int s = rig.w.spawn_part(t, 0.0, 0.0, 0.0, 0);  // lying along the belt: pinch its end faces
  ASSERT_GE(s, 0);
  rig.grip(0, M::kPinch);
  rig.wait(0.9);
  const auto& part = rig.w.parts()[static_cast<std::size_t>(s)];
  const Eigen::Vector3d p = part.T_world_part * Eigen::Vector3d(0.0, 0.0, 0.018);
  const Eigen::Vector3d a = part.T_world_part.rotation() * Eigen::Vector3d::UnitX();
  double yaw = std::atan2(a.y(), a.x());
  if (yaw > M_PI / 2) yaw -= M_PI;
  if (yaw < -M_PI / 2) yaw += M_PI;
  const double grasp_z = std::max(p.z(), cfg.conveyor.top_height_m + 0.023);
  rig.move_to({p.x(), p.y(), grasp_z + 0.15}, 0.8, yaw);
  rig.move_to({p.x(), p.y(), grasp_z}, 0.8, yaw);
  rig.grip(255, M::kPinch);
  rig.wait(1.2);
  ASSERT_TRUE(rig.w.gripper_status().object_detected);
  rig.move_to({p.x(), p.y(), grasp_z + 0.10}, 0.6, yaw);
  ASSERT_TRUE(rig.w.gripper_status().object_detected);
  // the part leaves the hand (taken out sideways): the fingers run on, and the status drops
  Pose away = part.T_world_part;
  away.translation() += Eigen::Vector3d(0.0, 0.25, 0.0);
  rig.w.place_part(s, away);
  rig.wait(0.3);
  EXPECT_FALSE(rig.w.gripper_status().object_detected);
  EXPECT_NE(part.phase, PartPhase::kHeld);
}

TEST(Gripper, ModesSetTheFingerSpreadAndClosingWithoutObjectIsNotADetection) {
  const model::CellConfig cfg = test::quiet_cell();
  Rig rig(cfg);
  struct Case {
    hal::GripperMode mode;
    double spread;
  };
  for (const Case c : {Case{hal::GripperMode::kBasic, cfg.gripper.basic_spread_m},
                       Case{hal::GripperMode::kWide, cfg.gripper.wide_spread_m},
                       Case{hal::GripperMode::kPinch, cfg.gripper.pinch_spread_m}}) {
    rig.grip(0, c.mode);
    rig.wait(1.2);
    EXPECT_TRUE(rig.w.gripper_status().activated);
    EXPECT_FALSE(rig.w.gripper_status().mode_changing);
    EXPECT_NEAR(rig.w.gripper_joints()[1], c.spread, 1e-3);
    EXPECT_NEAR(rig.w.gripper_joints()[3], c.spread, 1e-3);
    EXPECT_NEAR(rig.w.gripper_status().opening_m, 0.155, 2e-3);
    rig.grip(128, c.mode);
    rig.wait(0.2);
    EXPECT_TRUE(rig.w.gripper_status().moving);
    rig.wait(1.0);
    EXPECT_FALSE(rig.w.gripper_status().moving);
    EXPECT_FALSE(rig.w.gripper_status().object_detected);
    EXPECT_NEAR(rig.w.gripper_status().opening_m, hal::gripper_opening_m(128), 2e-3);
    EXPECT_NEAR(rig.w.gripper_status().position, 128, 2);
  }
  // scissor: the single finger retracts and the pair closes sideways
  rig.grip(0, hal::GripperMode::kScissor);
  rig.wait(1.5);
  EXPECT_LT(rig.w.gripper_joints()[0], 1e-3);
  EXPECT_GT(rig.w.gripper_joints()[2], 0.075);
  EXPECT_NEAR(rig.w.gripper_status().opening_m, 2 * (0.07 - cfg.gripper.pad_width_m / 2), 3e-3);
}

// The shared geometry (what planners check the open fingers against) is the simulated one: the
// pads MuJoCo collides sit where model::finger_boxes() puts them for every mode and opening, and
// the rails are model::rail_boxes().
TEST(Gripper, SharedFingerAndRailGeometryMatchesTheSimulatedBodies) {
  const model::CellConfig cfg = test::quiet_cell();
  Rig rig(cfg);
  model::GripperGeometry g;
  if (cfg.carrier.tool_depth_m > 0) g.tcp = cfg.carrier.tool_depth_m;
  for (const hal::GripperMode mode : {hal::GripperMode::kBasic, hal::GripperMode::kWide,
                                      hal::GripperMode::kPinch, hal::GripperMode::kScissor}) {
    for (const std::uint8_t pos : {std::uint8_t{0}, std::uint8_t{90}, std::uint8_t{170}}) {
      SCOPED_TRACE("mode " + std::to_string(static_cast<int>(mode)) + " position " +
                   std::to_string(pos));
      rig.grip(pos, mode);
      rig.wait(1.5);
      const model::FingerJoints q =
          model::finger_targets(cfg.gripper, g, mode, hal::gripper_opening_m(pos));
      const Pose T_tool = rig.w.T_world_tool();
      int pads = 0;
      for (const model::OrientedBox& b : model::finger_boxes(cfg.gripper, g, q)) {
        if (b.name.rfind("pad_", 0) != 0) continue;
        Pose T_sim;
        ASSERT_TRUE(rig.w.geom_pose(b.name, T_sim)) << b.name;
        EXPECT_LT(((T_tool * b.T).translation() - T_sim.translation()).norm(), 1.5e-3) << b.name;
        ++pads;
      }
      EXPECT_EQ(pads, 3);
    }
  }
  for (const model::OrientedBox& r : model::rail_boxes(cfg.conveyor)) {
    Pose T_sim;
    ASSERT_TRUE(rig.w.geom_pose(r.name, T_sim)) << r.name;
    EXPECT_LT((r.T.translation() - T_sim.translation()).norm(), 1e-9) << r.name;
  }
  // the overlap test itself: a pad against a rail, touching, apart, and apart by less than a margin
  model::OrientedBox a, b;
  a.half = b.half = Eigen::Vector3d(0.01, 0.01, 0.01);
  b.T = Eigen::Translation3d(0.019, 0, 0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(model::boxes_overlap(a, b, 0.0));
  b.T = Eigen::Translation3d(0.025, 0.0, 0.0);
  EXPECT_FALSE(model::boxes_overlap(a, b, 0.0));
  EXPECT_TRUE(model::boxes_overlap(a, b, 0.006));
  b.T =
      Eigen::Translation3d(0.03, 0.03, 0.0) * Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ());
  EXPECT_FALSE(model::boxes_overlap(a, b, 0.0));  // turned, apart along the diagonal
  // a point against a turned box: inside, outside along the box's own axis, inside by the margin
  EXPECT_TRUE(model::point_in_box(b, Eigen::Vector3d(0.03, 0.03, 0.0), 0.0));
  EXPECT_TRUE(model::point_in_box(b, b.T * Eigen::Vector3d(0.0099, -0.0099, 0.0099), 0.0));
  EXPECT_FALSE(model::point_in_box(b, b.T * Eigen::Vector3d(0.0101, 0.0, 0.0), 0.0));
  EXPECT_TRUE(model::point_in_box(b, b.T * Eigen::Vector3d(0.0101, 0.0, 0.0), 0.0005));
  EXPECT_TRUE(model::point_in_box(b, Eigen::Vector3d(0.03 + 0.013, 0.03, 0.0),
                                  0.0));  // toward a corner of the turned box
}

TEST(Gripper, UnactivatedGripperDoesNotMove) {
  const model::CellConfig cfg = test::quiet_cell();
  Rig rig(cfg);
  hal::GripperCommand c;
  c.activate = false;
  c.position = 255;
  c.go = true;
  rig.w.set_gripper_command(c);
  rig.wait(1.0);
  EXPECT_FALSE(rig.w.gripper_status().activated);
  EXPECT_LT(rig.w.gripper_joints()[0], 0.005);
}

}  // namespace
}  // namespace trackpick::sim
