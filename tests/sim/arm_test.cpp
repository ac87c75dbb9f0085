// The arm's MJCF is generated from the robot model: same kinematics, limits and drives.
#include <gtest/gtest.h>

#include "sim_test_util.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {
namespace {

Pose model_flange(const robot::RobotModel& m, const Eigen::VectorXd& q) {
  Pose T = m.T_world_base;
  for (int i = 0; i < m.dof(); ++i) {
    const auto& j = m.joints[static_cast<std::size_t>(i)];
    T = T * j.T_before * Eigen::AngleAxisd(q[i], j.axis) * j.T_after;
  }
  return T;
}

TEST(Arm, GeneratedFromTheRobotModel) {
  model::CellConfig cfg = test::quiet_cell();
  ASSERT_FALSE(cfg.robot_file.empty());
  const robot::RobotModel model =
      robot::load_robot(model::default_data_dir() + "/" + cfg.robot_file);
  auto w = World::create(cfg, false);
  ASSERT_TRUE(w->has_arm());
  ASSERT_EQ(w->arm_dof(), model.dof());
  EXPECT_TRUE(w->arm_torque_limits().isApprox(model.torque_limits(), 1e-9));
  Eigen::VectorXd q(7), qd(7), tau(7);
  w->arm_state(q, qd, tau);
  EXPECT_TRUE(q.isApprox(model.home, 1e-12));  // starts at the model's home
  // forward kinematics agree with the model's transforms, at home and elsewhere
  for (const Eigen::VectorXd& qt :
       {Eigen::VectorXd(model.home),
        Eigen::VectorXd(model.home + Eigen::VectorXd::Constant(7, 0.2))}) {
    w->set_arm_configuration(qt);
    const Pose a = w->T_world_flange(), b = model_flange(model, qt);
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-6);
    EXPECT_LT(Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle(), 1e-6);
    const Pose tool = b * model.T_flange_tool;
    EXPECT_LT((w->T_world_tool().translation() - tool.translation()).norm(), 1e-6);
  }
}

TEST(Arm, TorquePdWithGravityFeedForwardHoldsHome) {
  model::CellConfig cfg = test::quiet_cell();
  auto w = World::create(cfg, false);
  HoldController hold(*w);
  for (int i = 0; i < 1500; ++i) {
    hold.apply();
    w->step();
  }
  Eigen::VectorXd q(7), qd(7), tau(7);
  w->arm_state(q, qd, tau);
  EXPECT_LT((q - hold.target()).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT(qd.cwiseAbs().maxCoeff(), 0.01);
  EXPECT_EQ(w->counters().warnings, 0);
}

}  // namespace
}  // namespace trackpick::sim

namespace trackpick::sim {
namespace {

TEST(Arm, ToolPoseSolveRecoversAReachablePose) {
  model::CellConfig cfg = test::quiet_cell();
  auto w = World::create(cfg, false);
  Eigen::VectorXd q(7), qd(7), tau(7);
  w->arm_state(q, qd, tau);
  const Eigen::VectorXd home = q;
  Eigen::VectorXd qt = home + Eigen::VectorXd::Constant(7, 0.15);
  w->set_arm_configuration(qt);
  const Pose target = w->T_world_tool();
  w->set_arm_configuration(home);
  Eigen::VectorXd qs = home;
  ASSERT_TRUE(w->solve_tool_pose(target, qs));
  w->set_arm_configuration(qs);
  EXPECT_LT((w->T_world_tool().translation() - target.translation()).norm(), 1e-3);
}

}  // namespace
}  // namespace trackpick::sim
