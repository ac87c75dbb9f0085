#include "trackpick/model/part_check.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace trackpick::model {
namespace {

constexpr double kGravity = 9.81;

}  // namespace

HandlingLimits handling_limits(const CellConfig& cell, double max_payload_kg) {
  HandlingLimits l;
  l.max_payload_kg = max_payload_kg;
  l.pad_friction = cell.gripper.pad_friction;
  l.belt_width_m = cell.conveyor.width_m;
  return l;
}

std::vector<PoseGrip> pose_grips(const PartType& part, const HandlingLimits& limits) {
  const TriMesh mesh = part_mesh(part, 48);
  std::vector<PoseGrip> out;
  for (const auto& sp : part.stable_poses) {
    PoseGrip g;
    g.min_width_m = 1e9;
    double zmin = 1e9, zmax = -1e9;
    std::vector<Eigen::Vector2d> xy;
    xy.reserve(mesh.vertices.size());
    for (const auto& v : mesh.vertices) {
      const Eigen::Vector3d r = sp.R_rest_part * v.cast<double>();
      xy.emplace_back(r.x(), r.y());
      zmin = std::min(zmin, r.z());
      zmax = std::max(zmax, r.z());
    }
    g.height_m = zmax - zmin;
    // the footprint's width along each horizontal direction, every half degree over 180 deg
    for (int k = 0; k < 360; ++k) {
      const double a = M_PI * k / 360.0;
      const Eigen::Vector2d d(std::cos(a), std::sin(a));
      double lo = 1e9, hi = -1e9;
      for (const auto& p : xy) {
        lo = std::min(lo, p.dot(d));
        hi = std::max(hi, p.dot(d));
      }
      const double w = hi - lo;
      g.min_width_m = std::min(g.min_width_m, w);
      g.max_width_m = std::max(g.max_width_m, w);
    }
    // the width is continuous in the direction: some direction's lies in [min, max] grip
    g.graspable = g.min_width_m <= limits.max_grip_m && g.max_width_m >= limits.min_grip_m;
    out.push_back(g);
  }
  return out;
}

double grip_force_n(const PartType& part, const HandlingLimits& limits, double min_force_n) {
  const double need =
      part.mass_kg * kGravity * limits.hold_factor / (2.0 * std::max(limits.pad_friction, 1e-6));
  return std::clamp(need, std::min(min_force_n, limits.max_force_n), limits.max_force_n);
}

std::vector<std::string> handling_problems(const PartType& part, const HandlingLimits& limits) {
  std::vector<std::string> why;
  if (limits.max_payload_kg > 0.0 && part.mass_kg > limits.max_payload_kg)
    why.push_back(fmt::format(
        "mass {:.3f} kg exceeds the arm's payload of {:.3f} kg (the robot file's max_payload)",
        part.mass_kg, limits.max_payload_kg));
  // two opposing pad groups squeeze with the force; friction on both sides carries the weight
  const double holdable_kg =
      2.0 * limits.pad_friction * limits.max_force_n / (limits.hold_factor * kGravity);
  if (part.mass_kg > holdable_kg)
    why.push_back(fmt::format(
        "mass {:.3f} kg is more than the fingers hold by friction: {:.3f} kg at {:.0f} N "
        "(Table 4-4), pad friction {:.2f}, {:.1f} x the weight for the transfer",
        part.mass_kg, holdable_kg, limits.max_force_n, limits.pad_friction, limits.hold_factor));
  const auto grips = pose_grips(part, limits);
  bool any = false;
  double narrowest = 1e9, widest = 0.0;
  for (const auto& g : grips) {
    any |= g.graspable;
    narrowest = std::min(narrowest, g.min_width_m);
    widest = std::max(widest, g.max_width_m);
  }
  if (!grips.empty() && !any) {
    if (narrowest > limits.max_grip_m)
      why.push_back(fmt::format(
          "too large for the gripper: {:.1f} mm across in every direction of every resting pose, "
          "the fingers open to {:.0f} mm (Table 4-4)",
          narrowest * 1e3, limits.max_grip_m * 1e3));
    else
      why.push_back(fmt::format(
          "too small for the gripper: at most {:.1f} mm across in every resting pose, the "
          "fingers hold {:.0f} mm and more (Table 4-4)",
          widest * 1e3, limits.min_grip_m * 1e3));
  }
  if (limits.belt_width_m > 0.0 && !grips.empty()) {
    bool fits = false;
    for (const auto& g : grips) fits |= g.min_width_m < limits.belt_width_m;
    if (!fits)
      why.push_back(fmt::format(
          "does not fit on the belt: at least {:.1f} mm wide in every resting pose, the belt is "
          "{:.0f} mm between the rails",
          narrowest * 1e3, limits.belt_width_m * 1e3));
  }
  return why;
}

}  // namespace trackpick::model
