// The tools of the control core on the simulated cell (issue #5): move to joints and to a pose
// with their figures, refusals of bad targets before anything moves, the teach script parser's
// errors (file, line, field), and a scripted teaching session that records poses by name.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "sim_test_cell.hpp"
#include "support/scratch.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/teach.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

control::JointVector measured_q(simcell::SimBackend& b) {
  const control::RobotState s = b.core().state();
  control::JointVector q;
  for (int i = 0; i < control::kDof; ++i) q[i] = s.q[i];
  return q;
}

Pose measured_tool(simcell::SimBackend& b) { return b.T_base_world() * b.world().T_world_tool(); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(CellTools, MoveToJointsAndToAPoseReportTheirFigures) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  control::JointVector q = measured_q(b);
  q[0] += 20 * kDeg;
  q[3] -= 15 * kDeg;
  const MoveReport j = move_joints(b, q, 1.0);
  std::printf("move --joints: %.3f s, joint error %.4f deg, peak following %.3f deg\n",
              j.duration_s, j.joint_error_rad / kDeg, j.peak_following_rad / kDeg);
  EXPECT_EQ(j.status, control::SkillStatus::done);
  EXPECT_LT(j.joint_error_rad, 0.1 * kDeg);
  EXPECT_GT(j.duration_s, 0.3);
  EXPECT_GT(j.peak_following_rad, 0.0);
  EXPECT_LE(j.peak_following_rad, 0.5 * kDeg);

  Pose T = measured_tool(b);
  T.translation() += Eigen::Vector3d(-0.05, -0.04, 0.03);  // inwards: the start is near full reach
  T.linear() =
      Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T.linear();
  const MoveReport p = move_pose(b, T, PoseMotion::line, 1.0);
  std::printf("move --pose: %.3f s, tool error %.3f mm / %.4f deg, peak following %.3f deg\n",
              p.duration_s, p.position_error_m * 1e3, p.rotation_error_rad / kDeg,
              p.peak_following_rad / kDeg);
  EXPECT_EQ(p.status, control::SkillStatus::done);
  EXPECT_LT(p.position_error_m, 1e-3);
  EXPECT_LT(p.rotation_error_rad, 0.1 * kDeg);
  EXPECT_EQ(p.faults, "none");
}

TEST(CellTools, AJointMoveKeepsTheToolWithinItsSpeedLimit) {
  // joint 1 turned 90 deg from the start: uncapped, the joints' limits alone took the tool to
  // about twice the 0.5 m/s of the arm's table 4-1 limit
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  control::JointVector q = measured_q(b);
  q[0] += 90 * kDeg;
  const MoveReport j = move_joints(b, q, 1.0);
  const double limit = b.model().max_tool_speed;
  std::printf("move --joints (joint 1 +90 deg): %.3f s, peak tool speed %.3f m/s (limit %.2f)\n",
              j.duration_s, j.peak_tool_speed_mps, limit);
  ASSERT_EQ(j.status, control::SkillStatus::done);
  ASSERT_GT(limit, 0.0);
  EXPECT_LE(j.peak_tool_speed_mps, 1.02 * limit);
  EXPECT_GT(j.peak_tool_speed_mps, 0.8 * limit);  // capped, not crawling
}

TEST(CellTools, BadTargetsAreRefusedBeforeAnythingMoves) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.1);
  const control::JointVector q0 = measured_q(b);
  control::JointVector q = q0;
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { move_joints(b, q, 1.0); }).find("joint 3 target is not a number"),
            std::string::npos);
  q = q0;
  q[1] = 200 * kDeg;
  EXPECT_NE(error_of([&] {
              move_joints(b, q, 1.0);
            }).find("joint 2 target 200.00 deg outside its limits"),
            std::string::npos);
  EXPECT_NE(error_of([&] { move_joints(b, q0, 1.5); }).find("speed factor"), std::string::npos);
  // 3 m away: no IK solution
  Pose far = measured_tool(b);
  far.translation() = Eigen::Vector3d(3.0, 0, 0.5);
  EXPECT_NE(error_of([&] { move_pose(b, far, PoseMotion::line, 1.0); }).find("unreachable pose"),
            std::string::npos);
  Pose nan = far;
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { move_pose(b, nan, PoseMotion::line, 1.0); }).find("not a number"),
            std::string::npos);
  // nothing moved
  EXPECT_LT((measured_q(b) - q0).cwiseAbs().maxCoeff(), 1e-4);
}

// A straight line is checked before it runs, the way the core follows it (warm-started IK at
// small steps): a line that drives the wrist past its limit is refused naming the joint, a short
// one inside the limits passes, and a NaN target is refused.
TEST(CellTools, AStraightLineThatCrossesAJointLimitIsFoundBeforeItRuns) {
  const robot::RobotModel model = robot::load_robot(robot::default_robot_path());
  control::ArmKinematics kin(model);
  control::JointVector q;
  q << 0.2, 20 * kDeg, 0.0, 90 * kDeg, 0.0, 60 * kDeg, 0.3;
  const double upper6 = model.joints[5].upper;
  control::JointVector q_ok = q, q_far = q;
  q_ok[5] = 66 * kDeg;
  q_far[5] =
      upper6 - 0.5 * kDeg;  // inside the stop, inside the safety monitor's 1 deg: beyond the margin
  const LineCheck ok = check_line(kin, model, q, kin.tool_at(q_ok), {}, 2 * kDeg);
  EXPECT_TRUE(ok.reachable) << ok.why;
  EXPECT_DOUBLE_EQ(ok.fraction, 1.0);
  const LineCheck far = check_line(kin, model, q, kin.tool_at(q_far), {}, 2 * kDeg);
  EXPECT_FALSE(far.reachable);
  EXPECT_NE(far.why.find("joint 6"), std::string::npos) << far.why;
  EXPECT_GT(far.fraction, 0.5);  // most of the way is fine: the end is not
  EXPECT_LT(far.fraction, 1.0);
  Pose nan = kin.tool_at(q);
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const LineCheck bad = check_line(kin, model, q, nan);
  EXPECT_FALSE(bad.reachable);
  EXPECT_NE(bad.why.find("not a number"), std::string::npos) << bad.why;
}

// The IK choices the tracking cells share: every tool-down solution reaches the pose with joint 7
// in the turn nearest the start, the move time is the slowest joint's, and the choice takes the
// quickest clear candidate over any better-scored unclear one, else the best-scored.
TEST(CellTools, ToolDownSolutionsAndTheQuickestChoice) {
  const robot::RobotModel model = robot::load_robot(robot::default_robot_path());
  control::ArmKinematics kin(model);
  control::JointVector q_from;
  q_from << 0.2, 20 * kDeg, 0.0, 90 * kDeg, 0.0, 60 * kDeg, 0.3;
  control::JointVector q_pose = q_from;
  q_pose[0] = -0.4;
  q_pose[3] = 70 * kDeg;
  const Pose T = kin.tool_at(q_pose);
  const ToolDownSolutions sols = tool_down_solutions(kin, model, T, q_from);
  ASSERT_GE(sols.count, 2);
  int last_seed = -2;
  for (const SeededIk& s : sols) {
    const Pose T_s = kin.tool_at(s.q);
    EXPECT_LT((T_s.translation() - T.translation()).norm(), 1e-4) << "seed " << s.seed;
    EXPECT_LT(Eigen::AngleAxisd(T_s.linear() * T.linear().transpose()).angle(), 1e-3)
        << "seed " << s.seed;
    EXPECT_LE(std::abs(s.q[6] - q_from[6]), M_PI + 1e-9)
        << "seed " << s.seed;  // the 7th joint's span is over a turn
    EXPECT_GT(s.seed, last_seed);
    last_seed = s.seed;
  }
  const control::JointMotionLimits jl = control::JointMotionLimits::from_model(model);
  EXPECT_DOUBLE_EQ(joint_move_time(jl, q_from, q_from), 0.0);
  control::JointVector q_far = q_from;
  q_far[0] += 1.0;
  const double t1 = joint_move_time(jl, q_from, q_far);
  q_far[1] += 0.1;  // a shorter move of another joint does not add to it
  EXPECT_GT(t1, 0.0);
  EXPECT_LE(joint_move_time(jl, q_from, q_far), t1 + 1e-12);

  QuickestChoice<int> c;
  EXPECT_FALSE(c.found());
  c.offer(1, 2.0, false, 0.5);
  c.offer(2, 3.0, true, -1.0);
  c.offer(3, 1.0, false, 0.9);
  c.offer(4, 2.5, true, -2.0);
  c.offer(5, 2.5, true, 0.0);  // a tie on time keeps the first
  ASSERT_TRUE(c.found());
  EXPECT_EQ(c.chosen(), 4);
  QuickestChoice<int> f;
  f.offer(1, 2.0, false, 0.5);
  f.offer(2, 1.0, false, 0.7);
  f.offer(3, 0.5, false, 0.7);
  EXPECT_EQ(f.chosen(), 2);
}

TEST(CellTools, TeachScriptErrorsNameTheLineAndTheField) {
  auto err = [](const std::string& text) {
    return error_of([&] { parse_teach_script(text, "script.yaml"); });
  };
  EXPECT_NE(err("steps:\n  - {wait_s: 0.5}\n  - {push: [1, 2], for_s: 0.5}\n")
                .find("script.yaml: line 3: steps[1].push: expected 3"),
            std::string::npos)
      << err("steps:\n  - {wait_s: 0.5}\n  - {push: [1, 2], for_s: 0.5}\n");
  EXPECT_NE(err("steps:\n  - {push: [1, .nan, 0], for_s: 0.5}\n")
                .find("line 2: steps[0].push[1]: expected a number"),
            std::string::npos)
      << err("steps:\n  - {push: [1, .nan, 0], for_s: 0.5}\n");  // YAML .nan is refused as a number
  EXPECT_NE(err("steps:\n  - {push: [1, 0, 0]}\n").find("line 2: steps[0].for_s: missing field"),
            std::string::npos);
  EXPECT_NE(err("steps:\n  - {push: [500, 0, 0], for_s: 1}\n").find("over the 200 N allowed"),
            std::string::npos);
  EXPECT_NE(err("steps:\n  - {wait_s: 1, record: a}\n").find("exactly one of"), std::string::npos);
  EXPECT_NE(err("steps:\n  - {pull: [1, 0, 0]}\n").find("line 2: steps[0]"), std::string::npos);
  EXPECT_NE(err("steps:\n  - {mode: sideways}\n").find("'sideways' is not one of"),
            std::string::npos);
  EXPECT_NE(err("steps:\n  - {record: ''}\n").find("needs a name"), std::string::npos);
  EXPECT_NE(err("mode: translation\nsteps: [\n").find("malformed YAML at line"), std::string::npos);
  EXPECT_NE(err("steps: []\n").find("no steps"), std::string::npos);
  const TeachScript ok = parse_teach_script(
      "mode: rotation\nsteps:\n  - {twist: [0, 0, 1], for_s: 0.2}\n  - {record: a}\n", "s.yaml");
  ASSERT_EQ(ok.steps.size(), 2u);
  EXPECT_EQ(ok.mode, control::GuideMode::rotation);
  EXPECT_EQ(ok.steps[0].kind, TeachStep::Kind::push);
  EXPECT_EQ(ok.steps[0].line, 3);
  EXPECT_DOUBLE_EQ(ok.steps[0].torque_Nm.z(), 1.0);
  EXPECT_EQ(ok.steps[1].name, "a");
}

TEST(CellTools, ScriptedTeachingRecordsThePosesByName) {
  simcell::SimBackend b(test::quiet_cell(), test::options());
  b.advance(0.3);
  const Pose T0 = measured_tool(b);
  const TeachScript s =
      load_teach_script(model::default_data_dir() + "/control/teach_example.yaml");
  const TeachResult r = run_teach(b, s, default_guide_config(b),
                                  [](const std::string& l) { std::printf("%s\n", l.c_str()); });
  ASSERT_EQ(r.db.poses().size(), 3u);
  const Pose& a = r.db.at("pushed_x").T_base_tool;
  const Pose& c = r.db.at("raised").T_base_tool;
  const Pose& t = r.db.at("turned").T_base_tool;
  const Eigen::Vector3d d1 = a.translation() - T0.translation(),
                        d2 = c.translation() - a.translation();
  std::printf(
      "teach: pushed_x moved (%.1f, %.1f, %.1f) mm, raised (%.1f, %.1f, %.1f) mm, turned %.2f deg; "
      "%.2f s\n",
      d1.x() * 1e3, d1.y() * 1e3, d1.z() * 1e3, d2.x() * 1e3, d2.y() * 1e3, d2.z() * 1e3,
      Eigen::AngleAxisd(t.linear() * c.linear().transpose()).angle() / kDeg, r.duration_s);
  EXPECT_LT(d1.x(), -0.002);  // along -x (radially: stiff)
  EXPECT_LT(std::hypot(d1.y(), d1.z()), -0.3 * d1.x());
  EXPECT_LT(Eigen::AngleAxisd(a.linear() * T0.linear().transpose()).angle(),
            1 * kDeg);        // orientation held
  EXPECT_LT(d2.y(), -0.003);  // back and up
  EXPECT_GT(d2.z(), 0.002);
  EXPECT_GT(Eigen::AngleAxisd(t.linear() * c.linear().transpose()).angle(), 1 * kDeg);  // turned
  EXPECT_LT((t.translation() - c.translation()).norm(), 1e-3);                          // in place
  EXPECT_EQ(r.faults, "none");
  // the database round-trips through its file
  const std::string path = trackpick::test::scratch_path("teach_test.yaml").string();
  r.db.save(path);
  const control::TeachDb back = control::TeachDb::load(path);
  EXPECT_LT((back.at("turned").T_base_tool.translation() - t.translation()).norm(), 1e-9);
  EXPECT_LT((back.at("turned").q - r.db.at("turned").q).cwiseAbs().maxCoeff(), 1e-9);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace trackpick::cell
