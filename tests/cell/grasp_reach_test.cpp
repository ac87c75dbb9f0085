// The arm's reach check of a grasp where the static job picks (grasp generation, docs/parts.md):
// on the shipped cell a taught grasp of the hub is reached in the belt's middle turned about the
// vertical, a grasp two metres beside the part in none, with the placement and the
// failing step named; the placements sit on the belt top at the light sensor, within the feeder's
// lateral offset.
#include <gtest/gtest.h>

#include <filesystem>

#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/grasp_reach.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {
namespace {

namespace fs = std::filesystem;

struct ShippedCell {
  std::string file = robot::data_path("cell.yaml");
  model::CellConfig cell = model::load_cell_config(file);
  robot::RobotModel arm = robot::load_robot((fs::path(cell.data_dir) / cell.robot_file).string());
  SequenceConfig sequence = [this] {
    SequenceConfig s = load_sequence_config(file, cell);
    load_cell_settings(cell).sequence.apply(s);
    return s;
  }();
  grasp::OperationDb db =
      grasp::OperationDb::load((fs::path(cell.data_dir) / "grasps.yaml").string());
  model::PartType part(const std::string& name) const {
    for (const auto& p : model::load_parts((fs::path(cell.data_dir) / cell.parts_dir).string()))
      if (p.name == name) return p;
    throw std::runtime_error("no part " + name);
  }
};

TEST(GraspReach, PlacementsLieOnTheBeltTopAtTheLightSensorWithinTheFeedersOffset) {
  const ShippedCell s;
  const ReachPlacements p = static_placements(s.cell, s.arm.T_world_base);
  const Eigen::Vector3d world = s.arm.T_world_base * p.pick_point_base;
  EXPECT_NEAR(world.z(), s.cell.conveyor.top_height_m, 1e-9);
  EXPECT_NEAR(world.x(), s.cell.conveyor.center_xy.x() + s.cell.conveyor.light_sensor_x_m, 1e-9);
  EXPECT_NEAR(world.y(), s.cell.conveyor.center_xy.y(), 1e-9);
  EXPECT_EQ(p.lateral_m, s.cell.spawner.lateral_offset_m);
  // across the belt: the world's y in the base frame
  EXPECT_NEAR((s.arm.T_world_base.linear() * p.across_base - Eigen::Vector3d::UnitY()).norm(), 0.0,
              1e-9);
  // along it: the world's x (the parts come from -x and stop before the sensor)
  EXPECT_NEAR((s.arm.T_world_base.linear() * p.along_base - Eigen::Vector3d::UnitX()).norm(), 0.0,
              1e-9);
  EXPECT_GT(p.upstream_m, 0.0);
}

TEST(GraspReach, ATaughtGraspIsReachedOnTheBeltsMiddleAndOneBesideThePartNowhere) {
  const ShippedCell s;
  const model::PartType hub = s.part("hub");
  const grasp::Grasp* taught = s.db.find("hub", 0);
  ASSERT_NE(taught, nullptr);
  // in the middle of the belt at the light sensor, turned every 45 deg: reached each time
  ReachPlacements middle = static_placements(s.cell, s.arm.T_world_base);
  middle.lateral_steps = 1;
  middle.along_steps = 1;
  middle.yaw_steps = 8;
  GraspReachCheck at_middle(s.arm, s.sequence, s.cell, middle);
  const GraspReach m = at_middle.check(hub, *taught);
  EXPECT_EQ(m.placements, 8);
  EXPECT_EQ(m.reached, 8) << m.why;
  EXPECT_TRUE(m.why.empty()) << m.why;
  EXPECT_EQ(m.fraction(), 1.0);
  // over the whole stopping area: the misses, if any, named with their placement
  ReachPlacements where = static_placements(s.cell, s.arm.T_world_base);
  where.lateral_steps = 3;
  where.along_steps = 3;
  where.yaw_steps = 8;
  GraspReachCheck check(s.arm, s.sequence, s.cell, where);
  const GraspReach r = check.check(hub, *taught);
  EXPECT_EQ(r.placements, 3 * 3 * 8);
  EXPECT_GE(r.reached, m.reached);
  EXPECT_EQ(r.why.empty(), r.reached == r.placements) << r.why;
  // the same grasp two metres from the part: out of the arm's reach however the part is turned
  grasp::Grasp far = *taught;
  far.T_part_tool.translation() += Eigen::Vector3d(2.0, 0.0, 0.0);
  const GraspReach f = check.check(hub, far);
  EXPECT_EQ(f.placements, 3 * 3 * 8);
  EXPECT_EQ(f.reached, 0);
  EXPECT_LT(f.fraction(), 1e-9);
  EXPECT_NE(f.why.find("mm before the light sensor,"), std::string::npos) << f.why;
  EXPECT_NE(f.why.find("mm across the belt, turned"), std::string::npos) << f.why;
  EXPECT_NE(f.why.find("pre-pick"), std::string::npos) << f.why;
}

}  // namespace
}  // namespace trackpick::cell
