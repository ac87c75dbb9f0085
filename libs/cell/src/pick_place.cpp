#include "trackpick/cell/pick_place.hpp"

#include "trackpick/cell/cell_obstacles.hpp"
#include "trackpick/cell/motion_tools.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/hal_io.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/hal/gripper.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/motion/otg.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

using control::JointVector;

namespace {

constexpr double kDeg = M_PI / 180.0;

JointVector measured_q(CellBackend& b) {
  const control::RobotState s = b.core().state();
  JointVector q;
  for (int i = 0; i < control::kDof; ++i) q[i] = s.q[i];
  return q;
}

Pose measured_tool(CellBackend& b) {
  const control::RobotState s = b.core().state();
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
  T.linear() = Eigen::Quaterniond(s.tool_quaternion[0], s.tool_quaternion[1], s.tool_quaternion[2],
                                  s.tool_quaternion[3])
                   .normalized()
                   .toRotationMatrix();
  return T;
}

}  // namespace

hal::GripperMode hal_mode(grasp::GraspMode m) noexcept {
  switch (m) {
    case grasp::GraspMode::basic:
      return hal::GripperMode::kBasic;
    case grasp::GraspMode::pinch:
      return hal::GripperMode::kPinch;
    case grasp::GraspMode::wide:
      return hal::GripperMode::kWide;
    case grasp::GraspMode::scissor:
      return hal::GripperMode::kScissor;
  }
  return hal::GripperMode::kBasic;
}

const PlaceSpot* SequenceConfig::spot(const std::string& type) const noexcept {
  const PlaceSpot* any = nullptr;  // "*": every type without a spot of its own
  for (const PlaceSpot& s : place) {
    if (s.type == type) return &s;
    if (s.type == "*") any = &s;
  }
  return any;
}

SequenceConfig load_sequence_config(const std::string& cell_yaml, const model::CellConfig& cell) {
  const ConfigNode root = ConfigNode::load_file(cell_yaml);
  const ConfigNode n = root.at("sequence");
  n.allow_only(
      {"initial_q_deg", "pre_place_height_m", "release_clearance_m", "speed_factor", "place"});
  SequenceConfig c;
  // one value per arm joint (6 or 7; the backend checks the count against its arm)
  const auto q = n.at("initial_q_deg").as_doubles();
  if (q.size() < static_cast<std::size_t>(control::kMinDof) ||
      q.size() > static_cast<std::size_t>(control::kMaxDof))
    n.at("initial_q_deg")
        .fail(fmt::format("{} values; the arm has {} or {} joints", q.size(), control::kMinDof,
                          control::kMaxDof));
  c.initial_q_count = static_cast<int>(q.size());
  for (int i = 0; i < c.initial_q_count; ++i) {
    if (!std::isfinite(q[static_cast<std::size_t>(i)]) ||
        std::abs(q[static_cast<std::size_t>(i)]) > 360.0)
      n.at("initial_q_deg").fail("values must be in [-360, 360] deg");
    c.initial_q[i] = q[static_cast<std::size_t>(i)] * kDeg;
  }
  c.pre_place_height_m = n.get_double("pre_place_height_m", 0.0, 0.5);
  c.release_clearance_m = n.get_double("release_clearance_m", 0.0, 0.05);
  c.speed_factor = n.get_double("speed_factor", 0.05, 1.0);
  const ConfigNode list = n.at("place");
  if (!list.is_sequence()) list.fail("must be a list of {type, platform, offset_xy, yaw_deg}");
  for (const ConfigNode& e : list.elements()) {
    e.allow_only({"type", "platform", "offset_xy", "yaw_deg"});
    PlaceSpot s;
    s.type = e.get_string("type");
    s.platform = e.get_string("platform");
    bool known = false;
    for (const auto& p : cell.platforms) known |= p.name == s.platform;
    if (!known) e.at("platform").fail("unknown platform '" + s.platform + "' (not in platforms:)");
    if (e.has("offset_xy")) {
      const auto o = e.at("offset_xy").as_doubles(2);
      for (double v : o)
        if (!std::isfinite(v) || std::abs(v) > 0.5)
          e.at("offset_xy").fail("values must be in [-0.5, 0.5] m");
      s.offset_xy = Eigen::Vector2d(o[0], o[1]);
    }
    s.yaw_rad = e.get_double("yaw_deg", -360.0, 360.0, 0.0) * kDeg;
    for (const PlaceSpot& o : c.place)
      if (o.type == s.type) e.at("type").fail("duplicate place spot for type '" + s.type + "'");
    c.place.push_back(s);
  }
  return c;
}

const char* to_string(PickStep s) noexcept {
  switch (s) {
    case PickStep::none:
      return "none";
    case PickStep::pre_pick:
      return "pre_pick";
    case PickStep::pick:
      return "pick";
    case PickStep::post_pick:
      return "post_pick";
    case PickStep::initial:
      return "initial";
    case PickStep::pre_place:
      return "pre_place";
    case PickStep::place:
      return "place";
    case PickStep::post_place:
      return "post_place";
    case PickStep::back_to_initial:
      return "back_to_initial";
    case PickStep::done:
      return "done";
  }
  return "unknown";
}

const char* to_string(PickFailure f) noexcept {
  switch (f) {
    case PickFailure::none:
      return "none";
    case PickFailure::no_grasp:
      return "no_grasp";
    case PickFailure::no_place:
      return "no_place";
    case PickFailure::unreachable:
      return "unreachable";
    case PickFailure::motion_failed:
      return "motion_failed";
    case PickFailure::safety_stop:
      return "safety_stop";
    case PickFailure::no_object:
      return "no_object";
    case PickFailure::object_lost:
      return "object_lost";
    case PickFailure::gripper_failed:
      return "gripper_failed";
    case PickFailure::regrasp:
      return "regrasp";
  }
  return "unknown";
}

bool solve_via_point(control::ArmKinematics& kin, const robot::RobotModel& model,
                     const Pose& T_base_tool, const JointVector& prefer, JointVector& q,
                     double margin_rad) {
  const Eigen::Vector3d p = T_base_tool.translation();
  const double azimuth = std::atan2(p.y(), p.x());
  // the tool's rotation about the vertical relative to the azimuth, for the wrist seed
  const Eigen::Vector3d x_tool = T_base_tool.linear().col(0);
  const double tool_yaw = std::atan2(x_tool.y(), x_tool.x());
  std::vector<JointVector> seeds{prefer};
  if (model.dof() == control::kMaxDof) {
    // the iCeiRA arm's tool-down postures
    for (double q2 : {5.0, 20.0, 35.0})
      for (double q4 : {60.0, 90.0, 115.0}) {
        JointVector s;
        const double q6 = std::clamp(180.0 - q2 - q4, 20.0, 95.0);
        s << azimuth, q2 * kDeg, 0.0, q4 * kDeg, 0.0, q6 * kDeg, azimuth - tool_yaw;
        seeds.push_back(s);
      }
  } else {
    for (int k = 0; k < 9; ++k) seeds.push_back(model_seed(kin, model, azimuth, k));
  }
  const int n = model.dof();
  bool found = false;
  double best = 1e9;
  for (const JointVector& seed : seeds) {
    JointVector sol;
    if (kin.solve(T_base_tool, seed, sol) != control::IkOutcome::ok) continue;
    bool inside = true;
    for (int i = 0; i < n; ++i) {
      const auto& j = model.joints[static_cast<std::size_t>(i)];
      // the last joint is wound into the turn closest to the preference
      if (i == n - 1) {
        while (sol[i] - prefer[i] > M_PI && sol[i] - 2 * M_PI >= j.lower + margin_rad)
          sol[i] -= 2 * M_PI;
        while (prefer[i] - sol[i] > M_PI && sol[i] + 2 * M_PI <= j.upper - margin_rad)
          sol[i] += 2 * M_PI;
      }
      if (sol[i] < j.lower + margin_rad || sol[i] > j.upper - margin_rad) inside = false;
    }
    if (!inside) continue;
    const double d = (sol - prefer).cwiseAbs().maxCoeff();
    if (d < best) {
      best = d;
      q = sol;
      found = true;
    }
  }
  return found;
}

std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> part_stable_up(
    const model::CellConfig& cell) {
  const auto parts =
      model::load_parts((std::filesystem::path(cell.data_dir) / cell.parts_dir).string());
  std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> out;
  for (const auto& p : parts) {
    std::vector<Eigen::Vector3d> ups;
    for (const auto& sp : p.stable_poses)
      ups.push_back(sp.R_rest_part.conjugate() * Eigen::Vector3d::UnitZ());
    out.emplace_back(p.name, ups);
  }
  return out;
}

PickPlace::PickPlace(
    CellBackend& backend, const grasp::OperationDb& db, SequenceConfig config,
    const model::CellConfig& cell,
    std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> stable_up_part)
    : backend_(backend),
      db_(db),
      config_(std::move(config)),
      cell_(cell),
      stable_up_(std::move(stable_up_part)) {
  // the sim gripper's pad centres sit at the robot's tool point (sim/mjcf.cpp does the same)
  const Pose& F = backend_.model().T_flange_tool;
  gripper_geometry_.tcp = (F.rotation().transpose() * F.translation()).z();
  const Pose T_base_world = backend_.model().T_world_base.inverse();
  for (model::OrientedBox r : model::rail_boxes(cell_.conveyor)) {
    r.T = T_base_world * r.T;
    rails_base_.push_back(r);
  }
  for (const control::Obstacle& o : cell_obstacles(cell_, backend_.model().T_world_base))
    obstacles_base_.push_back(model::OrientedBox{o.name, o.box.T_base_box, o.box.half});
  for (const auto& p :
       model::load_parts((std::filesystem::path(cell_.data_dir) / cell_.parts_dir).string())) {
    std::vector<Eigen::Vector3d> v;
    for (const auto& x : model::part_mesh(p, 24).vertices) v.push_back(x.cast<double>());
    part_vertices_.emplace_back(p.name, std::move(v));
  }
}

namespace {

// the fingers to `opening_m` in `mode` at `force_n`, full speed (the core's gripper channel)
hal::GripperCommand opening_command(double opening_m, hal::GripperMode mode, double force_n) {
  hal::GripperCommand c;
  c.activate = true;
  c.mode = mode;
  c.position = hal::gripper_position_for_opening(opening_m);
  c.speed = 255;
  c.force = static_cast<std::uint8_t>(
      std::lround(255.0 * std::clamp((force_n - hal::kGripperMinForceN) /
                                         (hal::kGripperMaxForceN - hal::kGripperMinForceN),
                                     0.0, 1.0)));
  c.go = true;
  return c;
}

}  // namespace

std::unique_ptr<control::JointMove> sequence_joint_move(const CellBackend& b,
                                                        const SequenceConfig& config) {
  auto mv = std::make_unique<control::JointMove>(control::JointMotionLimits::from_model(b.model()));
  // joint-space transfers keep the tool within the arm's Cartesian speed (table 4-1, ~0.5 m/s):
  // at full joint speed the tool peaked at 1.24 m/s and shook marginal grasps loose
  mv->set_tool_speed_limit(b.tool_speed_limit());
  mv->set_cap_mode(config.cap_velocity_only ? control::JointMove::CapMode::velocity
                                            : control::JointMove::CapMode::time_scale);
  return mv;
}

namespace {

// runs the motions and gripper actions of one sequence, accumulating the outcome

// one step's skill: made from the arm's state when the step begins, owned until it ended
struct StageSkill {
  std::unique_ptr<control::ActiveSkill> skill;  // none: an instant step (or `borrowed`)
  std::function<const char*()> error;
  const char* what = "";
  bool gripper = false;  // judged as a gripper action (else as a motion)
  double timeout_s = 0;
  control::ActiveSkill* borrowed = nullptr;  // a skill the sequence keeps (read after its end)
  std::unique_ptr<CellTask> task = nullptr;  // a step that lets cell time pass (the grasp check)
  control::ActiveSkill* active() const noexcept { return skill ? skill.get() : borrowed; }
};

struct Runner {
  bool blocking = true;  // skills run by run_skill (the backend then knows their peaks)
  CellBackend& b;
  const SequenceConfig& cfg;
  PickOutcome& out;
  control::JointMotionLimits limits;
  control::ArmKinematics kin;

  Runner(CellBackend& backend, const SequenceConfig& c, PickOutcome& o)
      : b(backend),
        cfg(c),
        out(o),
        limits(control::JointMotionLimits::from_model(backend.model())),
        kin(backend.model()) {}

  bool check_status(control::SkillStatus st, const char* what, const char* error) {
    for (double e : b.core().state().peak_following_error)
      out.peak_following_error_rad = std::max(out.peak_following_error_rad, e);
    if (b.core().core_state() == control::CoreState::fault) {
      out.failure = PickFailure::safety_stop;
      out.safety_flags = b.core().faults();
      const control::SafetyReport rep = b.core().last_fault_report();
      out.reason =
          std::string(what) + ": safety stop (" + control::describe_safety_flags(out.safety_flags) +
          (rep.flags != 0 ? ", joint " + std::to_string(rep.joint + 1) + " value " +
                                std::to_string(rep.value) + " limit " + std::to_string(rep.limit)
                          : std::string()) +
          ")";
      return false;
    }
    if (st != control::SkillStatus::done) {
      out.failure = PickFailure::motion_failed;
      out.reason = std::string(what) +
                   (st == control::SkillStatus::running ? ": timed out" : ": failed") +
                   (error && *error ? std::string(" (") + error + ")" : std::string());
      return false;
    }
    return true;
  }

  // ---- a step prepared from the arm's state when it begins, then run (blocking here, or by a
  // SequenceTask on the cell runtime) and judged by finish()

  bool prep_joint_move(StageSkill& s, const JointVector& target, const char* what) {
    auto mv = sequence_joint_move(b, cfg);
    if (!mv->set_target(target, cfg.speed_factor)) {
      out.failure = PickFailure::unreachable;
      out.reason = std::string(what) + ": " + mv->error();
      return false;
    }
    const control::JointMove* m = mv.get();
    s = StageSkill{std::move(mv), [m] { return m->error(); }, what, false, cfg.motion_timeout_s};
    return true;
  }

  bool prep_joint_move_to_pose(StageSkill& s, const Pose& T, const char* what) {
    JointVector q;
    if (!solve_via_point(kin, b.model(), T, measured_q(b), q)) {
      out.failure = PickFailure::unreachable;
      out.reason = std::string(what) + ": no IK solution inside the joint limits";
      return false;
    }
    return prep_joint_move(s, q, what);
  }

  bool prep_line(StageSkill& s, const Pose& T, const char* what) {
    // checked before it runs: out of the limits, an IK jump or a crawl past a singularity is an
    // unreachable line, not a safety stop
    const LineCheck lc =
        check_line(kin, b.model(), measured_q(b), T, {}, cfg.line_limit_margin_deg * M_PI / 180.0);
    if (!lc.reachable) {
      out.failure = PickFailure::unreachable;
      out.reason = std::string(what) + ": the straight line " + lc.why;
      return false;
    }
    // the speed stays CartesianMove's (its joint check at five points): the check's factor
    // multiplied with it timed lines out (its 5 mm IK steps also move the redundancy)
    auto mv = std::make_unique<control::CartesianMove>(limits);
    if (!mv->set_target(T, cfg.speed_factor)) {
      out.failure = PickFailure::unreachable;
      out.reason = std::string(what) + ": " + mv->error();
      return false;
    }
    const control::CartesianMove* m = mv.get();
    s = StageSkill{std::move(mv), [m] { return m->error(); }, what, false, cfg.motion_timeout_s};
    return true;
  }

  void prep_gripper(StageSkill& s, std::unique_ptr<control::GripperAction> g, const char* what) {
    const control::GripperAction* a = g.get();
    s = StageSkill{std::move(g), [a] { return a->error(); }, what, true, cfg.gripper_timeout_s};
  }

  // the step's result from the status its skill ended with
  bool finish(const StageSkill& s, control::SkillStatus st) {
    const char* error = s.error ? s.error() : "";
    if (!s.gripper) return check_status(st, s.what, error);
    if (b.core().core_state() == control::CoreState::fault) return check_status(st, s.what, error);
    if (st != control::SkillStatus::done) {
      out.failure = PickFailure::gripper_failed;
      out.reason = std::string(s.what) + ": " + (error && *error ? error : "did not finish");
      return false;
    }
    return true;
  }

  bool run(StageSkill& s) { return finish(s, b.run_skill(*s.active(), s.timeout_s)); }

  bool joint_move(const JointVector& target, const char* what) {
    StageSkill s;
    return prep_joint_move(s, target, what) && run(s);
  }

  bool joint_move_to_pose(const Pose& T, const char* what) {
    StageSkill s;
    return prep_joint_move_to_pose(s, T, what) && run(s);
  }

  bool line(const Pose& T, const char* what) {
    StageSkill s;
    return prep_line(s, T, what) && run(s);
  }

  bool gripper(control::GripperAction& g, const char* what) {
    StageSkill s{nullptr, [&g] { return g.error(); }, what, true, cfg.gripper_timeout_s};
    return finish(s, b.run_skill(g, cfg.gripper_timeout_s));
  }
};

// a sequence's steps in order, each false when the sequence ends there (`out` says why)
using Stage = std::function<bool(Runner&, StageSkill&)>;

// run the steps one after the other, each skill run to its end on the calling thread
bool run_blocking(Runner& r, const std::vector<Stage>& stages) {
  for (const Stage& st : stages) {
    StageSkill s;
    if (!st(r, s)) return false;
    if (s.task) CellRuntime(r.b).run(*s.task);
    if (s.active() && !r.run(s)) return false;
  }
  return true;
}

// the same steps on the cell runtime: each skill a SkillRun polled every control cycle
class SequenceTask final : public CellTask {
 public:
  SequenceTask(CellBackend& b, const SequenceConfig& cfg, PickOutcome& out,
               std::vector<Stage> stages, double motion_timeout_s = 0.0)
      : b_(b), r_(b, cfg, out), stages_(std::move(stages)), motion_timeout_s_(motion_timeout_s) {
    r_.blocking = false;
  }

 private:
  Step step() override {
    if (running_) {
      if (!run_.poll(b_)) return Step::wait(SkillRun::poll_period_s());
      running_ = false;
      return end_stage(run_.status());
    }
    if (cur_.task) {  // a step's own task, ticked to its end
      const double wait = cur_.task->tick();
      if (!cur_.task->finished()) return Step::wait(wait);
      cur_.task.reset();
      return end_stage(control::SkillStatus::done);
    }
    if (next_ == stages_.size()) return Step::done();
    cur_ = StageSkill{};
    if (!stages_[next_](r_, cur_)) return Step::done();
    if (cur_.task) return Step::next();
    if (!cur_.active()) return end_stage(control::SkillStatus::done);
    if (motion_timeout_s_ > 0 && !cur_.gripper) cur_.timeout_s = motion_timeout_s_;
    if (!run_.start(b_, *cur_.active(), cur_.timeout_s)) return end_stage(run_.status());
    running_ = true;
    return Step::wait(SkillRun::poll_period_s());
  }
  Step end_stage(control::SkillStatus st) {
    if (cur_.active() && !r_.finish(cur_, st)) return Step::done();
    ++next_;
    return Step::next();
  }

  CellBackend& b_;
  Runner r_;
  std::vector<Stage> stages_;
  double motion_timeout_s_;  // > 0: instead of the motions' own bound
  std::size_t next_ = 0;
  StageSkill cur_;
  SkillRun run_;
  bool running_ = false;
};

// --- grasp check (issue #9): what PickPlace does with the post-pick hook's decision ---

// a skew is cancelled by turning the tool about its axis at pre-place and place (when both stay
// reachable); otherwise, or when asked, the part is put back where it was picked for a new grasp.
// @return true when it is to be put back (then `corrected`)
bool wants_regrasp(Runner& r, PickOutcome& out, Pose& T_pre_place, Pose& T_place,
                   bool allow_regrasp) {
  PostPickCheck& c = out.check;
  if (c.action == PostPickCheck::Action::place && c.place_yaw_correction_rad != 0.0) {
    const Pose turn(Eigen::AngleAxisd(c.place_yaw_correction_rad, Eigen::Vector3d::UnitZ()));
    const Pose place = T_place * turn, pre = T_pre_place * turn;
    JointVector q_pre, q_place;
    if (solve_via_point(r.kin, r.b.model(), pre, r.cfg.initial_q, q_pre) &&
        solve_via_point(r.kin, r.b.model(), place, q_pre, q_place)) {
      T_place = place;
      T_pre_place = pre;
      c.corrected = true;
      return false;
    }
    c.action = PostPickCheck::Action::regrasp;  // the turned place pose is out of reach
  }
  if (c.action != PostPickCheck::Action::regrasp || !allow_regrasp) return false;
  c.corrected = true;
  return true;
}

}  // namespace

Pose PickPlace::with_yaw_error(const std::string& type, const Pose& T_base_part, int stable_pose,
                               PickOutcome& out) const {
  if (!grasp_yaw_error_) return T_base_part;
  const double e = grasp_yaw_error_(type);
  if (e == 0.0) return T_base_part;
  // the part believed turned by e about the tool axis of its grasp (the grasp's centre stays)
  const auto ups = std::find_if(stable_up_.begin(), stable_up_.end(),
                                [&](const auto& u) { return u.first == type; });
  const Eigen::Matrix3d R_now = measured_tool(backend_).linear();
  const grasp::GraspChoice choice =
      stable_pose >= 0          ? db_.select(type, stable_pose, T_base_part, R_now)
      : ups != stable_up_.end() ? db_.select(type, T_base_part, ups->second, R_now)
                                : grasp::GraspChoice{};
  if (!choice.grasp) return T_base_part;
  out.injected_yaw_error_rad = e;
  return choice.T_tool * Eigen::AngleAxisd(e, Eigen::Vector3d::UnitZ()) * choice.T_tool.inverse() *
         T_base_part;
}

bool PickPlace::go_initial(std::string* reason) {
  PickOutcome o;
  Runner r(backend_, config_, o);
  const bool ok = r.joint_move(config_.initial_q, "initial");
  if (!ok && reason) *reason = o.reason;
  return ok;
}

bool PickPlace::lift(double dz_m, std::string* reason) {
  PickOutcome o;
  Runner r(backend_, config_, o);
  Pose T = measured_tool(backend_);
  T.translation().z() += dz_m;
  const bool ok = r.line(T, "lift");
  if (!ok && reason) *reason = o.reason;
  return ok;
}

bool PickPlace::recover_from_stop(double lift_m, std::string* reason) {
  PickOutcome out;
  const std::unique_ptr<CellTask> task = recover_task(lift_m, out);
  CellRuntime(backend_).run(*task);
  if (!out.success && reason) *reason = out.reason;
  return out.success;
}

namespace {

// After a safety stop, without blocking: reset the core (up to 20 times, 0.05 s apart, until
// the cause is gone), move a joint the stop left out of its range back in, lift the tool
// straight up, go to the initial point; a failed motion is followed by another reset.
class RecoveryTask final : public CellTask {
 public:
  RecoveryTask(CellBackend& b, const SequenceConfig& cfg, double lift_m, PickOutcome& out)
      : b_(b), r_(b, cfg, motion_), cfg_(cfg), lift_m_(lift_m), out_(out) {
    r_.blocking = false;
    out_ = PickOutcome{};
  }

 private:
  enum class S : std::uint8_t {
    resetting,
    cleared,
    range,
    range_failed,
    lift,
    lift_failed,
    lift_cleared,
    home,
    home_failed,
    failed,
    succeeded,
  };
  Step step() override {
    if (running_) {
      if (!run_.poll(b_)) return Step::wait(SkillRun::poll_period_s());
      running_ = false;
      return go(r_.finish(cur_, run_.status()) ? on_ok_ : on_fail_);
    }
    switch (s_) {
      case S::resetting:
        if (resets_ < 20 && !idle()) {
          b_.core().reset();
          ++resets_;
          return Step::wait(0.05);
        }
        return go(after_reset_);
      case S::cleared:
        if (!idle()) return fail(not_cleared("the fault does not clear"));
        return go(S::range);
      case S::range:
        return range();
      case S::range_failed:
      case S::home_failed:
        why_ = motion_.reason;
        return reset_then(S::failed);
      case S::lift: {
        // a stop near the belt may leave a finger against a rail or the part: first straight up,
        // then the joint-space move home (which would otherwise drag the fingers through it)
        Pose T = measured_tool(b_);
        T.translation().z() += lift_m_;
        return move(r_.prep_line(cur_, T, "lift"), S::home, S::lift_failed);
      }
      case S::lift_failed:
        spdlog::warn("lifting the tool after the stop failed: {}", motion_.reason);
        return reset_then(S::lift_cleared);
      case S::lift_cleared:
        if (!idle())
          return fail("the fault after the lift does not clear (" +
                      control::describe_safety_flags(b_.core().faults()) + ")");
        return go(S::home);
      case S::home:
        return move(r_.prep_joint_move(cur_, cfg_.initial_q, "initial"), S::succeeded,
                    S::home_failed);
      case S::failed:
        return fail(why_);
      case S::succeeded:
        out_.success = true;
        return Step::done();
    }
    return Step::done();
  }

  Step go(S s) {
    s_ = s;
    return Step::next();
  }
  bool idle() const { return b_.core().core_state() == control::CoreState::idle; }
  // reset the core until it is idle (at most 20 times, 0.05 s apart), then `then`
  Step reset_then(S then) {
    resets_ = 0;
    after_reset_ = then;
    return go(S::resetting);
  }
  std::string not_cleared(const char* what) const {
    const control::SafetyReport rep = b_.core().last_fault_report();
    std::string s = std::string(what) + " (" + control::describe_safety_flags(b_.core().faults());
    if (rep.joint >= 0)
      s += fmt::format(", joint {} at {:.2f} deg, limit {:.2f} deg", rep.joint + 1,
                       rep.value * 180 / M_PI, rep.limit * 180 / M_PI);
    return s + ")";
  }
  Step fail(std::string why) {
    out_.reason = std::move(why);
    return Step::done();
  }
  // a joint out of its range (the stop braked it past its limit, or whatever faulted left it
  // there): the reset cleared the fault into the monitor's recovery allowance, where that joint
  // may only move back in; so first that joint alone back inside its range, then the lift
  Step range() {
    const control::RobotState st = b_.core().state();
    control::JointVector q, back;
    for (int i = 0; i < control::kDof; ++i) q[i] = st.q[i];
    if (!control::recovery_target(b_.core().config().safety, q, cfg_.recovery_clearance_deg * kDeg,
                                  back))
      return go(S::lift);
    for (int i = 0; i < control::kDof; ++i)
      if (back[i] != q[i])
        spdlog::warn("joint {} at {:.2f} deg is out of its range: moving it back to {:.2f} deg",
                     i + 1, q[i] * 180 / M_PI, back[i] * 180 / M_PI);
    return move(r_.prep_joint_move(cur_, back, "back into the joint range"), S::lift,
                S::range_failed);
  }
  // one motion (prepared from the arm's state now), then `ok` or `failed`
  Step move(bool prepared, S ok, S failed) {
    on_ok_ = ok;
    on_fail_ = failed;
    if (!prepared) return go(failed);
    if (!run_.start(b_, *cur_.active(), cur_.timeout_s))
      return go(r_.finish(cur_, run_.status()) ? ok : failed);
    running_ = true;
    return Step::wait(SkillRun::poll_period_s());
  }

  CellBackend& b_;
  PickOutcome motion_;  // the last motion's failure
  Runner r_;
  const SequenceConfig& cfg_;
  double lift_m_;
  PickOutcome& out_;
  S s_ = S::resetting, after_reset_ = S::cleared, on_ok_ = S::failed, on_fail_ = S::failed;
  bool running_ = false;
  int resets_ = 0;
  std::string why_;
  StageSkill cur_;
  SkillRun run_;
};

}  // namespace

std::unique_ptr<CellTask> PickPlace::recover_task(double lift_m, PickOutcome& out) {
  return std::make_unique<RecoveryTask>(backend_, config_, lift_m, out);
}

Pose PickPlace::place_pose(const std::string& type, const grasp::GraspChoice& choice,
                           const Pose& T_base_part, double extra_yaw_rad) const {
  const PlaceSpot* s = config_.spot(type);
  if (!s || !choice.grasp) return choice.T_tool;
  const model::PlatformConfig* pl = nullptr;
  for (const auto& p : cell_.platforms)
    if (p.name == s->platform) pl = &p;
  if (!pl) return choice.T_tool;
  const Pose T_base_world = backend_.model().T_world_base.inverse();
  const Eigen::Vector3d spot =
      T_base_world * Eigen::Vector3d(pl->center.x() + s->offset_xy.x(),
                                     pl->center.y() + s->offset_xy.y(), pl->center.z());
  const Eigen::Vector3d part = T_base_part.translation();
  // the part keeps its pose relative to the tool: move it rigidly, turned about the vertical by the
  // base rotation between pick and place (the wrist stays as it was) plus the spot's yaw
  const double dpsi =
      std::atan2(spot.y(), spot.x()) - std::atan2(part.y(), part.x()) + s->yaw_rad + extra_yaw_rad;
  const double belt_top = (T_base_world * Eigen::Vector3d(0, 0, cell_.conveyor.top_height_m)).z();
  const double dz = spot.z() - belt_top + config_.release_clearance_m;
  const Eigen::Vector3d target(spot.x(), spot.y(), part.z() + dz);
  const Pose D = Eigen::Translation3d(target) * Eigen::AngleAxisd(dpsi, Eigen::Vector3d::UnitZ()) *
                 Eigen::Translation3d(-part);
  return D * choice.T_tool;
}

// one pick's plan, kept by its steps while they run
struct PickJob {
  std::string type;
  Pose T_base_part = Pose::Identity();  // as the grasp is made (an injected yaw error in it)
  grasp::GraspChoice taught, choice;    // the taught grasp; the one made (revised)
  PickPlace::PlacePlan plan;
  double t0 = 0;
  std::optional<control::GripperAction> close;  // read after its end (object detected)
  bool no_object = false, regrasp = false;
};

std::shared_ptr<PickJob> PickPlace::prepare_pick(const std::string& type,
                                                 const Pose& T_base_part_seen, int stable_pose,
                                                 PickOutcome& out) {
  auto job = std::make_shared<PickJob>();
  job->type = type;
  job->T_base_part = with_yaw_error(type, T_base_part_seen, stable_pose, out);
  const Pose& T_base_part = job->T_base_part;
  job->t0 = backend_.time_s();
  bool clear = true;
  job->taught = select_grasp(type, T_base_part, stable_pose, &clear, &out.opening_m);
  const grasp::GraspChoice& taught = job->taught;
  if (!taught.grasp) {
    out.failure = PickFailure::no_grasp;
    out.reason = "no grasp for " + type +
                 (stable_pose >= 0 ? " stable pose " + std::to_string(stable_pose) : std::string());
    return nullptr;
  }
  if (!clear) {
    out.failure = PickFailure::unreachable;
    out.reason = "every equivalent grasp brings an open finger within " +
                 fmt::format("{:.0f}", config_.finger_clearance_m * 1000) +
                 " mm of a conveyor rail";
    return nullptr;
  }
  out.stable_pose = taught.grasp->stable_pose;
  out.wrist_rotation_rad = taught.wrist_rotation_rad;
  if (!plan_place(type, taught, T_base_part, job->plan, out)) return nullptr;
  out.T_base_part_placed = job->plan.T_place * taught.T_tool.inverse() * T_base_part;
  // the grasp revised by past grasps (issue #9): the part then sits in the fingers as taught, so
  // the taught place plan holds
  job->choice = taught;
  if (grasp_revision_) {
    grasp::GraspChoice& choice = job->choice;
    choice.T_tool = grasp_revision_(
        PostPickContext{type, out.stable_pose, T_base_part, taught.T_tool, taught.T_tool});
    choice.T_pre = choice.T_tool * Eigen::Translation3d(0, 0, -taught.grasp->approach_m);
    if (!fingers_clear_of_rails(choice, out.opening_m))
      choice = taught;  // the revision would touch a rail
  }
  return job;
}

bool PickPlace::joint_path_clear(const JointVector& q_from, const JointVector& q_to,
                                 const PathCheck& what, double* duration_s) const {
  // the path of the move the sequence makes (sequence_joint_move()), planned from rest
  control::ArmKinematics kin(backend_.model());
  const auto mv = sequence_joint_move(backend_, config_);
  control::JointReference from;
  from.q = q_from;
  if (!mv->set_target(q_to, config_.speed_factor)) return false;
  mv->prepare(&from, kin);
  const motion::Trajectory<control::kDof>* traj = mv->planned_path();
  if (!traj) return false;
  if (duration_s) *duration_s = traj->duration();
  const model::FingerJoints fq =
      model::finger_targets(cell_.gripper, gripper_geometry_, what.mode, what.opening_m);
  const model::FingerBoxes fingers = model::finger_boxes(cell_.gripper, gripper_geometry_, fq);
  const std::vector<Eigen::Vector3d>* held = what.held.empty() ? nullptr : part_mesh(what.held);
  const std::vector<Eigen::Vector3d>* avoid = what.avoid.empty() ? nullptr : part_mesh(what.avoid);
  const double c = config_.path_clearance_m;
  // the held part's bounding box in its part frame (against the other parts on the belt)
  model::OrientedBox held_bounds{"held", Pose::Identity(), Eigen::Vector3d::Zero()};
  if (held && !held->empty()) {
    Eigen::Vector3d lo = held->front(), hi = held->front();
    for (const Eigen::Vector3d& x : *held) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    held_bounds.T.translation() = 0.5 * (lo + hi);
    held_bounds.half = 0.5 * (hi - lo);
  }
  // how far from the tool point the fingers and the held part reach, and each belt part's
  // vertices from its origin: a part farther off the tool at an instant is not checked there
  double reach = 0.0;
  for (const model::OrientedBox& f : fingers)
    reach = std::max(reach, f.T.translation().norm() + f.half.norm());
  if (held)
    reach = std::max(
        reach, (what.T_tool_held * held_bounds.T).translation().norm() + held_bounds.half.norm());
  std::vector<double> part_radius;
  part_radius.reserve(belt_parts_.size());
  for (const BeltPart& bp : belt_parts_) {
    double r = 0.0;
    if (const std::vector<Eigen::Vector3d>* m = part_mesh(bp.type))
      for (const Eigen::Vector3d& x : *m) r = std::max(r, x.norm());
    part_radius.push_back(r);
  }
  motion::DofVector<control::kDof> p, v, a, j;
  const int n = config_.path_check_samples;
  for (int k = 0; k <= n; ++k) {
    const double t_k = traj->duration() * k / n;
    traj->at_time(t_k, p, v, a, j);
    JointVector q;
    for (int i = 0; i < control::kDof; ++i) q[i] = p[static_cast<std::size_t>(i)];
    const Pose T = kin.tool_at(q);
    for (const model::OrientedBox& f : fingers) {
      model::OrientedBox fb = f;
      fb.T = T * f.T;
      for (const model::OrientedBox& o : obstacles_base_)
        if (model::boxes_overlap(o, fb, c)) return false;
      if (avoid)
        for (const Eigen::Vector3d& x : *avoid)
          if (model::point_in_box(fb, what.T_base_avoid * x, c)) return false;
    }
    if (held) {
      const Pose T_part = T * what.T_tool_held;
      for (const Eigen::Vector3d& x : *held)
        for (const model::OrientedBox& o : obstacles_base_)
          if (model::point_in_box(o, T_part * x, c)) return false;
    }
    for (std::size_t b = 0; b < belt_parts_.size(); ++b) {
      const BeltPart& bp = belt_parts_[b];
      const std::vector<Eigen::Vector3d>* m = part_mesh(bp.type);
      if (!m) continue;
      model::OrientedBox held_box = held_bounds;
      held_box.T = T * what.T_tool_held * held_bounds.T;
      // a moving part: where it is at this instant of the move, and on its way over the spread
      // (every finger_sweep_step_m of its travel)
      const double speed = bp.v_base.norm();
      const double travel = speed * what.t_spread_s;
      const int shifts =
          speed > 0 ? 1 + static_cast<int>(std::ceil(travel / config_.finger_sweep_step_m)) : 1;
      for (int i = 0; i < shifts; ++i) {
        const double t =
            what.t_start_s + t_k + (shifts > 1 ? what.t_spread_s * i / (shifts - 1) : 0.0);
        const Eigen::Vector3d shift = bp.v_base * t;
        if ((bp.T_base_part.translation() + shift - T.translation()).norm() >
            part_radius[b] + reach + c)
          continue;
        for (const Eigen::Vector3d& x : *m) {
          const Eigen::Vector3d p_base = bp.T_base_part * x + shift;
          for (const model::OrientedBox& f : fingers) {
            model::OrientedBox fb = f;
            fb.T = T * f.T;
            if (model::point_in_box(fb, p_base, c)) return false;
          }
          if (held && model::point_in_box(held_box, p_base, c)) return false;
        }
      }
    }
  }
  return true;
}

const std::vector<Eigen::Vector3d>* PickPlace::part_mesh(const std::string& type) const {
  const auto it = std::find_if(part_vertices_.begin(), part_vertices_.end(),
                               [&](const auto& e) { return e.first == type; });
  return it == part_vertices_.end() ? nullptr : &it->second;
}

double PickPlace::min_opening(const std::string& type, const grasp::GraspChoice& choice,
                              const Pose& T_base_part) const {
  const std::vector<Eigen::Vector3d>* mesh = part_mesh(type);
  if (!choice.grasp || !mesh) return 0.0;
  const int axis =
      choice.grasp->mode == grasp::GraspMode::scissor ? 1 : 0;  // the closing axis of the tool
  const Pose T_tool_part = choice.T_tool.inverse() * T_base_part;
  const double band =
      cell_.gripper.pad_length_m / 2 + config_.part_clearance_m;  // below the pads' lower end: free
  double half = 0.0;
  for (const Eigen::Vector3d& v : *mesh) {
    const Eigen::Vector3d p = T_tool_part * v;
    if (p.z() <= band) half = std::max(half, std::abs(p[axis]));
  }
  return 2.0 * (half + config_.part_clearance_m);
}

double PickPlace::pad_contact(const std::string& type, const grasp::GraspChoice& choice,
                              const Pose& T_base_part) const {
  const std::vector<Eigen::Vector3d>* mesh = part_mesh(type);
  if (!choice.grasp || !mesh || mesh->empty()) return 0.0;
  const Pose T_tool_part = choice.T_tool.inverse() * T_base_part;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& v : *mesh) {
    const double z = (T_tool_part * v).z();
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  const double half = cell_.gripper.pad_length_m / 2;  // the pads are centred on the tool centre
  return std::max(0.0, std::min(half, hi) - std::max(-half, lo)) / (2 * half);
}

double PickPlace::part_top_above_fingertips(const std::string& type,
                                            const grasp::GraspChoice& choice,
                                            const Pose& T_base_part) const {
  const std::vector<Eigen::Vector3d>* mesh = part_mesh(type);
  if (!choice.grasp || !mesh || mesh->empty()) return 0.0;
  const Pose T_tool_part = choice.T_tool.inverse() * T_base_part;
  double top = std::numeric_limits<double>::infinity();  // tool z runs from the palm into the part
  for (const Eigen::Vector3d& v : *mesh) top = std::min(top, (T_tool_part * v).z());
  return cell_.gripper.pad_length_m / 2 - top;
}

bool PickPlace::part_passes_fingers(const std::string& type, const grasp::GraspChoice& choice,
                                    const Pose& T_base_part, double hover_m,
                                    const Eigen::Vector3d& dir, double travel_m,
                                    double clearance_m) const {
  const std::vector<Eigen::Vector3d>* mesh = part_mesh(type);
  if (!choice.grasp || !mesh) return true;
  const model::FingerJoints q = model::finger_targets(
      cell_.gripper, gripper_geometry_, hal_mode(choice.grasp->mode), choice.grasp->opening_m);
  Pose T_hover = choice.T_tool;
  T_hover.translation().z() += hover_m;
  model::FingerBoxes fingers = model::finger_boxes(cell_.gripper, gripper_geometry_, q);
  for (model::OrientedBox& f : fingers) f.T = T_hover * f.T;  // tool -> base frame
  const double step = config_.finger_sweep_step_m;
  for (const Eigen::Vector3d& v : *mesh) {
    const Eigen::Vector3d p = T_base_part * v;
    for (double back = 0; back <= travel_m + 1e-9; back += step) {
      const Eigen::Vector3d x = p - back * dir;
      for (const model::OrientedBox& f : fingers)
        if (model::point_in_box(f, x, clearance_m)) return false;
    }
  }
  return true;
}

bool PickPlace::fingers_clear_of_rails(const grasp::GraspChoice& choice, double opening_m) const {
  if (!choice.grasp) return true;
  const model::FingerJoints q = model::finger_targets(cell_.gripper, gripper_geometry_,
                                                      hal_mode(choice.grasp->mode), opening_m);
  const model::FingerBoxes fingers = model::finger_boxes(cell_.gripper, gripper_geometry_, q);
  // the rails are 15 mm proud of the belt: the lower end matters
  const int samples = config_.rail_check_samples;
  for (int k = 0; k <= samples; ++k) {
    Pose T = choice.T_tool;
    const double s = static_cast<double>(k) / samples;
    T.translation() = (1 - s) * choice.T_pre.translation() + s * choice.T_tool.translation();
    for (const model::OrientedBox& f : fingers) {
      model::OrientedBox fb = f;
      fb.T = T * f.T;
      for (const model::OrientedBox& r : rails_base_)
        if (model::boxes_overlap(r, fb, config_.finger_clearance_m)) return false;
    }
  }
  return true;
}

grasp::GraspChoice PickPlace::select_grasp(const std::string& type, const Pose& T_base_part,
                                           int stable_pose, bool* fingers_clear,
                                           double* opening_m) const {
  const Eigen::Matrix3d R_now = measured_tool(backend_).linear();
  grasp::GraspChoice choice;
  if (stable_pose >= 0) {
    choice = db_.select(type, stable_pose, T_base_part, R_now);
  } else {
    for (const auto& [name, ups] : stable_up_)
      if (name == type) choice = db_.select(type, T_base_part, ups, R_now);
  }
  if (fingers_clear) *fingers_clear = true;
  if (opening_m) *opening_m = choice.grasp ? choice.grasp->opening_m : 0.0;
  if (!choice.grasp) return choice;
  if (fingers_clear_of_rails(choice, choice.grasp->opening_m)) {
    // the narrowest opening that still clears the part (a shorter close), when the fingertips
    // at pre-pick are clear above the part's top (the joint move there keeps the path clearance)
    if (config_.narrow_pre_grasp && opening_m &&
        choice.grasp->approach_m - part_top_above_fingertips(type, choice, T_base_part) >=
            2 * config_.path_clearance_m) {
      const double w = std::max(min_opening(type, choice, T_base_part), hal::kGripperMinWidthM);
      if (w < choice.grasp->opening_m && fingers_clear_of_rails(choice, w)) *opening_m = w;
    }
    return choice;
  }
  // a part near a rail, in order of preference: an equivalent grasp turned about the approach axis
  // (the single finger A on the belt's side rather than over the rail) at the taught opening;
  // then narrower openings that still clear the part; then the same a little higher up the part
  // (the pads' lower ends over the rail top) while the pads keep most of their length on it
  const double taught = choice.grasp->opening_m;
  const std::vector<grasp::GraspChoice> eq = grasp::OperationDb::equivalents(choice, R_now);
  const double step_m = config_.grasp_raise_step_m;
  const int raises = static_cast<int>(std::floor(config_.max_grasp_raise_m / step_m + 1e-9));
  for (int k = 0; k <= raises; ++k) {
    const double raise = k * step_m;
    std::vector<grasp::GraspChoice>
        raised;  // the equivalents this much higher with the pads on the part
    for (const grasp::GraspChoice& c0 : eq) {
      grasp::GraspChoice c = c0;
      if (raise > 0) {
        c.T_tool = c0.T_tool * Eigen::Translation3d(0, 0, -raise);  // back along the approach axis
        c.T_pre = c0.T_pre * Eigen::Translation3d(0, 0, -raise);
        if (pad_contact(type, c, T_base_part) < config_.min_pad_contact) continue;
      }
      raised.push_back(c);
    }
    for (const bool narrow : {false, true}) {
      for (const grasp::GraspChoice& c : raised) {
        const double lo =
            narrow ? std::max(min_opening(type, c, T_base_part), hal::kGripperMinWidthM) : taught;
        const double dw = config_.opening_step_m;
        for (double w = narrow ? taught - dw : taught; w >= lo - 1e-9; w -= dw) {
          if (!fingers_clear_of_rails(c, w)) continue;
          const double err = choice.stable_pose_error_rad;
          choice = c;
          choice.stable_pose_error_rad = err;
          if (opening_m) *opening_m = w;
          return choice;
        }
      }
    }
  }
  if (fingers_clear) *fingers_clear = false;
  return choice;
}

bool PickPlace::plan_place(const std::string& type, const grasp::GraspChoice& choice,
                           const Pose& T_base_part, PlacePlan& plan, PickOutcome& out) {
  if (!config_.spot(type)) {
    out.failure = PickFailure::no_place;
    out.reason = "no place spot for type " + type;
    return false;
  }
  control::ArmKinematics kin(backend_.model());
  const robot::RobotModel& model = backend_.model();
  const control::JointMotionLimits lim = control::JointMotionLimits::from_model(model);
  // where the transfer starts (quickest_place_yaw): the grasp's approach point as the arm reaches
  // it from the initial point
  JointVector q_lift;
  const bool timed = config_.quickest_place_yaw &&
                     solve_via_point(kin, model, choice.T_pre, config_.initial_q, q_lift);
  // the place and pre-place poses must be reachable before the part is picked: the part's yaw
  // on the platform is free, so other yaws are tried when the nominal one is out of reach (a
  // symmetric equivalent of the recognized pose can turn the wrist beyond its limits); with
  // quickest_place_yaw every reachable one is timed and the quickest kept
  double best_s = std::numeric_limits<double>::infinity();
  PlacePlan best;
  for (const double off_deg : {0.0, 90.0, -90.0, 180.0, 45.0, -45.0, 135.0, -135.0}) {
    PlacePlan p;
    p.T_place = place_pose(type, choice, T_base_part, off_deg * M_PI / 180.0);
    p.T_pre_place = p.T_place;
    p.T_pre_place.translation().z() += config_.pre_place_height_m;
    JointVector q_pre, q_place;
    if (!solve_via_point(kin, model, p.T_pre_place, config_.initial_q, q_pre) ||
        !solve_via_point(kin, model, p.T_place, q_pre, q_place))
      continue;
    if (!timed) {
      plan = p;
      return true;
    }
    const double t_s =
        joint_move_time(lim, q_lift, q_pre) + joint_move_time(lim, q_pre, config_.initial_q);
    if (t_s < best_s) {
      best_s = t_s;
      best = p;
    }
  }
  if (std::isfinite(best_s)) {
    plan = best;
    return true;
  }
  out.failure = PickFailure::unreachable;
  out.reason = "place: no reachable yaw on the platform for this grasp";
  return false;
}

namespace {

// a check that answers at once (PickPlace::set_post_pick_hook) as a task
class InstantCheck final : public CellTask {
 public:
  InstantCheck(PostPickHook hook, PostPickContext ctx, PostPickCheck& check)
      : hook_(std::move(hook)), ctx_(std::move(ctx)), check_(check) {}

 private:
  Step step() override {
    check_ = hook_(ctx_);
    return Step::done();
  }
  PostPickHook hook_;
  PostPickContext ctx_;
  PostPickCheck& check_;
};

// the post-pick check of a part lifted elsewhere, then its place-yaw correction (no re-grasp)
class HeldCheck final : public CellTask {
 public:
  HeldCheck(CellBackend& b, const SequenceConfig& cfg, std::unique_ptr<CellTask> check,
            PickPlace::PlacePlan& plan, PickOutcome& out)
      : b_(b), cfg_(cfg), check_(std::move(check)), plan_(plan), out_(out) {}

 private:
  Step step() override {
    const double wait = check_->tick();
    if (!check_->finished()) return Step::wait(wait);
    Runner r(b_, cfg_, out_);
    (void)wants_regrasp(r, out_, plan_.T_pre_place, plan_.T_place, false);
    return Step::done();
  }
  CellBackend& b_;
  const SequenceConfig& cfg_;
  std::unique_ptr<CellTask> check_;
  PickPlace::PlacePlan& plan_;
  PickOutcome& out_;
};

}  // namespace

void PickPlace::set_post_pick_hook(PostPickHook hook) {
  if (!hook) {
    post_pick_task_ = nullptr;
    return;
  }
  post_pick_task_ = [hook = std::move(hook)](const PostPickContext& ctx, PostPickCheck& check) {
    return std::make_unique<InstantCheck>(hook, ctx, check);
  };
}

std::unique_ptr<CellTask> PickPlace::check_held_task(const PostPickContext& ctx, PlacePlan& plan,
                                                     PickOutcome& out) {
  if (!post_pick_task_) return nullptr;
  return std::make_unique<HeldCheck>(backend_, config_, post_pick_task_(ctx, out.check), plan, out);
}

namespace {

// how far the fingers open to release the part: the grasp's opening, or (narrow_place_open) as far
// as clears the held part by part_clearance_m a side, never wider than the grasp's
double place_opening(const PickPlace& pp, const grasp::Grasp& g, const PickPlace::PlacePlan& plan) {
  if (!pp.config().narrow_place_open) return g.opening_m;
  grasp::GraspChoice at_place;
  at_place.grasp = &g;
  at_place.T_tool = plan.T_place;
  at_place.T_pre = plan.T_pre_place;
  const double w = pp.min_opening(g.part, at_place, plan.T_place * g.T_part_tool.inverse());
  return w > 0 ? std::clamp(w, hal::kGripperMinWidthM, g.opening_m) : g.opening_m;
}

// steps 4-7 of the sequence with the part in the hand (place_held, place_task)
std::vector<Stage> place_stages(const PickPlace& pp, CellBackend& backend,
                                const SequenceConfig& config, const grasp::Grasp& g,
                                std::shared_ptr<const PickPlace::PlacePlan> plan, PickOutcome& out,
                                bool back_to_initial = true) {
  struct Shared {
    double t_pick = 0, peak_speed = 0;
    bool direct = false;  // post-pick straight to pre-place (no initial point between)
  };
  auto sh = std::make_shared<Shared>();
  const hal::GripperMode mode = hal_mode(g.mode);
  // measured tool speed of the last motion, where the backend knows it (the sim, blocking runs)
  auto note_peak = [&backend, sh](Runner& r) {
    if (r.blocking)
      sh->peak_speed = std::max(sh->peak_speed, backend.last_skill_peaks().tool_speed_mps);
  };
  std::vector<Stage> st;
  // 4 initial point: a clearance via point for the arm; at it the wrist (joint 7) keeps its angle
  // so the held part is not swung round twice (pick -> initial -> place turned it ~2.4 rad).
  // direct_to_pre_place passes it by when the joint move from the lift straight to pre-place
  // keeps the held part and the fingers clear of the conveyor, its rails and the platforms, and
  // the way back from there keeps the open fingers clear. Pre-place is solved from the via point
  // (the arm's posture there is the one it has by the via point: solved from the lift's posture
  // it could take another branch, from which the unchecked way back swept the open fingers
  // through the near rail and the belt)
  st.emplace_back([&pp, &backend, &config, &g, &out, plan, sh, mode](Runner& r, StageSkill& s) {
    sh->t_pick = backend.time_s();
    out.reached = PickStep::initial;
    const JointVector q_now = measured_q(backend);
    JointVector q_via = config.initial_q;
    const int last = backend.model().dof() - 1;
    q_via[last] = q_now[last];
    JointVector q_pre;
    if (config.direct_to_pre_place &&
        solve_via_point(r.kin, backend.model(), plan->T_pre_place, q_via, q_pre)) {
      PickPlace::PathCheck held;
      held.mode = mode;
      held.opening_m = g.opening_m;
      held.held = g.part;
      held.T_tool_held = g.T_part_tool.inverse();
      PickPlace::PathCheck open;
      open.mode = mode;
      open.opening_m = g.opening_m;
      double t_held = 0;
      sh->direct = pp.joint_path_clear(q_now, q_pre, held, &t_held);
      // the way back starts after the place (down, open, up): a part on a running belt is
      // checked over the place's allowance after the move to pre-place
      open.t_start_s = t_held;
      open.t_spread_s = config.moving_part_allowance_s;
      sh->direct = sh->direct && pp.joint_path_clear(q_pre, config.initial_q, open);
      if (sh->direct) {
        out.reached = PickStep::pre_place;
        return r.prep_joint_move(s, q_pre, "pre-place");
      }
    }
    return r.prep_joint_move(s, q_via, "initial");
  });
  // 5 pre-place
  st.emplace_back([&out, plan, note_peak, sh](Runner& r, StageSkill& s) {
    note_peak(r);
    if (sh->direct) return true;
    out.reached = PickStep::pre_place;
    return r.prep_joint_move_to_pose(s, plan->T_pre_place, "pre-place");
  });
  // the part must still be in the hand after the transfer
  st.emplace_back([&backend, &out, note_peak](Runner& r, StageSkill&) {
    note_peak(r);
    if (backend.gripper().read(static_cast<hal::TimeNs>(backend.time_s() * 1e9), 1e-3) ==
            hal::Result::kOk &&
        !backend.gripper().status().object_detected) {
      out.failure = PickFailure::object_lost;
      out.reason = "the object was lost during the transfer";
      return false;
    }
    return true;
  });
  // 6 place: down, open
  st.emplace_back([&out, plan](Runner& r, StageSkill& s) {
    out.reached = PickStep::place;
    return r.prep_line(s, plan->T_place, "place");
  });
  st.emplace_back([&pp, &backend, &g, plan, mode](Runner& r, StageSkill& s) {
    auto open =
        std::make_unique<control::GripperAction>(backend.gripper(), r.cfg.gripper_timeout_s);
    (void)open->set_opening(place_opening(pp, g, *plan), mode, g.force_n);
    r.prep_gripper(s, std::move(open), "place open");
    return true;
  });
  // 7 post-place, back to the initial point
  st.emplace_back([&out, plan](Runner& r, StageSkill& s) {
    out.reached = PickStep::post_place;
    return r.prep_line(s, plan->T_pre_place, "post-place");
  });
  st.emplace_back([&backend, &config, &out, sh, back_to_initial](Runner& r, StageSkill& s) {
    out.place_duration_s = backend.time_s() - sh->t_pick;
    if (!back_to_initial) return true;  // the caller goes on from above the platform
    out.reached = PickStep::back_to_initial;
    return r.prep_joint_move(s, config.initial_q, "back to initial");
  });
  st.emplace_back([&out, sh, note_peak](Runner& r, StageSkill&) {
    note_peak(r);
    out.peak_tool_speed_mps = sh->peak_speed;
    out.reached = PickStep::done;
    out.success = true;
    return true;
  });
  return st;
}

// steps 1-3 (pick), the grasp check's decision and a re-grasp's put-back, then steps 4-7
std::vector<Stage> pick_stages(const PickPlace& pp, CellBackend& backend,
                               const SequenceConfig& config, const PostPickTask& hook,
                               const std::shared_ptr<PickJob>& job, PickOutcome& out) {
  const grasp::Grasp& g = *job->taught.grasp;
  const hal::GripperMode mode = hal_mode(g.mode);
  PickJob* j = job.get();  // the stages keep `job` alive (the last one holds it)
  std::vector<Stage> st;
  auto open_to = [&backend, &g, mode](Runner& r, StageSkill& s, double w, const char* what) {
    auto open =
        std::make_unique<control::GripperAction>(backend.gripper(), r.cfg.gripper_timeout_s);
    const bool ok = open->set_opening(w, mode, g.force_n);
    r.prep_gripper(s, std::move(open), what);
    return ok;
  };
  // 1 pre-pick: open to the taught opening in the grasp's mode, then to the approach point: a
  // joint move when its checked path is clear (pre_pick_joint_move), else a straight line at the
  // via-point height (an unchecked joint-space path from the initial point can dip the open
  // fingers into the belt rails)
  auto open_stage = [&out, open_to](Runner& r, StageSkill& s) {
    if (open_to(r, s, out.opening_m, "pre-pick open")) return true;
    out.failure = PickFailure::gripper_failed;
    out.reason = std::string("pre-pick open: ") + s.error();
    return false;
  };
  // open_while_moving: the fingers are sent to the opening by the core's gripper channel as the
  // move to pre-pick begins and only confirmed at pre-pick (the GripperAction below)
  st.emplace_back([&backend, &g, &out, mode, open_stage](Runner& r, StageSkill& s) {
    out.reached = PickStep::pre_pick;
    if (!r.cfg.open_while_moving) return open_stage(r, s);
    if (backend.core().command_gripper(opening_command(out.opening_m, mode, g.force_n)))
      return true;
    out.failure = PickFailure::gripper_failed;
    out.reason = "pre-pick open: no gripper on the core's channel";
    return false;
  });
  // a joint move when its path keeps the open fingers clear of the conveyor, its rails and the
  // part (quicker: the line's rotation and its joint-speed check slow it), else the line
  st.emplace_back([&pp, &backend, &out, mode, j](Runner& r, StageSkill& s) {
    const JointVector q_now = measured_q(backend);
    JointVector q_pre;
    if (r.cfg.pre_pick_joint_move &&
        solve_via_point(r.kin, backend.model(), j->choice.T_pre, q_now, q_pre,
                        r.cfg.pre_pick_joint_margin_deg * kDeg)) {
      PickPlace::PathCheck what;
      what.mode = mode;
      what.opening_m = out.opening_m;
      what.avoid = j->type;
      what.T_base_avoid = j->T_base_part;
      if (pp.joint_path_clear(q_now, q_pre, what)) return r.prep_joint_move(s, q_pre, "pre-pick");
    }
    return r.prep_line(s, j->choice.T_pre, "pre-pick");
  });
  st.emplace_back([open_stage](Runner& r, StageSkill& s) {
    return !r.cfg.open_while_moving || open_stage(r, s);
  });
  // 2 pick: along the approach axis, close
  st.emplace_back([&out, j](Runner& r, StageSkill& s) {
    out.reached = PickStep::pick;
    return r.prep_line(s, j->choice.T_tool, "pick approach");
  });
  st.emplace_back([&backend, &g, mode, j](Runner& r, StageSkill& s) {
    control::GripperAction& close = j->close.emplace(backend.gripper(), r.cfg.gripper_timeout_s);
    (void)close.set_request(true, mode, g.force_n);
    s = StageSkill{
        nullptr, [&close] { return close.error(); }, "pick close", true, r.cfg.gripper_timeout_s,
        &close};
    return true;
  });
  // 3 post-pick: back along the approach axis
  st.emplace_back([&out, j](Runner& r, StageSkill& s) {
    out.object_detected = j->close->object_detected();
    out.reached = PickStep::post_pick;
    return r.prep_line(s, j->choice.T_pre, "post-pick");
  });
  st.emplace_back([&out, j, open_to](Runner& r, StageSkill& s) {
    if (out.object_detected) return true;
    out.failure = PickFailure::no_object;
    out.reason = "the gripper closed on nothing";
    j->no_object = true;
    // leave the gripper open for the retry
    if (!open_to(r, s, out.opening_m, "reopen")) s = StageSkill{};
    return true;
  });
  st.emplace_back([&backend, &out, j](Runner&, StageSkill&) {
    out.pick_duration_s = backend.time_s() - j->t0;
    return !j->no_object;
  });
  // 3b grasp check (issue #9): the check's task looks at the held part, then its decision
  st.emplace_back([&out, &hook, j](Runner&, StageSkill& s) {
    if (!hook) return true;
    s.task = hook(PostPickContext{j->type, out.stable_pose, j->T_base_part, j->choice.T_tool,
                                  j->taught.T_tool},
                  out.check);
    return true;
  });
  st.emplace_back([&out, &hook, j](Runner& r, StageSkill&) {
    if (hook) j->regrasp = wants_regrasp(r, out, j->plan.T_pre_place, j->plan.T_place, true);
    return true;
  });
  // a re-grasp: put back where it was picked, open (the opening select_grasp chose), retreat
  st.emplace_back([j](Runner& r, StageSkill& s) {
    return !j->regrasp || r.prep_line(s, j->choice.T_tool, "re-grasp: put back");
  });
  st.emplace_back([&out, j, open_to](Runner& r, StageSkill& s) {
    if (j->regrasp) (void)open_to(r, s, out.opening_m, "re-grasp: open");
    return true;
  });
  st.emplace_back([j](Runner& r, StageSkill& s) {
    return !j->regrasp || r.prep_line(s, j->choice.T_pre, "re-grasp: retreat");
  });
  st.emplace_back([&out, j](Runner&, StageSkill&) {
    if (!j->regrasp) return true;
    const PostPickCheck& c = out.check;
    out.failure = PickFailure::regrasp;
    out.reason = std::isfinite(c.skew_estimate_rad)
                     ? fmt::format("{} grasp ({:+.1f} deg): put back for a new grasp", c.verdict,
                                   c.skew_estimate_rad * 180.0 / M_PI)
                     : c.verdict + " grasp: put back for a new grasp";
    return false;
  });
  for (Stage& s : place_stages(pp, backend, config, g,
                               std::shared_ptr<const PickPlace::PlacePlan>(job, &job->plan), out))
    st.push_back(std::move(s));
  st.emplace_back([&backend, &out, job](Runner&, StageSkill&) {
    out.total_duration_s = backend.time_s() - job->t0;
    return true;
  });
  return st;
}

}  // namespace

PickOutcome PickPlace::run(const std::string& type, const Pose& T_base_part, int stable_pose) {
  PickOutcome out;
  const std::shared_ptr<PickJob> job = prepare_pick(type, T_base_part, stable_pose, out);
  if (!job) return out;
  Runner r(backend_, config_, out);
  (void)run_blocking(r, pick_stages(*this, backend_, config_, post_pick_task_, job, out));
  return out;
}

std::unique_ptr<CellTask> PickPlace::pick_task(const std::string& type, const Pose& T_base_part,
                                               int stable_pose, PickOutcome& out) {
  out = PickOutcome{};
  const std::shared_ptr<PickJob> job = prepare_pick(type, T_base_part, stable_pose, out);
  std::vector<Stage> stages;
  if (job) stages = pick_stages(*this, backend_, config_, post_pick_task_, job, out);
  return std::make_unique<SequenceTask>(backend_, config_, out, std::move(stages));
}

bool PickPlace::place_held(const grasp::Grasp& g, const PlacePlan& plan, PickOutcome& out) {
  Runner r(backend_, config_, out);
  return run_blocking(
      r, place_stages(*this, backend_, config_, g, std::make_shared<PlacePlan>(plan), out));
}

std::unique_ptr<CellTask> PickPlace::place_task(const grasp::Grasp& g, const PlacePlan& plan,
                                                PickOutcome& out, double motion_timeout_s,
                                                bool back_to_initial) {
  return std::make_unique<SequenceTask>(
      backend_, config_, out,
      place_stages(*this, backend_, config_, g, std::make_shared<PlacePlan>(plan), out,
                   back_to_initial),
      motion_timeout_s);
}

std::unique_ptr<CellTask> PickPlace::go_initial_task(PickOutcome& out) {
  std::vector<Stage> st;
  st.emplace_back([this](Runner& r, StageSkill& s) {
    return r.prep_joint_move(s, config_.initial_q, "initial");
  });
  return std::make_unique<SequenceTask>(backend_, config_, out, std::move(st));
}

}  // namespace trackpick::cell
