// `trackpick robot info`, `trackpick ik`, `trackpick bench ik`: the robot model, IK and its
// benchmark.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/robot/chain.hpp"
#include "trackpick/robot/data_path.hpp"
#include "trackpick/robot/ik.hpp"
#include "trackpick/robot/ik_eval.hpp"
#include "trackpick/robot/kinematics.hpp"
#include "trackpick/robot/model.hpp"

namespace {

using namespace trackpick;
using namespace trackpick::robot;
constexpr double kDeg = 180.0 / std::numbers::pi;

struct RobotArgs {
  std::string file;
  std::string tip;
  RobotModel load() const { return load_robot(file.empty() ? default_robot_path() : file, tip); }
};

void add_robot_options(CLI::App* cmd, RobotArgs& a) {
  cmd->add_option("--robot", a.file,
                  "robot file (.yaml D-H or .urdf); default data/robot/iceira_arm_one.yaml");
  cmd->add_option("--tip", a.tip, "URDF tip link (default: the single leaf)");
}

std::string fmt_pose(const Pose& T) {
  const Eigen::Vector3d r = rotation_vector(T.linear());
  char buf[160];
  std::snprintf(buf, sizeof buf, "p = [%.4f %.4f %.4f] m, r = [%.2f %.2f %.2f] deg",
                T.translation().x(), T.translation().y(), T.translation().z(), r.x() * kDeg,
                r.y() * kDeg, r.z() * kDeg);
  return buf;
}

void robot_info(const RobotArgs& args) {
  const RobotModel m = args.load();
  std::printf("robot %s (%s): %d moving joints\n", m.name.c_str(), m.source.c_str(), m.dof());
  std::printf("%-3s %-14s %-10s %9s %9s %9s %9s %9s %7s\n", "#", "joint", "type", "lower", "upper",
              "vmax", "amax", "torque", "gear");
  for (int i = 0; i < m.dof(); ++i) {
    const Joint& j = m.joints[i];
    const double s = j.type == JointType::prismatic ? 1.0 : kDeg;
    const char* u = j.type == JointType::prismatic ? "m" : "deg";
    std::printf("%-3d %-14s %-10s %8.1f%s %8.1f%s %8.3f/s %8.2f/s2 %7.1fNm %7.0f\n", i + 1,
                j.name.c_str(), to_string(j.type), j.lower * s, u, j.upper * s, u, j.max_velocity,
                j.max_acceleration, j.max_torque, j.gear_ratio);
  }
  if (!m.dh.empty()) {
    std::printf("standard D-H  M = Rz(theta) Tz(d) Tx(a) Rx(alpha):\n%-3s %12s %9s %9s %10s\n", "#",
                "theta_off[deg]", "d[m]", "a[m]", "alpha[deg]");
    for (std::size_t i = 0; i < m.dh.size(); ++i)
      std::printf("%-3zu %12.1f %9.4f %9.4f %10.1f\n", i + 1, m.dh[i].theta_offset * kDeg,
                  m.dh[i].d, m.dh[i].a, m.dh[i].alpha * kDeg);
  } else {
    std::printf("URDF joint frames (T_before = origin in the previous link, axis):\n");
    for (int i = 0; i < m.dof(); ++i) {
      const Joint& j = m.joints[i];
      std::printf("%-3d %-14s origin %s, axis [%.3f %.3f %.3f]\n", i + 1, j.name.c_str(),
                  fmt_pose(j.T_before).c_str(), j.axis.x(), j.axis.y(), j.axis.z());
    }
  }
  double links = 0;
  for (const auto& l : m.links) links += l.mass;
  std::printf("T_flange_tool: %s\n", fmt_pose(m.T_flange_tool).c_str());
  std::printf(
      "mass: links %.2f kg + tool %.2f kg; payload <= %.2f kg; tool speed <= %.2f m/s (0 = not "
      "given)\n",
      links, m.tool.mass, m.max_payload, m.max_tool_speed);
  const ChainX chain(m);
  ChainX::Data d(chain);
  forward_kinematics(chain, d, chain.home());
  std::printf("home q [deg]:");
  for (int i = 0; i < m.dof(); ++i) std::printf(" %.1f", m.home[i] * kDeg);
  std::printf("\nhome tool pose (base): %s\n", fmt_pose(d.T_base_tool).c_str());
  const Eigen::Vector3d c = chain.reach_center();
  std::printf(
      "reach: tool within %.3f m of [%.3f %.3f %.3f] (base frame; bound from the link offsets)\n",
      chain.reach_bound(), c.x(), c.y(), c.z());
}

Eigen::VectorXd parse_vector(const std::vector<double>& v) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) x[static_cast<Eigen::Index>(i)] = v[i];
  return x;
}

void ik_command(const RobotArgs& args, const std::vector<double>& pose,
                const std::vector<double>& seed_in) {
  const RobotModel m = args.load();
  const ChainX chain(m);
  IkData<Eigen::Dynamic> ik(chain);
  if (pose.size() != 6)
    throw Error("--pose needs 6 numbers: x y z [m] rx ry rz [deg, rotation vector]");
  Eigen::VectorXd seed = chain.home();
  if (!seed_in.empty()) {
    if (static_cast<int>(seed_in.size()) != m.dof())
      throw Error("--from-joints needs " + std::to_string(m.dof()) + " joint values [deg], got " +
                  std::to_string(seed_in.size()));
    seed = parse_vector(seed_in) / kDeg;
  }
  const Pose target =
      make_pose({pose[0], pose[1], pose[2]}, {pose[3] / kDeg, pose[4] / kDeg, pose[5] / kDeg});
  Eigen::VectorXd q(m.dof());
  const IkResult r = solve_ik(chain, ik, target, seed, q);
  if (!r.ok() && r.status == IkStatus::unreachable && r.iterations == 0) {
    std::fprintf(stderr,
                 "trackpick: ik failed: unreachable (target %s is %.3f m beyond the reach sphere "
                 "of %.3f m)\n",
                 fmt_pose(target).c_str(), r.position_error, chain.reach_bound());
    trackpick::app::exit_code() = 2;
    return;
  }
  if (!r.ok()) {
    std::fprintf(stderr,
                 "trackpick: ik failed: %s (target %s; best attempt %.3g m / %.3g rad after %d "
                 "iterations, %d attempts)\n",
                 to_string(r.status), fmt_pose(target).c_str(), r.position_error, r.rotation_error,
                 r.iterations, r.attempts);
    trackpick::app::exit_code() = 2;
    return;
  }
  std::printf("q [rad]:");
  for (int i = 0; i < m.dof(); ++i) std::printf(" %.6f", q[i]);
  std::printf("\nq [deg]:");
  for (int i = 0; i < m.dof(); ++i) std::printf(" %.3f", q[i] * kDeg);
  std::printf("\nerror: %.2e m, %.2e rad; %d iterations, %d attempts\n", r.position_error,
              r.rotation_error, r.iterations, r.attempts);
}

nlohmann::json to_json(const Summary& s) {
  return {{"mean", s.mean}, {"p50", s.p50}, {"p90", s.p90},
          {"p99", s.p99},   {"max", s.max}, {"n", s.n}};
}

template <int N>
void bench_ik_run(const RobotModel& m, const IkEvalSettings& st, const std::string& json_path) {
  const Chain<N> chain(m);
  const IkEvalReport rep = evaluate_ik(chain, st);
  std::printf(
      "IK on %d random in-limit configurations of %s (seed %llu, %s chain), acceptance %.0e m / "
      "%.0e rad:\n",
      st.n, m.name.c_str(), static_cast<unsigned long long>(st.seed),
      N == Eigen::Dynamic ? "dynamic" : "fixed-size", st.accept_position, st.accept_rotation);
  nlohmann::json js = {
      {"robot", m.name}, {"n", st.n}, {"seed", st.seed}, {"perturbation_rad", st.perturbation}};
  for (const IkCaseStats* c : {&rep.near_seed, &rep.home_seed}) {
    std::printf(
        "  %-10s success %6.2f%% (%d/%d, status ok %d, limit violations %d)  max err %.1e m %.1e "
        "rad  "
        "time p50 %.1f us p99 %.1f us max %.1f us  iterations p50 %.0f p99 %.0f  |q-seed|inf p50 "
        "%.3f rad\n",
        c->name.c_str(), 100.0 * c->success_rate(), c->solved, c->n, c->status_ok,
        c->limit_violations, c->max_position_error, c->max_rotation_error, c->time_us.p50,
        c->time_us.p99, c->time_us.max, c->iterations.p50, c->iterations.p99,
        c->joint_distance.p50);
    js[c == &rep.near_seed ? "near_seed" : "home_seed"] = {
        {"success_rate", c->success_rate()},
        {"solved", c->solved},
        {"status_ok", c->status_ok},
        {"limit_violations", c->limit_violations},
        {"max_position_error_m", c->max_position_error},
        {"max_rotation_error_rad", c->max_rotation_error},
        {"time_us", to_json(c->time_us)},
        {"iterations", to_json(c->iterations)}};
  }
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    if (!out) throw Error("cannot write " + json_path);
    out << js.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
  }
  const bool all = rep.near_seed.solved == st.n && rep.home_seed.solved == st.n;
  if (!all) trackpick::app::exit_code() = 3;
}

const trackpick::app::CommandRegistrar reg(100, [](CLI::App& root) {
  static RobotArgs info_args, ik_args, bench_args;
  static std::vector<double> pose, seed;
  static IkEvalSettings st;
  static std::string json_path;

  auto* robot = root.add_subcommand("robot", "robot model: info");
  robot->require_subcommand(1);
  auto* info = robot->add_subcommand("info", "print joints, limits, D-H or URDF frames, reach");
  add_robot_options(info, info_args);
  info->footer(
      "Examples:\n"
      "  trackpick robot info\n"
      "  trackpick robot info --robot my_arm.urdf --tip tool0");
  info->callback([] { robot_info(info_args); });

  auto* ik = root.add_subcommand("ik", "inverse kinematics of a tool pose (base frame)");
  add_robot_options(ik, ik_args);
  ik->add_option("--pose", pose, "tool pose: x y z [m], rotation vector rx ry rz [deg]")
      ->required()
      ->expected(6);
  ik->add_option("--from-joints", seed, "start configuration q1..qn [deg] (default: home)")
      ->expected(1, 64);
  trackpick::app::renamed_option(ik, "--seed", "--from-joints (in degrees)");
  ik->footer(
      "Examples:\n"
      "  trackpick ik --pose 0.45 0.0 0.35 180 0 0          # tool down over the belt\n"
      "  trackpick ik --pose 0.40 0.20 0.40 180 0 45 --from-joints 0 30 0 60 0 45 0");
  ik->callback([] { ik_command(ik_args, pose, seed); });

  auto* bench = trackpick::app::group(root, "bench", "benchmarks and evaluations");
  bench->require_subcommand(1);
  auto* bik =
      bench->add_subcommand("ik", "IK success rate, error and time on random reachable poses");
  add_robot_options(bik, bench_args);
  bik->add_option("--n", st.n, "number of random poses")->check(CLI::Range(1, 10000000));
  bik->add_option("--seed", st.seed, "sampler seed");
  static double perturbation_deg = st.perturbation * kDeg;
  bik->add_option("--perturbation", perturbation_deg, "near-seed joint offset bound [deg]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  bik->add_option("--json", json_path, "write the figures as JSON to this file");
  bik->footer(
      "Examples:\n"
      "  trackpick bench ik --n 2000 --seed 1\n"
      "  trackpick bench ik --n 10000 --seed 1 --json ik.json");
  bik->callback([] {
    st.perturbation = perturbation_deg / kDeg;
    const RobotModel m = bench_args.load();
    if (m.dof() == 7)
      bench_ik_run<7>(m, st, json_path);
    else
      bench_ik_run<Eigen::Dynamic>(m, st, json_path);
  });
});

}  // namespace
