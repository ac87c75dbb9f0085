// JointMove and CartesianMove on the simulated arm through the whole control core: the targets
// are reached within 1 mm / 0.1 deg, every limit holds in every cycle, the straight line holds
// within 1 mm, and the following error stays within the 0.5 deg tuning goal (issue #5).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim_test_cell.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace trackpick::cell {
namespace {

using control::JointVector;
constexpr double kDeg = M_PI / 180.0;

struct Watch {
  double peak_following = 0;
  double peak_line_dev = 0;
  double peak_tool_speed = 0;
  JointVector peak_qd_ratio = JointVector::Zero();      // measured |qd| / v_max
  JointVector peak_qd_ref_ratio = JointVector::Zero();  // commanded |qd_ref| / v_max
  double peak_tau_ratio = 0;
  int violations = 0;
};

// run `skill` one cycle at a time, checking the limits of the model every cycle
control::SkillStatus run_watched(simcell::SimBackend& b, control::ActiveSkill& skill,
                                 double timeout_s, Watch& w,
                                 const Eigen::Vector3d* line_a = nullptr,
                                 const Eigen::Vector3d* line_b = nullptr) {
  const auto& model = b.model();
  const std::uint64_t f0 = b.core().skills_finished();
  EXPECT_TRUE(b.core().start(skill));
  Eigen::Vector3d last = b.world().T_world_tool().translation();
  for (int i = 0; i < static_cast<int>(timeout_s * 1000); ++i) {
    b.advance(0.001);
    const control::RobotState s = b.core().state();
    for (int j = 0; j < control::kDof; ++j) {
      const auto& jm = model.joints[static_cast<std::size_t>(j)];
      w.peak_following = std::max(w.peak_following, s.following_error[j]);
      w.peak_qd_ratio[j] = std::max(w.peak_qd_ratio[j], std::abs(s.qd[j]) / jm.max_velocity);
      w.peak_qd_ref_ratio[j] =
          std::max(w.peak_qd_ref_ratio[j], std::abs(s.qd_ref[j]) / jm.max_velocity);
      w.peak_tau_ratio = std::max(w.peak_tau_ratio, std::abs(s.tau_cmd[j]) / jm.max_torque);
      if (s.q[j] < jm.lower || s.q[j] > jm.upper) ++w.violations;
    }
    const Eigen::Vector3d p = b.world().T_world_tool().translation();
    w.peak_tool_speed = std::max(w.peak_tool_speed, (p - last).norm() / 0.001);
    last = p;
    if (line_a) {
      const Eigen::Vector3d pb = b.T_base_world() * p;
      const Eigen::Vector3d d = (*line_b - *line_a).normalized();
      const Eigen::Vector3d r = pb - *line_a;
      w.peak_line_dev = std::max(w.peak_line_dev, (r - r.dot(d) * d).norm());
    }
    if (s.faults != 0) {
      const control::SafetyReport r = b.core().last_fault_report();
      ADD_FAILURE() << "safety fault " << control::describe_safety_flags(s.faults) << " at " << i
                    << " ms; passive report " << control::describe_safety_flags(r.flags)
                    << " joint " << r.joint << " value " << r.value << " limit " << r.limit;
      return control::SkillStatus::failed;
    }
    if (s.skills_finished > f0) return s.last_skill_status;
  }
  return control::SkillStatus::running;
}

JointVector measured_q(simcell::SimBackend& b) {
  const control::RobotState s = b.core().state();
  JointVector q;
  for (int j = 0; j < control::kDof; ++j) q[j] = s.q[j];
  return q;
}

Pose tool_down(const simcell::SimBackend& b, double x, double y, double z, double yaw = 0) {
  Pose T = Pose::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = b.T_base_world() * Eigen::Vector3d(x, y, z);
  return T;
}

JointVector ik(simcell::SimBackend& b, const Pose& T, const JointVector& prefer) {
  control::ArmKinematics kin(b.model());
  JointVector q = prefer;
  EXPECT_TRUE(solve_via_point(kin, b.model(), T, prefer, q));
  return q;
}

TEST(CellMotion, JointMoveAtFullSpeedReachesTheTargetWithinTheLimits) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);  // the core takes over and holds
  const auto limits = control::JointMotionLimits::from_model(b.model());
  const SequenceConfig seq = load_sequence_config(test::cell_file(), b.cell_config());
  // the moves of a pick/place cycle: to the initial point, over the belt, to both platforms
  std::vector<JointVector> targets{seq.initial_q};
  targets.push_back(ik(b, tool_down(b, -0.15, 0.42, 0.38), seq.initial_q));
  targets.push_back(ik(b, tool_down(b, -0.45, -0.25, 0.34), seq.initial_q));
  targets.push_back(ik(b, tool_down(b, 0.45, -0.25, 0.34), seq.initial_q));
  targets.push_back(seq.initial_q);
  for (const JointVector& target : targets) {
    control::JointMove mv(limits);
    ASSERT_TRUE(mv.set_target(target, 1.0));
    Watch w;
    ASSERT_EQ(run_watched(b, mv, 20.0, w), control::SkillStatus::done);
    const double err = (measured_q(b) - target).cwiseAbs().maxCoeff();
    b.advance(0.05);
    const double err_settled = (measured_q(b) - target).cwiseAbs().maxCoeff();
    std::printf(
        "joint move %.2f s: final error %.4f deg (%.4f deg after 50 ms), peak following %.3f deg, "
        "peak |qd|/vmax %.2f, "
        "peak |tau|/limit %.2f, tool speed %.2f m/s\n",
        mv.duration(), err / kDeg, err_settled / kDeg, w.peak_following / kDeg,
        w.peak_qd_ratio.maxCoeff(), w.peak_tau_ratio, w.peak_tool_speed);
    EXPECT_LT(err_settled, 0.1 * kDeg);
    EXPECT_LE(w.peak_following, 0.5 * kDeg);
    // the commanded motion stays within the velocity limits; the measured one within the safety
    // tolerance of data/control/safety.yaml (5 %: tracking overshoot at the OTG's v_max plateau)
    EXPECT_LE(w.peak_qd_ref_ratio.maxCoeff(), 1.0 + 1e-6);
    EXPECT_LE(w.peak_qd_ratio.maxCoeff(), 1.05);
    EXPECT_LE(w.peak_tau_ratio, 1.0);
    EXPECT_EQ(w.violations, 0);
    EXPECT_EQ(b.core().faults(), 0u);
  }
  EXPECT_EQ(b.collisions(), 0);
  for (const auto& c : b.collision_events())
    std::printf("collision at %.3f s: %s - %s\n", c.t_s, c.arm_body.c_str(), c.other.c_str());
}

TEST(CellMotion, CartesianMoveAtHalfAMetrePerSecondKeepsTheLineAndReachesThePose) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  const auto limits = control::JointMotionLimits::from_model(b.model());
  const SequenceConfig seq = load_sequence_config(test::cell_file(), b.cell_config());
  {
    control::JointMove mv(limits);
    ASSERT_TRUE(mv.set_target(ik(b, tool_down(b, -0.40, 0.35, 0.36), seq.initial_q)));
    Watch w;
    ASSERT_EQ(run_watched(b, mv, 20.0, w), control::SkillStatus::done);
    b.advance(0.1);
  }
  // lines: along the belt (0.65 m: long enough for 0.5 m/s), up/down over it, diagonally with a
  // 20 deg wrist turn
  const Pose targets[] = {tool_down(b, 0.25, 0.35, 0.36), tool_down(b, 0.25, 0.35, 0.40),
                          tool_down(b, 0.25, 0.35, 0.34), tool_down(b, 0.0, 0.40, 0.36, 20 * kDeg)};
  for (const Pose& target : targets) {
    const control::RobotState s0 = b.core().state();
    const Eigen::Vector3d a(s0.tool_position[0], s0.tool_position[1], s0.tool_position[2]);
    const Eigen::Vector3d bpos = target.translation();
    control::CartesianMove mv(limits);
    ASSERT_TRUE(mv.set_target(target, 1.0));
    Watch w;
    ASSERT_EQ(run_watched(b, mv, 20.0, w, &a, &bpos), control::SkillStatus::done);
    b.advance(0.05);
    const Pose T = b.T_base_world() * b.world().T_world_tool();
    const double pos_err = (T.translation() - target.translation()).norm();
    const double rot_err = Eigen::AngleAxisd(T.linear() * target.linear().transpose()).angle();
    std::printf(
        "cartesian move %.2f m in %.2f s (line speed %.2f m/s, measured peak %.3f m/s): final "
        "error %.3f mm / %.4f deg, "
        "line deviation %.3f mm, peak following %.3f deg\n",
        (bpos - a).norm(), mv.duration(), mv.line_speed(), w.peak_tool_speed, pos_err * 1e3,
        rot_err / kDeg, w.peak_line_dev * 1e3, w.peak_following / kDeg);
    EXPECT_LT(pos_err, 1e-3);
    EXPECT_LT(rot_err, 0.1 * kDeg);
    EXPECT_LT(w.peak_line_dev, 1e-3);
    EXPECT_LE(w.peak_following, 0.5 * kDeg);
    // the commanded motion stays within the velocity limits; the measured one within the safety
    // tolerance of data/control/safety.yaml (5 %: tracking overshoot at the OTG's v_max plateau)
    EXPECT_LE(w.peak_qd_ref_ratio.maxCoeff(), 1.0 + 1e-6);
    EXPECT_LE(w.peak_qd_ratio.maxCoeff(), 1.05);
    EXPECT_LE(w.peak_tau_ratio, 1.0);
    EXPECT_LE(w.peak_tool_speed, 0.5 * 1.02);
    EXPECT_EQ(w.violations, 0);
  }
  EXPECT_EQ(b.collisions(), 0);
  for (const auto& c : b.collision_events())
    std::printf("collision at %.3f s: %s - %s\n", c.t_s, c.arm_body.c_str(), c.other.c_str());
}

}  // namespace
}  // namespace trackpick::cell
