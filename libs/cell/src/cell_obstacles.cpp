#include "trackpick/cell/cell_obstacles.hpp"

#include <string>

#include "trackpick/model/gripper_geometry.hpp"

namespace trackpick::cell {

namespace {

control::Obstacle box_obstacle(const std::string& name, const Pose& T_base_world,
                               const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  control::Obstacle o;
  o.name = name;
  o.box.T_base_box = T_base_world * Eigen::Translation3d(0.5 * (lo + hi));
  o.box.half = 0.5 * (hi - lo);
  return o;
}

}  // namespace

std::vector<control::Obstacle> cell_obstacles(const model::CellConfig& cell,
                                              const Pose& T_world_base) {
  const Pose T_base_world = T_world_base.inverse();
  std::vector<control::Obstacle> out;
  out.push_back(box_obstacle("floor", T_base_world, {-3.0, -3.0, -0.1}, {3.0, 3.0, 0.0}));
  const auto& cv = cell.conveyor;
  // belt, rails (30 mm wide, see model::rail_boxes) and legs as one box
  const double rail_top = model::rail_top_height(cv);
  out.push_back(box_obstacle(
      "conveyor", T_base_world,
      {cv.center_xy.x() - cv.length_m / 2 - 0.03, cv.center_xy.y() - cv.width_m / 2 - 0.03, 0.0},
      {cv.center_xy.x() + cv.length_m / 2 + 0.03, cv.center_xy.y() + cv.width_m / 2 + 0.03,
       rail_top}));
  for (const auto& p : cell.platforms) {
    out.push_back(box_obstacle(
        p.name, T_base_world,
        {p.center.x() - p.size_xy.x() / 2, p.center.y() - p.size_xy.y() / 2, 0.0},
        {p.center.x() + p.size_xy.x() / 2, p.center.y() + p.size_xy.y() / 2, p.center.z()}));
  }
  return out;
}

}  // namespace trackpick::cell
