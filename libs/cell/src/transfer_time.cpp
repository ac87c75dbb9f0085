#include "trackpick/cell/transfer_time.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/motion/otg.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {

double joint_transfer_time_s(const robot::RobotModel& model, control::ArmKinematics& kin,
                             const control::JointVector& q_from, const control::JointVector& q_to,
                             double speed_factor, double tool_speed_mps) {
  using control::kDof;
  constexpr auto N = static_cast<std::size_t>(kDof);
  const control::JointMotionLimits lim = control::JointMotionLimits::from_model(model);
  const double s = std::clamp(speed_factor, 1e-3, 1.0);
  motion::OtgInput<N> in;
  for (std::size_t k = 0; k < N; ++k) {
    const int i = static_cast<int>(k);
    in.current_position[k] = q_from[i];
    in.current_velocity[k] = in.current_acceleration[k] = 0;
    in.target_position[k] = q_to[i];
    in.target_velocity[k] = in.target_acceleration[k] = 0;
    in.max_velocity[k] = lim.v_max[i] * s;
    in.max_acceleration[k] = lim.a_max[i] * s;
    in.max_jerk[k] = lim.j_max[i] * s;
  }
  motion::Otg<N> otg(0.001);  // the control cycle (only its plan is used)
  motion::Trajectory<N> plan;
  motion::OtgError err;
  if (motion::is_error(otg.calculate(in, plan, err)))
    return std::numeric_limits<double>::quiet_NaN();
  const double T = plan.duration();
  if (!(tool_speed_mps > 0) || !(T > 0)) return T;
  // the tool's peak speed along the plan (sampled as JointMove samples it): a move from rest
  // slowed to the tool limit by the time scaling v x c, a x c^2, j x c^3 takes T / c
  constexpr int kSamples = 32;
  double peak = 0;
  motion::DofVector<N> p, v, a, j;
  for (int k = 1; k < kSamples; ++k) {
    plan.at_time(T * k / kSamples, p, v, a, j);
    control::JointVector qk, vk;
    for (std::size_t d = 0; d < N; ++d) {
      qk[static_cast<int>(d)] = p[d];
      vk[static_cast<int>(d)] = v[d];
    }
    Pose X;
    control::Jacobian J;
    kin.tool_and_jacobian_at(qk, X, J);
    peak = std::max(peak, (J.topRows<3>() * vk).norm());
  }
  return peak > tool_speed_mps ? T * peak / tool_speed_mps : T;
}

}  // namespace trackpick::cell
