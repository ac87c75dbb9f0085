#include "trackpick/cell/track_planning.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/control/motion_skills.hpp"
#include "trackpick/robot/ik.hpp"

namespace trackpick::cell {

Pose translated(const Pose& T, const Eigen::Vector3d& d) {
  Pose out = T;
  out.translation() += d;
  return out;
}

void walk_track(control::ArmKinematics& kin, const robot::RobotModel& model, const Pose& G0,
                const Eigen::Vector3d& dir, const double (&heights)[3], double max_travel_m,
                double step_m, double span_m, TrackChain& c) {
  const robot::IkOptions ik_opts;
  control::JointVector q = c.q;
  control::JointVector last[3];  // the solution at each height one step back
  c.reach_m = -1;
  for (double ds = 0; ds <= max_travel_m + 1e-9; ds += step_m) {
    for (int k = 0; k < 3; ++k) {
      const double h = heights[k];
      control::JointVector next;
      const Pose T = translated(translated(G0, ds * dir), Eigen::Vector3d(0, 0, h));
      // 0.03 rad from the limits: the safety's 1 deg, and some
      if (ik_chain_step(kin, model, T, q, next, 0.03, 0.3).stop != IkStepStop::none) return;
      for (int i = 0; i < model.dof(); ++i) {
        const auto& j = model.joints[static_cast<std::size_t>(i)];
        if (ds <= span_m && i < model.dof() - 1) {
          // joint 6 tilts the hand down over the belt: it works inside its band (about 90 deg of
          // its +-100 deg) on every solution; 0.1 rad from its limit then (the eye-in-hand follow
          // margin)
          const double band = i == 5 ? 0.1 : ik_opts.limit_margin * (j.upper - j.lower);
          c.limit_clearance =
              std::min(c.limit_clearance, std::min(next[i] - j.lower, j.upper - next[i]) - band);
        }
      }
      if (ds <= span_m) {
        c.shoulder_clearance = std::min(c.shoulder_clearance, std::abs(next[1]));
        if (ds > 0)
          for (int i = 0; i < model.dof(); ++i) {
            const double vmax = model.joints[static_cast<std::size_t>(i)].max_velocity;
            if (vmax > 0)
              c.joint_rate =
                  std::max(c.joint_rate, std::abs(next[i] - last[k][i]) / (step_m * vmax));
          }
      }
      last[k] = next;
      q = next;
    }
    c.reach_m = ds;
  }
}

HoverChoice choose_hover(control::ArmKinematics& kin, const robot::RobotModel& model,
                         const HoverRequest& r, const control::JointVector& q_now) {
  const Pose T_hover = translated(r.G_meet, Eigen::Vector3d(0, 0, r.heights[0]));
  const control::JointMotionLimits jl = control::JointMotionLimits::from_model(model);
  TrackChain longest;
  QuickestChoice<TrackChain> choice;
  for (const SeededIk& sol : tool_down_solutions(kin, model, T_hover, q_now)) {
    TrackChain c;
    c.q = sol.q;
    walk_track(kin, model, r.G_meet, r.belt_dir, r.heights, r.travel_m, r.step_m, r.span_m, c);
    if (c.reach_m < std::min(r.travel_m, r.span_m) - 1e-9) {  // not along the whole track
      if (c.reach_m > longest.reach_m) longest = c;
      continue;
    }
    c.t_move = joint_move_time(jl, q_now, c.q);
    const double share = c.joint_rate * r.tool_speed_mps;  // of a joint's speed limit
    if (r.verbose)
      spdlog::info(
          "  hover seed {}: reach {:.2f} m, limit clearance {:+.3f} rad, |q2| >= {:.3f} rad, "
          "joint speed share {:.2f}, move {:.2f} s",
          sol.seed, c.reach_m, c.limit_clearance, c.shoulder_clearance, share, c.t_move);
    choice.offer(c, c.t_move, c.limit_clearance >= 0 && share <= r.joint_speed_share,
                 std::min(c.limit_clearance, r.joint_speed_share - share));
  }
  if (!choice.found() && longest.reach_m >= 2 * r.step_m) {
    // none along the whole track: the one reaching farthest (the window ends there; the planner
    // refuses when the rendezvous does not fit in it)
    choice.fallback = longest;
    choice.have_fallback = true;
  }
  HoverChoice out;
  out.found = choice.found();
  if (out.found) {
    out.chain = choice.chosen();
    out.clear = choice.have_best;
  }
  return out;
}

ReachWindow reachable_window(control::ArmKinematics& kin, const robot::RobotModel& model,
                             const Pose& T_grasp, const Eigen::Vector3d& dir, double s0,
                             double s_max, double step_m, double hover_m, double lift_m,
                             control::JointVector prefer) {
  ReachWindow w;
  control::JointVector q;
  bool inside = false;
  for (double ds = 0; s0 + ds <= s_max + 1e-9; ds += step_m) {
    const Pose G = translated(T_grasp, ds * dir);
    bool ok = true;
    control::JointVector seed = prefer;
    for (double h : {hover_m, 0.0, lift_m}) {
      if (!solve_via_point(kin, model, translated(G, Eigen::Vector3d(0, 0, h)), seed, q)) {
        ok = false;
        break;
      }
      seed = q;
    }
    if (!ok) {
      if (inside) break;
      continue;
    }
    prefer = seed;
    if (!inside) w.s_enter = s0 + ds;
    inside = true;
    w.s_exit = s0 + ds;
  }
  if (!inside) w.s_enter = s0;
  return w;
}

bool fingers_clear_at(const PickPlace& pick_place, const std::string& type,
                      const grasp::GraspChoice& choice, const Pose& T_base_part, double h_m,
                      const Eigen::Vector3d& dir, double travel_m, double clearance_m) {
  return h_m >= pick_place.part_top_above_fingertips(type, choice, T_base_part) + clearance_m ||
         pick_place.part_passes_fingers(type, choice, T_base_part, h_m, dir, travel_m, clearance_m);
}

bool fingers_clear_aside(const PickPlace& pick_place, const Eigen::Vector3d& belt_dir,
                         const std::string& type, const grasp::GraspChoice& choice,
                         const Pose& T_base_part, double h_m, Eigen::Vector3d d,
                         double clearance_m) {
  d.z() = 0;
  const double along = d.dot(belt_dir);
  const Eigen::Vector3d across = d - along * belt_dir;
  const Eigen::Vector3d dir = along >= 0 ? belt_dir : Eigen::Vector3d(-belt_dir);
  constexpr int kAcross = 4;
  for (int i = 0; i <= kAcross; ++i) {
    // the part as the hand sees it this far across from over the grasp
    Pose T_shifted = T_base_part;
    T_shifted.translation() -= (static_cast<double>(i) / kAcross) * across;
    if (!fingers_clear_at(pick_place, type, choice, T_shifted, h_m, dir, std::abs(along),
                          clearance_m))
      return false;
  }
  return true;
}

}  // namespace trackpick::cell
