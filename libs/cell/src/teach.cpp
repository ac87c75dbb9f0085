#include "trackpick/cell/teach.hpp"

#include <cmath>

#include <fmt/format.h>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {
namespace {

constexpr double kMaxForce = 200.0;  // [N] well over an operator's push; a typo guard
constexpr double kMaxTorque = 20.0;  // [N m]
constexpr double kMaxStep = 60.0;    // [s]

Eigen::Vector3d vec3(const ConfigNode& n, double limit, const char* unit) {
  const auto v = n.as_doubles(3);
  for (double x : v) {
    if (!std::isfinite(x)) n.fail("values must be finite numbers");
  }
  const Eigen::Vector3d e(v[0], v[1], v[2]);
  if (e.norm() > limit)
    n.fail(
        fmt::format("magnitude {:.1f} {} over the {:.0f} {} allowed", e.norm(), unit, limit, unit));
  return e;
}

control::GuideMode parse_mode(const ConfigNode& n) {
  return n.as_choice({"translation", "rotation"}) == "rotation" ? control::GuideMode::rotation
                                                                : control::GuideMode::translation;
}

TeachStep parse_step(const ConfigNode& n) {
  if (!n.is_map())
    n.fail(
        "a step is a map: {push: [..], for_s: ..}, {twist: ..}, {wait_s: ..}, {mode: ..} or "
        "{record: NAME}");
  n.allow_only({"push", "twist", "for_s", "wait_s", "mode", "record"});
  TeachStep s;
  const int kinds = (n.has("push") || n.has("twist") ? 1 : 0) + (n.has("wait_s") ? 1 : 0) +
                    (n.has("mode") ? 1 : 0) + (n.has("record") ? 1 : 0);
  if (kinds != 1)
    n.fail("a step needs exactly one of push/twist (with for_s), wait_s, mode, record");
  if (n.has("push") || n.has("twist")) {
    s.kind = TeachStep::Kind::push;
    if (n.has("push")) s.force_N = vec3(n.at("push"), kMaxForce, "N");
    if (n.has("twist")) s.torque_Nm = vec3(n.at("twist"), kMaxTorque, "N m");
    s.duration_s = n.get_double("for_s", 1e-3, kMaxStep);
  } else if (n.has("for_s")) {
    n.at("for_s").fail("for_s belongs to a push or twist step");
  } else if (n.has("wait_s")) {
    s.kind = TeachStep::Kind::wait;
    s.duration_s = n.get_double("wait_s", 1e-3, kMaxStep);
  } else if (n.has("mode")) {
    s.kind = TeachStep::Kind::mode;
    s.mode = parse_mode(n.at("mode"));
  } else {
    s.kind = TeachStep::Kind::record;
    s.name = n.get_string("record");
    if (s.name.empty()) n.at("record").fail("a recorded pose needs a name");
  }
  return s;
}

TeachScript parse(const ConfigNode& root) {
  root.allow_only({"mode", "steps"});
  TeachScript t;
  t.source = root.file();
  if (root.has("mode")) t.mode = parse_mode(root.at("mode"));
  const ConfigNode steps = root.at("steps");
  int i = 0;
  for (const ConfigNode& n : steps.elements()) {
    const int line = n.yaml().Mark().line + 1;
    try {
      TeachStep s = parse_step(n);
      s.line = line;
      t.steps.push_back(s);
    } catch (const ConfigError& e) {
      // the same error with the step's line in front of the field
      const std::string what = e.what();
      const std::string prefix =
          (e.file().empty() ? std::string("<input>") : e.file()) + ": " + e.field() + ": ";
      const std::string message = what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
      throw ConfigError(e.file(),
                        fmt::format("line {}: {}", line,
                                    e.field().empty() ? fmt::format("steps[{}]", i) : e.field()),
                        message);
    }
    ++i;
  }
  if (t.steps.empty()) steps.fail("the script has no steps");
  return t;
}

const char* mode_name(control::GuideMode m) {
  return m == control::GuideMode::rotation ? "rotation" : "translation";
}

}  // namespace

TeachScript load_teach_script(const std::string& path) {
  return parse(ConfigNode::load_file(path));
}

TeachScript parse_teach_script(const std::string& text, const std::string& origin) {
  return parse(ConfigNode::load_string(text, origin));
}

control::HandGuideConfig default_guide_config(const CellBackend& backend) {
  control::HandGuideConfig c;
  // half the model's static friction: the full value, added along the deflection, balances the
  // joint's stiction and holds a released joint deflected (the push would seem to go on)
  for (int i = 0; i < backend.model().dof(); ++i)
    c.friction[i] = 0.5 * backend.model().joints[static_cast<std::size_t>(i)].friction;
  return c;
}

TeachResult run_teach(CellBackend& b, const TeachScript& script,
                      const control::HandGuideConfig& guide_cfg,
                      const std::function<void(const std::string&)>& progress) {
  Disturbance* push = b.disturbance();
  if (push == nullptr)
    throw Error(
        "teach: this cell has no way to push the arm (scripted pushes need the simulated cell)");
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  control::ControlCore& core = b.core();
  TeachResult out;
  const double t0 = b.time_s();
  control::HandGuideConfig cfg = guide_cfg;
  cfg.mode = script.mode;
  control::HandGuide guide(cfg);
  auto fail_if_faulted = [&](const TeachStep* step) {
    if (core.faults() == 0 && core.core_state() != control::CoreState::fault) return;
    push->release();
    throw Error(fmt::format(
        "teach: safety fault {}{}", control::describe_safety_flags(core.faults()),
        step ? fmt::format(" during the step at line {} of {}", step->line, script.source)
             : std::string()));
  };
  auto start_guiding = [&](const TeachStep* step) {
    const std::uint64_t f0 = core.skills_finished();
    if (!core.start(guide))
      throw Error("teach: the core refused hand guiding (state " +
                  std::string(to_string(core.core_state())) + ")");
    b.advance(0.002);
    if (core.skills_finished() > f0 || core.state().skill != control::SkillId::hand_guide)
      throw Error(std::string("teach: hand guiding did not start: ") + guide.error());
    fail_if_faulted(step);
  };
  // runs `seconds`, watching faults and the tool speed
  auto run_for = [&](double seconds, const TeachStep* step) {
    const int n = static_cast<int>(std::llround(seconds * 1000));
    control::RobotState s = core.state();
    Eigen::Vector3d last(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
    for (int k = 0; k < n; ++k) {
      b.advance(0.001);
      s = core.state();
      const Eigen::Vector3d p(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
      out.max_push_speed_mps = std::max(out.max_push_speed_mps, (p - last).norm() / 0.001);
      last = p;
      fail_if_faulted(step);
      if (s.skill != control::SkillId::hand_guide)
        throw Error(std::string("teach: hand guiding ended: ") + guide.error());
    }
  };
  say(fmt::format("guiding in {} mode", mode_name(cfg.mode)));
  start_guiding(nullptr);
  for (const TeachStep& step : script.steps) {
    switch (step.kind) {
      case TeachStep::Kind::push: {
        say(fmt::format(
            "line {}: push {:.1f} {:.1f} {:.1f} N, twist {:.2f} {:.2f} {:.2f} N m for {:.2f} s",
            step.line, step.force_N.x(), step.force_N.y(), step.force_N.z(), step.torque_Nm.x(),
            step.torque_Nm.y(), step.torque_Nm.z(), step.duration_s));
        push->set_tool_wrench(step.force_N, step.torque_Nm);
        run_for(step.duration_s, &step);
        push->release();
        break;
      }
      case TeachStep::Kind::wait:
        say(fmt::format("line {}: wait {:.2f} s", step.line, step.duration_s));
        run_for(step.duration_s, &step);
        break;
      case TeachStep::Kind::mode: {
        say(fmt::format("line {}: {} mode", step.line, mode_name(step.mode)));
        core.request_stop();
        for (int k = 0; k < 5000 && core.core_state() != control::CoreState::idle; ++k) {
          b.advance(0.001);
          fail_if_faulted(&step);
        }
        guide.set_mode(step.mode);
        start_guiding(&step);
        break;
      }
      case TeachStep::Kind::record: {
        // wait until the arm is at rest (tool speed under 1 mm/s over 50 ms, at most 3 s)
        control::RobotState s = core.state();
        Eigen::Vector3d last(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
        int still = 0;
        for (int k = 0; k < 3000 && still < 50; ++k) {
          b.advance(0.001);
          s = core.state();
          const Eigen::Vector3d p(s.tool_position[0], s.tool_position[1], s.tool_position[2]);
          still = (p - last).norm() < 1e-6 ? still + 1 : 0;
          last = p;
          fail_if_faulted(&step);
        }
        control::TaughtPose tp;
        tp.T_base_tool.translation() = last;
        tp.T_base_tool.linear() = Eigen::Quaterniond(s.tool_quaternion[0], s.tool_quaternion[1],
                                                     s.tool_quaternion[2], s.tool_quaternion[3])
                                      .toRotationMatrix();
        for (int i = 0; i < control::kDof; ++i) tp.q[i] = s.q[i];
        out.db.record(step.name, tp);
        say(fmt::format("line {}: recorded '{}' at ({:.4f}, {:.4f}, {:.4f}) m{}", step.line,
                        step.name, last.x(), last.y(), last.z(),
                        still < 50 ? " (the arm was still moving)" : ""));
        break;
      }
    }
  }
  push->release();
  core.request_stop();
  for (int k = 0; k < 5000 && core.core_state() == control::CoreState::active; ++k)
    b.advance(0.001);
  for (int k = 0; k < 5000 && core.core_state() == control::CoreState::stopping; ++k)
    b.advance(0.001);
  out.duration_s = b.time_s() - t0;
  out.faults = control::describe_safety_flags(core.faults());
  return out;
}

}  // namespace trackpick::cell
