// `trackpick otg solve`: solves OTG problems read from stdin, one per line (see issue #3).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/stats.hpp"
#include "trackpick/motion/otg.hpp"
#include "trackpick/motion/otg_row.hpp"

namespace {

using namespace trackpick::motion;

struct Options {
  std::string sync = "time";
  std::string interface = "position";
  bool verify = false;
  bool time = false;
};

// integrates the output at 1 ms and checks limits (after any brake prefix) and the final state
std::string verify(const OtgInput<0>& start, const Options& o, const Trajectory<0>& traj) {
  Otg<0> otg(start.dofs(), 0.001);
  OtgInput<0> in = start;
  OtgOutput<0> out(start.dofs());
  double brake = 0.0;
  for (std::size_t i = 0; i < start.dofs(); ++i) {
    const Profile& p = traj.profile(i);
    double tb = 0.0;
    for (std::size_t k = 0; k < p.n_brake; ++k) tb += p.t[k];
    brake = std::max(brake, tb);
  }
  const bool pos = o.interface == "position";
  Result r = Result::Working;
  long cycles = 0;
  char buf[256];
  while ((r = otg.update(in, out)) == Result::Working) {
    if (++cycles > 100000000L) return "no end after 1e8 cycles";
    if (out.time > brake + 1e-9) {
      for (std::size_t i = 0; i < in.dofs(); ++i) {
        const double vt = 1e-12 * std::max(1.0, in.max_velocity[i]);
        const double at = 1e-12 * std::max(1.0, in.max_acceleration[i]);
        if ((pos && std::abs(out.new_velocity[i]) > in.max_velocity[i] + vt) ||
            std::abs(out.new_acceleration[i]) > in.max_acceleration[i] + at ||
            std::abs(out.new_jerk[i]) > in.max_jerk[i] * (1 + 1e-12)) {
          std::snprintf(buf, sizeof buf, "dof %zu exceeds a limit at t=%.6f (v=%.9g a=%.9g j=%.9g)",
                        i, out.time, out.new_velocity[i], out.new_acceleration[i], out.new_jerk[i]);
          return buf;
        }
      }
    }
    out.pass_to_input(in);
  }
  if (is_error(r)) return std::string("update failed: ") + to_string(r);
  // the last cycle may end up to one period after the duration; past it the motion continues
  // with the target velocity and acceleration, so compare against the target state moved on
  const double over = std::max(0.0, out.time - traj.duration());
  for (std::size_t i = 0; i < in.dofs(); ++i) {
    const double vt = start.target_velocity[i], at = start.target_acceleration[i];
    const double ep =
        out.new_position[i] - (start.target_position[i] + vt * over + 0.5 * at * over * over);
    const double ev = out.new_velocity[i] - (vt + at * over);
    const double ea = out.new_acceleration[i] - at;
    if ((pos && std::abs(ep) > 1e-8 * std::max(1.0, std::abs(start.target_position[i]))) ||
        std::abs(ev) > 1e-8 * std::max(1.0, std::abs(start.target_velocity[i])) ||
        std::abs(ea) > 1e-10 * std::max(1.0, std::abs(start.target_acceleration[i]))) {
      std::snprintf(buf, sizeof buf, "dof %zu final state off by p %.3g v %.3g a %.3g", i, ep, ev,
                    ea);
      return buf;
    }
  }
  return "";
}

void solve(const Options& o) {
  Synchronization sync = Synchronization::Time;
  if (o.sync == "phase") sync = Synchronization::Phase;
  if (o.sync == "none") sync = Synchronization::None;
  const Interface itf = o.interface == "velocity" ? Interface::Velocity : Interface::Position;
  std::map<std::size_t, std::unique_ptr<Otg<0>>> otgs;  // one per DoF count (allocates once)
  std::vector<double> micros, vals;
  std::string line;
  long lineno = 0, bad = 0, failed = 0;
  while (std::getline(std::cin, line)) {
    ++lineno;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    std::size_t dof = 0;
    const std::string perr = parse_otg_row(line, dof, vals);
    if (!perr.empty()) {
      std::fprintf(stderr, "line %ld: malformed: %s\n", lineno, perr.c_str());
      std::printf("nan,%d\n", static_cast<int>(Result::ErrorInvalidInput));
      ++bad;
      continue;
    }
    auto& otg = otgs[dof];
    if (!otg) otg = std::make_unique<Otg<0>>(dof, 0.001);
    OtgInput<0> in(dof);
    otg_input_from_row(vals, in);
    in.synchronization = sync;
    in.control_interface = itf;
    Trajectory<0> traj(dof);
    OtgError err;
    const trackpick::Stopwatch sw;
    const Result r = otg->calculate(in, traj, err);
    micros.push_back(sw.micros());
    if (is_error(r)) {
      std::printf("nan,%d\n", static_cast<int>(r));
      if (r == Result::ErrorInvalidInput) {
        std::fprintf(stderr, "line %ld: invalid input: dof %d field %s\n", lineno, err.dof,
                     to_string(err.field));
      } else {
        std::fprintf(stderr, "line %ld: %s (dof %d)\n", lineno, to_string(r), err.dof);
      }
      continue;
    }
    std::printf("%.9f,0\n", traj.duration());
    if (o.verify) {
      const std::string v = verify(in, o, traj);
      if (!v.empty()) {
        std::fprintf(stderr, "line %ld: verify failed: %s\n", lineno, v.c_str());
        ++failed;
      }
    }
  }
  std::fflush(stdout);
  if (o.time && !micros.empty()) {
    const trackpick::Summary s = trackpick::summarize(micros);
    std::fprintf(stderr, "calc time [us] over %zu calls: mean %.2f p50 %.2f p99 %.2f max %.2f\n",
                 s.n, s.mean, s.p50, s.p99, s.max);
  }
  if (o.verify) std::fprintf(stderr, "verify: %ld failure(s)\n", failed);
  if (bad > 0 || failed > 0) trackpick::app::exit_code() = 1;
}

const trackpick::app::CommandRegistrar reg(300, [](CLI::App& root) {
  auto* otg = root.add_subcommand("otg", "online trajectory generator tools");
  otg->require_subcommand(1);
  auto* s = otg->add_subcommand(
      "solve",
      "solve problems from stdin: 'dof, then per DoF p0,v0,a0,pt,vt,at,vmax,amax,jmax' per line;"
      " prints 'duration,code'");
  auto opt = std::make_shared<Options>();
  s->add_option("--sync", opt->sync, "synchronization")
      ->check(CLI::IsMember({"time", "phase", "none"}));
  s->add_option("--interface", opt->interface, "control interface")
      ->check(CLI::IsMember({"position", "velocity"}));
  s->add_flag("--verify", opt->verify, "integrate at 1 ms and check the final state and limits");
  s->add_flag("--time", opt->time, "print calculation time statistics on stderr");
  s->footer(
      "Examples:\n"
      "  echo '1,0,0,0,1,0,0,1,2,20' | trackpick otg solve --verify\n"
      "  trackpick otg solve --sync time --time < problems.csv");
  s->callback([opt] { solve(*opt); });
});

}  // namespace
