#include "trackpick/control/safety.hpp"

#include <algorithm>
#include <cmath>

#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::control {

const char* safety_flag_name(std::uint32_t bit) noexcept {
  switch (bit) {
    case kPositionLimit:
      return "position_limit";
    case kVelocityLimit:
      return "velocity_limit";
    case kTorqueLimit:
      return "torque_limit";
    case kFollowingError:
      return "following_error";
    case kWorkspace:
      return "workspace";
    case kCollision:
      return "collision";
    case kSelfCollision:
      return "self_collision";
    case kOverrun:
      return "overrun";
    case kInvalidState:
      return "invalid_state";
    case kIkFailure:
      return "ik_failure";
    case kDeviceFault:
      return "device_fault";
    case kStopRequest:
      return "stop_request";
    case kExternalStop:
      return "external_stop";
    default:
      return "unknown";
  }
}

std::string describe_safety_flags(std::uint32_t flags) {
  std::string s;
  for (std::uint32_t bit = 1; bit != 0; bit <<= 1) {
    if ((flags & bit) == 0) continue;
    if (!s.empty()) s += ",";
    s += safety_flag_name(bit);
  }
  return s.empty() ? "none" : s;
}

SafetyConfig SafetyConfig::load_file(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  root.allow_only({"position_margin_deg", "stop_reaction_ms", "velocity_tolerance",
                   "torque_tolerance", "saturation_max_ms", "workspace", "collision_margin",
                   "capsules", "obstacles", "ignore", "self_pairs"});
  SafetyConfig c;
  c.position_margin = root.get_double("position_margin_deg", 0, 10) * M_PI / 180;
  if (root.has("stop_reaction_ms"))
    c.stop_reaction_time = root.get_double("stop_reaction_ms", 0, 100) * 1e-3;
  c.velocity_tolerance = root.get_double("velocity_tolerance", 0, 1);
  c.torque_tolerance = root.get_double("torque_tolerance", 0, 1);
  c.saturation_max_cycles = static_cast<int>(root.get_int("saturation_max_ms", 1, 10000));
  const ConfigNode ws = root.at("workspace");
  ws.allow_only({"min", "max"});
  const auto lo = ws.at("min").as_doubles(3), hi = ws.at("max").as_doubles(3);
  c.workspace_min = Eigen::Vector3d(lo[0], lo[1], lo[2]);
  c.workspace_max = Eigen::Vector3d(hi[0], hi[1], hi[2]);
  c.collision_margin = root.get_double("collision_margin", 0, 0.5);
  for (const ConfigNode& n : root.at("capsules").elements()) {
    n.allow_only({"from", "to", "radius", "end_fraction"});
    c.capsules.push_back(ArmCapsule{
        static_cast<int>(n.get_int("from", 0, kArmPoints - 1)),
        static_cast<int>(n.get_int("to", 0, kArmPoints - 1)), n.get_double("radius", 0, 0.5),
        n.has("end_fraction") ? n.get_double("end_fraction", 0, 1) : 1.0});
  }
  for (const ConfigNode& n : root.at("obstacles").elements()) {
    n.allow_only({"name", "center", "half_extents", "rpy_deg"});
    Obstacle o;
    o.name = n.get_string("name");
    const auto ctr = n.at("center").as_doubles(3), half = n.at("half_extents").as_doubles(3);
    std::vector<double> rpy{0, 0, 0};
    if (n.has("rpy_deg")) rpy = n.at("rpy_deg").as_doubles(3);
    for (double h : half) {
      if (!(h > 0)) n.at("half_extents").fail("half extents must be > 0");
    }
    const double k = M_PI / 180;
    o.box.T_base_box = Pose::Identity();
    o.box.T_base_box.translation() = Eigen::Vector3d(ctr[0], ctr[1], ctr[2]);
    o.box.T_base_box.linear() = (Eigen::AngleAxisd(rpy[2] * k, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(rpy[1] * k, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(rpy[0] * k, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
    o.box.half = Eigen::Vector3d(half[0], half[1], half[2]);
    c.obstacles.push_back(o);
  }
  if (root.has("ignore")) {
    for (const ConfigNode& n : root.at("ignore").elements()) {
      n.allow_only({"capsule", "obstacle"});
      const int cap = static_cast<int>(n.get_int("capsule", 0, 1000));
      const std::string name = n.get_string("obstacle");
      int idx = -1;
      for (std::size_t i = 0; i < c.obstacles.size(); ++i) {
        if (c.obstacles[i].name == name) idx = static_cast<int>(i);
      }
      if (idx < 0) n.at("obstacle").fail("no obstacle named '" + name + "'");
      c.ignore_obstacle.emplace_back(cap, idx);
    }
  }
  if (root.has("self_pairs")) {
    for (const ConfigNode& n : root.at("self_pairs").elements()) {
      const auto v = n.as_doubles(2);
      c.self_pairs.emplace_back(static_cast<int>(v[0]), static_cast<int>(v[1]));
    }
  }
  c.validate(path);
  return c;
}

void SafetyConfig::validate(const std::string& origin) const {
  auto fail = [&](const std::string& field, const std::string& msg) {
    throw ConfigError(origin, field, msg);
  };
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const auto& c = capsules[i];
    if (c.from < 0 || c.from >= kArmPoints || c.to < 0 || c.to >= kArmPoints) {
      fail("capsules[" + std::to_string(i) + "]",
           "point index outside 0.." + std::to_string(kArmPoints - 1));
    }
    if (!(c.radius >= 0)) fail("capsules[" + std::to_string(i) + "].radius", "must be >= 0");
    if (!(c.end_fraction >= 0 && c.end_fraction <= 1)) {
      fail("capsules[" + std::to_string(i) + "].end_fraction", "must be in [0, 1]");
    }
  }
  for (const auto& [cap, obs] : ignore_obstacle) {
    if (cap < 0 || cap >= static_cast<int>(capsules.size())) {
      fail("ignore", "capsule index " + std::to_string(cap) + " outside the capsule list");
    }
    if (obs < 0 || obs >= static_cast<int>(obstacles.size()))
      fail("ignore", "obstacle index invalid");
  }
  for (const auto& [a, b] : self_pairs) {
    if (a < 0 || b < 0 || a >= static_cast<int>(capsules.size()) ||
        b >= static_cast<int>(capsules.size()) || a == b) {
      fail("self_pairs", "pair (" + std::to_string(a) + ", " + std::to_string(b) +
                             ") must name two different capsules");
    }
  }
  if ((workspace_min.array() >= workspace_max.array()).any())
    fail("workspace", "min must be < max");
  if (!(q_lower.array() < q_upper.array()).all()) fail("joint limits", "lower must be < upper");
  if (!(v_max.array() > 0).all() || !(tau_max.array() > 0).all()) {
    fail("joint limits", "velocity and torque limits must be > 0");
  }
  const bool no_braking = (stop_acceleration.array() == 0).all() && (stop_jerk.array() == 0).all();
  if (!no_braking && !((stop_acceleration.array() > 0).all() && (stop_jerk.array() > 0).all())) {
    fail("stop limits",
         "the controlled stop's acceleration and jerk limits must all be > 0 (or all 0: no braking "
         "check)");
  }
  if (!(stop_reaction_time >= 0)) fail("stop_reaction_ms", "must be >= 0");
}

namespace {
// the largest and smallest position within one constant-jerk piece of `t` seconds from (p, v, a)
void piece_extent(double& p, double& v, double& a, double j, double t, StopExtent& e) noexcept {
  auto pos = [&](double s) noexcept { return p + s * (v + s * (a / 2 + s * j / 6)); };
  auto visit = [&](double s) noexcept {
    if (s > 0 && s < t) {
      const double x = pos(s);
      e.max = std::max(e.max, x);
      e.min = std::min(e.min, x);
    }
  };
  // turning points: v + a s + j s^2 / 2 = 0
  if (j != 0) {
    const double disc = a * a - 2 * j * v;
    if (disc >= 0) {
      const double r = std::sqrt(disc);
      visit((-a + r) / j);
      visit((-a - r) / j);
    }
  } else if (a != 0) {
    visit(-v / a);
  }
  const double p_end = pos(t);
  v += t * (a + t * j / 2);
  a += t * j;
  p = p_end;
  e.max = std::max(e.max, p);
  e.min = std::min(e.min, p);
}
}  // namespace

StopExtent stopping_extent(double v, double a, double a_max, double j_max) noexcept {
  StopExtent e;
  a = std::clamp(a, -a_max, a_max);  // the stop starts within the limit (StopSkill::start)
  // mirror so that the velocity left once the acceleration is brought to zero (the quickest way)
  // is >= 0: then the stop decelerates to -ap (<= a_max), perhaps holds it, and comes back to 0
  const double s = v + a * std::abs(a) / (2 * j_max) >= 0 ? 1.0 : -1.0;
  v *= s;
  a *= s;
  const double rest = v + a * a / (2 * j_max);  // >= a^2 / j_max: ap >= |a| when a < 0
  double ap = std::sqrt(std::max(0.0, j_max * rest));
  double t_hold = 0;
  if (ap > a_max) {
    ap = a_max;
    t_hold = (rest - a_max * a_max / j_max) / a_max;
  }
  double p = 0;
  piece_extent(p, v, a, -j_max, (a + ap) / j_max, e);
  piece_extent(p, v, a, 0, t_hold, e);
  piece_extent(p, v, a, j_max, ap / j_max, e);
  e.end = p;
  if (s < 0) e = StopExtent{-e.min, -e.max, -e.end};
  return e;
}

SafetyMonitor::SafetyMonitor(SafetyConfig config) : config_(std::move(config)) {
  config_.validate("safety config");
  braking_ = (config_.stop_acceleration.array() > 0).all();
  ignore_.assign(config_.capsules.size() * std::max<std::size_t>(config_.obstacles.size(), 1), 0);
  for (const auto& [cap, obs] : config_.ignore_obstacle) {
    ignore_[static_cast<std::size_t>(cap) * config_.obstacles.size() +
            static_cast<std::size_t>(obs)] = 1;
  }
}

namespace {
Capsule capsule_of(const ArmCapsule& ac, const ArmPoints& pts) noexcept {
  const Eigen::Vector3d& a = pts[static_cast<std::size_t>(ac.from)];
  const Eigen::Vector3d& b = pts[static_cast<std::size_t>(ac.to)];
  return Capsule{a, a + ac.end_fraction * (b - a), ac.radius};
}
}  // namespace

void SafetyMonitor::check_geometry(const ArmPoints& pts, bool predicted,
                                   SafetyReport& r) const noexcept {
  const std::size_t nc = config_.capsules.size(), no = config_.obstacles.size();
  for (std::size_t i = 0; i < nc; ++i) {
    const ArmCapsule& ac = config_.capsules[i];
    const Capsule ci = capsule_of(ac, pts);
    for (std::size_t o = 0; o < no; ++o) {
      if (ignore_[i * no + o] != 0) continue;
      const double c = capsule_box_clearance(ci, config_.obstacles[o].box);
      r.min_clearance = std::min(r.min_clearance, c);
      if (c < config_.collision_margin && (r.flags & kCollision) == 0) {
        r.flags |= kCollision;
        r.capsule = static_cast<int>(i);
        r.other = static_cast<int>(o);
        r.predicted = predicted;
        r.value = c;
        r.limit = config_.collision_margin;
      }
    }
  }
  for (std::size_t k = 0; k < config_.self_pairs.size(); ++k) {
    const auto [i, j] = config_.self_pairs[k];
    const ArmCapsule& ac = config_.capsules[static_cast<std::size_t>(i)];
    const ArmCapsule& bc = config_.capsules[static_cast<std::size_t>(j)];
    const Capsule ci = capsule_of(ac, pts);
    const Capsule cj = capsule_of(bc, pts);
    const double c = capsule_capsule_clearance(ci, cj);
    r.min_clearance = std::min(r.min_clearance, c);
    if (c < config_.collision_margin && (r.flags & kSelfCollision) == 0) {
      r.flags |= kSelfCollision;
      if (r.capsule < 0) {
        r.capsule = i;
        r.other = j;
        r.predicted = predicted;
        r.value = c;
        r.limit = config_.collision_margin;
      }
    }
  }
}

bool recovery_target(const SafetyConfig& c, const JointVector& q, double clearance,
                     JointVector& target) noexcept {
  target = q;
  bool out = false;
  for (int i = 0; i < kDof; ++i) {
    const double lo = c.q_lower[i] + c.position_margin, hi = c.q_upper[i] - c.position_margin;
    if (q[i] < lo) target[i] = std::min(lo + clearance, 0.5 * (c.q_lower[i] + c.q_upper[i]));
    if (q[i] > hi) target[i] = std::max(hi - clearance, 0.5 * (c.q_lower[i] + c.q_upper[i]));
    out = out || target[i] != q[i];
  }
  return out;
}

void SafetyMonitor::allow_overrun(const JointVector& q) noexcept {
  const auto& c = config_;
  constexpr double kSlack = 0.5 * M_PI / 180;
  for (int i = 0; i < kDof; ++i) {
    if (!std::isfinite(q[i])) continue;
    // past the soft limit, and also past the hard one (a stop that ended there, a start there):
    // moving back in is the only way out
    if (q[i] < c.q_lower[i] + c.position_margin) {
      overrun_[0][i] = true;
      overrun_lo_[i] = q[i] - kSlack;
    }
    if (q[i] > c.q_upper[i] - c.position_margin) {
      overrun_[1][i] = true;
      overrun_hi_[i] = q[i] + kSlack;
    }
  }
}

SafetyReport SafetyMonitor::check(const SafetyInput& in) noexcept {
  SafetyReport r;
  auto joint_fault = [&r](std::uint32_t flag, int joint, double value, double limit) {
    if (r.joint < 0) {
      r.joint = joint;
      r.value = value;
      r.limit = limit;
    }
    r.flags |= flag;
  };
  const auto& m = in.meas;
  if (!m.q.allFinite() || !m.qd.allFinite() || !m.tau.allFinite()) {
    r.flags |= kInvalidState;
    return r;
  }
  const auto& c = config_;
  for (int i = 0; i < kDof; ++i) {
    double lo = c.q_lower[i] + c.position_margin, hi = c.q_upper[i] - c.position_margin;
    if (overrun_[0][i]) {
      if (m.q[i] >= lo)
        overrun_[0][i] = false;  // back in range: the allowance ends
      else
        lo = overrun_lo_[i];
    }
    if (overrun_[1][i]) {
      if (m.q[i] <= hi)
        overrun_[1][i] = false;
      else
        hi = overrun_hi_[i];
    }
    if (overrun_[0][i] || overrun_[1][i]) r.recovery_mask |= 1u << i;
    if (m.q[i] < lo) joint_fault(kPositionLimit, i, m.q[i], lo);
    if (m.q[i] > hi) joint_fault(kPositionLimit, i, m.q[i], hi);
    if (braking_) {
      // braking distance: where the controlled stop from the reference (started up to the
      // reaction time later) would take the joint; it must end inside the same limits
      const double q0 = in.have_ref ? in.ref.q[i] : m.q[i];
      const double v0 = in.have_ref ? in.ref.qd[i] : m.qd[i];
      const double a0 = in.have_ref ? in.ref.qdd[i] : 0.0;
      const StopExtent e = stopping_extent(v0, a0, c.stop_acceleration[i], c.stop_jerk[i]);
      const double late = v0 * c.stop_reaction_time;
      const double q_hi = q0 + e.max + std::max(0.0, late), q_lo = q0 + e.min + std::min(0.0, late);
      if ((r.flags & kPositionLimit) == 0 && (q_hi > hi || q_lo < lo)) {
        if (r.joint < 0) r.predicted = true;
        joint_fault(kPositionLimit, i, q_hi > hi ? q_hi : q_lo, q_hi > hi ? hi : lo);
      }
    }
    const double vmax = c.v_max[i] * (1 + c.velocity_tolerance);
    if (std::abs(m.qd[i]) > vmax) joint_fault(kVelocityLimit, i, m.qd[i], vmax);
    const double tmax = c.tau_max[i] * (1 + c.torque_tolerance);
    if (std::abs(m.tau[i]) > tmax) joint_fault(kTorqueLimit, i, m.tau[i], tmax);
    saturated_cycles_[i] = ((in.saturated_mask >> i) & 1u) != 0 ? saturated_cycles_[i] + 1 : 0;
    if (saturated_cycles_[i] > c.saturation_max_cycles) {
      joint_fault(kTorqueLimit, i, saturated_cycles_[i], c.saturation_max_cycles);
    }
  }
  const Eigen::Vector3d& tool = in.points[kArmPoints - 1];
  if ((tool.array() < c.workspace_min.array()).any() ||
      (tool.array() > c.workspace_max.array()).any()) {
    r.flags |= kWorkspace;
    if (r.joint < 0) r.value = tool.norm();
  }
  check_geometry(in.points, false, r);
  if (in.have_stop_points && (r.flags & (kCollision | kSelfCollision)) == 0) {
    check_geometry(in.stop_points, true, r);
    const Eigen::Vector3d& stop_tool = in.stop_points[kArmPoints - 1];
    if ((stop_tool.array() < c.workspace_min.array()).any() ||
        (stop_tool.array() > c.workspace_max.array()).any()) {
      r.flags |= kWorkspace;
    }
  }
  return r;
}

}  // namespace trackpick::control
