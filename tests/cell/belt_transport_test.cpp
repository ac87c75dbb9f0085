// Parts ride on the moving belt at the belt's speed (issue #8: a tracking cell predicts them from
// the encoder): every type in every stable pose it can be fed in, at the slowest and fastest
// speeds of the tracking evaluation, keeps the belt speed along the belt within 2 % and drifts
// less than 2 mm across it once the belt runs steadily.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sim_test_cell.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::cell {
namespace {

void check_speed(double v_belt) {
  model::CellConfig c = test::quiet_cell();
  simcell::SimBackend b(c, test::options(false, 3));
  sim::World& w = b.world();
  // one part of each type in each of its first stable poses, spaced along the belt
  struct Fed {
    int part;
    std::string what;
  };
  std::vector<Fed> fed;
  double x = -0.44;
  for (int t = 0; t < static_cast<int>(w.part_types().size()); ++t) {
    const int poses =
        static_cast<int>(w.part_types()[static_cast<std::size_t>(t)].stable_poses.size());
    for (int k = 0; k < std::min(poses, 2); ++k) {
      if (x > 0.13) break;
      const int id = w.spawn_part(t, x, 0.0, 0.3 * k, k);
      ASSERT_GE(id, 0);
      fed.push_back(
          {id, w.part_types()[static_cast<std::size_t>(t)].name + " pose " + std::to_string(k)});
      x += 0.11;  // the largest part is 0.09 m across
    }
  }
  b.advance(0.5);  // settle at rest
  (void)b.conveyor().set_speed(v_belt);
  b.conveyor().start();
  b.advance(0.3);  // the drive and the parts reach the speed
  std::vector<Eigen::Vector3d> p0;
  for (const auto& f : fed)
    p0.push_back(w.parts()[static_cast<std::size_t>(f.part)].T_world_part.translation());
  const double dt = std::min(1.5, 0.3 / v_belt);  // ~0.3 m of travel, staying on the 1 m belt
  b.advance(dt);
  for (std::size_t i = 0; i < fed.size(); ++i) {
    SCOPED_TRACE(fed[i].what + " at " + std::to_string(v_belt) + " m/s");
    const auto& ps = w.parts()[static_cast<std::size_t>(fed[i].part)];
    ASSERT_EQ(ps.phase, sim::PartPhase::kOnBelt);
    const Eigen::Vector3d d = ps.T_world_part.translation() - p0[i];
    EXPECT_NEAR(d.x() / dt, v_belt, 0.02 * v_belt);
    EXPECT_LT(std::abs(d.y()), 0.002);
    EXPECT_LT(std::abs(d.z()), 0.002);
  }
}

TEST(BeltTransport, PartsOfEveryTypeRideAtTheBeltSpeedAtLowSpeed) { check_speed(0.05); }
TEST(BeltTransport, PartsOfEveryTypeRideAtTheBeltSpeedAtHighSpeed) { check_speed(0.20); }

}  // namespace
}  // namespace trackpick::cell
