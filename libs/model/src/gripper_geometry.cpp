#include "trackpick/model/gripper_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace trackpick::model {

FingerJoints finger_targets(const GripperConfig& gc, const GripperGeometry& g,
                            hal::GripperMode mode, double opening_m) {
  FingerJoints q;
  if (mode == hal::GripperMode::kScissor) {
    // A stays open; B and C move to the middle and pinch across y
    const double s =
        std::clamp(gc.pad_width_m / 2 + opening_m / 2, gc.pad_width_m / 2, g.spread_max);
    q.a = 0.0;
    q.spread_b = q.spread_c = s;
    q.b = q.c = g.bc_travel_max;
    return q;
  }
  double spread = gc.basic_spread_m;
  if (mode == hal::GripperMode::kWide) spread = gc.wide_spread_m;
  if (mode == hal::GripperMode::kPinch) spread = gc.pinch_spread_m;
  q.a = q.b = q.c = std::clamp((2 * g.half_open - opening_m) / 2, 0.0, g.half_open);
  q.spread_b = q.spread_c = spread;
  return q;
}

FingerBoxes finger_boxes(const GripperConfig& gc, const GripperGeometry& g, const FingerJoints& q) {
  FingerBoxes out;
  std::size_t n = 0;
  const double link_len = g.tcp - g.palm_depth;
  // finger body origin in the palm frame; `dir`: the side the pad faces (+1: +x)
  auto add = [&](const char* link_name, const char* pad_name, const Eigen::Vector3d& origin,
                 double dir) {
    OrientedBox& link = out[n++];
    link.name = link_name;
    link.half = Eigen::Vector3d(g.link_half_thickness, g.link_half_width, link_len / 2);
    link.T = Eigen::Translation3d(
        origin + Eigen::Vector3d(-dir * (g.pad_thickness + g.link_half_thickness), 0,
                                 g.palm_depth + link_len / 2 - gc.pad_length_m / 4 - g.tcp));
    OrientedBox& pad = out[n++];
    pad.name = pad_name;
    pad.half = Eigen::Vector3d(g.pad_thickness / 2, gc.pad_width_m / 2, gc.pad_length_m / 2);
    pad.T = Eigen::Translation3d(origin + Eigen::Vector3d(-dir * g.pad_thickness / 2, 0, 0));
  };
  add("finger_a", "pad_a", Eigen::Vector3d(g.half_open - q.a, 0, 0), -1.0);
  add("finger_b", "pad_b", Eigen::Vector3d(-g.half_open + q.b, q.spread_b, 0), 1.0);
  add("finger_c", "pad_c", Eigen::Vector3d(-g.half_open + q.c, -q.spread_c, 0), 1.0);
  return out;
}

std::vector<OrientedBox> rail_boxes(const ConveyorConfig& cv) {
  // 30 mm wide, kRailProudM above the belt top, 70 mm tall, 3 cm past each belt end (see mjcf.cpp)
  const double rail_h = 0.035, rail_top = rail_top_height(cv);
  std::vector<OrientedBox> out;
  for (int s = -1; s <= 1; s += 2) {
    OrientedBox b;
    b.name = s < 0 ? "rail_near" : "rail_far";
    b.half = Eigen::Vector3d(cv.length_m / 2 + 0.03, 0.015, rail_h);
    b.T = Eigen::Translation3d(cv.center_xy.x(), cv.center_xy.y() + s * (cv.width_m / 2 + 0.015),
                               rail_top - rail_h);
    out.push_back(b);
  }
  return out;
}

bool boxes_overlap(const OrientedBox& a, const OrientedBox& b, double margin_m) noexcept {
  const Eigen::Matrix3d A = a.T.linear(), B = b.T.linear();
  const Eigen::Vector3d ha = a.half.array() + margin_m, hb = b.half;
  const Eigen::Matrix3d R = A.transpose() * B;  // b's axes in a's frame
  const Eigen::Vector3d t = A.transpose() * (b.T.translation() - a.T.translation());
  Eigen::Matrix3d absR = R.cwiseAbs().array() + 1e-12;  // parallel edges: no degenerate cross axes
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > ha[i] + hb.dot(absR.row(i))) return false;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > ha.dot(absR.col(j)) + hb[j]) return false;
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ha[i1] * absR(i2, j) + ha[i2] * absR(i1, j);
      const double rb = hb[j1] * absR(i, j2) + hb[j2] * absR(i, j1);
      if (std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb) return false;
    }
  }
  return true;
}

bool point_in_box(const OrientedBox& box, const Eigen::Vector3d& p, double margin_m) noexcept {
  const Eigen::Vector3d l = box.T.inverse() * p;
  const Eigen::Vector3d half = box.half + Eigen::Vector3d::Constant(margin_m);
  return std::abs(l.x()) <= half.x() && std::abs(l.y()) <= half.y() && std::abs(l.z()) <= half.z();
}

}  // namespace trackpick::model
