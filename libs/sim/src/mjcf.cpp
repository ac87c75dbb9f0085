#include "mjcf.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "trackpick/common/error.hpp"

namespace trackpick::sim {
namespace {

// contact classes (bit = contype; conaffinity = classes it touches)
constexpr int kEnv = 1, kPart = 2, kArm = 4, kGrip = 8;
constexpr int kEnvAff = kPart | kArm | kGrip;
constexpr int kPartAff = kEnv | kPart | kArm | kGrip;
constexpr int kArmAff = kEnv | kPart;
constexpr int kGripAff = kEnv | kPart;

std::string v3(const Eigen::Vector3d& v) {
  return fmt::format("{:.9g} {:.9g} {:.9g}", v.x(), v.y(), v.z());
}
std::string q4(const Eigen::Quaterniond& q) {
  return fmt::format("{:.12g} {:.12g} {:.12g} {:.12g}", q.w(), q.x(), q.y(), q.z());
}
std::string pose_attr(const Pose& T) {
  return fmt::format("pos=\"{}\" quat=\"{}\"", v3(T.translation()),
                     q4(Eigen::Quaterniond(T.rotation()).normalized()));
}
std::string collide(int type, int aff) {
  return fmt::format("contype=\"{}\" conaffinity=\"{}\"", type, aff);
}
const char* kVisual = "contype=\"0\" conaffinity=\"0\" group=\"1\" density=\"0\"";

// camera orientation (MuJoCo camera looks along -z with y up) from look-at
Eigen::Quaterniond camera_quat(const model::CameraConfig& c) {
  const Eigen::Vector3d z = (c.look_at - c.position).normalized();  // optical forward
  Eigen::Vector3d x = z.cross(c.up);
  if (x.norm() < 1e-6) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // optical down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = -y;
  R.col(2) = -z;
  return Eigen::Quaterniond(R).normalized();
}

std::string stl_bytes(const model::TriMesh& m) {
  std::string s(84 + 50 * m.triangles.size(), '\0');
  const std::uint32_t n = static_cast<std::uint32_t>(m.triangles.size());
  std::memcpy(&s[80], &n, 4);
  std::size_t off = 84;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f a = m.vertices[static_cast<std::size_t>(t[0])],
                          b = m.vertices[static_cast<std::size_t>(t[1])],
                          c = m.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3f nrm = (b - a).cross(c - a).normalized();
    const float buf[12] = {nrm.x(), nrm.y(), nrm.z(), a.x(), a.y(), a.z(),
                           b.x(),   b.y(),   b.z(),   c.x(), c.y(), c.z()};
    std::memcpy(&s[off], buf, sizeof(buf));
    off += 50;
  }
  return s;
}

void camera_xml(std::ostringstream& x, const model::CameraConfig& c) {
  x << fmt::format("<camera name=\"{}\" pos=\"{}\" quat=\"{}\" fovy=\"{:.6g}\"/>\n", c.name,
                   v3(c.position), q4(camera_quat(c)), c.fovy_deg);
}

// The palm's inertial such that palm + fingers (open, at the initial spread) have the tool's mass,
// COM and inertia (palm frame; inertia about the COM). The control core's model then matches the
// simulated gripper. Empty when the tool inertia is not given or the remainder is not physical.
std::string palm_inertial(const model::GripperGeometry& g, const model::CellConfig& cfg,
                          double tool_mass, const Eigen::Vector3d& tool_com,
                          const Eigen::Matrix3d& tool_inertia, double finger_mass,
                          double spread_mass) {
  if (!(tool_mass > 0) || tool_inertia.isZero()) return {};
  const double link_len = g.tcp - g.palm_depth;
  const double z = g.palm_depth + link_len / 2;
  const double s = cfg.gripper.basic_spread_m;
  struct Piece {
    double m;
    Eigen::Vector3d c;
    Eigen::Vector3d diag;
  };
  // must mirror the bodies written by gripper_xml()
  const Piece pieces[] = {{finger_mass, {g.half_open + 0.012, 0, z}, {2e-4, 2e-4, 5e-5}},
                          {finger_mass, {-g.half_open - 0.012, s, z}, {2e-4, 2e-4, 5e-5}},
                          {finger_mass, {-g.half_open - 0.012, -s, z}, {2e-4, 2e-4, 5e-5}},
                          {spread_mass, {-g.half_open, s, 0.08}, {1e-5, 1e-5, 1e-5}},
                          {spread_mass, {-g.half_open, -s, 0.08}, {1e-5, 1e-5, 1e-5}}};
  auto about_origin = [](double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& Ic) {
    return Eigen::Matrix3d(Ic +
                           m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose()));
  };
  double m = tool_mass;
  Eigen::Vector3d mc = tool_mass * tool_com;
  Eigen::Matrix3d I = about_origin(tool_mass, tool_com, tool_inertia);
  for (const Piece& p : pieces) {
    m -= p.m;
    mc -= p.m * p.c;
    I -= about_origin(p.m, p.c, p.diag.asDiagonal());
  }
  if (m <= 0.1) return {};
  const Eigen::Vector3d c = mc / m;
  Eigen::Matrix3d Ic = I - m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Ic);
  Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (ev[0] <= 1e-6) return {};
  // the principal moments of a body obey ev0 + ev1 >= ev2; the model's cylinder tool with these
  // fingers sits on that edge: raise the two smaller moments just enough (a few 1e-5 kg m^2)
  if (ev[0] + ev[1] < 1.001 * ev[2]) {
    const double k = 1.001 * ev[2] / (ev[0] + ev[1]);
    if (k > 1.5) return {};
    ev[0] *= k;
    ev[1] *= k;
    Ic = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  }
  return fmt::format(
      "<inertial pos=\"{}\" mass=\"{:.9g}\" fullinertia=\"{:.9g} {:.9g} {:.9g} {:.9g} {:.9g} "
      "{:.9g}\"/>\n",
      v3(c), m, Ic(0, 0), Ic(1, 1), Ic(2, 2), Ic(0, 1), Ic(0, 2), Ic(1, 2));
}

// The calibration board (model::CellConfig::calibration_board) as visual geoms in the frame
// T_parent_board: a white plate behind the printed face, black squares whose front faces are the
// board plane z = 0 (0.1 mm proud of the plate, so the corners lie exactly on the plane), and for a
// board in the gripper a handle between the pads.
void board_xml(std::ostringstream& x, const model::CalibrationBoardConfig& b,
               const Pose& T_parent_board) {
  const double sq = b.square_m, m = b.margin_m, t = 0.003, proud = 0.0001;
  const Eigen::Quaterniond q(T_parent_board.linear());
  auto box = [&](const Eigen::Vector3d& centre_board, const Eigen::Vector3d& half,
                 const char* material) {
    x << fmt::format("<geom type=\"box\" size=\"{}\" pos=\"{}\" quat=\"{}\" material=\"{}\" {}/>\n",
                     v3(half), v3(T_parent_board * centre_board), q4(q), material, kVisual);
  };
  const double x0 = -sq - m, x1 = b.cols * sq + m, y0 = -sq - m, y1 = b.rows * sq + m;
  box({0.5 * (x0 + x1), 0.5 * (y0 + y1), proud + 0.5 * t},
      {0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * t}, "board_white");
  for (int i = -1; i < b.cols; ++i)
    for (int j = -1; j < b.rows; ++j)
      if ((i + j + 2) % 2 == 0)
        box({(i + 0.5) * sq, (j + 0.5) * sq, 0.5 * proud}, {0.5 * sq, 0.5 * sq, 0.5 * proud},
            "board_black");
  if (b.mount == "gripper")
    box({x0 - 0.03, 0.5 * (y0 + y1), proud + 0.5 * t}, {0.03, 0.02, 0.5 * t}, "board_white");
}

void gripper_xml(std::ostringstream& x, const model::CellConfig& cfg,
                 const model::GripperGeometry& g, double tool_mass_kg = 0.0,
                 const Eigen::Vector3d& tool_com = Eigen::Vector3d::Zero(),
                 const Eigen::Matrix3d& tool_inertia = Eigen::Matrix3d::Zero()) {
  const auto& gc = cfg.gripper;
  const double finger_mass = 0.1;   // assumed, per finger
  const double spread_mass = 0.02;  // assumed, per spread carriage
  const double palm_mass = (tool_mass_kg > 0.0 ? tool_mass_kg : gc.mass_kg) - 3 * finger_mass;
  const std::string matched =
      palm_inertial(g, cfg, tool_mass_kg, tool_com, tool_inertia, finger_mass, spread_mass);
  const std::string pad = fmt::format(
      "type=\"box\" priority=\"2\" condim=\"3\" friction=\"{:.4g} 0.005 0.0001\" solref=\"0.005 "
      "1\" solimp=\"0.95 0.99 0.001\" {} "
      "rgba=\"0.1 0.1 0.1 1\" density=\"0\"",
      gc.pad_friction, collide(kGrip, kGripAff));
  const double link_len = g.tcp - g.palm_depth;
  x << "<body name=\"palm\">\n";
  if (!matched.empty())
    x << matched;
  else
    x << fmt::format(
        "<inertial pos=\"0 0 0.045\" mass=\"{:.6g}\" diaginertia=\"0.006 0.006 0.005\"/>\n",
        palm_mass);
  x << fmt::format(
      "<geom name=\"palm\" type=\"box\" size=\"0.07 0.065 0.045\" pos=\"0 0 0.045\" rgba=\"0.25 "
      "0.25 0.28 1\" {} density=\"0\"/>\n",
      collide(kGrip, kGripAff));
  x << "<geom type=\"cylinder\" size=\"0.045 0.006\" pos=\"0 0 0.006\" rgba=\"0.6 0.6 0.62 1\" "
    << kVisual << "/>\n";
  // calibration ball on the palm side (hand-eye calibration target; its centre is known in the
  // flange frame)
  x << "<geom name=\"marker\" type=\"sphere\" size=\"0.012\" pos=\"0.05 -0.077 0.045\" rgba=\"0.1 "
       "0.9 0.1 1\" "
    << kVisual << "/>\n";
  x << fmt::format("<site name=\"tool\" pos=\"0 0 {:.6g}\" size=\"0.005\" rgba=\"1 0 0 0\"/>\n",
                   g.tcp);
  auto finger = [&](const char* name, double dir) {
    // finger body frame: pad contact face at x = 0, facing dir (+1: faces +x, -1: faces -x)
    x << fmt::format(
        "<inertial pos=\"{:.6g} 0 {:.6g}\" mass=\"{:.6g}\" diaginertia=\"2e-4 2e-4 5e-5\"/>\n",
        -dir * 0.012, g.palm_depth + link_len / 2, finger_mass);
    x << fmt::format(
        "<geom type=\"box\" size=\"{:.6g} {:.6g} {:.6g}\" pos=\"{:.6g} 0 {:.6g}\" rgba=\"0.35 0.35 "
        "0.38 1\" {}/>\n",
        g.link_half_thickness, g.link_half_width, link_len / 2,
        -dir * (g.pad_thickness + g.link_half_thickness),
        g.palm_depth + link_len / 2 - gc.pad_length_m / 4, kVisual);
    x << fmt::format(
        "<geom name=\"pad_{}\" size=\"{:.6g} {:.6g} {:.6g}\" pos=\"{:.6g} 0 {:.6g}\" {}/>\n", name,
        g.pad_thickness / 2, gc.pad_width_m / 2, gc.pad_length_m / 2, -dir * g.pad_thickness / 2,
        g.tcp, pad);
  };
  // finger A: the single finger, closes along -x
  x << fmt::format("<body name=\"finger_a\" pos=\"{:.6g} 0 0\">\n", g.half_open);
  x << fmt::format(
      "<joint name=\"finger_a\" type=\"slide\" axis=\"-1 0 0\" range=\"0 {:.6g}\" "
      "damping=\"5\"/>\n",
      g.half_open);
  finger("a", -1.0);
  x << "</body>\n";
  // fingers B and C: spread along y (mode), close along +x
  for (int k = 0; k < 2; ++k) {
    const char* n = k == 0 ? "b" : "c";
    x << fmt::format("<body name=\"spread_{}\" pos=\"{:.6g} 0 0\">\n", n, -g.half_open);
    x << fmt::format(
        "<joint name=\"spread_{}\" type=\"slide\" axis=\"0 {} 0\" range=\"0 {:.6g}\" "
        "damping=\"5\"/>\n",
        n, k == 0 ? 1 : -1, g.spread_max);
    x << fmt::format(
        "<inertial pos=\"0 0 0.08\" mass=\"{:.6g}\" diaginertia=\"1e-5 1e-5 1e-5\"/>\n",
        spread_mass);
    x << fmt::format("<body name=\"finger_{}\">\n", n);
    x << fmt::format(
        "<joint name=\"finger_{}\" type=\"slide\" axis=\"1 0 0\" range=\"0 {:.6g}\" "
        "damping=\"5\"/>\n",
        n, g.bc_travel_max);
    finger(n, 1.0);
    x << "</body>\n</body>\n";
  }
  // a calibration board clamped between the fingers (palm frame = tool frame moved back by tcp)
  if (cfg.calibration_board && cfg.calibration_board->mount == "gripper")
    board_xml(x, *cfg.calibration_board,
              Eigen::Translation3d(0, 0, g.tcp) * cfg.calibration_board->T_mount_board);
  // webcam (eye in hand)
  const auto& wc = cfg.camera("webcam");
  x << fmt::format(
      "<geom type=\"box\" size=\"0.015 0.03 0.012\" pos=\"{}\" rgba=\"0.05 0.05 0.05 1\" {}/>\n",
      v3(wc.position - 0.02 * (wc.look_at - wc.position).normalized()), kVisual);
  camera_xml(x, wc);
  x << "</body>\n";
}

void arm_xml(std::ostringstream& x, const ArmDescription& arm, const model::CellConfig& cfg,
             const model::GripperGeometry& g) {
  x << fmt::format("<body name=\"arm_base\" {}>\n", pose_attr(arm.T_world_base));
  x << fmt::format("<inertial pos=\"0 0 0.05\" mass=\"{:.6g}\" diaginertia=\"0.05 0.05 0.05\"/>\n",
                   arm.base_mass_kg);
  x << "<geom type=\"cylinder\" size=\"0.09 0.05\" pos=\"0 0 0.05\" rgba=\"0.3 0.3 0.33 1\" "
    << collide(kArm, kArmAff) << " density=\"0\"/>\n";
  Pose T_parent_body =
      Pose::Identity();             // parent link frame -> parent body (joint) frame correction
  Pose pending = Pose::Identity();  // transform from the parent body frame to the next joint frame
  for (std::size_t i = 0; i < arm.joints.size(); ++i) {
    const auto& j = arm.joints[i];
    const Pose T_body = pending * j.T_before;
    x << fmt::format("<body name=\"link{}\" {}>\n", i + 1, pose_attr(T_body));
    const std::string range =
        j.limited ? fmt::format(" range=\"{:.9g} {:.9g}\"", j.lower_rad, j.upper_rad)
                  : std::string();
    x << fmt::format(
        "<joint name=\"{}\" type=\"{}\" axis=\"{}\"{} damping=\"{:.6g}\" frictionloss=\"{:.6g}\" "
        "armature=\"{:.6g}\"/>\n",
        j.name, j.prismatic ? "slide" : "hinge", v3(j.axis.normalized()), range, j.damping_nms,
        j.friction_nm, j.armature_kgm2);
    // inertial in the joint (body) frame: link frame = body * T_after
    const Eigen::Vector3d com = j.T_after * j.com;
    const Eigen::Matrix3d R = j.T_after.rotation();
    const Eigen::Matrix3d I = R * j.inertia * R.transpose();
    x << fmt::format(
        "<inertial pos=\"{}\" mass=\"{:.9g}\" fullinertia=\"{:.9g} {:.9g} {:.9g} {:.9g} {:.9g} "
        "{:.9g}\"/>\n",
        v3(com), j.mass_kg, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    // a capsule from this joint to the next joint (or the flange), in this body's (joint) frame
    const Pose T_next = i + 1 < arm.joints.size() ? j.T_after * arm.joints[i + 1].T_before
                                                  : j.T_after * arm.T_last_flange;
    const Eigen::Vector3d b = T_next.translation();
    const double r = j.visual_radius_m;
    // the first link's capsule starts one radius up its axis: from the joint origin on the floor
    // it would press into the floor for ever (a standing contact the solver carries every step)
    const Eigen::Vector3d a = (i == 0 && b.norm() > 2 * r + 0.02)
                                  ? Eigen::Vector3d(b.normalized() * (r + 0.01))
                                  : Eigen::Vector3d::Zero();
    const float shade = (i % 2 == 0) ? 0.85f : 0.55f;
    if ((b - a).norm() > 1e-3)
      x << fmt::format(
          "<geom type=\"capsule\" fromto=\"{} {}\" size=\"{:.4g}\" rgba=\"{} {} {} 1\" {} "
          "density=\"0\"/>\n",
          v3(a), v3(b), r, shade, shade, shade + 0.05f, collide(kArm, kArmAff));
    else
      x << fmt::format(
          "<geom type=\"sphere\" pos=\"{}\" size=\"{:.4g}\" rgba=\"{} {} {} 1\" {} "
          "density=\"0\"/>\n",
          v3(a), r, shade, shade, shade + 0.05f, collide(kArm, kArmAff));
    pending = j.T_after;
  }
  x << fmt::format("<body name=\"flange\" {}>\n", pose_attr(pending * arm.T_last_flange));
  // the palm sits on the tool axis so that the pads' centre is the model's tool frame
  const Pose T_flange_palm = arm.T_flange_tool * Eigen::Translation3d(0, 0, -g.tcp);
  x << fmt::format("<body name=\"gripper_mount\" {}>\n", pose_attr(T_flange_palm));
  // the model's tool inertia, from the flange frame into the palm frame
  const Pose T_palm_flange = T_flange_palm.inverse();
  const Eigen::Matrix3d R = T_palm_flange.rotation();
  gripper_xml(x, cfg, g, arm.tool_mass_kg, T_palm_flange * arm.tool_com,
              R * arm.tool_inertia * R.transpose());
  x << "</body>\n</body>\n";
  for (std::size_t i = 0; i < arm.joints.size(); ++i) x << "</body>\n";
  x << "</body>\n";
  (void)T_parent_body;
}

void carrier_xml(std::ostringstream& x, const model::CellConfig& cfg,
                 const model::GripperGeometry& g) {
  // the tool points down: flange above the tool centre by tcp
  const Eigen::Vector3d p = cfg.carrier.home + Eigen::Vector3d(0, 0, g.tcp);
  x << fmt::format("<body name=\"carrier\" pos=\"{}\">\n", v3(p));
  x << "<joint name=\"carrier_x\" type=\"slide\" axis=\"1 0 0\" range=\"-1 1\" damping=\"20\"/>\n";
  x << "<joint name=\"carrier_y\" type=\"slide\" axis=\"0 1 0\" range=\"-1 1\" damping=\"20\"/>\n";
  x << "<joint name=\"carrier_z\" type=\"slide\" axis=\"0 0 1\" range=\"-1 1\" damping=\"20\"/>\n";
  x << "<joint name=\"carrier_yaw\" type=\"hinge\" axis=\"0 0 1\" range=\"-3.2 3.2\" "
       "damping=\"2\"/>\n";
  x << fmt::format("<inertial pos=\"0 0 0.05\" mass=\"{:.6g}\" diaginertia=\"0.03 0.03 0.03\"/>\n",
                   cfg.carrier.mass_kg);
  x << "<geom type=\"cylinder\" size=\"0.04 0.05\" pos=\"0 0 0.05\" rgba=\"0.7 0.7 0.72 1\" "
    << kVisual << "/>\n";
  x << "<body name=\"flange\" quat=\"0 1 0 0\">\n";
  gripper_xml(x, cfg, g);
  x << "</body>\n</body>\n";
}

}  // namespace

Eigen::Vector3d park_position(int slot) {
  return {-4.0 + 0.35 * (slot % 8), -4.0 - 0.35 * (slot / 8), 0.5};
}

MjcfOutput build_mjcf(const model::CellConfig& cfg, const std::vector<model::PartType>& parts,
                      const std::optional<ArmDescription>& arm) {
  MjcfOutput out;
  if (arm) {
    // distance of the tool origin along the tool axis
    out.gripper.tcp =
        (arm->T_flange_tool.rotation().transpose() * arm->T_flange_tool.translation()).z();
    if (out.gripper.tcp < out.gripper.palm_depth + 0.03 || out.gripper.tcp > 0.4)
      throw ConfigError(
          arm->name, "T_flange_tool",
          fmt::format(
              "tool depth {:.3f} m along the tool axis is outside the gripper's [{:.2f}, 0.40] m",
              out.gripper.tcp, out.gripper.palm_depth + 0.03));
  } else if (cfg.carrier.tool_depth_m > 0.0) {
    out.gripper.tcp = cfg.carrier.tool_depth_m;
    if (out.gripper.tcp < out.gripper.palm_depth + 0.03 || out.gripper.tcp > 0.4)
      throw ConfigError(cfg.source, "carrier tool depth",
                        fmt::format("{:.3f} m is outside the gripper's [{:.2f}, 0.40] m",
                                    out.gripper.tcp, out.gripper.palm_depth + 0.03));
  }
  const auto& cv = cfg.conveyor;
  int max_w = 0, max_h = 0;
  for (const auto& c : cfg.cameras) {
    max_w = std::max(max_w, c.width);
    max_h = std::max(max_h, c.height);
  }
  std::ostringstream x;
  x << "<mujoco model=\"trackpick_cell\">\n";
  x << "<compiler angle=\"radian\" autolimits=\"true\"/>\n";
  // Euler, 1 ms, elliptic cones with a high impratio: friction grasps that do not creep
  x << fmt::format(
      "<option timestep=\"{:.6g}\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"30\">\n<flag "
      "multiccd=\"enable\"/>\n</option>\n",
      cfg.timestep_s);
  x << "<size njmax=\"800\" nconmax=\"300\"/>\n";
  x << fmt::format(
      "<visual>\n<global offwidth=\"{}\" offheight=\"{}\"/>\n<quality shadowsize=\"{}\" "
      "offsamples=\"{}\"/>\n",
      max_w, max_h, cfg.shadows ? 2048 : 0, cfg.antialias ? 4 : 0);
  x << "<map znear=\"0.01\" zfar=\"50\"/>\n<headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.45 "
       "0.45 0.45\" specular=\"0.1 0.1 0.1\"/>\n</visual>\n";
  // fixed extent so the clip planes do not depend on what the model contains
  x << fmt::format("<statistic extent=\"2\" center=\"{} {} {}\"/>\n", cv.center_xy.x(),
                   cv.center_xy.y(), cv.top_height_m);
  x << "<asset>\n";
  x << "<texture name=\"floor\" type=\"2d\" builtin=\"checker\" rgb1=\"0.62 0.62 0.60\" "
       "rgb2=\"0.52 0.52 0.50\" width=\"256\" height=\"256\"/>\n";
  x << "<material name=\"floor\" texture=\"floor\" texrepeat=\"10 10\" reflectance=\"0\"/>\n";
  if (cfg.calibration_board) {  // matte print: no highlight moves a corner
    x << "<material name=\"board_white\" rgba=\"0.92 0.92 0.92 1\" specular=\"0\" shininess=\"0\" "
         "reflectance=\"0\"/>\n";
    x << "<material name=\"board_black\" rgba=\"0.04 0.04 0.04 1\" specular=\"0\" shininess=\"0\" "
         "reflectance=\"0\"/>\n";
  }
  for (const auto& p : parts) {
    x << fmt::format("<mesh name=\"vis_{}\" file=\"{}\"/>\n", p.name, p.mesh_file);
    out.disk_meshes.push_back(p.mesh_file);
    for (std::size_t k = 0; k < p.pieces.size(); ++k) {
      const auto& piece = p.pieces[k];
      if (piece.kind == model::PartPiece::Kind::kMesh) {
        // a convex piece of the part's decomposition: MuJoCo collides its convex hull
        std::string verts;
        for (const auto& v : piece.vertices)
          verts +=
              fmt::format("{}{:.9g} {:.9g} {:.9g}", verts.empty() ? "" : " ", v.x(), v.y(), v.z());
        x << fmt::format("<mesh name=\"col_{}_{}\" vertex=\"{}\"/>\n", p.name, k, verts);
        continue;
      }
      if (piece.kind != model::PartPiece::Kind::kHexPrism) continue;
      model::PartType one;
      model::PartPiece centred = piece;
      centred.position.setZero();
      centred.rotation.setIdentity();
      one.pieces = {centred};
      const std::string name = fmt::format("col_{}_{}.stl", p.name, k);
      out.files.push_back({name, stl_bytes(part_mesh(one))});
      x << fmt::format("<mesh name=\"col_{}_{}\" file=\"{}\"/>\n", p.name, k, name);
    }
  }
  x << "</asset>\n<worldbody>\n";
  x << "<light directional=\"true\" pos=\"0 0 4\" dir=\"0.2 0.3 -1\" diffuse=\"0.5 0.5 0.5\" "
       "specular=\"0.1 0.1 0.1\" castshadow=\"true\"/>\n";
  x << "<light directional=\"true\" pos=\"0 0 4\" dir=\"-0.3 -0.2 -1\" diffuse=\"0.25 0.25 0.25\" "
       "specular=\"0 0 0\" castshadow=\"false\"/>\n";
  x << fmt::format("<geom name=\"floor\" type=\"plane\" size=\"6 6 0.1\" material=\"floor\" {}/>\n",
                   collide(kEnv, kEnvAff));
  // conveyor: belt on a slide joint (friction drive), aluminium side rails, legs, rollers. The
  // belt and its bed are one 40 mm slab: on a 10 mm slab, a cylinder dropped near the slab's end
  // got a sideways contact impulse and shot off the belt (tests/sim/conveyor_test.cpp)
  const double L = cv.length_m, W = cv.width_m, top = cv.top_height_m;
  const double cx = cv.center_xy.x(), cy = cv.center_xy.y();
  x << fmt::format("<body name=\"belt\" pos=\"{} {} {}\">\n", cx, cy, top - 0.02);
  x << "<joint name=\"belt\" type=\"slide\" axis=\"1 0 0\"/>\n<inertial pos=\"0 0 0\" mass=\"5\" "
       "diaginertia=\"0.5 0.5 0.5\"/>\n";
  x << fmt::format(
      "<geom name=\"belt\" type=\"box\" size=\"{} {} 0.02\" priority=\"1\" friction=\"{:.4g} 0.005 "
      "0.0001\" rgba=\"0.13 0.13 0.14 1\" {}/>\n",
      L / 2, W / 2, cv.belt_friction, collide(kEnv, kEnvAff));
  x << "</body>\n";
  for (const model::OrientedBox& r : rail_boxes(cv))
    x << fmt::format(
        "<geom name=\"{}\" type=\"box\" size=\"{}\" pos=\"{}\" rgba=\"0.78 0.78 0.80 1\" {}/>\n",
        r.name, v3(r.half), v3(r.T.translation()), collide(kEnv, kEnvAff));
  for (int s = -1; s <= 1; s += 2) {
    for (int e = -1; e <= 1; e += 2)
      x << fmt::format(
          "<geom type=\"box\" size=\"0.02 0.02 {}\" pos=\"{} {} {}\" rgba=\"0.5 0.5 0.52 1\" "
          "{}/>\n",
          (top - 0.07) / 2, cx + e * (L / 2 - 0.02), cy + s * (W / 2 + 0.015), (top - 0.07) / 2,
          collide(kEnv, kEnvAff));
  }
  for (int e = -1; e <= 1; e += 2)
    x << fmt::format(
        "<geom type=\"cylinder\" size=\"0.025 {}\" pos=\"{} {} {}\" euler=\"1.5707963 0 0\" "
        "rgba=\"0.4 0.4 0.42 1\" {}/>\n",
        W / 2, cx + e * L / 2, cy, top - 0.026, kVisual);
  // light sensor: emitter and reflector on the rails (Fig. 2.2)
  const double lx = cx + cv.light_sensor_x_m;
  const double rail_top = rail_top_height(cv);
  for (int s = -1; s <= 1; s += 2)
    x << fmt::format(
        "<geom type=\"box\" size=\"0.012 0.012 0.02\" pos=\"{} {} {}\" rgba=\"0.95 0.55 0.05 1\" "
        "{}/>\n",
        lx, cy + s * (W / 2 + 0.015), rail_top + 0.02, kVisual);
  // platforms
  for (const auto& p : cfg.platforms)
    x << fmt::format(
        "<geom name=\"{}\" type=\"box\" size=\"{} {} {}\" pos=\"{} {} {}\" rgba=\"0.72 0.58 0.38 "
        "1\" {}/>\n",
        p.name, p.size_xy.x() / 2, p.size_xy.y() / 2, p.center.z() / 2, p.center.x(), p.center.y(),
        p.center.z() / 2, collide(kEnv, kEnvAff));
  // world cameras (a Kinect housing behind the lens)
  for (const auto& c : cfg.cameras) {
    if (c.mount != "world") continue;
    camera_xml(x, c);
    if (c.name == "kinect") {
      const Eigen::Vector3d back = c.position - 0.05 * (c.look_at - c.position).normalized();
      x << fmt::format(
          "<geom type=\"box\" size=\"0.035 0.14 0.025\" pos=\"{}\" quat=\"{}\" rgba=\"0.08 0.08 "
          "0.08 1\" {}/>\n",
          v3(back),
          q4(camera_quat(c) *
             Eigen::Quaterniond(Eigen::AngleAxisd(1.5707963, Eigen::Vector3d::UnitZ()))),
          kVisual);
      x << fmt::format(
          "<geom type=\"cylinder\" size=\"0.012 {}\" pos=\"{} {} {}\" rgba=\"0.3 0.3 0.3 1\" "
          "{}/>\n",
          back.z() / 2, back.x(), back.y(), back.z() / 2, kVisual);
    }
  }
  if (cfg.calibration_board && cfg.calibration_board->mount == "world")
    board_xml(x, *cfg.calibration_board, cfg.calibration_board->T_mount_board);
  // the arm (or the gantry carrier)
  if (arm)
    arm_xml(x, *arm, cfg, out.gripper);
  else
    carrier_xml(x, cfg, out.gripper);
  // the part pool
  int slot = 0;
  for (std::size_t t = 0; t < parts.size(); ++t) {
    const auto& p = parts[t];
    bool wanted = false;
    for (const auto& name : cfg.spawner.types) wanted |= name == p.name;
    if (!wanted) continue;
    for (int k = 0; k < cfg.spawner.pool_per_type; ++k, ++slot) {
      out.pool_types.push_back(static_cast<int>(t));
      x << fmt::format("<body name=\"part{}\" pos=\"{}\">\n<freejoint name=\"part{}\"/>\n", slot,
                       v3(park_position(slot)), slot);
      x << fmt::format("<geom type=\"mesh\" mesh=\"vis_{}\" rgba=\"{} {} {} 1\" {}/>\n", p.name,
                       p.rgb.x(), p.rgb.y(), p.rgb.z(), kVisual);
      if (!p.inertia.isZero(0.0)) {
        // the mass properties of the solid, not of the overlapping hulls of its decomposition
        const Eigen::Matrix3d& I = p.inertia;
        x << fmt::format(
            "<inertial pos=\"{}\" mass=\"{:.9g}\" fullinertia=\"{:.9g} {:.9g} {:.9g} {:.9g} "
            "{:.9g} {:.9g}\"/>\n",
            v3(p.com), p.mass_kg, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
      }
      for (std::size_t q = 0; q < p.pieces.size(); ++q) {
        const auto& piece = p.pieces[q];
        const std::string common = fmt::format(
            "pos=\"{}\" quat=\"{}\" group=\"3\" density=\"{:.6g}\" friction=\"{:.4g} 0.005 "
            "0.0001\" rgba=\"0.5 0.5 0.5 0.4\" {}",
            v3(piece.position), q4(piece.rotation), p.density_kg_m3, cfg.part_friction,
            collide(kPart, kPartAff));
        switch (piece.kind) {
          case model::PartPiece::Kind::kBox:
            x << fmt::format("<geom type=\"box\" size=\"{}\" {}/>\n", v3(piece.size), common);
            break;
          case model::PartPiece::Kind::kCylinder:
            x << fmt::format("<geom type=\"cylinder\" size=\"{:.9g} {:.9g}\" {}/>\n",
                             piece.size.x(), piece.size.y(), common);
            break;
          case model::PartPiece::Kind::kHexPrism:
          case model::PartPiece::Kind::kMesh:
            x << fmt::format("<geom type=\"mesh\" mesh=\"col_{}_{}\" {}/>\n", p.name, q, common);
            break;
        }
      }
      x << "</body>\n";
    }
  }
  out.pool_size = slot;
  x << "</worldbody>\n<actuator>\n";
  x << fmt::format(
      "<velocity name=\"belt\" joint=\"belt\" kv=\"{:.6g}\" ctrlrange=\"0 {:.6g}\" "
      "forcerange=\"{:.6g} {:.6g}\"/>\n",
      cv.drive_gain, cv.max_speed_mps, -cv.drive_force_n, cv.drive_force_n);
  if (arm) {
    for (const auto& j : arm->joints)
      x << fmt::format("<motor name=\"{}\" joint=\"{}\" ctrlrange=\"{:.9g} {:.9g}\"/>\n", j.name,
                       j.name, -j.max_torque_nm, j.max_torque_nm);
  } else {
    for (const char* a : {"carrier_x", "carrier_y", "carrier_z"})
      x << fmt::format("<motor name=\"{}\" joint=\"{}\" ctrlrange=\"-400 400\"/>\n", a, a);
    x << "<motor name=\"carrier_yaw\" joint=\"carrier_yaw\" ctrlrange=\"-40 40\"/>\n";
  }
  for (const char* f : {"finger_a", "spread_b", "finger_b", "spread_c", "finger_c"})
    x << fmt::format("<motor name=\"{}\" joint=\"{}\" ctrlrange=\"-200 200\"/>\n", f, f);
  x << "</actuator>\n</mujoco>\n";
  out.xml = x.str();
  return out;
}

}  // namespace trackpick::sim
