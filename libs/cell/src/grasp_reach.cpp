#include "trackpick/cell/grasp_reach.hpp"

#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/control/arm_kinematics.hpp"

namespace trackpick::cell {

ReachPlacements static_placements(const model::CellConfig& cell, const Pose& T_world_base) {
  const Pose T_base_world = T_world_base.inverse();
  const auto& cv = cell.conveyor;
  ReachPlacements p;
  p.pick_point_base = T_base_world * Eigen::Vector3d(cv.center_xy.x() + cv.light_sensor_x_m,
                                                     cv.center_xy.y(), cv.top_height_m);
  p.across_base = (T_base_world.linear() * Eigen::Vector3d::UnitY()).normalized();
  p.along_base = (T_base_world.linear() * Eigen::Vector3d::UnitX()).normalized();
  p.lateral_m = cell.spawner.lateral_offset_m;
  return p;
}

struct GraspReachCheck::Impl {
  robot::RobotModel model;
  control::ArmKinematics kin;
  SequenceConfig seq;
  model::CellConfig cell;
  ReachPlacements where;
  model::GripperGeometry geometry;
  std::vector<model::OrientedBox> rails;  // base frame
  Impl(const robot::RobotModel& m, const SequenceConfig& s, const model::CellConfig& c,
       ReachPlacements p)
      : model(m), kin(model), seq(s), cell(c), where(std::move(p)) {
    // the pads' centre at the robot's tool point, as PickPlace has it
    const Pose& F = model.T_flange_tool;
    geometry.tcp = (F.rotation().transpose() * F.translation()).z();
    const Pose T_base_world = model.T_world_base.inverse();
    for (model::OrientedBox r : model::rail_boxes(cell.conveyor)) {
      r.T = T_base_world * r.T;
      rails.push_back(r);
    }
  }

  // the open fingers along the approach keep the sequence's clearance from the rails (as
  // PickPlace::fingers_clear_of_rails, at the grasp's own opening)
  bool clear_of_rails(const grasp::GraspChoice& c) const {
    const model::FingerBoxes fingers = model::finger_boxes(
        cell.gripper, geometry,
        model::finger_targets(cell.gripper, geometry, hal_mode(c.grasp->mode), c.grasp->opening_m));
    const int n = std::max(1, seq.rail_check_samples);
    for (int k = 0; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      Pose T = c.T_tool;
      T.translation() = (1 - s) * c.T_pre.translation() + s * c.T_tool.translation();
      for (const model::OrientedBox& f : fingers) {
        model::OrientedBox fb = f;
        fb.T = T * f.T;
        for (const model::OrientedBox& r : rails)
          if (model::boxes_overlap(r, fb, seq.finger_clearance_m)) return false;
      }
    }
    return true;
  }
};

GraspReachCheck::GraspReachCheck(const robot::RobotModel& model, const SequenceConfig& sequence,
                                 const model::CellConfig& cell, ReachPlacements placements)
    : impl_(std::make_unique<Impl>(model, sequence, cell, std::move(placements))) {}

GraspReachCheck::~GraspReachCheck() = default;

GraspReach GraspReachCheck::check(const model::PartType& part, const grasp::Grasp& g) {
  Impl& m = *impl_;
  GraspReach out;
  const model::StablePose& sp = part.stable_poses.at(static_cast<std::size_t>(g.stable_pose));
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  // the base stands upright
  const Eigen::Matrix3d R_now = m.kin.tool_at(m.seq.initial_q).linear();
  const double margin = m.seq.line_limit_margin_deg * M_PI / 180.0;
  const int nl = std::max(1, m.where.lateral_steps), ny = std::max(1, m.where.yaw_steps);
  const int na = std::max(1, m.where.along_steps);
  for (int ia = 0; ia < na; ++ia) {
    const double along = na == 1 ? 0.0 : -m.where.upstream_m * ia / (na - 1);
    for (int il = 0; il < nl; ++il) {
      const double lateral = nl == 1 ? 0.0 : m.where.lateral_m * (2.0 * il / (nl - 1) - 1.0);
      for (int iy = 0; iy < ny; ++iy) {
        const double yaw = 2 * M_PI * iy / ny;
        ++out.placements;
        Pose T_part = Pose::Identity();
        T_part.linear() = Eigen::AngleAxisd(yaw, up).toRotationMatrix() * sp.R_rest_part;
        T_part.translation() = m.where.pick_point_base + lateral * m.where.across_base +
                               along * m.where.along_base + sp.origin_height_m * up;
        grasp::GraspChoice first;
        first.grasp = &g;
        first.T_tool = T_part * g.T_part_tool;
        first.T_pre = first.T_tool * Eigen::Translation3d(0, 0, -g.approach_m);
        // the equivalent the cell picks: the closest to the wrist, the next where that one's open
        // fingers come near a rail
        const grasp::GraspChoice* chosen = nullptr;
        const std::vector<grasp::GraspChoice> eq = grasp::OperationDb::equivalents(first, R_now);
        for (const grasp::GraspChoice& c : eq) {
          if (m.clear_of_rails(c)) {
            chosen = &c;
            break;
          }
        }
        const auto miss = [&](const std::string& why) {
          if (out.why.empty())
            out.why = fmt::format(
                "{:.0f} mm before the light sensor, {:+.0f} mm across the belt, "
                "turned {:.0f} deg: {}",
                -along * 1e3, lateral * 1e3, yaw * 180 / M_PI, why);
        };
        if (!chosen) {
          miss("every equivalent grasp brings an open finger near a rail");
          continue;
        }
        const LineCheck to_pre =
            check_line(m.kin, m.model, m.seq.initial_q, chosen->T_pre, {}, margin);
        if (!to_pre.reachable) {
          miss("pre-pick: the straight line " + to_pre.why);
          continue;
        }
        const LineCheck down = check_line(m.kin, m.model, to_pre.q_end, chosen->T_tool, {}, margin);
        if (!down.reachable) {
          miss("pick approach: the straight line " + down.why);
          continue;
        }
        ++out.reached;
      }
    }
  }
  return out;
}

}  // namespace trackpick::cell
