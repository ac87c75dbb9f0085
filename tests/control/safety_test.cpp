#include "trackpick/control/safety.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "support/alloc_guard.hpp"
#include "support/scratch.hpp"
#include "trackpick/common/error.hpp"

namespace tc = trackpick::control;
using Eigen::Vector3d;
using tc::JointVector;

namespace {

tc::SafetyConfig config() {
  tc::SafetyConfig c;
  c.q_lower.setConstant(-2);
  c.q_upper.setConstant(2);
  c.v_max.setConstant(1);
  c.tau_max.setConstant(50);
  c.position_margin = 0.01;
  c.velocity_tolerance = 0.05;
  c.torque_tolerance = 0.1;
  c.saturation_max_cycles = 10;
  c.workspace_min = Vector3d(-1, -1, 0);
  c.workspace_max = Vector3d(1, 1, 1.5);
  c.collision_margin = 0.02;
  // a straight chain of capsules along the points
  for (int i = 0; i + 1 < tc::kArmPoints; ++i) c.capsules.push_back({i, i + 1, 0.05, 1.0});
  tc::Obstacle table;
  table.name = "table";
  table.box.T_base_box.translation() = Vector3d(0, 0, -0.05);
  table.box.half = Vector3d(1, 1, 0.05);
  c.obstacles.push_back(table);
  tc::Obstacle post;
  post.name = "post";
  post.box.T_base_box.translation() = Vector3d(0.6, 0, 0.5);
  post.box.half = Vector3d(0.05, 0.05, 0.5);
  c.obstacles.push_back(post);
  c.ignore_obstacle.push_back({0, 0});  // the base capsule stands on the table
  c.self_pairs = {{0, 7}, {1, 7}, {0, 5}};
  return c;
}

// arm standing straight up from the base, 0.15 m between points
tc::SafetyInput upright() {
  tc::SafetyInput in;
  for (int i = 0; i < tc::kArmPoints; ++i)
    in.points[static_cast<std::size_t>(i)] = Vector3d(0, 0, 0.15 * i);
  return in;
}

}  // namespace

// After a stop that left a joint past its soft limit (margin 0.01 before the limit 2), a reset
// lets it stay and move back in, never further out; once back in range the limit is whole again.
TEST(Safety, AResetAllowsAnOverrunJointOnlyBackIntoRange) {
  tc::SafetyMonitor mon(config());
  auto in = upright();
  in.meas.q[2] = 1.996;
  in.meas.q[4] = -1.997;
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  mon.allow_overrun(in.meas.q);
  EXPECT_EQ(mon.check(in).flags, 0u);
  in.meas.q[2] = 2.006;  // further out than the 0.5 deg slack (past the hard limit too)
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  in.meas.q[2] = 2.003;  // within the slack: past the hard limit, but no further than allowed
  EXPECT_EQ(mon.check(in).flags, 0u);
  in.meas.q[2] = 1.993;  // back in, still past the soft limit
  EXPECT_EQ(mon.check(in).flags, 0u);
  in.meas.q[4] = -2.0065;  // further out than the slack
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  in.meas.q[4] = -1.9;  // back in range: the allowance ends
  in.meas.q[2] = 1.9;
  EXPECT_EQ(mon.check(in).flags, 0u);
  in.meas.q[2] = 1.993;
  const auto r = mon.check(in);
  EXPECT_EQ(r.flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  EXPECT_EQ(r.joint, 2);
  // a reset with every joint in range grants nothing
  in = upright();
  mon.allow_overrun(in.meas.q);
  in.meas.q[1] = 1.995;
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
}

// A joint past its hard limit at the reset (a stop that braked past it, a start there) gets the
// allowance too: the fault clears and the joint may only come back in.
TEST(Safety, AResetAllowsAJointPastItsHardLimitBackIntoRange) {
  tc::SafetyMonitor mon(config());
  auto in = upright();
  in.meas.q[1] = 2.05;  // 0.05 rad past the hard limit 2
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  mon.allow_overrun(in.meas.q);
  auto r = mon.check(in);
  EXPECT_EQ(r.flags, 0u);
  EXPECT_EQ(r.recovery_mask, 1u << 1);
  in.meas.q[1] = 2.06;  // further out
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  in.meas.q[1] = 2.0;  // on the way in
  EXPECT_EQ(mon.check(in).flags, 0u);
  in.meas.q[1] = 1.98;  // in range: the allowance ends
  r = mon.check(in);
  EXPECT_EQ(r.flags, 0u);
  EXPECT_EQ(r.recovery_mask, 0u);
  in.meas.q[1] = 1.995;
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
}

TEST(Safety, RecoveryTargetMovesOnlyTheJointsOutOfRange) {
  const auto c = config();  // limits +-2, margin 0.01
  JointVector q = JointVector::Constant(0.5), target;
  EXPECT_FALSE(tc::recovery_target(c, q, 0.02, target));
  EXPECT_EQ(target, q);
  q[2] = 2.05;
  q[5] = -1.995;
  ASSERT_TRUE(tc::recovery_target(c, q, 0.02, target));
  EXPECT_NEAR(target[2], 2 - 0.01 - 0.02, 1e-12);
  EXPECT_NEAR(target[5], -2 + 0.01 + 0.02, 1e-12);
  for (int i : {0, 1, 3, 4, 6}) EXPECT_EQ(target[i], q[i]);
}

// The stopping distance of the braking check, against closed forms: from rest nothing; at
// constant velocity with the acceleration limit reached v^2/(2a) + v a/(2j); a joint already
// braking at the limit goes less far, one accelerating farther; mirror symmetric.
TEST(Safety, StoppingExtentMatchesTheJerkLimitedBrake) {
  const double A = 2.5, J = 25;
  auto e = tc::stopping_extent(0, 0, A, J);
  EXPECT_EQ(e.max, 0);
  EXPECT_EQ(e.min, 0);
  e = tc::stopping_extent(1.0, 0, A, J);  // 1.0 > A^2/J = 0.25: the deceleration saturates
  EXPECT_NEAR(e.end, 1.0 / (2 * A) + 1.0 * A / (2 * J), 1e-12);
  EXPECT_NEAR(e.max, e.end, 1e-12);
  EXPECT_EQ(e.min, 0);
  // small speed: triangular deceleration, peak sqrt(v J), distance v sqrt(v / J)
  e = tc::stopping_extent(0.1, 0, A, J);
  EXPECT_NEAR(e.end, 0.1 * std::sqrt(0.1 / J), 1e-12);
  const double braking = tc::stopping_extent(1.0, -A, A, J).end;
  const double accelerating = tc::stopping_extent(1.0, A, A, J).end;
  EXPECT_NEAR(braking, 1.0 / (2 * A) + A * A * A / (24 * J * J),
              1e-12);  // no jerk phase into the brake
  EXPECT_GT(accelerating, 1.0 / (2 * A) + A / J);
  const auto m = tc::stopping_extent(-1.0, -A, A, J);
  EXPECT_NEAR(m.min, -accelerating, 1e-12);
  EXPECT_EQ(m.max, 0);
  // an acceleration beyond the limit is taken at the limit (as the stop starts)
  EXPECT_NEAR(tc::stopping_extent(1.0, 5 * A, A, J).end, accelerating, 1e-12);
  EXPECT_NEAR(tc::stopping_extent(1.0, -5 * A, A, J).end, braking, 1e-12);
  // moving away from + while accelerating toward it: the stop turns it, the turn goes past the
  // start
  e = tc::stopping_extent(-0.05, A, A, J);
  EXPECT_GT(e.end, 0);
  EXPECT_LT(e.min, 0);
  EXPECT_NEAR(e.max, e.end, 1e-12);
}

// A joint toward its limit faults once the controlled stop from its reference would end within
// the margin, long before it reaches the margin; moving away or slow enough it does not.
TEST(Safety, BrakingDistanceToTheLimitFaultsInTime) {
  auto c = config();  // limits +-2, margin 0.01
  c.stop_acceleration.setConstant(2.5);
  c.stop_jerk.setConstant(25);
  tc::SafetyMonitor mon(c);
  auto in = upright();
  in.have_ref = true;
  const double d = tc::stopping_extent(1.0, 0, 2.5, 25).end;  // 0.25 rad
  in.ref.q[3] = in.meas.q[3] = 2 - 0.01 - d + 1e-3;           // the stop would end 1 mrad past
  in.ref.qd[3] = in.meas.qd[3] = 1.0;
  auto r = mon.check(in);
  EXPECT_EQ(r.flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  EXPECT_EQ(r.joint, 3);
  EXPECT_TRUE(r.predicted);
  EXPECT_NEAR(r.value, 2 - 0.01 + 1e-3, 1e-9);
  EXPECT_NEAR(r.limit, 2 - 0.01, 1e-12);
  in.ref.q[3] = in.meas.q[3] = 2 - 0.01 - d - 1e-3;  // 1 mrad short
  EXPECT_EQ(mon.check(in).flags, 0u);
  in.ref.q[3] = in.meas.q[3] = 2 - 0.01 - d + 1e-3;
  in.ref.qd[3] = in.meas.qd[3] = -1.0;  // away from it
  EXPECT_EQ(mon.check(in).flags, 0u);
  // the lower limit likewise
  in = upright();
  in.have_ref = true;
  in.ref.q[0] = -2 + 0.01 + d - 1e-3;
  in.ref.qd[0] = -1.0;
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  // the stop may start late: the reaction time adds its travel
  c.stop_reaction_time = 0.002;
  tc::SafetyMonitor late(c);
  in = upright();
  in.have_ref = true;
  in.ref.q[3] = 2 - 0.01 - d - 1e-3;
  in.ref.qd[3] = 1.0;
  EXPECT_EQ(late.check(in).flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  // without stop limits only the position is checked
  tc::SafetyMonitor plain(config());
  EXPECT_EQ(plain.check(in).flags, 0u);
}

TEST(Safety, HealthyStateRaisesNothing) {
  tc::SafetyMonitor mon(config());
  const auto r = mon.check(upright());
  EXPECT_EQ(r.flags, 0u) << tc::describe_safety_flags(r.flags);
  EXPECT_GT(r.min_clearance, 0.02);
}

TEST(Safety, JointLimitsAreFlaggedWithTheJoint) {
  tc::SafetyMonitor mon(config());
  auto in = upright();
  in.meas.q[3] = 1.995;  // within the 0.01 margin of the limit 2
  auto r = mon.check(in);
  EXPECT_EQ(r.flags, static_cast<std::uint32_t>(tc::kPositionLimit));
  EXPECT_EQ(r.joint, 3);
  in = upright();
  in.meas.qd[5] = -1.06;  // 6% over 1 rad/s
  r = mon.check(in);
  EXPECT_EQ(r.flags, static_cast<std::uint32_t>(tc::kVelocityLimit));
  EXPECT_EQ(r.joint, 5);
  in.meas.qd[5] = -1.04;  // within the 5% tolerance
  EXPECT_EQ(mon.check(in).flags, 0u);
  in = upright();
  in.meas.tau[0] = 56;
  r = mon.check(in);
  EXPECT_EQ(r.flags, static_cast<std::uint32_t>(tc::kTorqueLimit));
  in.meas.tau[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(mon.check(in).flags, static_cast<std::uint32_t>(tc::kInvalidState));
}

TEST(Safety, SustainedSaturationIsATorqueFault) {
  tc::SafetyMonitor mon(config());
  auto in = upright();
  in.saturated_mask = 1u << 2;
  for (int k = 0; k < 10; ++k) ASSERT_EQ(mon.check(in).flags, 0u) << k;
  const auto r = mon.check(in);
  EXPECT_EQ(r.flags, static_cast<std::uint32_t>(tc::kTorqueLimit));
  EXPECT_EQ(r.joint, 2);
  in.saturated_mask = 0;
  EXPECT_EQ(mon.check(in).flags, 0u);
}

TEST(Safety, WorkspaceBoxOnTheTool) {
  tc::SafetyMonitor mon(config());
  auto in = upright();
  in.points[tc::kArmPoints - 1] = Vector3d(0, 0, 1.6);
  EXPECT_NE(mon.check(in).flags & tc::kWorkspace, 0u);
}

TEST(Safety, CollisionWithTheCellNowAndOnTheStoppingCourse) {
  tc::SafetyMonitor mon(config());
  // arm bent towards the post: last capsule ends 1 cm from its face (radius 5 cm -> overlap)
  auto in = upright();
  in.points[tc::kArmPoints - 1] = Vector3d(0.54, 0, 0.9);
  auto r = mon.check(in);
  EXPECT_NE(r.flags & tc::kCollision, 0u);
  EXPECT_EQ(r.capsule, tc::kArmPoints - 2);
  EXPECT_EQ(r.other, 1);
  EXPECT_FALSE(r.predicted);
  // clear now, but the stopping configuration reaches the post: collision course
  in = upright();
  in.stop_points = in.points;
  in.stop_points[tc::kArmPoints - 1] = Vector3d(0.56, 0, 0.9);
  in.have_stop_points = true;
  r = mon.check(in);
  EXPECT_NE(r.flags & tc::kCollision, 0u);
  EXPECT_TRUE(r.predicted);
  // the base capsule on the table is ignored; a lower capsule dipping into it is not
  in = upright();
  in.points[3] = Vector3d(0.3, 0, 0.03);
  EXPECT_NE(mon.check(in).flags & tc::kCollision, 0u);
}

TEST(Safety, ShortenedCapsuleLetsTheFingertipsTouch) {
  auto cfg = config();
  cfg.capsules.back().end_fraction = 0.5;  // palm ends half way to the tool point
  tc::SafetyMonitor mon(cfg);
  auto in = upright();
  // tool point 1 cm above the post top face, the palm capsule ends 8.5 cm above it
  in.points[tc::kArmPoints - 2] = Vector3d(0.6, 0, 1.16);
  in.points[tc::kArmPoints - 1] = Vector3d(0.6, 0, 1.01);
  EXPECT_EQ(mon.check(in).flags & tc::kCollision, 0u);
  tc::SafetyMonitor full(config());
  EXPECT_NE(full.check(in).flags & tc::kCollision, 0u);
}

TEST(Safety, SelfCollisionBetweenNonAdjacentLinks) {
  tc::SafetyMonitor mon(config());
  auto in = upright();
  // fold the tool back down next to the second capsule
  in.points[tc::kArmPoints - 1] = Vector3d(0.05, 0, 0.2);
  in.points[tc::kArmPoints - 2] = Vector3d(0.3, 0, 1.0);
  const auto r = mon.check(in);
  EXPECT_NE(r.flags & tc::kSelfCollision, 0u) << tc::describe_safety_flags(r.flags);
}

TEST(Safety, CheckAllocatesNothing) {
  auto c = config();
  c.stop_acceleration.setConstant(2.5);
  c.stop_jerk.setConstant(25);
  tc::SafetyMonitor mon(c);
  auto in = upright();
  in.stop_points = in.points;
  in.have_stop_points = true;
  in.have_ref = true;
  std::uint32_t any = 0;
  trackpick::test::AllocGuard guard;
  for (int k = 0; k < 5000; ++k) {
    in.meas.q[0] = in.ref.q[0] = 0.0004 * k;
    in.ref.qd[0] = 0.5;
    any |= mon.check(in).flags;
  }
  if (trackpick::test::alloc_guard_available()) {
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_NE(any, 0u);  // q0 crosses the 2 - 0.01 limit at k = 4975
}

TEST(Safety, YamlLoadsAndNamesBadFields) {
  namespace fs = std::filesystem;
  const std::string path = trackpick::test::scratch_path("safety_test.yaml").string();
  {
    std::ofstream out(path);
    out << "position_margin_deg: 1\nvelocity_tolerance: 0.05\ntorque_tolerance: 0.1\n"
           "saturation_max_ms: 50\nworkspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
           "collision_margin: 0.02\ncapsules:\n  - {from: 0, to: 1, radius: 0.08}\n"
           "obstacles:\n  - {name: table, center: [0, 0, -0.05], half_extents: [1, 1, 0.05]}\n"
           "ignore:\n  - {capsule: 0, obstacle: table}\nself_pairs: [[0, 0]]\n";
  }
  EXPECT_THROW((void)tc::SafetyConfig::load_file(path), trackpick::ConfigError);  // pair (0, 0)
  {
    std::ofstream out(path);
    out << "position_margin_deg: 1\nvelocity_tolerance: 0.05\ntorque_tolerance: 0.1\n"
           "saturation_max_ms: 50\nworkspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
           "collision_margin: 0.02\ncapsules:\n  - {from: 0, to: 1, radius: 0.08}\n"
           "obstacles:\n  - {name: table, center: [0, 0, -0.05], half_extents: [1, 1, 0.05]}\n"
           "ignore:\n  - {capsule: 0, obstacle: table}\n";
  }
  auto c = tc::SafetyConfig::load_file(path);
  EXPECT_NEAR(c.position_margin, M_PI / 180, 1e-12);
  ASSERT_EQ(c.obstacles.size(), 1u);
  EXPECT_EQ(c.ignore_obstacle.size(), 1u);
  {
    std::ofstream out(path);
    out << "position_margin_deg: 1\nvelocity_tolerance: 0.05\ntorque_tolerance: 0.1\n"
           "saturation_max_ms: 50\nworkspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
           "collision_margin: 0.02\ncapsules: []\n"
           "obstacles:\n  - {name: table, center: [0, 0, -0.05], half_extents: [1, -1, 0.05]}\n";
  }
  try {
    (void)tc::SafetyConfig::load_file(path);
    FAIL() << "negative half extent accepted";
  } catch (const trackpick::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("half_extents"), std::string::npos) << e.what();
  }
  fs::remove(path);
}
