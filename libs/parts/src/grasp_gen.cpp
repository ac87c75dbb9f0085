#include "trackpick/parts/grasp_gen.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "trackpick/hal/gripper.hpp"

namespace trackpick::parts {
namespace {

constexpr double kDeg = M_PI / 180.0;

// surface samples of the part in its resting frame (plane z = 0), each with its face's normal
struct Surface {
  std::vector<Eigen::Vector3d> p, n;
  double top = 0.0;
};

Surface sample_surface(const model::TriMesh& mesh, const Pose& T_rest_part, double spacing) {
  Surface s;
  std::vector<Eigen::Vector3d> v;
  v.reserve(mesh.vertices.size());
  for (const auto& x : mesh.vertices) v.push_back(T_rest_part * x.cast<double>());
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& x : v) zmin = std::min(zmin, x.z());
  for (auto& x : v) x.z() -= zmin;  // resting on z = 0 whatever the rounding of origin_height
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = v[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d& b = v[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3d& c = v[static_cast<std::size_t>(t[2])];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    const int ni = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
    const int nj = std::max(1, static_cast<int>(std::ceil((c - a).norm() / spacing)));
    for (int i = 0; i <= ni; ++i) {
      for (int j = 0; j <= nj; ++j) {
        const double u = static_cast<double>(i) / ni, w = static_cast<double>(j) / nj;
        if (u + w > 1.0 + 1e-9) continue;
        s.p.push_back(a + u * (b - a) + w * (c - a));
        s.n.push_back(n);
      }
    }
  }
  for (const auto& x : v) s.top = std::max(s.top, x.z());
  return s;
}

// tool frame of a top-down grasp closing along `yaw` (tool x), pads' centre at `centre`
Pose tool_pose(double yaw, const Eigen::Vector3d& centre) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
               Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  T.translation() = centre;
  return T;
}

bool in_box(const model::OrientedBox& b, const Eigen::Vector3d& p_tool, double margin) {
  const Eigen::Vector3d d = (p_tool - b.T.translation()).cwiseAbs();
  return d.x() <= b.half.x() + margin && d.y() <= b.half.y() + margin &&
         d.z() <= b.half.z() + margin;
}

// the finger boxes at `opening`, each swept back (up) along the tool axis by `sweep`
model::FingerBoxes swept_boxes(const GraspGenOptions& o, hal::GripperMode mode, double opening,
                               double sweep) {
  model::FingerBoxes boxes = model::finger_boxes(
      o.gripper, o.geometry, model::finger_targets(o.gripper, o.geometry, mode, opening));
  for (auto& b : boxes) {
    b.half.z() += sweep / 2;
    b.T.translation().z() -= sweep / 2;
  }
  return boxes;
}

struct Evaluation {
  bool ok = false;
  std::string why;
  GraspCandidate c;
  Pose T_rest_tool = Pose::Identity();
};

// the pads that hold the part in a mode: which side of the closing axis they close from (+1: from
// +axis toward -axis), their centre across it, and their half width across it. Basic, pinch and
// wide close along tool x (A alone on +x, B and C on -x spread along +-y, pad faces 30 mm wide);
// scissor along tool y (B on +y against C, the pads' 8 mm edges facing each other)
struct Pad {
  double side, lateral, half;
};
std::vector<Pad> pads_of(const GraspGenOptions& o, hal::GripperMode m) {
  const double hw = o.gripper.pad_width_m / 2;
  if (m == hal::GripperMode::kScissor)
    return {{1.0, 0.0, o.geometry.pad_thickness / 2}, {-1.0, 0.0, o.geometry.pad_thickness / 2}};
  double spread = o.gripper.basic_spread_m;
  if (m == hal::GripperMode::kWide) spread = o.gripper.wide_spread_m;
  if (m == hal::GripperMode::kPinch) spread = o.gripper.pinch_spread_m;
  return {{1.0, 0.0, hw}, {-1.0, spread, hw}, {-1.0, -spread, hw}};
}

// the largest opening of a mode: scissor's B and C spread at most spread_max
double max_opening(const GraspGenOptions& o, hal::GripperMode m) {
  if (m == hal::GripperMode::kScissor)
    return std::min(hal::kGripperMaxWidthM,
                    2 * (o.geometry.spread_max - o.gripper.pad_width_m / 2));
  return hal::kGripperMaxWidthM;
}

// one candidate: tool x turned by `yaw` about the vertical, pads' centre `h` above the plane, the
// grip line `lateral` off the centre of mass across the closing axis
Evaluation evaluate(const Surface& s, const Eigen::Vector3d& com, const GraspGenOptions& o,
                    hal::GripperMode mode, double yaw, double h, double lateral) {
  Evaluation e;
  const Eigen::Vector3d tx(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d ty(std::sin(yaw), -std::cos(yaw), 0.0);  // tool y (tool z down)
  const bool scissor = mode == hal::GripperMode::kScissor;
  const Eigen::Vector3d d = scissor ? ty : tx;  // closing axis (from the + side's pad)
  const Eigen::Vector3d y = scissor ? tx : ty;  // across it
  const Eigen::Vector3d c0(com.x() + lateral * y.x(), com.y() + lateral * y.y(), h);
  const double half_len = o.gripper.pad_length_m / 2;
  const std::vector<Pad> pads = pads_of(o, mode);
  if (h - half_len < o.belt_clearance_m - 1e-9) {
    e.why = "the pads would touch the belt";
    return e;
  }
  if (s.top > h + o.geometry.tcp - o.geometry.palm_depth - 0.005) {
    e.why = "the palm would touch the part's top";
    return e;
  }
  // the contact along the closing axis in each pad's strip
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> contact(pads.size());
  for (std::size_t k = 0; k < pads.size(); ++k) contact[k] = pads[k].side > 0 ? -inf : inf;
  for (std::size_t i = 0; i < s.p.size(); ++i) {
    const Eigen::Vector3d r = s.p[i] - c0;
    if (std::abs(r.z()) > half_len) continue;
    const double l = r.dot(y), u = r.dot(d);
    for (std::size_t k = 0; k < pads.size(); ++k) {
      if (std::abs(l - pads[k].lateral) > pads[k].half) continue;
      contact[k] = pads[k].side > 0 ? std::max(contact[k], u) : std::min(contact[k], u);
    }
  }
  double s_plus = -inf, s_minus = inf, lo_plus = inf, hi_minus = -inf;
  for (std::size_t k = 0; k < pads.size(); ++k) {
    if (!std::isfinite(contact[k])) {
      e.why = "a finger finds nothing to hold";
      return e;
    }
    if (pads[k].side > 0) {
      s_plus = std::max(s_plus, contact[k]);
      lo_plus = std::min(lo_plus, contact[k]);
    } else {
      s_minus = std::min(s_minus, contact[k]);
      hi_minus = std::max(hi_minus, contact[k]);
    }
  }
  const double width = s_plus - s_minus;
  const double lo = hal::kGripperMinWidthM, hi = max_opening(o, mode);
  if (width < lo + 0.002 || width + 2 * o.min_clearance_m > hi) {
    e.why = fmt::format("width outside the gripper's {:.0f}-{:.0f} mm", lo * 1e3, hi * 1e3);
    return e;
  }
  // B and C stall independently: a step between their contacts leaves one of them short
  if (s_plus - lo_plus > 0.003 || hi_minus - s_minus > 0.003) {
    e.why = "fingers B and C meet the part at different depths";
    return e;
  }
  const double opening = std::min(hi, width + 2 * o.want_clearance_m);
  // the tool centred between the contacts: both sides touch together
  const double uc = (s_plus + s_minus) / 2;
  const Eigen::Vector3d centre = c0 + uc * d;
  const Pose T = tool_pose(yaw, centre);
  const Pose T_inv = T.inverse();
  // contact faces: height and normals of the surface each pad touches
  struct Contact {
    double zlo = std::numeric_limits<double>::infinity();
    double zhi = -std::numeric_limits<double>::infinity();
    int facing = 0;
    double align = 0.0;
  };
  std::vector<Contact> touch(pads.size());
  const double cos_max = std::cos(o.max_contact_angle_deg * kDeg);
  const model::FingerBoxes open_boxes =
      swept_boxes(o, mode, opening, o.approach_m);  // the descent with the hand open
  const model::FingerBoxes closed = swept_boxes(o, mode, width, 0.0);
  constexpr double kTouch = 0.0015;  // a surface point this near a pad's contact plane touches it
  for (std::size_t i = 0; i < s.p.size(); ++i) {
    const Eigen::Vector3d pt = T_inv * s.p[i];
    for (const auto& b : open_boxes) {
      if (in_box(b, pt, 0.001)) {
        e.why = "the open fingers hit the part on the way down";
        return e;
      }
    }
    for (const std::size_t k : {std::size_t{0}, std::size_t{2}, std::size_t{4}}) {  // links
      if (in_box(closed[k], pt, 0.0005)) {
        e.why = "a finger link touches the part when closed";
        return e;
      }
    }
    const Eigen::Vector3d r = s.p[i] - c0;
    if (std::abs(r.z()) > half_len) continue;
    const double l = r.dot(y), u = r.dot(d);
    for (std::size_t k = 0; k < pads.size(); ++k) {
      if (std::abs(l - pads[k].lateral) > pads[k].half) continue;
      if (pads[k].side * (u - contact[k]) < -kTouch) continue;
      const double a = s.n[i].dot(pads[k].side * d);
      if (a < cos_max) continue;
      Contact& c = touch[k];
      ++c.facing;
      c.align += a;
      c.zlo = std::min(c.zlo, s.p[i].z());
      c.zhi = std::max(c.zhi, s.p[i].z());
    }
  }
  double contact_h = inf, align = 0.0;
  for (const Contact& c : touch) {
    if (c.facing == 0) {
      e.why = "the contact faces do not oppose";
      return e;
    }
    contact_h = std::min(contact_h, c.zhi - c.zlo);
    align += c.align / c.facing / static_cast<double>(touch.size());
  }
  if (contact_h < o.min_contact_m) {
    e.why = "the pads touch less than the minimum contact height";
    return e;
  }
  // how far the pads reach across the closing axis: three spread pads hold a part against
  // turning about the closing axis, two opposed scissor edges only by their friction
  double reach = 0.0;
  for (const Pad& p : pads) reach = std::max(reach, std::abs(p.lateral) + p.half);
  const Eigen::Vector3d off = com - centre;
  const double com_lat = std::abs(off.dot(y)), com_along = std::abs(off.dot(d));
  const double clearance = (opening - width) / 2;
  // the score (lengths in mm): the centre of mass on the grip line counts most (gravity's
  // torque about the closing axis is what turns a part in the fingers), then the pads' contact
  // height and reach, the faces' alignment, the room the open hand leaves; a narrow opening (the
  // open hand then keeps off the rails and the neighbours)
  const double mm = 1e3;
  e.c.score = -0.05 * com_lat * mm - 0.01 * com_along * mm - 0.004 * std::abs(com.z() - h) * mm +
              0.04 * std::min(contact_h, 0.02) * mm + 1.0 * align +
              0.01 * std::min(clearance, o.want_clearance_m) * mm +
              0.01 * std::min(reach, 0.05) * mm - 0.005 * opening * mm;
  e.c.width_m = width;
  e.c.clearance_m = clearance;
  e.c.com_offset_m = com_lat;
  e.c.contact_height_m = contact_h;
  e.c.yaw_deg = yaw / kDeg;
  e.c.height_m = h;
  e.c.grasp.mode = mode == hal::GripperMode::kWide      ? grasp::GraspMode::wide
                   : mode == hal::GripperMode::kPinch   ? grasp::GraspMode::pinch
                   : mode == hal::GripperMode::kScissor ? grasp::GraspMode::scissor
                                                        : grasp::GraspMode::basic;
  e.c.grasp.opening_m = opening;
  e.c.grasp.force_n = o.force_n;
  e.c.grasp.approach_m = o.approach_m;
  e.c.grasp.generated = true;
  e.T_rest_tool = T;
  e.ok = true;
  return e;
}

}  // namespace

std::vector<PoseCandidates> generate_grasps(const model::PartType& part, const model::TriMesh& mesh,
                                            const GraspGenOptions& o) {
  std::vector<PoseCandidates> out;
  const int yaws = std::max(1, static_cast<int>(std::lround(360.0 / o.yaw_step_deg)));
  for (std::size_t k = 0; k < part.stable_poses.size(); ++k) {
    const model::StablePose& sp = part.stable_poses[k];
    PoseCandidates pc;
    pc.stable_pose = static_cast<int>(k);
    Pose T_rest_part = Pose::Identity();
    T_rest_part.linear() = sp.R_rest_part.toRotationMatrix();
    // the resting plane at z = 0 (sample_surface moves the lowest point there)
    const Surface s = sample_surface(mesh, T_rest_part, o.sample_m);
    double zmin = std::numeric_limits<double>::infinity();
    for (const auto& v : mesh.vertices) zmin = std::min(zmin, (T_rest_part * v.cast<double>()).z());
    T_rest_part.translation().z() = -zmin;
    const Eigen::Vector3d com = T_rest_part * part.com;
    // pads' centre heights: lowest allowed, at the centre of mass, with the pads' top at the top
    const double h_min = o.belt_clearance_m + o.gripper.pad_length_m / 2;
    std::vector<double> heights;
    for (double h : {h_min, com.z(), s.top - o.gripper.pad_length_m / 2}) {
      h = std::max(h, h_min);
      bool dup = false;
      for (double x : heights) dup |= std::abs(x - h) < 0.002;
      if (!dup) heights.push_back(h);
    }
    std::vector<Evaluation> ok;
    std::map<std::string, int> why;
    for (const hal::GripperMode mode : {hal::GripperMode::kPinch, hal::GripperMode::kBasic,
                                        hal::GripperMode::kWide, hal::GripperMode::kScissor}) {
      for (int iy = 0; iy < yaws; ++iy) {
        const double yaw = 2 * M_PI * iy / yaws;
        for (const double h : heights) {
          for (const double lat : {0.0, 0.006, -0.006, 0.012, -0.012}) {
            ++pc.tried;
            Evaluation e = evaluate(s, com, o, mode, yaw, h, lat);
            if (!e.ok) {
              ++why[e.why];
              continue;
            }
            // the same grip turned by 180 deg (finger A on the other side) as an equivalent
            const Evaluation turned = evaluate(s, com, o, mode, yaw + M_PI, h, -lat);
            e.c.grasp.symmetry_order =
                turned.ok && std::abs(turned.c.width_m - e.c.width_m) < 0.002 &&
                        (turned.T_rest_tool.translation() - e.T_rest_tool.translation()).norm() <
                            0.002
                    ? 2
                    : 1;
            ok.push_back(std::move(e));
          }
        }
      }
    }
    std::stable_sort(ok.begin(), ok.end(), [](const Evaluation& a, const Evaluation& b) {
      return a.c.score > b.c.score;
    });
    // keep distinct ones: another mode, or turned by 20 deg or more, or another height; with a
    // reach check, the best `reach_checks` of them ordered by reach, then score
    const int distinct = o.reach ? std::max(o.keep, o.reach_checks) : o.keep;
    for (const Evaluation& e : ok) {
      if (static_cast<int>(pc.candidates.size()) >= distinct) break;
      bool close = false;
      for (const GraspCandidate& c : pc.candidates) {
        double dyaw = std::fmod(std::abs(c.yaw_deg - e.c.yaw_deg), 360.0);
        dyaw = std::min(dyaw, 360.0 - dyaw);
        close |= c.grasp.mode == e.c.grasp.mode && dyaw < 20.0 &&
                 std::abs(c.height_m - e.c.height_m) < 0.004;
      }
      if (close) continue;
      GraspCandidate c = e.c;
      c.grasp.part = part.name;
      c.grasp.stable_pose = pc.stable_pose;
      c.grasp.T_part_tool = T_rest_part.inverse() * e.T_rest_tool;
      if (o.reach) {
        c.reach = std::clamp(o.reach(c.grasp, &c.reach_why), 0.0, 1.0);
        // a lower pre-pick: the approach shorter while the open fingertips there clear the top
        const double tips = c.height_m - o.gripper.pad_length_m / 2;  // at the grasp
        for (double a = c.grasp.approach_m - o.approach_step_m;
             c.reach < 1.0 && o.approach_step_m > 0 && a >= o.min_approach_m - 1e-9 &&
             tips + a >= s.top + o.pre_pick_clearance_m - 1e-9;
             a -= o.approach_step_m) {
          grasp::Grasp shorter = c.grasp;
          shorter.approach_m = a;
          std::string why;
          const double r = std::clamp(o.reach(shorter, &why), 0.0, 1.0);
          if (r <= c.reach) continue;
          c.grasp = shorter;
          c.reach = r;
          c.reach_why = why;
        }
      }
      pc.candidates.push_back(c);
    }
    std::stable_sort(
        pc.candidates.begin(), pc.candidates.end(),
        [](const GraspCandidate& a, const GraspCandidate& b) { return a.reach > b.reach; });
    if (static_cast<int>(pc.candidates.size()) > o.keep)
      pc.candidates.resize(static_cast<std::size_t>(std::max(0, o.keep)));
    if (pc.candidates.empty()) {
      auto most = why.begin();
      for (auto it = why.begin(); it != why.end(); ++it)
        if (it->second > most->second) most = it;
      pc.why_none = most == why.end() ? "no candidate"
                                      : fmt::format("{} ({} of {} candidates)", most->first,
                                                    most->second, pc.tried);
    }
    out.push_back(std::move(pc));
  }
  return out;
}

std::vector<PoseGrasp> check_grasps(const std::vector<PoseCandidates>& candidates,
                                    const GraspTrial& trial, const std::function<bool(int)>& taught,
                                    int max_trials) {
  std::vector<PoseGrasp> out;
  for (const PoseCandidates& pc : candidates) {
    PoseGrasp pg;
    pg.stable_pose = pc.stable_pose;
    if (taught && taught(pc.stable_pose)) {
      pg.taught = true;
      out.push_back(pg);
      continue;
    }
    for (const GraspCandidate& c : pc.candidates) {
      if (pg.trials >= max_trials) break;
      ++pg.trials;
      pg.verdict = trial(c.grasp);
      if (!pg.verdict.held) continue;
      pg.chosen = c;
      pg.found = true;
      if (c.grasp.symmetry_order == 2) {
        grasp::Grasp turned = c.grasp;
        turned.T_part_tool.linear() =
            turned.T_part_tool.linear() *
            Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        turned.symmetry_order = 1;
        if (!trial(turned).held) pg.chosen.grasp.symmetry_order = 1;
      }
      break;
    }
    if (!pg.found) {
      if (pc.candidates.empty())
        pg.why_none = pc.why_none;
      else
        pg.why_none =
            fmt::format("none of {} simulated grasps held (last: {})", pg.trials, pg.verdict.why);
    }
    out.push_back(pg);
  }
  return out;
}

std::string missing_grasps_report(const std::string& part, const std::vector<PoseGrasp>& grasps) {
  std::string s;
  for (const PoseGrasp& g : grasps) {
    if (g.taught || g.found) continue;
    s += (s.empty() ? part + ": " : "; ") +
         fmt::format("no feasible grasp in stable pose {} ({})", g.stable_pose, g.why_none);
  }
  return s;
}

}  // namespace trackpick::parts
