// The unplanned part contact count (sim::World::part_contact_episodes, GroundTruth::part_contacts):
// a finger swept into a part resting on the stopped belt with the hand open counts, with the
// part as the target and the gripper open; a clean static pick and place counts none.

#include <gtest/gtest.h>

#include <cstdio>

#include "pick_cell.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

using test::PickCell;

void print(const simcell::SimBackend& b) {
  for (const TruePartContact& c : b.part_contact_events(0))
    std::printf("part contact at %.3f s: %s with part %d (%s, %s)%s, gripper %s, phase %s\n", c.t_s,
                c.arm_geom.c_str(), c.part, c.part_type.c_str(), c.part_geom.c_str(),
                c.target ? " target" : "", c.gripper.c_str(), c.phase.c_str());
}

TEST(PartContacts, ACleanStaticPickAndPlaceHasNone) {
  PickCell pc;
  std::string reason;
  ASSERT_TRUE(pc.pp.go_initial(&reason)) << reason;
  const TruePart part =
      test::settled_at_sensor(pc.b, pc.cell, pc.b.world().part_type_index("hub"), 0.0, 0.5, 0);
  ASSERT_EQ(part.phase, TruePart::Phase::on_belt);
  ASSERT_EQ(pc.b.part_contacts(), 0);
  const PickOutcome o = pc.pp.run("hub", part.T_base_part);
  pc.b.advance(0.5);
  ASSERT_TRUE(o.success) << to_string(o.failure) << ": " << o.reason;
  EXPECT_EQ(pc.b.part_contacts(), 0);
  EXPECT_EQ(pc.b.collisions(), 0);
  print(pc.b);
}

TEST(PartContacts, AnOpenFingerSweptIntoARestingPartCounts) {
  PickCell pc;
  simcell::SimBackend& b = pc.b;
  std::string reason;
  ASSERT_TRUE(pc.pp.go_initial(&reason)) << reason;
  b.label_phase("sweep test");
  const TruePart part =
      test::settled_at_sensor(b, pc.cell, b.world().part_type_index("hub"), 0.0, 0.5, 0);
  ASSERT_EQ(part.phase, TruePart::Phase::on_belt);
  // the open hand tool-down beside the part, along its opening axis (tool x), pads at the part's
  // top half; then across to the part's centre: the far finger runs into it
  const control::RobotState s0 = b.core().state();
  Pose T = Pose::Identity();
  T.linear() = Eigen::Quaterniond(s0.tool_quaternion[0], s0.tool_quaternion[1],
                                  s0.tool_quaternion[2], s0.tool_quaternion[3])
                   .normalized()
                   .toRotationMatrix();
  Eigen::Vector3d side = T.linear().col(0);
  side.z() = 0;
  ASSERT_GT(side.norm(), 0.5) << "the initial tool is not tool-down";
  side.normalize();
  const Eigen::Vector3d c = part.T_base_part.translation() + Eigen::Vector3d(0, 0, 0.02);
  const control::JointMotionLimits limits = control::JointMotionLimits::from_model(b.model());
  T.translation() = c + 0.13 * side + Eigen::Vector3d(0, 0, 0.10);
  control::CartesianMove above(limits);
  ASSERT_TRUE(above.set_target(T, 0.3)) << above.error();
  ASSERT_EQ(b.run_skill(above, 20.0), control::SkillStatus::done);
  T.translation() = c + 0.13 * side;
  control::CartesianMove down(limits);
  ASSERT_TRUE(down.set_target(T, 0.1)) << down.error();
  ASSERT_EQ(b.run_skill(down, 20.0), control::SkillStatus::done);
  ASSERT_EQ(b.part_contacts(), 0) << "touched the part before the sweep";
  T.translation() = c;
  control::CartesianMove sweep(limits);
  ASSERT_TRUE(sweep.set_target(T, 0.1)) << sweep.error();
  (void)b.run_skill(sweep, 20.0);  // it may stop on the contact
  print(b);
  EXPECT_GE(b.part_contacts(), 1);
  const std::vector<TruePartContact> ev = b.part_contact_events(0);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.front().part, part.id);
  EXPECT_TRUE(ev.front().target);
  EXPECT_EQ(ev.front().gripper, "open");
  EXPECT_EQ(ev.front().phase, "sweep test");
  EXPECT_EQ(ev.front().part_type, "hub");
}

}  // namespace
}  // namespace trackpick::cell
