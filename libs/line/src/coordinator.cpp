#include "trackpick/line/coordinator.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "trackpick/common/error.hpp"
#include "trackpick/common/stats.hpp"
#include "trackpick/line/section_link.hpp"

namespace trackpick::line {

std::vector<dds::LinePart> make_infeed(const InfeedConfig& f, const LineGeometry& g) {
  if (f.types.empty()) throw Error("line infeed: no part types to feed");
  if (!(f.spacing_min_m > 0) || f.spacing_max_m < f.spacing_min_m)
    throw Error(
        fmt::format("line infeed: spacing {}:{} m (positive, the maximum not below the "
                    "minimum)",
                    f.spacing_min_m, f.spacing_max_m));
  if (!(g.belt_speed_mps > 0)) throw Error("line infeed: the belt speed must be positive");
  std::mt19937_64 rng(f.seed);
  std::vector<std::size_t> bag;
  std::size_t bag_pos = 0;
  std::vector<dds::LinePart> out;
  double t_entry = f.first_entry_s;
  for (int i = 0; i < f.parts; ++i) {
    if (bag_pos >= bag.size()) {  // shuffled rounds: each type once per round
      bag.resize(f.types.size());
      for (std::size_t k = 0; k < bag.size(); ++k) bag[k] = k;
      std::shuffle(bag.begin(), bag.end(), rng);
      bag_pos = 0;
    }
    const FeedType& type = f.types[bag[bag_pos++]];
    dds::LinePart p;
    p.part = i + 1;
    p.type = type.name;
    p.lateral_m =
        std::uniform_real_distribution<double>(-f.lateral_offset_m, f.lateral_offset_m)(rng);
    p.yaw_rad = std::uniform_real_distribution<double>(-f.yaw_range_rad, f.yaw_range_rad)(rng);
    p.stable_pose = std::uniform_int_distribution<int>(0, std::max(type.stable_poses, 1) - 1)(rng);
    p.has_pose = false;
    p.t_s = t_entry - g.lag_s();
    out.push_back(std::move(p));
    t_entry += std::uniform_real_distribution<double>(f.spacing_min_m, f.spacing_max_m)(rng) /
               g.belt_speed_mps;
  }
  return out;
}

namespace {
constexpr double kMatchM = 0.10;  // a report names a known part within this of its u [m]
}

struct Coordinator::Impl {
  CoordinatorConfig cfg;
  dds::LineBus* bus = nullptr;

  // the inbox: the bus's threads queue, the run loop takes
  std::mutex m;
  std::deque<dds::SectionFlow> flows;
  std::deque<dds::RobotStatus> statuses;
  std::deque<dds::PartReport> reports;

  struct Robot {
    RobotRecord r;
    dds::RobotStatus st;
    bool ready = false;
    std::int64_t last_hb_ns = 0;
    int serving_lp = -1;
    double serving_t = 0, free_from = 0;
    double busy_sum = 0;
    int busy_n = 0;
    double cycle(double fallback) const { return busy_n > 0 ? busy_sum / busy_n : fallback; }
  };
  struct Lp {  // a part as the robots named it
    int id = 0;
    double u = 0;
    std::string type;
    int owner = -1;
    bool done = false;
  };
  struct InFlight {
    dds::LinePart from;  // as handed in (its pose relative to the upstream exit line)
    double t_entry = 0;
  };

  std::vector<Robot> robots;
  std::vector<Lp> lps;
  std::vector<dds::LinePart> feed;
  std::map<int, LinePartRecord> rec;
  std::vector<double> progress;                  // per section
  std::vector<std::map<int, InFlight>> inside;   // per section: feed number -> how it came in
  std::map<int, std::string> placed_platform;    // feed number -> platform (truth)
  std::map<int, dds::PartReport> placed_report;  // feed number -> the robot's report of it
  std::map<std::string, std::string> platform_of_type;  // learned from correct placements
  double t_ref = 0, travel_ref = 0;                     // the belt's travel at a recent cell time
  int open = 0;
  bool killed = false;

  int n() const { return cfg.robots; }
  const LineGeometry& g() const { return cfg.geometry; }
  double travel_at(double t) const { return travel_ref + g().belt_speed_mps * (t - t_ref); }
  bool dead(int k) const {
    return k >= 0 && k < n() && !robots[static_cast<std::size_t>(k)].r.alive;
  }

  void publish(const dds::SectionFlow& f) {
    try {
      bus->publish(f);
    } catch (const std::exception& e) {
      spdlog::error("line: relay flow: {}", e.what());
    }
  }
  void publish(const dds::LineAssignment& a) {
    try {
      bus->publish(a);
    } catch (const std::exception& e) {
      spdlog::error("line: assignment: {}", e.what());
    }
  }

  void terminal(int f, const std::string& outcome, const std::string& reason, double t,
                int robot = -1) {
    auto it = rec.find(f);
    if (it == rec.end() || !it->second.outcome.empty()) return;
    it->second.outcome = outcome;
    it->second.reason = reason;
    it->second.done_s = t;
    if (robot >= 0) it->second.robot = robot;
    --open;
  }

  // a placed part is done once its robot reported it (or, the robot stopped, by the platform
  // its type went to before)
  void settle_placed(int f) {
    const auto pl = placed_platform.find(f);
    if (pl == placed_platform.end()) return;
    const auto r = placed_report.find(f);
    if (r != placed_report.end()) {
      const dds::PartReport& rep = r->second;
      terminal(f, rep.outcome, rep.reason, rep.t_s, rep.robot);
      return;
    }
    const LinePartRecord& lr = rec[f];
    const int k = lr.assigned.empty() ? -1 : lr.assigned.back();
    if (k >= 0 && dead(k)) {
      const auto want = platform_of_type.find(lr.type);
      const bool right = want != platform_of_type.end() && want->second == pl->second;
      terminal(f, right ? "placed_correct" : "placed_wrong",
               fmt::format("on {} (robot {} stopped before it reported)", pl->second, k),
               robots[static_cast<std::size_t>(k)].r.stopped_at_s, k);
    }
  }

  double free_at(int k, double t) const {
    const Robot& r = robots[static_cast<std::size_t>(k)];
    const double cycle = r.cycle(cfg.cycle_s);
    double free = std::max(t, r.serving_lp >= 0 ? r.serving_t + cycle : r.free_from);
    const double w0 = k * g().pitch_m + r.st.s_start_m;
    std::vector<double> t_in;
    const double w1 = k * g().pitch_m + r.st.s_exit_m;
    for (const Lp& lp : lps)
      if (lp.owner == k && !lp.done && lp.id != r.serving_lp && lp.u + travel_at(t) < w1)
        t_in.push_back(t + (w0 - (lp.u + travel_at(t))) / g().belt_speed_mps);
    std::sort(t_in.begin(), t_in.end());
    for (double ti : t_in) free = std::max(ti, free) + cycle;
    return free;
  }

  std::vector<RobotView> views(double t) const {
    std::vector<RobotView> v(static_cast<std::size_t>(n()));
    for (int k = 0; k < n(); ++k) {
      const Robot& r = robots[static_cast<std::size_t>(k)];
      RobotView& o = v[static_cast<std::size_t>(k)];
      o.alive = r.r.alive && r.st.state == "running";  // its window known
      o.window_start_m = k * g().pitch_m + r.st.s_start_m;
      o.window_end_m = k * g().pitch_m + r.st.s_exit_m;
      o.free_at_s = free_at(k, t);
    }
    return v;
  }

  void assign(Lp& lp, int first, double t, int reporter, int reporter_local,
              std::int64_t report_ns) {
    const int k =
        choose_robot(views(t), lp.u, travel_at(t), t, g().belt_speed_mps, cfg.reach_s, first);
    lp.owner = k;
    if (k >= 0) ++robots[static_cast<std::size_t>(k)].r.assigned;
    dds::LineAssignment a;
    a.line_part = lp.id;
    a.u_m = lp.u;
    a.type = lp.type;
    a.robot = k;
    a.reporter = reporter;
    a.reporter_local = reporter_local;
    a.report_wall_ns = report_ns;
    publish(a);
  }

  void on_report(const dds::PartReport& r) {
    if (r.robot < 0 || r.robot >= n()) return;
    Robot& rob = robots[static_cast<std::size_t>(r.robot)];
    t_ref = r.t_s;
    if (r.event == "recognized") {
      travel_ref = r.travel_m;
      Lp* best = nullptr;
      double best_d = kMatchM;
      for (Lp& lp : lps)
        if (!lp.done && std::abs(lp.u - r.u_m) < best_d) {
          best_d = std::abs(lp.u - r.u_m);
          best = &lp;
        }
      if (!best) {
        lps.push_back({static_cast<int>(lps.size()), r.u_m, r.type, -1, false});
        best = &lps.back();
      }
      if (best->owner < 0 || dead(best->owner) || best->owner < r.robot) {
        // new, or its robot stopped, or it came past its robot (which then never saw it: its
        // Kinect was busy tracking another part)
        assign(*best, r.robot, r.t_s, r.robot, r.local, r.wall_ns);
      } else {  // known: its robot as assigned (a robot upstream that lets it pass reassigns it)
        publish(dds::LineAssignment{best->id, best->u, best->type, best->owner, r.robot, r.local,
                                    r.wall_ns});
      }
      return;
    }
    if (r.event == "serving") {
      rob.serving_lp = r.line_part;
      rob.serving_t = r.t_s;
      return;
    }
    if (r.event != "finished") return;
    ++rob.r.finished;
    const bool placed = r.outcome == "placed_correct" || r.outcome == "placed_wrong";
    if (r.line_part >= 0 && r.line_part < static_cast<int>(lps.size())) {
      Lp& lp = lps[static_cast<std::size_t>(r.line_part)];
      if (rob.serving_lp == lp.id) {
        if (placed) {
          rob.busy_sum += r.t_s - rob.serving_t;
          ++rob.busy_n;
        }
        rob.serving_lp = -1;
        rob.free_from = r.t_s;
      }
      if (placed || r.outcome == "dropped") {
        lp.done = true;
      } else if (lp.owner == r.robot) {
        // it passed this robot: the robots downstream may take it
        assign(lp, r.robot + 1, r.t_s, -1, -1, 0);
      }
    }
    if (r.true_part >= 0 && rec.count(r.true_part)) {
      LinePartRecord& lr = rec[r.true_part];
      if (lr.assigned.empty() || lr.assigned.back() != r.robot) lr.assigned.push_back(r.robot);
      if (placed) {
        placed_report[r.true_part] = r;
        if (r.outcome == "placed_correct") {
          ++rob.r.placed_correct;
          if (placed_platform.count(r.true_part))
            platform_of_type[lr.type] = placed_platform[r.true_part];
        }
        settle_placed(r.true_part);
      }
    }
  }

  void on_flow(const dds::SectionFlow& f) {
    const int s = f.section;
    if (s < -1 || s >= n()) return;
    if (s >= 0)
      progress[static_cast<std::size_t>(s)] =
          std::max(progress[static_cast<std::size_t>(s)], f.progress_s);
    const double len_s = g().length_m() / g().belt_speed_mps, lag = g().lag_s();
    dds::SectionFlow relay;
    relay.section = s + 1;
    for (const dds::LinePart& e : f.exits) {
      if (s >= 0) inside[static_cast<std::size_t>(s)].erase(e.part);
      if (s == n() - 1) {
        terminal(e.part, "missed", "passed every robot: it left the end of the line", e.t_s);
        continue;
      }
      inside[static_cast<std::size_t>(s + 1)][e.part] = {e, e.t_s + lag};
      if (dead(s + 1)) {
        dds::LinePart out = e;
        out.t_s = e.t_s + lag + len_s;
        relay.exits.push_back(out);
      }
    }
    for (const dds::TruthEvent& ev : f.events) {
      if (!rec.count(ev.part) || s < 0) continue;
      LinePartRecord& lr = rec[ev.part];
      if (ev.event == "held") {
        lr.held_in.insert(s);
      } else if (ev.event == "placed") {
        ++lr.placements;
        inside[static_cast<std::size_t>(s)].erase(ev.part);
        placed_platform[ev.part] = ev.platform;
        settle_placed(ev.part);
      } else if (ev.event == "kept") {
        inside[static_cast<std::size_t>(s)].erase(ev.part);
        terminal(ev.part, "missed", fmt::format("left in robot {}'s gripper (held for 30 s)", s),
                 ev.t_s, s);
      } else if (ev.event == "stuck") {
        inside[static_cast<std::size_t>(s)].erase(ev.part);
        terminal(ev.part, "missed",
                 fmt::format("stuck at robot {}: no longer carried by the belt", s), ev.t_s, s);
      } else if (ev.event == "fell") {
        inside[static_cast<std::size_t>(s)].erase(ev.part);
        terminal(ev.part, "missed", fmt::format("fell off the belt at robot {}", s), ev.t_s, s);
      }
    }
    if (s + 1 < n() && dead(s + 1)) {
      relay.progress_s =
          f.progress_s >= SectionLink::kDone ? SectionLink::kDone : f.progress_s + lag + len_s;
      publish(relay);
    }
  }

  void stopped(int k, const std::string& why) {
    Robot& rob = robots[static_cast<std::size_t>(k)];
    if (!rob.r.alive) return;
    rob.r.alive = false;
    rob.r.stopped_at_s = rob.st.t_s;
    rob.r.stop_reason = why;
    spdlog::warn("line: robot {} stopped at {:.1f} s: {}", k, rob.st.t_s, why);
    // its parts to the robots downstream
    for (Lp& lp : lps)
      if (lp.owner == k && !lp.done) assign(lp, k + 1, rob.st.t_s, -1, -1, 0);
    // its stretch of belt relayed: the parts on it ride on as they came in
    const double p_last = progress[static_cast<std::size_t>(k)];
    const double len_s = g().length_m() / g().belt_speed_mps, lag = g().lag_s();
    dds::SectionFlow relay;
    relay.section = k;
    std::vector<int> gone;
    for (const auto& [f, in] : inside[static_cast<std::size_t>(k)]) {
      const LinePartRecord& lr = rec[f];
      if (!lr.outcome.empty() || placed_platform.count(f)) continue;
      if (lr.held_in.count(k)) {
        terminal(f, "lost", fmt::format("held by robot {} when it stopped", k), rob.st.t_s, k);
        gone.push_back(f);
        continue;
      }
      const double t_exit = in.t_entry + len_s;
      if (t_exit > p_last) {
        dds::LinePart out = in.from;
        out.t_s = t_exit;
        relay.exits.push_back(out);
      } else {
        terminal(f, "lost", fmt::format("on robot {}'s stretch of belt when it stopped", k),
                 rob.st.t_s, k);
        gone.push_back(f);
      }
    }
    for (int f : gone) inside[static_cast<std::size_t>(k)].erase(f);
    std::sort(relay.exits.begin(), relay.exits.end(),
              [](const dds::LinePart& a, const dds::LinePart& b) { return a.t_s < b.t_s; });
    const double up = k == 0 ? SectionLink::kDone : progress[static_cast<std::size_t>(k - 1)];
    relay.progress_s =
        up >= SectionLink::kDone ? SectionLink::kDone : std::max(p_last, up + lag + len_s);
    publish(relay);
    for (const auto& [f, pl] : placed_platform) settle_placed(f);
  }

  void drain_inbox() {
    std::deque<dds::SectionFlow> fl;
    std::deque<dds::RobotStatus> st;
    std::deque<dds::PartReport> rp;
    {
      std::lock_guard<std::mutex> lock(m);
      fl.swap(flows);
      st.swap(statuses);
      rp.swap(reports);
    }
    for (const auto& s : st) {
      if (s.robot < 0 || s.robot >= n()) continue;
      Robot& r = robots[static_cast<std::size_t>(s.robot)];
      r.st = s;
      r.last_hb_ns = dds::monotonic_ns();
      r.ready = true;  // it is up (its window comes with "running")
    }
    // reports before flows: a placement's report may settle what the flow's truth opened
    for (const auto& f : fl) on_flow(f);
    for (const auto& r : rp) on_report(r);
  }
};

Coordinator::Coordinator(CoordinatorConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cfg = std::move(config);
  if (m.cfg.robots < 1 || m.cfg.robots > 16)
    throw Error(fmt::format("line: {} robots (1..16)", m.cfg.robots));
  m.robots.resize(static_cast<std::size_t>(m.cfg.robots));
  for (int k = 0; k < m.cfg.robots; ++k) m.robots[static_cast<std::size_t>(k)].r.robot = k;
  m.progress.assign(static_cast<std::size_t>(m.cfg.robots), -1.0);
  m.inside.resize(static_cast<std::size_t>(m.cfg.robots));
  m.feed = make_infeed(m.cfg.feed, m.cfg.geometry);
}

Coordinator::~Coordinator() = default;

dds::LineBus::Handlers Coordinator::handlers() {
  Impl* m = impl_.get();
  dds::LineBus::Handlers h;
  h.flow = [m](const dds::SectionFlow& f) {
    std::lock_guard<std::mutex> lock(m->m);
    m->flows.push_back(f);
  };
  h.status = [m](const dds::RobotStatus& s) {
    std::lock_guard<std::mutex> lock(m->m);
    m->statuses.push_back(s);
  };
  h.report = [m](const dds::PartReport& r) {
    std::lock_guard<std::mutex> lock(m->m);
    m->reports.push_back(r);
  };
  return h;
}

void Coordinator::attach(dds::LineBus* bus) { impl_->bus = bus; }

std::vector<RobotView> Coordinator::robot_views(double t_s) const { return impl_->views(t_s); }

LineResult Coordinator::run(const RobotProcesses& proc, const std::atomic<bool>* stop) {
  Impl& m = *impl_;
  if (!m.bus) throw Error("line: the coordinator has no bus");
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto reap = [&] { return proc.reap ? proc.reap() : -1; };
  // every robot ready
  for (;;) {
    m.drain_inbox();
    bool all = true;
    for (const auto& r : m.robots) all = all && r.ready;
    if (all) break;
    if (const int k = reap(); k >= 0)
      throw Error(
          fmt::format("line: robot {} stopped before it was ready (its log: robot_{}/"
                      "log.txt)",
                      k, k));
    if (stop && stop->load()) throw Error("line: interrupted before the robots were ready");
    if (std::chrono::duration<double>(clock::now() - t0).count() > m.cfg.ready_timeout_s)
      throw Error(
          fmt::format("line: the robots were not ready within {:.0f} s", m.cfg.ready_timeout_s));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  spdlog::info("line: {} robots ready; feeding {} parts", m.n(), m.feed.size());
  // the infeed
  dds::SectionFlow infeed;
  infeed.section = -1;
  infeed.progress_s = SectionLink::kDone;
  infeed.exits = m.feed;
  const double lag = m.g().lag_s();
  for (const dds::LinePart& p : m.feed) {
    LinePartRecord r;
    r.part = p.part;
    r.type = p.type;
    r.entry_s = p.t_s + lag;
    m.rec[p.part] = r;
    m.inside[0][p.part] = {p, p.t_s + lag};
  }
  m.open = static_cast<int>(m.feed.size());
  m.bus->publish(infeed);

  LineResult result;
  const double last_entry = m.feed.empty() ? 0 : m.feed.back().t_s + lag;
  const double end_by = last_entry + m.n() * m.g().pitch_m / m.g().belt_speed_mps + m.cfg.drain_s;
  for (;;) {
    m.drain_inbox();
    if (const int k = reap(); k >= 0) m.stopped(k, "its process ended");
    const std::int64_t now = dds::monotonic_ns();
    for (int k = 0; k < m.n(); ++k) {
      Impl::Robot& r = m.robots[static_cast<std::size_t>(k)];
      if (!r.r.alive) continue;
      if (static_cast<double>(now - r.last_hb_ns) * 1e-9 > m.cfg.heartbeat_timeout_s) {
        m.stopped(k, fmt::format("no heartbeat for {:.0f} s", m.cfg.heartbeat_timeout_s));
        if (proc.kill) proc.kill(k);
      }
    }
    if (m.cfg.kill_robot >= 0 && m.cfg.kill_robot < m.n() && !m.killed &&
        m.robots[static_cast<std::size_t>(m.cfg.kill_robot)].st.t_s >= m.cfg.kill_at_s) {
      m.killed = true;
      spdlog::warn("line: killing robot {} at {:.1f} s of cell time (fault injection)",
                   m.cfg.kill_robot, m.robots[static_cast<std::size_t>(m.cfg.kill_robot)].st.t_s);
      if (proc.kill) proc.kill(m.cfg.kill_robot);
    }
    if (m.open <= 0) {
      result.completed = true;
      break;
    }
    bool any = false;
    double slowest = std::numeric_limits<double>::infinity();
    for (const auto& r : m.robots)
      if (r.r.alive) {
        any = true;
        slowest = std::min(slowest, r.st.t_s);
      }
    if (!any) {
      result.stop_reason = "every robot stopped";
      break;
    }
    if (slowest > end_by) {
      result.stop_reason = fmt::format("parts still on the line {:.0f} s after the last one came",
                                       end_by - last_entry);
      break;
    }
    if (stop && stop->load()) {
      result.stop_reason = "interrupted";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (auto& [f, r] : m.rec)
    if (r.outcome.empty()) {
      r.outcome = "open";
      r.reason = result.stop_reason.empty() ? "no outcome" : result.stop_reason;
    }
  try {
    m.bus->publish_command("end");
  } catch (const std::exception& e) {
    spdlog::error("line: end command: {}", e.what());
  }
  result.first_entry_s = m.feed.empty() ? 0 : m.feed.front().t_s + lag;
  for (const auto& [f, r] : m.rec) {
    result.parts.push_back(r);
    result.last_outcome_s = std::max(result.last_outcome_s, r.done_s);
  }
  for (const auto& r : m.robots) {
    RobotRecord rr = r.r;
    rr.cycle_sum_s = r.busy_sum;
    rr.cycles = r.busy_n;
    result.robots.push_back(rr);
  }
  return result;
}

std::string line_summary_json(const CoordinatorConfig& c, const LineResult& r) {
  nlohmann::json j;
  j["robots"] = c.robots;
  j["belt_speed_mps"] = c.geometry.belt_speed_mps;
  j["pitch_m"] = c.geometry.pitch_m;
  j["seed"] = c.feed.seed;
  j["spacing_m"] = {c.feed.spacing_min_m, c.feed.spacing_max_m};
  j["parts_fed"] = static_cast<int>(r.parts.size());
  int correct = 0, wrong = 0, twice = 0, open = 0;
  std::map<std::string, int> missed;
  nlohmann::json parts = nlohmann::json::array();
  for (const LinePartRecord& p : r.parts) {
    if (p.outcome == "placed_correct")
      ++correct;
    else if (p.outcome == "placed_wrong")
      ++wrong;
    else if (p.outcome == "open")
      ++open;
    else
      ++missed[p.reason];
    if (p.held_in.size() > 1 || p.placements > 1) ++twice;
    parts.push_back({{"part", p.part},
                     {"type", p.type},
                     {"entry_s", p.entry_s},
                     {"outcome", p.outcome},
                     {"reason", p.reason},
                     {"robot", p.robot},
                     {"done_s", p.done_s},
                     {"assigned", p.assigned},
                     {"held_in", std::vector<int>(p.held_in.begin(), p.held_in.end())},
                     {"placements", p.placements}});
  }
  const double span = r.last_outcome_s - r.first_entry_s;
  j["parts_placed_correct"] = correct;
  j["parts_placed_wrong"] = wrong;
  j["parts_not_placed"] = static_cast<int>(r.parts.size()) - correct - wrong - open;
  j["not_placed_by_reason"] = missed;
  j["parts_picked_twice"] = twice;
  j["parts_without_outcome"] = open;
  j["completed"] = r.completed;
  j["stop_reason"] = r.stop_reason;
  j["first_entry_s"] = r.first_entry_s;
  j["last_outcome_s"] = r.last_outcome_s;
  j["parts_per_minute"] = span > 0 ? 60.0 * correct / span : 0.0;
  j["placed_fraction"] = r.parts.empty() ? 0.0 : static_cast<double>(correct) / r.parts.size();
  nlohmann::json lat;
  const Summary ls = summarize(r.latency_ms);
  lat["n"] = ls.n;
  lat["p50"] = ls.n > 0 ? nlohmann::json(ls.p50) : nlohmann::json(nullptr);
  lat["p99"] = ls.n > 0 ? nlohmann::json(ls.p99) : nlohmann::json(nullptr);
  lat["max"] = ls.n > 0 ? nlohmann::json(ls.max) : nlohmann::json(nullptr);
  j["assignment_latency_ms"] = lat;
  nlohmann::json robots = nlohmann::json::array();
  for (const RobotRecord& rr : r.robots) {
    robots.push_back({{"robot", rr.robot},
                      {"alive", rr.alive},
                      {"stopped_at_s", rr.stopped_at_s},
                      {"stop_reason", rr.stop_reason},
                      {"parts_assigned", rr.assigned},
                      {"parts_placed_correct", rr.placed_correct},
                      {"parts_per_minute", span > 0 ? 60.0 * rr.placed_correct / span : 0.0},
                      {"mean_busy_s", rr.cycles > 0 ? rr.cycle_sum_s / rr.cycles : 0.0},
                      {"collisions", rr.collisions},
                      {"safety_stops", rr.safety_stops},
                      {"pauses", rr.pauses},
                      {"paused_s", rr.paused_s}});
  }
  j["per_robot"] = robots;
  j["parts"] = parts;
  return j.dump(2);
}

}  // namespace trackpick::line
