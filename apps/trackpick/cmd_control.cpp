// The control-core tools:
//   `trackpick move --joints q1..q7` / `--pose x y z rx ry rz`: one motion on the simulated cell
//   `trackpick teach --script FILE`: a scripted hand-guiding session, poses saved by name
//   `trackpick log to-csv IN OUT`: convert a binary control log to CSV.
// Degrees at this edge only; everything inside is in radians.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "command.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/teach.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace {

constexpr double kDeg = M_PI / 180.0;

struct CellArgs {
  std::string config;
  std::uint64_t seed = 0;
  std::string out_dir;
};

void add_cell_args(CLI::App* app, CellArgs& a) {
  app->add_option("--config", a.config, "cell file (default data/cell.yaml)");
  app->add_option("--seed", a.seed, "seed of the cell (0: the file's)");
  app->add_option("--out", a.out_dir,
                  "output folder: the 1 kHz control log (control.tplog) and the command's files");
  trackpick::app::renamed_option(app, "--log-dir", "--out");
}

// the cell with the feeder off and the belt still: only the arm matters here
std::unique_ptr<trackpick::simcell::SimBackend> make_cell(const CellArgs& a) {
  trackpick::model::CellConfig c = trackpick::model::load_cell_config(
      a.config.empty() ? trackpick::model::default_data_dir() + "/cell.yaml" : a.config);
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  trackpick::simcell::SimBackendOptions o;
  o.cameras = false;
  o.seed = a.seed;
  o.out_dir = a.out_dir;
  auto b = std::make_unique<trackpick::simcell::SimBackend>(std::move(c), o);
  b->advance(0.3);  // the core takes over and holds the initial configuration
  return b;
}

void require_finite(const std::vector<double>& v, const char* option, const char* const* names) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      throw trackpick::Error(fmt::format("{}: {} is not a finite number", option, names[i]));
  }
}

void print_report(const char* what, const trackpick::cell::MoveReport& r, bool joints) {
  std::printf("%s: %s in %.3f s\n", what,
              r.status == trackpick::control::SkillStatus::done ? "done" : "FAILED", r.duration_s);
  if (!r.error.empty()) std::printf("  reason: %s\n", r.error.c_str());
  if (joints)
    std::printf("  final joint error %.4f deg (largest joint)\n", r.joint_error_rad / kDeg);
  std::printf("  final tool error %.3f mm, %.4f deg\n", r.position_error_m * 1e3,
              r.rotation_error_rad / kDeg);
  std::printf("  peak following error %.3f deg, peak tool speed %.3f m/s, safety faults: %s\n",
              r.peak_following_rad / kDeg, r.peak_tool_speed_mps, r.faults.c_str());
}

const trackpick::app::CommandRegistrar reg(300, [](CLI::App& root) {
  // ---- move
  auto* move = root.add_subcommand(
      "move",
      "one motion of the arm on the simulated cell, with its final error, duration and peak "
      "following error");
  static std::vector<double> joints, pose;
  static double speed = 1.0;
  static bool joint_space = false;
  static CellArgs move_args;
  auto* oj = move->add_option("--joints", joints, "joint move to q1 .. q7 [deg]")->expected(7);
  auto* op =
      move->add_option("--pose", pose,
                       "tool move to x y z [m] and rx ry rz [deg]: position and rotation vector "
                       "(axis times angle) of "
                       "the tool in the robot base frame; a straight line unless --joint-space")
          ->expected(6);
  oj->excludes(op);
  move->add_flag("--joint-space", joint_space,
                 "with --pose: joint move to an IK solution instead of a straight line");
  move->add_option("--speed", speed, "fraction (0, 1] of the joint / tool speed limits")
      ->capture_default_str();
  add_cell_args(move, move_args);
  move->footer(
      "Examples:\n"
      "  trackpick move --joints 0 30 0 60 0 45 0\n"
      "  trackpick move --pose 0.45 0.10 0.30 180 0 0 --out runs/move     # straight line, logged\n"
      "  trackpick move --pose 0.45 0.10 0.30 180 0 0 --joint-space --speed 0.5");
  move->callback([] {
    if (joints.empty() == pose.empty())
      throw trackpick::Error("move: give --joints q1..q7 [deg] or --pose x y z rx ry rz [m, deg]");
    if (!(speed > 0 && speed <= 1))
      throw trackpick::Error(fmt::format("move: --speed {} outside (0, 1]", speed));
    trackpick::cell::MoveReport r;
    if (!joints.empty()) {
      static const char* const names[] = {"q1", "q2", "q3", "q4", "q5", "q6", "q7"};
      require_finite(joints, "--joints", names);
      auto cell = make_cell(move_args);
      trackpick::control::JointVector q;
      for (int i = 0; i < trackpick::control::kDof; ++i)
        q[i] = joints[static_cast<std::size_t>(i)] * kDeg;
      r = trackpick::cell::move_joints(*cell, q, speed);
      print_report("joint move", r, true);
    } else {
      static const char* const names[] = {"x", "y", "z", "rx", "ry", "rz"};
      require_finite(pose, "--pose", names);
      auto cell = make_cell(move_args);
      const Eigen::Vector3d rv(pose[3] * kDeg, pose[4] * kDeg, pose[5] * kDeg);
      const trackpick::Pose T =
          trackpick::make_pose(Eigen::Vector3d(pose[0], pose[1], pose[2]), rv);
      const auto how = joint_space ? trackpick::cell::PoseMotion::joint_space
                                   : trackpick::cell::PoseMotion::line;
      r = trackpick::cell::move_pose(*cell, T, how, speed);
      print_report(joint_space ? "joint-space move to the pose" : "straight-line move to the pose",
                   r, joint_space);
    }
    if (!move_args.out_dir.empty())
      std::printf("control log: %s/control.tplog\n", move_args.out_dir.c_str());
    if (r.status != trackpick::control::SkillStatus::done) trackpick::app::exit_code() = 2;
  });

  // ---- teach
  auto* teach = root.add_subcommand(
      "teach",
      "teaching by touching on the simulated cell: a script of pushes at the tool drives "
      "hand guiding; the poses it records are saved by name");
  static std::string script;
  static CellArgs teach_args;
  teach_args.out_dir = "runs/teach";
  teach
      ->add_option("--script", script,
                   "teach script (YAML): mode and steps of push [N] / twist [N m] for_s [s], "
                   "wait_s, mode, record NAME "
                   "(see data/control/teach_example.yaml)")
      ->required();
  add_cell_args(teach, teach_args);
  teach->get_option("--out")
      ->description(
          "output folder: taught_poses.yaml (per name: position [m], rotation vector and joints, "
          "stored in rad) and control.tplog")
      ->capture_default_str();
  teach->footer(
      "Examples:\n"
      "  trackpick teach --script data/control/teach_example.yaml\n"
      "  trackpick teach --script my_pushes.yaml --out runs/teach2");
  teach->callback([] {
    const trackpick::cell::TeachScript s =
        trackpick::cell::load_teach_script(script);  // errors before any sim set-up
    std::filesystem::create_directories(teach_args.out_dir);
    const std::string out =
        (std::filesystem::path(teach_args.out_dir) / "taught_poses.yaml").string();
    auto cell = make_cell(teach_args);
    const auto result = trackpick::cell::run_teach(
        *cell, s, trackpick::cell::default_guide_config(*cell),
        [](const std::string& line) { std::printf("%s\n", line.c_str()); });
    result.db.save(out);
    std::printf(
        "%zu poses recorded in %.2f s of cell time (peak tool speed %.3f m/s, safety faults: %s) "
        "-> %s\n",
        result.db.poses().size(), result.duration_s, result.max_push_speed_mps,
        result.faults.c_str(), out.c_str());
    for (const auto& [name, p] : result.db.poses()) {
      const Eigen::Vector3d t = p.T_base_tool.translation();
      const Eigen::Vector3d r = trackpick::rotation_vector(p.T_base_tool.linear()) / kDeg;
      std::printf("  %-16s position %.4f %.4f %.4f m, rotation vector %.2f %.2f %.2f deg\n",
                  name.c_str(), t.x(), t.y(), t.z(), r.x(), r.y(), r.z());
    }
  });

  // ---- log
  auto* log = root.add_subcommand("log", "control-core logs (binary, one record per 1 kHz cycle)");
  log->require_subcommand(1);
  auto* to_csv =
      log->add_subcommand("to-csv", "convert a binary log to CSV (one column per element)");
  static std::string in, csv;
  to_csv->add_option("IN", in, "binary log written by the control core")->required();
  to_csv->add_option("OUT", csv, "CSV file to write")->required();
  to_csv->footer(
      "Examples:\n"
      "  trackpick log to-csv runs/demo/control.tplog control.csv");
  to_csv->callback([] {
    const auto info = trackpick::control::log_to_csv(in, csv);
    std::printf("%s: %llu records (dof %u, %zu fields), dropped %llu, sequence gaps %llu%s\n",
                csv.c_str(), static_cast<unsigned long long>(info.records), info.dof,
                info.fields.size(), static_cast<unsigned long long>(info.dropped),
                static_cast<unsigned long long>(info.sequence_gaps),
                info.has_trailer ? "" : " (no trailer: the writer did not finish)");
    if (!info.has_trailer || info.dropped > 0 || info.sequence_gaps > 0) {
      trackpick::app::exit_code() = 2;
    }
  });
});

}  // namespace
