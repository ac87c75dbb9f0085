// bench_control: compute time of the 1 kHz RT cycle of the control core (CartesianMove and
// TrackTarget: OTG + IK + dynamics + joint control + logging, plus the passive safety check),
// and a wall-clock run of the three-thread executive (jitter, overruns, the log read back).
//
//   bench_control [--cycles N]            lockstep figures on the rigid-body arm (default 20000
//                                         cycles per skill)
//   bench_control --sim [--cycles N]      the same skills on the MuJoCo cell (SimBackend, lockstep);
//                                         the core's own compute time per cycle from its log
//   bench_control --wall SECONDS          wall-clock executive run (default 60 s) of CartesianMoves
//                                         back and forth; the log is read back and checked for
//                                         missing sequence numbers
//
// The plant is the in-test rigid-body arm (tests/control/rigid_arm.hpp); its step is not part
// of the measured cycle in lockstep. In wall-clock mode it runs inside the cycle's write.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "rigid_arm.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/stats.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/data_path.hpp"
#ifdef TRACKPICK_BENCH_SIM
#include <random>

#include "trackpick/cell/pick_place.hpp"
#include "trackpick/cell/sim_backend.hpp"
#include "trackpick/sim/cell_config.hpp"
#endif

namespace tc = trackpick::control;

namespace {

void print(const char* what, const trackpick::Summary& s) {
  std::printf("%-34s n=%zu  mean %.1f  p50 %.1f  p99 %.1f  max %.1f us\n", what, s.n, s.mean, s.p50, s.p99, s.max);
}

struct Setup {
  Setup()
      : model(trackpick::robot::load_robot(trackpick::robot::default_robot_path())),
        cfg(tc::load_core_config(model, trackpick::robot::data_path("control/safety.yaml"))),
        arm(model),
        limits(tc::JointMotionLimits::from_model(model)),
        stop(limits),
        core(model, cfg, arm, stop),
        passive(model, core) {}
  trackpick::robot::RobotModel model;
  tc::ControlCoreConfig cfg;
  tc::test::RigidArm arm;
  tc::JointMotionLimits limits;
  tc::StopSkill stop;
  tc::ControlCore core;
  tc::PassiveSkills passive;
};

// run `cycles` lockstep cycles timing rt_cycle and passive_tick separately
void timed(Setup& s, int cycles, std::vector<double>& rt_us, std::vector<double>& passive_us,
           const std::function<void(int, std::int64_t)>& each) {
  for (int k = 0; k < cycles; ++k) {
    tc::CycleTiming t;
    static std::uint64_t seq = 0;
    t.seq = seq++;
    t.t_ns = static_cast<std::int64_t>(t.seq) * tc::kPeriodNs;
    if (each) each(k, t.t_ns);
    const std::int64_t a = trackpick::monotonic_ns();
    s.core.rt_cycle(t);
    const std::int64_t b = trackpick::monotonic_ns();
    s.passive.passive_tick(t.t_ns);
    const std::int64_t c = trackpick::monotonic_ns();
    s.arm.advance(tc::kPeriodNs);
    rt_us.push_back(1e-3 * static_cast<double>(b - a));
    passive_us.push_back(1e-3 * static_cast<double>(c - b));
  }
}

int lockstep(int cycles) {
  Setup s;
  std::vector<double> rt, pas;
  timed(s, 100, rt, pas, {});  // settle
  const trackpick::Pose T0 = s.core.rt_kinematics().tool_at(s.arm.q());
  // CartesianMove back and forth between the start pose and one 0.29 m away
  rt.clear();
  pas.clear();
  tc::CartesianMove a(s.limits), b(s.limits);
  trackpick::Pose P1 = T0, P2 = T0;
  P1.translation() += Eigen::Vector3d(-0.15, -0.20, 0.15);
  (void)a.set_target(P1);
  (void)b.set_target(P2);
  bool toggle = false;
  timed(s, cycles, rt, pas, [&](int, std::int64_t) {
    if (s.core.core_state() == tc::CoreState::idle) {
      (void)s.core.start(toggle ? b : a);
      toggle = !toggle;
    }
  });
  std::printf("CartesianMove (%s faults: %s)\n", toggle ? "moving," : "", tc::describe_safety_flags(s.core.faults()).c_str());
  print("  RT cycle (read..write, IK)", trackpick::summarize(rt));
  print("  passive safety tick", trackpick::summarize(pas));
  // TrackTarget: a target moving at 0.3 m/s, posted at 30 Hz
  Setup t;
  rt.clear();
  pas.clear();
  timed(t, 100, rt, pas, {});
  rt.clear();
  pas.clear();
  tc::TrackTarget track(t.limits);
  (void)t.core.start(track);
  const trackpick::Pose S0 = t.core.rt_kinematics().tool_at(t.arm.q());
  const Eigen::Vector3d rv = trackpick::rotation_vector(S0.linear());
  timed(t, cycles, rt, pas, [&](int k, std::int64_t t_ns) {
    if (k % 33 != 0) return;
    const double phase = std::fmod(1e-3 * k, 1.0);  // back and forth every second
    const double dir = (static_cast<int>(1e-3 * k) % 2 == 0) ? -1.0 : 1.0;
    tc::TrackTargetMsg m;
    m.stamp_ns = t_ns;
    const Eigen::Vector3d p = S0.translation() + Eigen::Vector3d(dir < 0 ? -0.3 * phase : -0.3 + 0.3 * phase, 0, 0.1);
    for (int i = 0; i < 3; ++i) {
      m.position[i] = p[i];
      m.rotvec[i] = rv[i];
    }
    m.velocity[0] = 0.3 * dir;
    track.post_target(m);
  });
  std::printf("TrackTarget 0.3 m/s, 30 Hz (faults: %s)\n", tc::describe_safety_flags(t.core.faults()).c_str());
  print("  RT cycle (read..write, IK)", trackpick::summarize(rt));
  print("  passive safety tick", trackpick::summarize(pas));
  return 0;
}

// plant stepped inside the cycle for the wall-clock run
class SteppedArm final : public tc::JointIo {
 public:
  explicit SteppedArm(tc::test::RigidArm& arm) : arm_(arm) {}
  bool read(std::int64_t t, double p, tc::JointSample& out) noexcept override { return arm_.read(t, p, out); }
  bool write(std::int64_t t, double p, const tc::JointVector& tau) noexcept override {
    const bool ok = arm_.write(t, p, tau);
    arm_.advance(tc::kPeriodNs);
    return ok;
  }

 private:
  tc::test::RigidArm& arm_;
};

int wall(double seconds) {
  auto model = trackpick::robot::load_robot(trackpick::robot::default_robot_path());
  auto cfg = tc::load_core_config(model, trackpick::robot::data_path("control/safety.yaml"));
  tc::test::RigidArm arm(model);
  SteppedArm io(arm);
  auto limits = tc::JointMotionLimits::from_model(model);
  tc::StopSkill stop(limits);
  const std::string path = "/tmp/trackpick_bench_control.bin";
  tc::Logger log(path);
  tc::ControlCore core(model, cfg, io, stop, &log);
  tc::PassiveSkills passive(model, core);
  tc::ExecutiveConfig ec;  // SCHED_FIFO + mlockall requested (warned and best effort if refused)
  tc::Executive exec(core, &passive, &log, ec);
  // CartesianMoves (OTG + IK every cycle) back and forth between the start pose and one 0.29 m away
  const trackpick::Pose T0 = tc::ArmKinematics(model).tool_at(arm.q());
  trackpick::Pose P1 = T0;
  P1.translation() += Eigen::Vector3d(-0.15, -0.20, 0.15);
  tc::CartesianMove a(limits), b(limits);
  (void)a.set_target(P1);
  (void)b.set_target(T0);
  exec.start();
  bool toggle = false;
  const trackpick::Stopwatch sw;
  while (sw.seconds() < seconds) {
    if (core.core_state() == tc::CoreState::idle) {
      (void)core.start(toggle ? b : a);
      toggle = !toggle;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  exec.stop();
  const auto& st = exec.stats();
  std::printf("wall-clock executive %.1f s: SCHED_FIFO %s, mlockall %s\n", seconds,
              exec.realtime_status().fifo ? "yes" : "no", exec.realtime_status().memory_locked ? "yes" : "no");
  std::printf("  cycles %llu, overruns %llu, skipped periods %llu, max consecutive overruns %u\n",
              static_cast<unsigned long long>(st.cycles()), static_cast<unsigned long long>(st.overruns()),
              static_cast<unsigned long long>(st.skipped_periods()), exec.max_consecutive_overruns());
  print("  wake-up jitter", st.jitter_us());
  print("  cycle compute (incl. plant step)", st.compute_us());
  std::printf("  log: %llu records written, %llu dropped, %llu sequence gaps; core faults: %s\n",
              static_cast<unsigned long long>(log.written()), static_cast<unsigned long long>(log.dropped()),
              static_cast<unsigned long long>(log.sequence_gaps()), tc::describe_safety_flags(core.faults()).c_str());
  // read the file back: every cycle run is there, in order
  std::uint64_t expect = 0, missing = 0, moves = 0;
  std::vector<double> core_us;
  core_us.reserve(static_cast<std::size_t>(st.cycles()));
  const auto info = tc::read_log(path, [&](const unsigned char* p) {
    const tc::LogRecord r = tc::decode_record(p);
    if (r.seq != expect) missing += r.seq > expect ? r.seq - expect : 1;
    expect = r.seq + 1;
    moves += r.skill_id == static_cast<std::uint32_t>(tc::SkillId::cartesian_move) ? 1 : 0;
    if (r.seq > 0) core_us.push_back(1e-3 * r.compute_ns);
  });
  std::printf("  log read back: %llu records (executive ran %llu cycles), %llu missing sequence numbers, trailer %s, "
              "%llu cycles in CartesianMove\n",
              static_cast<unsigned long long>(info.records), static_cast<unsigned long long>(st.cycles()),
              static_cast<unsigned long long>(missing), info.has_trailer ? "present" : "MISSING",
              static_cast<unsigned long long>(moves));
  print("  core compute (from the log)", trackpick::summarize(core_us));
  std::filesystem::remove(path);
  return missing == 0 && info.records == st.cycles() && info.has_trailer ? 0 : 1;
}

#ifdef TRACKPICK_BENCH_SIM
// The skills on the MuJoCo cell in lockstep; the core's compute time per cycle (read devices ..
// write devices, without the physics step) from its control log, by skill.
int sim_bench(int cycles) {
  namespace cell = trackpick::cell;
  const std::string cell_file = trackpick::sim::default_data_dir() + "/cell.yaml";
  trackpick::sim::CellConfig c = trackpick::sim::load_cell_config(cell_file);
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  cell::SimBackendOptions o;
  o.cameras = false;
  o.out_dir = (std::filesystem::temp_directory_path() / "trackpick_bench_control_sim").string();
  std::string log_path;
  {
    cell::SimBackend b(c, o);
    b.advance(0.3);
    const auto limits = tc::JointMotionLimits::from_model(b.model());
    const cell::SequenceConfig seq = cell::load_sequence_config(cell_file, b.cell_config());
    tc::ArmKinematics kin(b.model());
    auto tool_down = [&](double x, double y, double z) {
      trackpick::Pose T = trackpick::Pose::Identity();
      T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
      T.translation() = b.T_base_world() * Eigen::Vector3d(x, y, z);
      return T;
    };
    tc::JointVector q0;
    if (!cell::solve_via_point(kin, b.model(), tool_down(-0.30, 0.38, 0.42), seq.initial_q, q0)) {
      std::fprintf(stderr, "no IK for the start pose\n");
      return 1;
    }
    tc::JointMove jm(limits);
    (void)jm.set_target(q0);
    (void)b.run_skill(jm, 10);
    // CartesianMoves along the belt and back until `cycles` cycles passed
    const double t_end = b.time_s() + 1e-3 * cycles;
    bool there = false;
    while (b.time_s() < t_end) {
      tc::CartesianMove mv(limits);
      (void)mv.set_target(there ? tool_down(-0.30, 0.38, 0.42) : tool_down(0.20, 0.38, 0.36));
      (void)b.run_skill(mv, 10);
      there = !there;
    }
    // TrackTarget: 0.3 m/s back and forth along the belt, 30 Hz with 30 % dropped
    tc::TrackTarget track(limits);
    (void)b.core().start(track);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> uni(0, 1);
    const Eigen::Vector3d rv = trackpick::rotation_vector(tool_down(0, 0, 0).linear());
    for (int k = 0; k < cycles; ++k) {
      if (k % 33 == 0 && uni(rng) >= 0.3) {
        const double t = 1e-3 * k, phase = std::fmod(t, 1.6);
        const double dir = (static_cast<int>(t / 1.6) % 2 == 0) ? 1.0 : -1.0;
        const double x = dir > 0 ? -0.30 + 0.3 * phase : 0.18 - 0.3 * phase;
        const trackpick::Pose T = tool_down(x, 0.38, 0.42);
        tc::TrackTargetMsg m;
        m.stamp_ns = std::llround(b.time_s() * 1e9);
        const Eigen::Vector3d v = b.T_base_world().linear() * Eigen::Vector3d(0.3 * dir, 0, 0);
        for (int i = 0; i < 3; ++i) {
          m.position[i] = T.translation()[i];
          m.rotvec[i] = rv[i];
          m.velocity[i] = v[i];
        }
        track.post_target(m);
      }
      b.advance(0.001);
    }
    b.core().request_stop();
    b.advance(0.5);
    std::printf("MuJoCo cell, lockstep: faults %s, real-time factor %.2f\n", tc::describe_safety_flags(b.core().faults()).c_str(),
                b.real_time_factor());
    log_path = b.control_log_path();
    b.finish();
  }
  // record k carries the compute time of cycle k-1: attribute it to that cycle's skill
  std::vector<double> cart, trk;
  std::uint32_t prev_skill = 0;
  bool first = true;
  tc::read_log(log_path, [&](const unsigned char* p) {
    const tc::LogRecord r = tc::decode_record(p);
    if (!first) {
      if (prev_skill == static_cast<std::uint32_t>(tc::SkillId::cartesian_move)) cart.push_back(1e-3 * r.compute_ns);
      if (prev_skill == static_cast<std::uint32_t>(tc::SkillId::track_target)) trk.push_back(1e-3 * r.compute_ns);
    }
    first = false;
    prev_skill = r.skill_id;
  });
  print("  RT cycle, CartesianMove", trackpick::summarize(cart));
  print("  RT cycle, TrackTarget", trackpick::summarize(trk));
  std::filesystem::remove_all(o.out_dir);
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  int cycles = 20000;
  bool sim = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--cycles") == 0 && i + 1 < argc) {
      cycles = std::stoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--sim") == 0) {
      sim = true;
    } else if (std::strcmp(argv[i], "--wall") == 0) {
      const double s = (i + 1 < argc) ? std::stod(argv[i + 1]) : 60.0;
      return wall(s);
    } else {
      std::fprintf(stderr, "usage: bench_control [--sim] [--cycles N] | [--wall SECONDS]\n");
      return 2;
    }
  }
  if (sim) {
#ifdef TRACKPICK_BENCH_SIM
    return sim_bench(cycles);
#else
    std::fprintf(stderr, "bench_control: built without the cell layer (--sim unavailable)\n");
    return 2;
#endif
  }
  return lockstep(cycles);
}
