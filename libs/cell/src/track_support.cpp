#include "trackpick/cell/track_support.hpp"

#include <spdlog/spdlog.h>

#include <cmath>

#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/pose.hpp"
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
  if (lift_m > kLiftM) {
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
