// bench_control: compute time of the 1 kHz RT cycle of the control core (CartesianMove and
// TrackTarget: OTG + IK + dynamics + joint control + logging, plus the passive safety check),
// and a wall-clock run of the three-thread executive (jitter, overruns, the log read back).
//
//   bench_control [--cycles N]            lockstep figures on the rigid-body arm (default 20000
//                                         cycles per skill): CartesianMove, TrackTarget, and
//                                         JointMove with the tool-speed cap (the cycles that start
//                                         a move: cap planned ahead vs planned on the RT thread),
//                                         and JointMoves on torque- and position-commanded arms
//                                         of 7 (iCeiRA) and 6 joints (UR5e)
//   bench_control --sim [--cycles N]      the same skills on the MuJoCo cell (simcell::SimBackend,
//   lockstep);
//                                         the core's own compute time per cycle from its log
//   bench_control --wall SECONDS          wall-clock executive run (default 60 s): CartesianMove,
//                                         capped JointMove back, 3 s of TrackTarget, stop, again;
//                                         the log is read back and checked for missing sequence
//                                         numbers, and gives the compute time per skill
//
// The plant is the in-test rigid-body arm (tests/control/rigid_arm.hpp); its step is not part
// of the measured cycle in lockstep. In wall-clock mode it runs inside the cycle's write and its
// time is measured there and taken off the per-skill compute figures.
// Exit status 1 when a run ends in a fault or the log misses a cycle.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "rigid_arm.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/stats.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/logger.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/hal/fake_joint_group.hpp"
#include "trackpick/robot/data_path.hpp"
#ifdef TRACKPICK_BENCH_SIM
#include <random>

#include "trackpick/cell/pick_place.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/simcell/sim_backend.hpp"
#endif

namespace tc = trackpick::control;

namespace {

void print(const char* what, const trackpick::Summary& s) {
  std::printf("%-34s n=%zu  mean %.1f  p50 %.1f  p99 %.1f  max %.1f us\n", what, s.n, s.mean, s.p50,
              s.p99, s.max);
}

struct Setup {
  explicit Setup(const std::string& robot_file = trackpick::robot::default_robot_path())
      : model(trackpick::robot::load_robot(robot_file)),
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

// JointMoves with the tool-speed cap (0.5 m/s, as PickPlace sets it) back and forth between the
// settled home and a far configuration. Started while the core holds, the cap is planned in
// ControlCore::start() (application thread); preempting a moving skill, start() plans it on the
// RT thread. Returns the faults of both runs.
std::uint32_t joint_move_cap(int cycles) {
  std::uint32_t faults = 0;
  for (const bool preempt : {false, true}) {
    Setup s;
    std::vector<double> rt, pas, start_us;
    timed(s, 100, rt, pas, {});
    rt.clear();
    pas.clear();
    tc::JointVector far;
    far << 0.6, 0.5, -0.4, 1.2, 0.5, -0.3, 0.8;
    tc::JointMove a(s.limits), b(s.limits);
    (void)a.set_target(far);
    (void)b.set_target(s.arm.q());
    a.set_tool_speed_limit(0.5);
    b.set_tool_speed_limit(0.5);
    bool toggle = false;
    int since = 0, starts = 0, ahead = 0;
    std::vector<int> start_cycles;
    tc::JointMove* last = nullptr;
    timed(s, cycles, rt, pas, [&](int k, std::int64_t) {
      if (last != nullptr && since == 1) ahead += last->cap_planned_ahead() ? 1 : 0;
      ++since;
      if (s.core.core_state() == tc::CoreState::idle || (preempt && since > 400)) {
        tc::JointMove& m = toggle ? b : a;
        if (s.core.start(m)) {
          start_cycles.push_back(k);
          last = &m;
          toggle = !toggle;
          since = 0;
          ++starts;
        }
      }
    });
    for (int k : start_cycles) start_us.push_back(rt[static_cast<std::size_t>(k)]);
    std::printf(
        "JointMove, tool-speed cap 0.5 m/s, %s (faults: %s): %d starts, %d with the cap planned "
        "ahead\n",
        preempt ? "each preempting the moving one after 0.4 s" : "started while holding",
        tc::describe_safety_flags(s.core.faults()).c_str(), starts, ahead);
    print("  RT cycle (read..write)", trackpick::summarize(rt));
    print("  RT cycle that starts the move", trackpick::summarize(start_us));
    faults |= s.core.faults();
  }
  return faults;
}

// The arm's command interface: JointMoves back and forth (0.3 / -0.2 rad on alternate joints),
// for the 7-joint iCeiRA arm and the 6-joint UR5e, commanded in torque (the joint controller's
// torques to the rigid-body arm) and in position (the reference through HalJointIo to a
// FakeJointGroup that follows it exactly). The four runs are interleaved in rounds in this one
// process, so a load change on the machine falls on all of them alike.
struct PositionArm {
  explicit PositionArm(const std::string& robot_file)
      : model(trackpick::robot::load_robot(robot_file)),
        group("fake_arm", model.dof()),
        limits(tc::JointMotionLimits::from_model(model)),
        stop(limits) {
    (void)group.configure();
    (void)group.activate();
    tc::HalJointIoConfig c;
    c.mode = trackpick::hal::CommandMode::kPosition;
    io = std::make_unique<tc::HalJointIo>(group, c);
    core = std::make_unique<tc::ControlCore>(model, tc::default_core_config(model), *io, stop);
    passive = std::make_unique<tc::PassiveSkills>(model, *core);
  }
  trackpick::robot::RobotModel model;
  trackpick::hal::FakeJointGroup group;
  tc::JointMotionLimits limits;
  tc::StopSkill stop;
  std::unique_ptr<tc::HalJointIo> io;
  std::unique_ptr<tc::ControlCore> core;
  std::unique_ptr<tc::PassiveSkills> passive;
};

std::uint32_t command_modes(int cycles) {
  const std::string ur5e = trackpick::robot::data_path("robot/ur5e.urdf");
  const std::string iceira = trackpick::robot::default_robot_path();
  struct Run {
    std::string what;
    std::unique_ptr<Setup> torque;
    std::unique_ptr<PositionArm> position;
    tc::ControlCore* core = nullptr;
    tc::PassiveSkills* passive = nullptr;
    std::unique_ptr<tc::JointMove> out, back;
    bool toggle = false;
    std::uint64_t seq = 0;
    std::vector<double> rt;
  };
  std::vector<Run> runs(4);
  for (int r = 0; r < 4; ++r) {
    Run& x = runs[static_cast<std::size_t>(r)];
    const bool six = r >= 2, torque = r % 2 == 0;
    const std::string& file = six ? ur5e : iceira;
    const tc::JointMotionLimits* limits = nullptr;
    if (torque) {
      x.torque = std::make_unique<Setup>(file);
      x.core = &x.torque->core;
      x.passive = &x.torque->passive;
      limits = &x.torque->limits;
    } else {
      x.position = std::make_unique<PositionArm>(file);
      x.core = x.position->core.get();
      x.passive = x.position->passive.get();
      limits = &x.position->limits;
    }
    const int n = six ? 6 : 7;
    x.what = std::string(torque ? "torque" : "position") + "-commanded, " + std::to_string(n) +
             " joints (" + (six ? "UR5e" : "iCeiRA") + ")";
    tc::JointVector from = tc::JointVector::Zero();
    if (torque)
      for (int i = 0; i < n; ++i) from[i] = x.torque->model.home[i];
    tc::JointVector to = from;
    for (int i = 0; i < n; ++i) to[i] += i % 2 == 0 ? 0.3 : -0.2;
    x.out = std::make_unique<tc::JointMove>(*limits);
    x.back = std::make_unique<tc::JointMove>(*limits);
    (void)x.out->set_target(to);
    (void)x.back->set_target(from);
  }
  auto step = [](Run& x, int n_cycles, bool keep) {
    for (int k = 0; k < n_cycles; ++k) {
      tc::CycleTiming t;
      t.seq = x.seq++;
      t.t_ns = static_cast<std::int64_t>(t.seq) * tc::kPeriodNs;
      if (x.core->core_state() == tc::CoreState::idle) {
        (void)x.core->start(x.toggle ? *x.back : *x.out);
        x.toggle = !x.toggle;
      }
      const std::int64_t a = trackpick::monotonic_ns();
      x.core->rt_cycle(t);
      const std::int64_t b = trackpick::monotonic_ns();
      x.passive->passive_tick(t.t_ns);
      if (x.torque) x.torque->arm.advance(tc::kPeriodNs);
      if (keep) x.rt.push_back(1e-3 * static_cast<double>(b - a));
    }
  };
  for (Run& x : runs) step(x, 100, false);  // settle
  constexpr int kRounds = 8;
  for (int round = 0; round < kRounds; ++round)
    for (Run& x : runs) step(x, std::max(1, cycles / kRounds), true);
  std::uint32_t faults = 0;
  std::printf("JointMove back and forth by command interface (interleaved in %d rounds):\n",
              kRounds);
  for (Run& x : runs) {
    std::printf("  %s (faults: %s)\n", x.what.c_str(),
                tc::describe_safety_flags(x.core->faults()).c_str());
    print("    RT cycle (read..write)", trackpick::summarize(x.rt));
    faults |= x.core->faults();
  }
  return faults;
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
  std::printf("CartesianMove (%s faults: %s)\n", toggle ? "moving," : "",
              tc::describe_safety_flags(s.core.faults()).c_str());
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
  timed(t, cycles, rt, pas, [&](int k, std::int64_t t_ns) {
    if (k % 33 == 0) track.post_target(tc::test::reversing_target(S0, k, t_ns));
  });
  std::printf("TrackTarget 0.3 m/s, 30 Hz (faults: %s)\n",
              tc::describe_safety_flags(t.core.faults()).c_str());
  if (t.core.faults() != 0) {
    const tc::SafetyReport r = t.core.last_fault_report();
    std::printf("  fault report: %s, joint %d, value %.4f, limit %.4f\n",
                tc::describe_safety_flags(r.flags).c_str(), r.joint, r.value, r.limit);
  }
  print("  RT cycle (read..write, IK)", trackpick::summarize(rt));
  print("  passive safety tick", trackpick::summarize(pas));
  const std::uint32_t faults =
      s.core.faults() | t.core.faults() | joint_move_cap(cycles) | command_modes(cycles);
  return faults == 0 ? 0 : 1;
}

// plant stepped inside the cycle for the wall-clock run; the time of every step is kept (one
// write per cycle: entry k is cycle k's) to take it off the core's compute time
class SteppedArm final : public tc::JointIo {
 public:
  SteppedArm(tc::test::RigidArm& arm, std::size_t cycles) : arm_(arm), step_ns_(cycles, 0) {}
  bool read(std::int64_t t, double p, tc::JointSample& out) noexcept override {
    return arm_.read(t, p, out);
  }
  bool write(std::int64_t t, double p, const tc::JointVector& tau) noexcept override {
    const std::int64_t a = trackpick::monotonic_ns();
    const bool ok = arm_.write(t, p, tau);
    arm_.advance(tc::kPeriodNs);
    if (n_ < step_ns_.size()) step_ns_[n_] = trackpick::monotonic_ns() - a;
    ++n_;
    return ok;
  }
  // plant step of cycle k [ns] (0 past the preallocated range)
  std::int64_t step_ns(std::uint64_t k) const noexcept {
    return k < step_ns_.size() ? step_ns_[k] : 0;
  }

 private:
  tc::test::RigidArm& arm_;
  std::vector<std::int64_t> step_ns_;
  std::size_t n_ = 0;
};

int wall(double seconds) {
  auto model = trackpick::robot::load_robot(trackpick::robot::default_robot_path());
  auto cfg = tc::load_core_config(model, trackpick::robot::data_path("control/safety.yaml"));
  tc::test::RigidArm arm(model);
  SteppedArm io(arm, static_cast<std::size_t>(seconds * 1000 * 1.1) + 10'000);
  auto limits = tc::JointMotionLimits::from_model(model);
  tc::StopSkill stop(limits);
  const std::string path = "/tmp/trackpick_bench_control.bin";
  tc::Logger log(path);
  tc::ControlCore core(model, cfg, io, stop, &log);
  tc::PassiveSkills passive(model, core);
  tc::ExecutiveConfig ec;  // SCHED_FIFO + mlockall requested (warned and best effort if refused)
  tc::Executive exec(core, &passive, &log, ec);
  // a round: CartesianMove (OTG + IK every cycle) to a pose 0.29 m away, JointMove back with the
  // tool-speed cap, TrackTarget of a target going back and forth at 0.3 m/s (posted at 30 Hz)
  // for 3 s, controlled stop
  const trackpick::Pose T0 = tc::ArmKinematics(model).tool_at(arm.q());
  const tc::JointVector q0 = arm.q();
  trackpick::Pose P1 = T0;
  P1.translation() += Eigen::Vector3d(-0.15, -0.20, 0.15);
  tc::CartesianMove out(limits);
  tc::JointMove back(limits);
  tc::TrackTarget track(limits);
  (void)out.set_target(P1);
  (void)back.set_target(q0);
  back.set_tool_speed_limit(0.5);
  const Eigen::Vector3d rv = trackpick::rotation_vector(T0.linear());
  const std::int64_t t0 = trackpick::monotonic_ns();  // ~ the core's clock origin
  exec.start();
  int phase = 2;  // the last one started
  int rounds = 0, backs = 0, ahead = 0;
  bool tracking = false;
  double track_start = 0, last_post = -1;
  const trackpick::Stopwatch sw;
  while (sw.seconds() < seconds && core.core_state() != tc::CoreState::fault) {
    const double now = sw.seconds();
    if (tracking) {
      if (now - track_start < 3.0) {
        if (now - last_post >= 1.0 / 30) {
          const double tt = now - track_start, ph = std::fmod(tt, 1.0);
          const double dir = (static_cast<int>(tt) % 2 == 0) ? -1.0 : 1.0;
          tc::TrackTargetMsg m;
          m.stamp_ns = trackpick::monotonic_ns() - t0;
          const Eigen::Vector3d p =
              T0.translation() + Eigen::Vector3d(dir < 0 ? -0.3 * ph : -0.3 + 0.3 * ph, 0, 0.1);
          for (int i = 0; i < 3; ++i) {
            m.position[i] = p[i];
            m.rotvec[i] = rv[i];
          }
          m.velocity[0] = 0.3 * dir;
          track.post_target(m);
          last_post = now;
        }
      } else {
        core.request_stop();
        tracking = false;
      }
    } else if (core.core_state() == tc::CoreState::idle) {
      if (phase == 1) {  // `back` finished: safe to read
        ++backs;
        ahead += back.cap_planned_ahead() ? 1 : 0;
      }
      phase = (phase + 1) % 3;
      if (phase == 0) {
        (void)core.start(out);
        ++rounds;
      } else if (phase == 1) {
        (void)core.start(back);
      } else {
        (void)core.start(track);
        tracking = true;
        track_start = now;
        last_post = -1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(tracking ? 5 : 10));
  }
  exec.stop();
  const auto& st = exec.stats();
  std::printf(
      "wall-clock executive %.1f s: SCHED_FIFO %s, mlockall %s; %d rounds, %d capped JointMoves "
      "done, %d of "
      "them with the cap planned ahead\n",
      seconds, exec.realtime_status().fifo ? "yes" : "no",
      exec.realtime_status().memory_locked ? "yes" : "no", rounds, backs, ahead);
  std::printf(
      "  cycles %llu, overruns %llu, skipped periods %llu, max consecutive overruns %u\n",
      static_cast<unsigned long long>(st.cycles()), static_cast<unsigned long long>(st.overruns()),
      static_cast<unsigned long long>(st.skipped_periods()), exec.max_consecutive_overruns());
  print("  wake-up jitter", st.jitter_us());
  print("  cycle compute (incl. plant step)", st.compute_us());
  std::printf("  log: %llu records written, %llu dropped, %llu sequence gaps; core faults: %s\n",
              static_cast<unsigned long long>(log.written()),
              static_cast<unsigned long long>(log.dropped()),
              static_cast<unsigned long long>(log.sequence_gaps()),
              tc::describe_safety_flags(core.faults()).c_str());
  // read the file back: every cycle run is there, in order. Record k carries the compute time of
  // cycle k-1 (read devices .. publish, plant step included: taken off with its own timing)
  std::uint64_t expect = 0, missing = 0;
  std::vector<double> all_us, cart_us, jm_us, jm_start_us, trk_us;
  all_us.reserve(static_cast<std::size_t>(st.cycles()));
  std::uint32_t prev_skill = 0, prev_prev_skill = 0;
  const auto jm_id = static_cast<std::uint32_t>(tc::SkillId::joint_move);
  const auto info = tc::read_log(path, [&](const unsigned char* p) {
    const tc::LogRecord r = tc::decode_record(p);
    if (r.seq != expect) missing += r.seq > expect ? r.seq - expect : 1;
    expect = r.seq + 1;
    if (r.seq > 0) {
      const double us = 1e-3 * static_cast<double>(static_cast<std::int64_t>(r.compute_ns) -
                                                   io.step_ns(r.seq - 1));
      all_us.push_back(us);
      if (prev_skill == static_cast<std::uint32_t>(tc::SkillId::cartesian_move))
        cart_us.push_back(us);
      if (prev_skill == static_cast<std::uint32_t>(tc::SkillId::track_target)) trk_us.push_back(us);
      if (prev_skill == jm_id) (prev_prev_skill == jm_id ? jm_us : jm_start_us).push_back(us);
    }
    prev_prev_skill = prev_skill;
    prev_skill = r.skill_id;
  });
  std::printf(
      "  log read back: %llu records (executive ran %llu cycles), %llu missing sequence numbers, "
      "trailer %s\n",
      static_cast<unsigned long long>(info.records), static_cast<unsigned long long>(st.cycles()),
      static_cast<unsigned long long>(missing), info.has_trailer ? "present" : "MISSING");
  std::printf(
      "  core compute per cycle from the log, plant step taken off (read devices .. publish):\n");
  print("    every cycle", trackpick::summarize(all_us));
  print("    CartesianMove", trackpick::summarize(cart_us));
  print("    TrackTarget", trackpick::summarize(trk_us));
  print("    JointMove (capped)", trackpick::summarize(jm_us));
  print("    the cycle that starts a JointMove", trackpick::summarize(jm_start_us));
  std::filesystem::remove(path);
  return missing == 0 && info.records == st.cycles() && info.has_trailer && core.faults() == 0 ? 0
                                                                                               : 1;
}

#ifdef TRACKPICK_BENCH_SIM
// The skills on the MuJoCo cell in lockstep; the core's compute time per cycle (read devices ..
// write devices, without the physics step) from its control log, by skill.
int sim_bench(int cycles) {
  namespace cell = trackpick::cell;
  const std::string cell_file = trackpick::model::default_data_dir() + "/cell.yaml";
  trackpick::model::CellConfig c = trackpick::model::load_cell_config(cell_file);
  c.spawner.enabled = false;
  c.conveyor.start_running = false;
  trackpick::simcell::SimBackendOptions o;
  o.cameras = false;
  o.out_dir = (std::filesystem::temp_directory_path() / "trackpick_bench_control_sim").string();
  std::string log_path;
  std::uint32_t faults = 0;
  {
    trackpick::simcell::SimBackend b(c, o);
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
    faults = b.core().faults();
    std::printf("MuJoCo cell, lockstep: faults %s, real-time factor %.2f\n",
                tc::describe_safety_flags(faults).c_str(), b.real_time_factor());
    if (faults != 0) {
      const tc::SafetyReport r = b.core().last_fault_report();
      std::printf("  fault report: %s, joint %d, value %.4f, limit %.4f\n",
                  tc::describe_safety_flags(r.flags).c_str(), r.joint, r.value, r.limit);
    }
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
      if (prev_skill == static_cast<std::uint32_t>(tc::SkillId::cartesian_move))
        cart.push_back(1e-3 * r.compute_ns);
      if (prev_skill == static_cast<std::uint32_t>(tc::SkillId::track_target))
        trk.push_back(1e-3 * r.compute_ns);
    }
    first = false;
    prev_skill = r.skill_id;
  });
  print("  RT cycle, CartesianMove", trackpick::summarize(cart));
  print("  RT cycle, TrackTarget", trackpick::summarize(trk));
  std::filesystem::remove_all(o.out_dir);
  return faults == 0 ? 0 : 1;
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
