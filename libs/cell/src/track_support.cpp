#include "trackpick/cell/track_support.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/hal/gripper.hpp"

namespace trackpick::cell {

tracking::ToolState measured_tool_state(CellBackend& backend, control::ArmKinematics& kin) {
  const control::RobotState s = backend.core().state();
  tracking::ToolState tool;
  Pose T;
  control::Jacobian J;
  control::JointVector qd;
  for (int i = 0; i < control::kDof; ++i) qd[i] = s.qd[i];
  kin.tool_and_jacobian_at(measured_q(s), T, J);
  tool.T_base_tool = T;
  const Vector6d twist = J * qd;
  tool.v = twist.head<3>();
  tool.t = backend.time_s();
  return tool;
}

control::TrackTargetMsg track_msg(const tracking::MotionTarget& m, double t) {
  control::TrackTargetMsg msg;
  msg.stamp_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
  const Eigen::Vector3d r = rotation_vector(m.pose.linear());
  for (int i = 0; i < 3; ++i) {
    msg.position[i] = m.pose.translation()[i];
    msg.rotvec[i] = r[i];
    msg.velocity[i] = m.velocity[i];
  }
  return msg;
}

bool command_gripper(control::ControlCore& core, bool close, const grasp::Grasp& g) {
  hal::GripperCommand c;
  c.activate = true;
  c.mode = hal_mode(g.mode);
  c.position = close ? 255 : hal::gripper_position_for_opening(g.opening_m);
  c.speed = 255;
  c.force =
      static_cast<std::uint8_t>(std::lround(255.0 * (g.force_n - hal::kGripperMinForceN) /
                                            (hal::kGripperMaxForceN - hal::kGripperMinForceN)));
  c.go = true;
  return core.command_gripper(c);
}

const char* contact_phase_label(const tracking::MotionTarget& target,
                                const tracking::ThesisInterceptor* thesis) noexcept {
  if (!thesis) return tracking::to_string(target.phase);
  switch (thesis->phase()) {
    case tracking::InterceptPhase::kFollow:
      return "thesis follow";
    case tracking::InterceptPhase::kStrike:
      return "thesis strike";
    case tracking::InterceptPhase::kApproach:
      return "thesis approach";
    case tracking::InterceptPhase::kDescend:
      return "thesis descend";
    case tracking::InterceptPhase::kClose:
      return "thesis close";
    case tracking::InterceptPhase::kLift:
      return "thesis lift";
    case tracking::InterceptPhase::kDone:
      return "thesis done";
    case tracking::InterceptPhase::kRetreat:
      return "thesis retreat";
  }
  return "thesis ?";
}

void SpeedPeak::log(double commanded_peak_mps, double cap_mps) const {
  spdlog::info(
      "  tool speed: measured peak {:.4f} m/s at {:.2f} s (target phase {}, thesis phase {}), "
      "commanded peak {:.4f} m/s, "
      "cap {:.4f} m/s",
      speed_mps, t_s, seen ? tracking::to_string(target_phase) : "-",
      seen && thesis ? tracking::to_string(thesis_phase) : "-", commanded_peak_mps, cap_mps);
}

void BeltStopOnLift::update(hal::Conveyor& conv, bool closed, tracking::InterceptStatus status,
                            double lift_m) noexcept {
  const bool lifting_now = closed && (status == tracking::InterceptStatus::kLifting ||
                                      status == tracking::InterceptStatus::kDone);
  if (!lifting_now || stopped) return;
  if (!lifting) {
    lifting = true;
    counts_at_lift = conv.status().encoder_counts;
  }
  if (lift_m > kLiftM && !keep_running) {
    conv.stop();
    stopped = true;
  }
}

double BeltStopOnLift::travel_m(const hal::Conveyor& conv) const noexcept {
  const auto& cs = conv.status();
  if (!lifting || !(cs.counts_per_metre > 0)) return -1.0;
  return static_cast<double>(cs.encoder_counts - counts_at_lift) / cs.counts_per_metre;
}

void finish_intercept(control::ControlCore& core, InterceptOutcome& io, bool closed,
                      const grasp::Grasp& g) {
  const control::RobotState st = core.state();
  io.object_detected = !st.gripper_fault && st.gripper_object_detected;
  // a gripper that does not answer (or reports a fault) is not a grasp of nothing
  if (io.lifted && !io.object_detected && st.gripper_fault)
    io.fail(FailureCause::gripper_failed,
            "the gripper did not answer or reported a fault when the grasp closed");
  else if (io.lifted && !io.object_detected)
    io.fail(FailureCause::closed_on_nothing, "the gripper closed on nothing");
  if (!io.lifted && closed) (void)command_gripper(core, false, g);
}

}  // namespace trackpick::cell

namespace trackpick::cell {

int stop_polls(double seconds) noexcept {
  return static_cast<int>(std::lround(seconds / CoreStopWait::period_s));
}

bool HandOpening::set(CellBackend& backend, const grasp::Grasp& g, double timeout_s) {
  open_.emplace(backend.gripper(), timeout_s);
  return open_->set_opening(g.opening_m, hal_mode(g.mode), g.force_n);
}

bool HandOpening::start(CellBackend& backend, const grasp::Grasp& g, double timeout_s) {
  return set(backend, g, timeout_s) && run_.start(backend, *open_, timeout_s);
}

bool HandOpening::run(CellBackend& backend, const grasp::Grasp& g, double timeout_s) {
  return set(backend, g, timeout_s) &&
         backend.run_skill(*open_, timeout_s) == control::SkillStatus::done;
}

std::string HandOpening::failure() const {
  return open_ && *open_->error() ? open_->error() : "did not finish";
}

void InterceptTail::post(GroundTruth* labels, control::TrackTarget& track,
                         const tracking::MotionTarget& target,
                         const tracking::ThesisInterceptor* thesis, double t) {
  if (labels) labels->label_phase(contact_phase_label(target, thesis));
  track.post_target(track_msg(target, t));
}

bool InterceptTail::ends_after(hal::Conveyor& conv, tracking::InterceptStatus status, double lift_m,
                               double t_rel, double timeout_s, InterceptOutcome& io) {
  // the belt stops once the part is lifted clear: running on through the lift, at 0.1 m/s the
  // thesis's 2.8 s track carried the belt 0.28 m, the feeder's spacing, and each next part was
  // seen farther downstream until one was out of reach (seed 1 at ratio 1.4: parts 23 and 27)
  belt_stop.update(conv, closed, status, lift_m);
  if (status == tracking::InterceptStatus::kDone) {
    io.lifted = true;
    return true;
  }
  if (t_rel > timeout_s) {
    io.fail(FailureCause::timed_out, "interception timed out");
    return true;
  }
  return false;
}

bool InterceptTail::retreat(GroundTruth* labels, control::TrackTarget& track,
                            const tracking::MotionTarget& target, const tracking::ToolState& tool,
                            double t, double timeout_s) {
  if (!retreating_) {
    retreating_ = true;
    t_retreat_ = t;
  }
  if (labels) labels->label_phase("retreat");
  track.post_target(track_msg(target, t));
  return t - t_retreat_ > timeout_s || tracking::at_rest_at(tool, target.pose.translation());
}

void InterceptTail::begin_brake(CellBackend& backend, bool stop_belt, double max_s) {
  if (stop_belt) backend.conveyor().stop();
  stop_wait_.begin(backend.core(), false, stop_polls(max_s));
}

bool InterceptTail::braking(CellBackend& backend, const control::TrackTarget& track,
                            InterceptOutcome& io) {
  control::ControlCore& core = backend.core();
  if (stop_wait_.wait_more(core, false, false)) return true;
  if (core.core_state() == control::CoreState::fault)
    io.fail(FailureCause::safety_stop,
            "safety stop: " + control::describe_safety_flags(core.faults()));
  else
    io.fail(FailureCause::motion_failed,
            std::string("tracking skill ended: ") +
                (*track.error()
                     ? track.error()
                     : fmt::format("stopped (core {})", control::to_string(core.core_state()))));
  return false;
}

void InterceptTail::begin_end(CellBackend& backend, InterceptOutcome& io, double t_start,
                              const control::TrackTarget& track, double v_track, bool verbose,
                              double max_s) {
  io.duration_s = backend.time_s() - t_start;
  io.peak_tool_speed_mps = peak.speed_mps;
  io.belt_travel_lifting_m = belt_stop.travel_m(backend.conveyor());
  if (verbose) peak.log(track.peak_speed(), v_track);
  // a controlled stop (the OTG's target was at rest for a lift or a retreat), then the hand-over
  const bool faulted = backend.core().core_state() == control::CoreState::fault;
  stop_wait_.begin(backend.core(), !faulted, faulted ? 0 : stop_polls(max_s));
}

bool InterceptTail::ending(CellBackend& backend, InterceptOutcome& io, const grasp::Grasp& g) {
  control::ControlCore& core = backend.core();
  if (stop_wait_.wait_more(core, true, false)) return true;
  finish_intercept(core, io, closed, g);
  return false;
}

}  // namespace trackpick::cell
