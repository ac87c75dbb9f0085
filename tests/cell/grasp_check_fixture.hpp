#pragma once
// The grasp check on the simulated cell (issue #9): one pick of a part at the light sensor with a
// given closing yaw error, and the truth of the hold taken from the sim where the checker looks.
// Shared by tests/cell/grasp_check_test.cpp and the sweep measurement bench/cell/skew_sweep.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "sim_test_cell.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/cell/grasp_verifier.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell::test {

inline constexpr double kDeg = M_PI / 180.0;

inline Pose measured_tool(simcell::SimBackend& b) {
  const control::RobotState s = b.core().state();
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
  T.linear() = Eigen::Quaterniond(s.tool_quaternion[0], s.tool_quaternion[1], s.tool_quaternion[2],
                                  s.tool_quaternion[3])
                   .normalized()
                   .toRotationMatrix();
  return T;
}

inline TruePart true_part(const simcell::SimBackend& b, int id) {
  for (const TruePart& p : b.parts())
    if (p.id == id) return p;
  return {};
}

// yaw of R_a R_b^T about the vertical, folded into (-90, 90] deg (the hexbar and the bracket's
// grasp are 2-fold symmetric about the vertical in these poses)
inline double yaw_between_deg(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb, int fold) {
  const Eigen::Matrix3d R = Ra * Rb.transpose();
  const double y = std::atan2(R(1, 0), R(0, 0)) / kDeg;
  const double period = 360.0 / fold;
  return std::remainder(y, period);
}

struct Shot {
  PickOutcome out;
  double true_skew_deg = NAN;  // held part about the tool axis vs the plan (+ = the checker's sign)
  double true_tilt_deg = NAN;  // held part's remaining rotation off the tool axis vs the plan
  Eigen::Vector3d true_offset_m = Eigen::Vector3d::Constant(NAN);  // held vs planned, tool frame
  double placed_yaw_error_deg = NAN;  // placed part vs the planned placement, about the vertical
  int platform = -1;
  int slot = -1;
  TruePart::Phase phase_after = TruePart::Phase::parked;
};

class GraspCheckOnSim : public ::testing::Test {
 protected:
  void SetUp() override {
    const model::CellConfig cell = test::quiet_cell();
    backend_ = std::make_unique<simcell::SimBackend>(cell, test::options(true));
    (void)backend_->kinect().deactivate();  // only the webcam is needed
    db_ = std::make_unique<grasp::OperationDb>(
        grasp::OperationDb::load(model::default_data_dir() + "/grasps.yaml"));
    seq_ = load_sequence_config(test::cell_file(), backend_->cell_config());
    pp_ = std::make_unique<PickPlace>(*backend_, *db_, seq_, backend_->cell_config(),
                                      part_stable_up(backend_->cell_config()));
    GraspCheckConfig gc;
    if (const char* dir = std::getenv("TRACKPICK_TEST_FRAMES"))
      gc.frame_dir = dir;  // to look at the frames
    checker_ = std::make_unique<GraspChecker>(make_grasp_checker(*backend_, gc));
    std::string reason;
    ASSERT_TRUE(pp_->go_initial(&reason)) << reason;
  }

  Shot pick(const char* type, int pose, double yaw, double yaw_error_deg, bool revise = false) {
    Shot s;
    simcell::SimBackend& b = *backend_;
    b.world().clear_platforms();
    const int slot = b.world().spawn_part(
        b.world().part_type_index(type), b.cell_config().conveyor.light_sensor_x_m, 0.0, yaw, pose);
    EXPECT_GE(slot, 0);
    s.slot = slot;
    b.advance(1.0);
    const TruePart before = true_part(b, slot);
    EXPECT_EQ(before.phase, TruePart::Phase::on_belt);
    pp_->set_grasp_yaw_error([yaw_error_deg](const std::string&) { return yaw_error_deg * kDeg; });
    if (revise)
      pp_->set_grasp_revision([this](const PostPickContext& ctx) { return checker_->revise(ctx); });
    else
      pp_->set_grasp_revision({});
    // the truth of the hold, taken where the checker looks
    pp_->set_post_pick_hook([&](const PostPickContext& ctx) {
      PostPickCheck c = (*checker_)(ctx);
      // vs the taught grasp: what the place plan assumes
      const Pose T_tool_part_planned = ctx.T_base_tool_taught.inverse() * ctx.T_base_part;
      const Pose T_tool_part_held = measured_tool(b).inverse() * true_part(b, slot).T_base_part;
      const Eigen::Matrix3d R =
          T_tool_part_held.linear() * T_tool_part_planned.linear().transpose();
      s.true_skew_deg = std::atan2(R(1, 0), R(0, 0)) / kDeg;
      s.true_tilt_deg = std::acos(std::clamp(R(2, 2), -1.0, 1.0)) / kDeg;
      s.true_offset_m = T_tool_part_held.translation() - T_tool_part_planned.translation();
      return c;
    });
    s.out = pp_->run(type, before.T_base_part, pose);
    b.advance(0.5);
    const TruePart after = true_part(b, slot);
    s.platform = after.platform;
    s.phase_after = after.phase;
    if (after.phase != TruePart::Phase::on_platform) {  // out of the way of the next shot
      Pose park = Pose::Identity();
      park.translation() = Eigen::Vector3d(-3.0 - 0.3 * slot, -3.0, 0.05);
      b.world().place_part(slot, park);
    }
    if (after.phase == TruePart::Phase::on_platform)
      s.placed_yaw_error_deg =
          yaw_between_deg(after.T_base_part.linear(), s.out.T_base_part_placed.linear(), 2);
    std::printf(
        "%s pose %d yaw error %+.1f deg: true skew %+.2f deg (vs the taught grasp), revision "
        "%+.2f deg, verdict %s, estimate %+.2f deg, %s%s, corrected %d, "
        "check %.1f ms, placed yaw error %+.2f deg, platform %d\n",
        type, pose, yaw_error_deg, s.true_skew_deg, s.out.check.revision_yaw_rad / kDeg,
        s.out.check.verdict.c_str(), s.out.check.skew_estimate_rad / kDeg,
        s.out.success ? "placed" : to_string(s.out.failure),
        s.out.reason.empty() ? "" : (": " + s.out.reason).c_str(), s.out.check.corrected,
        s.out.check.calculation_ms, s.placed_yaw_error_deg, s.platform);
    return s;
  }

  int platform_of(const char* type) const {
    const PlaceSpot* spot = seq_.spot(type);
    for (std::size_t k = 0; k < backend_->cell_config().platforms.size(); ++k)
      if (spot && backend_->cell_config().platforms[k].name == spot->platform)
        return static_cast<int>(k);
    return -1;
  }

  std::unique_ptr<simcell::SimBackend> backend_;
  std::unique_ptr<grasp::OperationDb> db_;
  SequenceConfig seq_;
  std::unique_ptr<PickPlace> pp_;
  std::unique_ptr<GraspChecker> checker_;
};

}  // namespace trackpick::cell::test
