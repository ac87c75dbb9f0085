// The continuous line (TrackingCell::run with TrackingCellConfig::continuous.enabled): the belt
// never stops for a pick. Two tasks share the queue of parts on the belt:
//
// - the looker accepts every light-sensor arrival, looks at each part on the moving belt once it
//   is past the sensor (a Kinect frame, its pose stamped with the frame's capture time and
//   carried along the belt by the encoder trail), plans it (grasp, place, window), decides the
//   placements of the parts the arm released, and lets pass the parts whose window closed;
// - the arm job takes the part the scheduler chooses (choose_next_part: earliest window end of
//   the parts it can still reach), intercepts it with the belt running, places it, and takes the
//   next one; a part it cannot take passes, counted as missed with its reason.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <deque>
#include <memory>
#include <optional>

#include "trackpick/robot/model.hpp"

#include "trackpick/cell/camera_wait.hpp"
#include "trackpick/cell/line_scheduler.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pause_hold.hpp"
#include "trackpick/cell/tracking_cell.hpp"

namespace trackpick::cell {

namespace {
constexpr double kReadyMarginRad = 5.0 * M_PI / 180.0;  // the ready pose inside the joint limits
}  // namespace

/// One part on the continuous line.
struct TrackingCell::LinePart {
  PartFlow f;
  int looks = 0;               ///< Kinect looks at it so far
  double t_pose_s = 0;         ///< when f.det.T_base_part holds (the frame's capture) [s]
  bool planned = false;        ///< recognized, grasp, place and window chosen: waiting for the arm
  bool served = false;         ///< the arm took it
  bool placing = false;        ///< released on a platform, its placement not yet decided
  int place_looks = 0;         ///< placement looks so far
  double next_place_look = 0;  ///< [s]
  bool done = false;           ///< its record is finished
};

/// What the two tasks share.
struct TrackingCell::LineQueue {
  std::deque<std::unique_ptr<LinePart>> parts;  ///< in arrival order, until finished
  int accepted = 0, finished = 0, limit = 0;
  bool arm_tracking = false;  ///< an interception uses the Kinect
  bool ended = false;
  LineState line;           ///< the last accepted arrival's count and length
  double last_event_s = 0;  ///< the last arrival or finished part [s]
  RunSummary* summary = nullptr;
  const std::atomic<bool>* stop = nullptr;
  const RunProgress* progress = nullptr;
};

std::optional<control::JointVector> TrackingCell::ready_configuration() {
  const robot::RobotModel& model = backend_.model();
  const ContinuousLineConfig& cl = config_.continuous;
  const control::JointVector q0 = pick_place_.config().initial_q;
  Pose T = kin_.tool_at(q0);  // tool down as at the initial point
  T.translation() = config_.belt.point_at(
                        config_.belt.s_of(config_.base.pick_point_base) + cl.ready_after_sensor_m,
                        cl.ready_lateral_m) +
                    Eigen::Vector3d(0, 0, cl.ready_height_m);
  const control::JointMotionLimits lim = control::JointMotionLimits::from_model(model);
  QuickestChoice<control::JointVector> pick;
  for (const SeededIk& s : tool_down_solutions(kin_, model, T, q0)) {
    bool inside = true;
    for (int i = 0; i < control::kDof; ++i)
      inside = inside && s.q[i] > lim.q_lower[i] + kReadyMarginRad &&
               s.q[i] < lim.q_upper[i] - kReadyMarginRad;
    // the solution solved from the initial point itself first (the arm's posture there), else
    // the quickest to reach
    if (inside && (kin_.tool_at(s.q).translation() - T.translation()).norm() < 1e-3)
      pick.offer(s.q, s.seed < 0 ? -1.0 : joint_move_time(lim, q0, s.q), true, 0.0);
  }
  if (!pick.found()) return std::nullopt;
  return pick.chosen();
}

double TrackingCell::carried_s(const LinePart& p) const {
  const auto& cs = backend_.conveyor().status();
  return config_.belt.s_of(p.f.det.T_base_part.translation()) +
         trail_.travel_m(p.t_pose_s, backend_.time_s(), cs.counts_per_metre);
}

void TrackingCell::finish_line_part(LineQueue& q, LinePart& p) {
  const int id = p.f.arrival.part;
  const double now = backend_.time_s();
  if (parts_.contains(id)) {
    if (!parts_.at(id).finished())
      parts_.finish(id, final_state(p.f.rec.outcome), p.f.rec.outcome, p.f.rec.cause,
                    p.f.rec.failure, now);
    p.f.rec.states = parts_.at(id).timeline;
  }
  if (member_) member_->finished(id, p.f.rec, p.f.true_id, now);
  if (p.f.rec.cause == FailureCause::for_another_robot)
    ++q.summary->parts_passed_on;  // another robot's: not this cell's record
  else
    statics_.finish_part(*q.summary, p.f.rec);
  p.done = true;
  ++q.finished;
  q.last_event_s = now;
  if (*q.progress) (*q.progress)(*q.summary);
}

// ---- the looker

class TrackingCell::LineLooker final : public CellTask {
 public:
  LineLooker(TrackingCell& c, LineQueue& q) : c_(c), q_(q) {}

 private:
  Step step() override {
    if (q_.ended) return Step::done();
    const double now = c_.backend_.time_s();
    if (q_.stop && q_.stop->load()) return end("interrupted");
    if (LineMember* m = c_.member_) {
      m->tick(now, cpm() > 0 ? c_.trail_.counts_at(now) / cpm() : 0.0);
      if (m->ended()) return end("");
    }
    // the finished parts leave the queue here only (the arm's choice holds pointers into it)
    while (!q_.parts.empty() && q_.parts.front()->done) q_.parts.pop_front();
    accept();
    decide_placements(now);
    pass_late();
    if (*q_.progress && now - last_progress_s_ > 1.0) {  // about once per second of cell time
      last_progress_s_ = now;
      if (GroundTruth* gt = c_.backend_.ground_truth()) q_.summary->parts_fed = gt->parts_fed();
      q_.summary->sim_time_s = now;
      (*q_.progress)(*q_.summary);
    }
    if (q_.finished >= q_.limit) return end("");
    if (!c_.member_ && q_.parts.empty() &&
        now - q_.last_event_s >= c_.config_.base.arrival_timeout_s)
      return end(fmt::format("no part reached the light sensor for {:.0f} s",
                             c_.config_.base.arrival_timeout_s));
    if (looking_ != nullptr) return poll_look();
    if (!q_.arm_tracking)
      if (LinePart* p = due()) return start_look(*p);
    return Step::wait(kPeriodS);
  }
  static constexpr double kPeriodS = 0.01;

  Step end(const std::string& why) {
    if (!why.empty()) {
      q_.summary->stop_reason = why;
      q_.summary->interrupted = true;
    }
    q_.ended = true;
    return Step::done();
  }

  double cpm() const { return c_.backend_.conveyor().status().counts_per_metre; }

  // every new light-sensor edge is a part, except the edges the last one makes itself as the
  // rest of it passes the beam (within its length along the belt of its first edge)
  void accept() {
    while (!c_.arrivals_.empty()) {
      const Arrival a = c_.arrivals_.front();
      c_.arrivals_.pop_front();
      LineState& line = q_.line;
      if (line.have_last && cpm() > 0 &&
          static_cast<double>(a.counts - line.last_arrival_counts) / cpm() < line.last_length_m) {
        if (c_.config_.base.verbose)
          spdlog::info("light-sensor edge at {:.2f} s: the last part itself", a.t);
        c_.parts_.forget(a.part);
        continue;
      }
      auto p = std::make_unique<LinePart>();
      p->f.arrival = a;
      p->f.rec.index = ++q_.accepted;
      p->f.rec.arrival_s = a.t;
      line.have_last = true;
      line.last_arrival_counts = a.counts;
      line.last_length_m = c_.config_.unknown_part_length_m;
      q_.last_event_s = a.t;
      q_.parts.push_back(std::move(p));
    }
  }

  // the next part to look at: the first one not yet recognized that has come far enough past
  // the sensor for this look (each look a little farther on: another view of it)
  LinePart* due() {
    const auto& cl = c_.config_.continuous;
    for (auto& p : q_.parts)
      if (!p->done && !p->planned &&
          c_.travel_since(p->f.arrival.counts) >= cl.look_after_m + p->looks * cl.relook_after_m)
        return p.get();
    return nullptr;
  }

  Step start_look(LinePart& p) {
    c_.statics_.begin_look(p.f.rec);
    looking_ = &p;
    if (!frame_.start(c_.backend_, c_.backend_.kinect(), c_.config_.base.frame_timeout_s))
      return judge(p, StaticCell::Look::no_frame, c_.backend_.time_s());
    return poll_look();
  }

  Step poll_look() {
    LinePart& p = *looking_;
    hal::RgbdFrame& frame = c_.statics_.look_frame();
    if (!frame_.poll(c_.backend_, c_.backend_.kinect(), frame))
      return Step::wait(frame_.period_s());
    if (!frame_.got()) return judge(p, StaticCell::Look::no_frame, c_.backend_.time_s());
    // where the part is expected in the frame: under the sensor, carried on by the belt's travel
    // from its edge to the frame's capture
    const double t_frame = static_cast<double>(frame.stamp_ns) * 1e-9;
    const double travel =
        cpm() > 0 ? (c_.trail_.counts_at(t_frame) - static_cast<double>(p.f.arrival.counts)) / cpm()
                  : 0.0;
    const Eigen::Vector3d expected =
        c_.config_.base.pick_point_base + travel * c_.config_.belt.direction;
    c_.statics_.set_pick_point(expected);
    p.f.true_id = nearest_true_part(c_.backend_.ground_truth(), expected, &p.f.truth);
    if (p.f.true_id >= 0) p.f.rec.true_type = p.f.truth.type;
    return judge(p, c_.statics_.recognize_frame(p.f.rec, p.f.det), t_frame);
  }

  Step judge(LinePart& p, StaticCell::Look seen, double t_frame) {
    looking_ = nullptr;
    ++p.looks;
    p.f.seen = seen;
    const int attempts = c_.config_.continuous.look_attempts;
    if (seen != StaticCell::Look::found && p.looks < attempts) {
      ++q_.summary->recognition_retries;
      return Step::wait(kPeriodS);
    }
    LineState scratch;
    const bool last = !q_.parts.empty() && q_.parts.back().get() == &p;
    c_.finish_look(p.f, last ? q_.line : scratch);
    if (seen == StaticCell::Look::found) {
      p.t_pose_s = t_frame;
      c_.parts_.recognized(p.f.arrival.part, p.f.det.type, p.f.det.T_base_part,
                           static_cast<std::int64_t>(std::llround(c_.trail_.counts_at(t_frame))),
                           t_frame);
    }
    c_.plan_part(p.f, *q_.summary);
    if (p.f.rec.cause != FailureCause::none) {
      c_.finish_line_part(q_, p);
      return Step::wait(kPeriodS);
    }
    c_.parts_.set_state(p.f.arrival.part, PartState::planned, c_.backend_.time_s());
    p.planned = true;
    if (c_.member_)
      c_.member_->recognized(p.f.arrival.part, p.f.det.type,
                             c_.config_.belt.s_of(p.f.det.T_base_part.translation()),
                             cpm() > 0 ? c_.trail_.counts_at(t_frame) / cpm() : 0.0, t_frame);
    return Step::wait(kPeriodS);
  }

  // a part the arm could not take before its window closed passes (missed); one never recognized
  // that left the tracking window passes as not recognized
  void pass_late() {
    for (auto& up : q_.parts) {
      LinePart& p = *up;
      if (p.done || p.served || &p == looking_) continue;
      if (p.planned && c_.carried_s(p) >= p.f.s_exit) {
        const LineClaim claim = c_.member_ ? c_.member_->claim(p.f.arrival.part) : LineClaim::mine;
        if (claim != LineClaim::mine) {
          p.f.rec.outcome = PartOutcome::passed;  // another robot's (or nobody's yet)
          p.f.rec.cause = FailureCause::for_another_robot;
          p.f.rec.failure = claim == LineClaim::other
                                ? "passed on: the line assigned it to another robot"
                                : "passed on: the line had not assigned it";
          c_.finish_line_part(q_, p);
          return;
        }
        p.f.rec.outcome = PartOutcome::missed;
        const RunControl* control = c_.backend_.run_control();
        if (control && control->paused())
          record_failure(*q_.summary, p.f.rec, FailureCause::paused,
                         "missed: its window closed while the cell was paused");
        else
          record_failure(*q_.summary, p.f.rec, FailureCause::passed_exit,
                         "missed: its window closed while the arm served other parts");
        c_.finish_line_part(q_, p);
        return;  // the deque may have changed
      }
      if (!p.planned && c_.config_.belt.s_of(c_.config_.base.pick_point_base) +
                                c_.travel_since(p.f.arrival.counts) >
                            c_.config_.belt.s_exit) {
        p.f.rec.outcome = PartOutcome::passed;
        record_failure(*q_.summary, p.f.rec, FailureCause::not_recognized,
                       "recognition: not recognized before it left the tracking window");
        c_.finish_line_part(q_, p);
        return;
      }
    }
  }

  // the parts released on a platform: at rest there shortly after (30 looks 0.1 s apart)
  void decide_placements(double now) {
    for (auto& up : q_.parts) {
      LinePart& p = *up;
      if (p.done || !p.placing || now < p.next_place_look) continue;
      if (p.place_looks == 30) {
        StaticCell::not_on_platform(p.f.rec);
      } else if (!c_.statics_.placement_decided(p.f.rec, p.f.true_id, p.f.t_place)) {
        ++p.place_looks;
        p.next_place_look = now + 0.1;
        continue;
      }
      p.placing = false;
      if (p.f.rec.outcome != PartOutcome::placed_correct) ++q_.summary->failures[p.f.rec.cause];
      c_.finish_line_part(q_, p);
      return;
    }
  }

  TrackingCell& c_;
  LineQueue& q_;
  LinePart* looking_ = nullptr;
  FreshFrameWait frame_;
  double last_progress_s_ = 0;
};

// ---- the arm

class TrackingCell::ArmJob final : public CellTask {
 public:
  ArmJob(TrackingCell& c, LineQueue& q) : c_(c), q_(q), q_ready_(c.ready_configuration()) {
    if (!q_ready_) spdlog::warn("the line's ready pose is out of reach: the arm waits where it is");
  }

 private:
  enum class S : std::uint8_t { ready, to_ready, intercept, check, place, home, recovering };
  Step step() override {
    switch (s_) {
      case S::ready:
        return ready();
      case S::to_ready:
        return to_ready();
      case S::intercept:
        return intercept();
      case S::check:
        return check();
      case S::place:
        return place();
      case S::home:
        return home();
      case S::recovering:
        return recovering();
    }
    return Step::done();
  }
  double now() const { return c_.backend_.time_s(); }
  void state(PartState st) { c_.parts_.set_state(p_->f.arrival.part, st, now()); }

  // the part the scheduler chooses among the planned ones; those it can no longer take pass
  Step ready() {
    if (q_.ended) {
      hold_.end(now(), *q_.summary);
      return Step::done();
    }
    // a gripper in fault (a fault code, a device that stopped answering) re-activated before the
    // arm serves the next part: a task, ticked here as a stop's recovery is (tried once a second
    // while it stays in fault)
    if (now() >= next_gripper_try_s_)
      if (std::unique_ptr<CellTask> gripper = c_.statics_.gripper_recovery()) {
        next_gripper_try_s_ = now() + 1.0;
        return recover(std::move(gripper), nullptr);
      }
    // the operator's pause: the arm waits at the ready pose, the belt (the line's) runs on
    if (hold_.hold(c_.backend_.run_control(), now(), *q_.summary))
      return at_ready_ ? Step::wait(0.05) : start_to_ready();
    std::vector<QueuedPart> queue;
    std::vector<LinePart*> by_id;
    for (auto& up : q_.parts)
      if (!up->done && up->planned && !up->served &&
          (!c_.member_ || c_.member_->claim(up->f.arrival.part) == LineClaim::mine)) {
        queue.push_back({static_cast<int>(by_id.size()), c_.carried_s(*up), up->f.s_exit});
        by_id.push_back(up.get());
      }
    if (queue.empty()) return at_ready_ ? Step::wait(0.01) : start_to_ready();
    const LineChoice choice =
        choose_next_part(queue, c_.config_.base.belt_speed_mps, c_.config_.continuous.reach_time_s);
    LinePart* next = choice.next >= 0 ? by_id[static_cast<std::size_t>(choice.next)] : nullptr;
    for (int i : choice.too_late) {
      LinePart& p = *by_id[static_cast<std::size_t>(i)];
      p.f.rec.outcome = PartOutcome::missed;
      record_failure(*q_.summary, p.f.rec, FailureCause::window_too_short,
                     "missed: too little of its window left for the arm to reach it");
      c_.finish_line_part(q_, p);
    }
    if (next == nullptr) return at_ready_ ? Step::wait(0.01) : start_to_ready();
    return serve(*next);
  }

  // no part to take: the arm waits at the ready pose over the belt
  Step start_to_ready() {
    at_ready_ = true;  // tried once until the next part (a failed move is not retried)
    if (!q_ready_) return Step::wait(0.01);
    const robot::RobotModel& model = c_.backend_.model();
    ready_move_.emplace(control::JointMotionLimits::from_model(model));
    ready_move_->set_tool_speed_limit(c_.backend_.tool_speed_limit());
    if (!ready_move_->set_target(*q_ready_, c_.pick_place_.config().speed_factor) ||
        !ready_run_.start(c_.backend_, *ready_move_, c_.config_.motion_timeout_s)) {
      spdlog::warn("to the ready pose: {}",
                   *ready_move_->error() ? ready_move_->error() : "refused");
      return Step::wait(0.01);
    }
    s_ = S::to_ready;
    return Step::wait(SkillRun::poll_period_s());
  }
  Step to_ready() {
    if (!ready_run_.poll(c_.backend_)) return Step::wait(SkillRun::poll_period_s());
    if (ready_run_.status() != control::SkillStatus::done)
      spdlog::warn("to the ready pose: {}",
                   *ready_move_->error() ? ready_move_->error() : "did not finish");
    s_ = S::ready;
    return Step::next();
  }

  Step serve(LinePart& p) {
    p_ = &p;
    p.served = true;
    at_ready_ = false;
    if (c_.member_) c_.member_->serving(p.f.arrival.part, now());
    // the pose and its grasp carried from the frame to now along the belt
    const Eigen::Vector3d d =
        c_.trail_.travel_m(p.t_pose_s, now(), c_.backend_.conveyor().status().counts_per_metre) *
        c_.config_.belt.direction;
    p.f.det.T_base_part.pretranslate(d);
    p.f.choice.T_tool.pretranslate(d);
    p.t_pose_s = now();
    const Pose T_now = p.f.det.T_base_part;
    ++p.f.rec.grasp_attempts;
    if (GroundTruth* gt = c_.backend_.ground_truth()) gt->label_phase("track start");
    p.f.intercept =
        c_.intercept_task(p.f.rec.index, T_now, p.f.choice, ReachWindow{p.f.s_enter, p.f.s_exit});
    q_.arm_tracking = true;
    state(PartState::approach);
    s_ = S::intercept;
    return Step::next();
  }

  Step intercept() {
    LinePart& p = *p_;
    const double wait = p.f.intercept.task->tick();
    state(p.f.intercept.phase());  // approach, track, close: as the task has come
    if (!p.f.intercept.task->finished()) return Step::wait(wait);
    q_.arm_tracking = false;
    const InterceptOutcome io = p.f.intercept.outcome();
    p.f.intercept = {};
    if (!c_.record_intercept(p.f, io, *q_.summary)) {
      if (c_.backend_.core().core_state() == control::CoreState::fault) {
        state(PartState::recover);
        return recover(c_.stop_recovery(*q_.summary, p.f.choice.grasp), &p);
      }
      c_.finish_line_part(q_, p);
      return go_home();
    }
    state(PartState::lift);
    p.f.t_place = now();
    p.f.placed = PickOutcome{};
    p.f.sequence = c_.check_held_task(p.f.rec, p.f.plan, p.f.placed, *q_.summary);
    s_ = S::check;
    return Step::next();
  }
  // the grasp check (eye in hand) before the place
  Step check() {
    LinePart& p = *p_;
    if (p.f.sequence) {
      const double wait = p.f.sequence->tick();
      if (!p.f.sequence->finished()) return Step::wait(wait);
    }
    state(PartState::place);
    c_.keep_clear_of_belt_parts(p.f.arrival.part);
    p.f.sequence = c_.pick_place_.place_task(*p.f.choice.grasp, p.f.plan, p.f.placed, 0.0,
                                             !c_.config_.continuous.skip_initial_after_place);
    s_ = S::place;
    return Step::next();
  }

  Step place() {
    LinePart& p = *p_;
    const double wait = p.f.sequence->tick();
    if (!p.f.sequence->finished()) return Step::wait(wait);
    p.f.sequence.reset();
    p_ = nullptr;
    if (!p.f.placed.success) {
      std::unique_ptr<CellTask> recovery = c_.record_place(p.f, p.f.placed, *q_.summary);
      if (recovery) {
        c_.parts_.set_state(p.f.arrival.part, PartState::recover, now());
        return recover(std::move(recovery), &p);
      }
      restart_belt();
      c_.finish_line_part(q_, p);
      return go_home();
    }
    // the looker decides the placement while the arm goes on
    p.placing = true;
    p.next_place_look = now();
    s_ = S::ready;
    return Step::next();
  }

  Step go_home() {
    p_ = nullptr;
    home_out_ = PickOutcome{};
    home_ = c_.pick_place_.go_initial_task(home_out_);
    s_ = S::home;
    return Step::next();
  }
  Step home() {
    const double wait = home_->tick();
    if (!home_->finished()) return Step::wait(wait);
    home_.reset();
    auto& core = c_.backend_.core();
    if (home_out_.failure != PickFailure::none) {
      spdlog::warn("back to the initial point failed: {}", home_out_.reason);
      if (core.core_state() == control::CoreState::fault)
        return recover(c_.stop_recovery(*q_.summary, nullptr), nullptr);
    }
    return after_home();
  }
  // the line goes on once the core is idle
  Step after_home() {
    auto& core = c_.backend_.core();
    if (core.core_state() != control::CoreState::idle) {
      q_.summary->stop_reason = fmt::format(
          "the cell does not recover from the stop (core {}, faults: {})",
          control::to_string(core.core_state()), control::describe_safety_flags(core.faults()));
      q_.summary->interrupted = true;
      q_.ended = true;
      return Step::done();
    }
    s_ = S::ready;
    return Step::next();
  }

  // after a safety stop: its recovery as a task (StopRecovery), then the belt restarted and, for
  // the part `p` the arm served, its record finished and the way home; without one (also the
  // gripper's re-activation), the line goes on from the way home's end
  Step recover(std::unique_ptr<CellTask> recovery, LinePart* p) {
    recovery_ = std::move(recovery);
    recovered_part_ = p;
    s_ = S::recovering;
    return Step::next();
  }
  Step recovering() {
    const double wait = recovery_->tick();
    if (!recovery_->finished()) return Step::wait(wait);
    recovery_.reset();
    restart_belt();
    if (!recovered_part_) return after_home();
    c_.finish_line_part(q_, *recovered_part_);
    recovered_part_ = nullptr;
    return go_home();
  }

  // after a stop that took the belt with it, the line runs on
  void restart_belt() {
    auto& conv = c_.backend_.conveyor();
    if (conv.status().running) return;
    (void)conv.set_speed(c_.config_.base.belt_speed_mps);
    conv.start();
  }

  TrackingCell& c_;
  LineQueue& q_;
  S s_ = S::ready;
  LinePart* p_ = nullptr;  // the part the arm serves
  std::unique_ptr<CellTask> home_;
  PickOutcome home_out_;
  std::unique_ptr<CellTask> recovery_;  // after a safety stop, or the gripper's re-activation
  LinePart* recovered_part_ = nullptr;  // the part served when it came
  std::optional<control::JointVector> q_ready_;
  bool at_ready_ = false;                         // at the ready pose, or it was tried
  double next_gripper_try_s_ = 0;                 // the gripper's next re-activation [s]
  PauseHold hold_;                                // the operator's pause (run_control.hpp)
  std::optional<control::JointMove> ready_move_;  // lives until the core let go of it
  SkillRun ready_run_;
};

void TrackingCell::run_line(int parts, RunSummary& summary, const std::atomic<bool>* stop,
                            const RunProgress& progress, CellTask& watch) {
  LineQueue q;
  line_ = &q;
  struct Unset {  // line_gauges() reads the queue while it lives only, also when a task throws
    const LineQueue*& line;
    ~Unset() { line = nullptr; }
  } unset{line_};
  q.limit = parts;
  q.summary = &summary;
  q.stop = stop;
  q.progress = &progress;
  q.last_event_s = backend_.time_s();
  if (member_) member_->begin(config_.belt.s_start, config_.belt.s_exit);
  LineLooker looker(*this, q);
  ArmJob arm(*this, q);
  CellRuntime(backend_).run({&looker, &arm}, {&watch});
  // the parts still on the line when it ended: their records as they stand
  for (auto& p : q.parts)
    if (!p->done) {
      if (p->placing) {
        if (!statics_.placement_decided(p->f.rec, p->f.true_id, p->f.t_place))
          StaticCell::not_on_platform(p->f.rec);
        if (p->f.rec.outcome != PartOutcome::placed_correct) ++summary.failures[p->f.rec.cause];
      } else if (p->f.rec.outcome == PartOutcome::pending) {
        p->f.rec.outcome = PartOutcome::passed;
        record_failure(summary, p->f.rec, FailureCause::not_arrived,
                       "still on the line when the run ended");
      }
      finish_line_part(q, *p);
    }
  statics_.finish_run(summary);
}

LineGauges TrackingCell::line_gauges() const noexcept {
  LineGauges g;
  g.line_parts = line_ ? line_->parts.size() : 0;
  g.arrivals = arrivals_.size();
  g.in_flight = parts_.in_flight();
  g.records = parts_.parts().size();
  g.trail_samples = trail_.size();
  g.trail_capacity = trail_.capacity();
  return g;
}

}  // namespace trackpick::cell
