// simcell::SimBackend: the lockstep cell (world + devices + control core) is deterministic for a
// seed, streams Kinect frames at 30 Hz of simulated time, drives the conveyor through the HAL,
// reports the true parts in the base frame and writes the control log without gaps.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>

#include "cell/sim_test_cell.hpp"
#include "trackpick/cell/cell_obstacles.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

using control::JointVector;

std::uint64_t run_and_hash(std::uint64_t seed) {
  model::CellConfig c = model::load_cell_config(test::cell_file());
  c.spawner.first_at_s = 0.05;
  simcell::SimBackend b(c, test::options(false, seed));
  control::JointMove mv(control::JointMotionLimits::from_model(b.model()));
  JointVector q = JointVector::Zero();
  q << 0.6, 0.7, 0.0, 1.0, 0.2, 0.6, 0.3;
  EXPECT_TRUE(mv.set_target(q));
  EXPECT_EQ(b.run_skill(mv, 10.0), control::SkillStatus::done);
  b.advance(0.5);
  return b.world().state_hash();
}

TEST(SimBackend, SameSeedSameRunDifferentSeedDifferentParts) {
  const std::uint64_t a = run_and_hash(3), b = run_and_hash(3), c = run_and_hash(4);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(SimBackend, HoldsTheInitialConfigurationAndDrivesTheConveyorThroughTheHal) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  control::JointVector home = control::JointVector::Zero();
  for (int j = 0; j < b.model().dof(); ++j) home[j] = b.model().home[j];
  b.advance(1.0);
  const control::RobotState s = b.core().state();
  for (int j = 0; j < control::kDof; ++j) EXPECT_NEAR(s.q[j], home[j], 1e-3);
  EXPECT_EQ(s.state, control::CoreState::idle);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_NEAR(b.time_s(), 1.0, 1e-9);
  ASSERT_EQ(b.conveyor().set_speed(0.2), hal::Result::kOk);
  b.conveyor().start();
  b.advance(1.0);
  EXPECT_NEAR(b.world().belt_speed(), 0.2, 0.01);
  const double counts_per_m = b.conveyor().status().counts_per_metre;
  const double travelled = static_cast<double>(b.conveyor().status().encoder_counts) / counts_per_m;
  EXPECT_NEAR(travelled, b.world().belt_travel_m(), 1e-3);
  b.conveyor().stop();
  b.advance(0.5);
  EXPECT_NEAR(b.world().belt_speed(), 0.0, 0.01);
}

TEST(SimBackend, TruePartsAreInTheBaseFrameAndTheLightSensorFires) {
  model::CellConfig c = test::quiet_cell();
  simcell::SimBackend b(c, test::options());
  const int type = b.world().part_type_index("bracket");
  ASSERT_GE(type, 0);
  const int slot = b.world().spawn_part(type, -0.35, 0.0, 0.0, 0);
  ASSERT_GE(slot, 0);
  b.advance(0.3);
  auto parts = b.parts();
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].id, slot);
  EXPECT_EQ(parts[0].type, "bracket");
  EXPECT_EQ(parts[0].phase, TruePart::Phase::on_belt);
  const Pose expect =
      b.T_base_world() * b.world().parts()[static_cast<std::size_t>(slot)].T_world_part;
  EXPECT_LT((parts[0].T_base_part.translation() - expect.translation()).norm(), 1e-9);
  // resting on the belt top (the part frame is on its bottom face)
  EXPECT_NEAR((b.T_base_world().inverse() * parts[0].T_base_part).translation().z(),
              c.conveyor.top_height_m, 0.005);
  b.world().place_part(
      slot, Eigen::Translation3d(c.conveyor.center_xy.x() - 0.35, c.conveyor.center_xy.y(),
                                 c.conveyor.top_height_m) *
                Pose::Identity());
  ASSERT_EQ(b.conveyor().set_speed(0.3), hal::Result::kOk);
  b.conveyor().start();
  bool blocked = false;
  for (int i = 0; i < 300 && !blocked; ++i) {
    b.advance(0.01);
    hal::LightEdge e;
    while (b.conveyor().pop_edge(e)) blocked |= e.blocked;
  }
  EXPECT_TRUE(blocked);
}

// the cell with the 6-joint UR5e from its URDF in place of the iCeiRA arm
model::CellConfig ur5e_cell() {
  model::CellConfig c = test::quiet_cell();
  c.robot_file = (std::filesystem::path(c.data_dir) / "robot/ur5e.urdf").string();
  return c;
}

TEST(SimBackend, TheCoreModelsInertiaMatchesTheSimulatedArmWithItsGripper) {
  for (const model::CellConfig& cell : {test::quiet_cell(), ur5e_cell()}) {
    simcell::SimBackend b(cell, test::options());
    SCOPED_TRACE(b.model().name);
    b.advance(0.01);
    control::ArmKinematics kin(b.model());
    const control::RobotState s = b.core().state();
    control::JointVector q = control::JointVector::Zero();
    const int n = b.model().dof();
    for (int j = 0; j < n; ++j) q[j] = s.q[j];
    const control::JointMatrix Mm = kin.mass_matrix(q);
    const Eigen::MatrixXd Ms = b.world().arm_mass_matrix();
    ASSERT_EQ(Ms.rows(), n);
    // the gripper's fingers and palm together carry the model's tool mass, COM and inertia (a
    // URDF's links past the last joint are that tool); within 2 % for the iCeiRA arm, 3 % for
    // the UR5e (its wrist 3: 0.00012 of 0.0060 kg m^2, 2.0 %, not traced further)
    const double tol = n == control::kMaxDof ? 0.02 : 0.03;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        EXPECT_NEAR(Mm(i, j), Ms(i, j), tol * std::sqrt(Ms(i, i) * Ms(j, j))) << i << "," << j;
  }
}

// the arm's command interface (cell file robot.command_mode): torque from the core's joint
// controller, or the reference to the drives' own servo in position or velocity; a JointMove and
// a CartesianMove end where they should: the 6-joint UR5e in the three modes, the 7-joint iCeiRA
// arm in torque (its drives are torque drives; the sim's per-joint servo does not hold its
// nearly coaxial joints 1 and 3, see sim_devices.hpp)
TEST(SimBackend, TheArmFollowsMovesInTorquePositionAndVelocityMode) {
  for (const bool six : {false, true}) {
    for (const char* mode : {"torque", "position", "velocity"}) {
      if (!six && std::string(mode) != "torque") continue;
      model::CellConfig cell = six ? ur5e_cell() : test::quiet_cell();
      cell.robot_command_mode = mode;
      simcell::SimBackend b(cell, test::options());
      SCOPED_TRACE(b.model().name + " " + mode);
      b.advance(0.05);
      const int n = b.model().dof();
      control::JointVector q = control::JointVector::Zero();
      for (int j = 0; j < n; ++j) q[j] = b.core().state().q[j] + (j % 2 == 0 ? 0.2 : -0.15);
      control::JointMove mv(control::JointMotionLimits::from_model(b.model()));
      ASSERT_TRUE(mv.set_target(q));
      EXPECT_EQ(b.run_skill(mv, 10.0), control::SkillStatus::done);
      b.advance(0.3);
      const control::RobotState s = b.core().state();
      for (int j = 0; j < n; ++j) EXPECT_NEAR(s.q[j], q[j], 0.3 * M_PI / 180) << "joint " << j + 1;
      control::ArmKinematics kin(b.model());
      Pose goal = kin.tool_at(q);
      goal.translation() += Eigen::Vector3d(0.0, 0.0, 0.05);
      control::CartesianMove cm(control::JointMotionLimits::from_model(b.model()));
      ASSERT_TRUE(cm.set_target(goal));
      EXPECT_EQ(b.run_skill(cm, 10.0), control::SkillStatus::done);
      b.advance(0.3);
      control::JointVector qm = control::JointVector::Zero();
      for (int j = 0; j < n; ++j) qm[j] = b.core().state().q[j];
      EXPECT_LT((kin.tool_at(qm).translation() - goal.translation()).norm(), 2e-3);
      EXPECT_EQ(b.core().faults(), 0u) << control::describe_safety_flags(b.core().faults());
    }
  }
}

TEST(SimBackend, ControlLogHasEveryCycle) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("trackpick_simbackend_log_" + std::to_string(::getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  std::string path;
  {
    simcell::SimBackend b(test::quiet_cell(), test::options(false, 0, dir));
    b.advance(2.0);
    path = b.control_log_path();
    b.finish();
  }
  const control::LogFileInfo info = control::read_log(path);
  EXPECT_TRUE(info.has_trailer);
  EXPECT_EQ(info.records, 2000u);
  EXPECT_EQ(info.dropped, 0u);
  EXPECT_EQ(info.sequence_gaps, 0u);
  std::filesystem::remove_all(dir);
}

TEST(SimBackend, KinectStreamsAt30HzOfSimulatedTime) {
  simcell::SimBackend b(test::quiet_cell(), test::options(true));
  hal::RgbdFrame f;
  int frames = 0;
  std::uint64_t last = 0;
  for (int i = 0; i < 1000; ++i) {
    b.advance(0.001);
    if (b.kinect().grab(f) == hal::FrameResult::kNewFrame) {
      ++frames;
      EXPECT_GT(f.sequence, last);
      last = f.sequence;
      EXPECT_EQ(f.depth.width, 640);
    }
  }
  EXPECT_GE(frames, 29);
  EXPECT_LE(frames, 31);
  // the mounting reported is where the camera is
  const Pose T = b.T_base_world() * b.world().T_world_camera(sim::CameraId::kKinect);
  EXPECT_LT((T.translation() - b.T_base_kinect().translation()).norm(), 1e-9);
}

}  // namespace
}  // namespace trackpick::cell

namespace trackpick::cell {
namespace {

// data/control/safety.yaml lists the cell's obstacles for cores built without a cell; the sim
// derives them from data/cell.yaml. Both must describe the same cell.
TEST(SimBackend, SafetyFileObstaclesAreTheCellFileObstacles) {
  const model::CellConfig cell = model::load_cell_config(test::cell_file());
  const robot::RobotModel model =
      robot::load_robot((std::filesystem::path(cell.data_dir) / cell.robot_file).string());
  const control::SafetyConfig file =
      control::SafetyConfig::load_file(cell.data_dir + "/control/safety.yaml");
  const std::vector<control::Obstacle> derived = cell::cell_obstacles(cell, model.T_world_base);
  ASSERT_EQ(file.obstacles.size(), derived.size());
  for (std::size_t i = 0; i < derived.size(); ++i) {
    const auto& a = file.obstacles[i];
    const auto& b = derived[i];
    EXPECT_EQ(a.name, b.name) << "obstacle " << i;
    EXPECT_LT((a.box.T_base_box.translation() - b.box.T_base_box.translation()).norm(), 1e-9)
        << a.name;
    EXPECT_LT((a.box.T_base_box.linear() - b.box.T_base_box.linear()).norm(), 1e-9) << a.name;
    EXPECT_LT((a.box.half - b.box.half).norm(), 1e-9) << a.name;
  }
}

}  // namespace
}  // namespace trackpick::cell
