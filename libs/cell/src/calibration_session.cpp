// Camera calibration on a cell: plan board views, move there on the control core, grab frames.
#include "trackpick/cell/calibration_session.hpp"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "trackpick/cell/camera_wait.hpp"
#include "trackpick/cell/motion_tools.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/control/arm_kinematics.hpp"
#include "trackpick/control/control_core.hpp"
#include "trackpick/control/safety.hpp"
#include "trackpick/robot/model.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

void write_png(const std::string& path, const hal::RgbImage& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw Error("cannot write image " + path);
}

perception::GreyImage to_grey(const hal::RgbImage& rgb, const std::string& name) {
  perception::GreyImage g;
  g.width = rgb.width;
  g.height = rgb.height;
  g.name = name;
  g.pixels.resize(static_cast<std::size_t>(rgb.width) * rgb.height);
  for (std::size_t i = 0; i < g.pixels.size(); ++i) {
    const double y =
        0.299 * rgb.data[3 * i] + 0.587 * rgb.data[3 * i + 1] + 0.114 * rgb.data[3 * i + 2];
    g.pixels[i] = static_cast<std::uint8_t>(std::clamp(std::lround(y), 0L, 255L));
  }
  return g;
}

Eigen::Matrix3d frame_with_z(const Eigen::Vector3d& z, const Eigen::Vector3d& x_hint) {
  const Eigen::Vector3d zn = z.normalized();
  Eigen::Vector3d x = x_hint - x_hint.dot(zn) * zn;
  if (x.norm() < 1e-6) x = zn.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = zn.cross(x);
  R.col(2) = zn;
  return R;
}

// the four outer corners of the printed squares (one square beyond the inner corners), board frame
std::vector<Eigen::Vector3d> outer_corners(const perception::Board& b) {
  const double s = b.square_m;
  return {{-s, -s, 0}, {b.cols * s, -s, 0}, {-s, b.rows * s, 0}, {b.cols * s, b.rows * s, 0}};
}

bool shows_board(const perception::Intrinsics& K, const Pose& T_camera_board,
                 const perception::Board& b, double margin_px, double max_v_fraction) {
  if ((T_camera_board.linear().col(2)).dot(T_camera_board.translation().normalized()) <
      std::cos(65 * kDeg))
    return false;
  for (const auto& p : outer_corners(b)) {
    const Eigen::Vector3d c = T_camera_board * p;
    if (c.z() < 0.1) return false;
    const Eigen::Vector2d px = perception::project_point(K, {}, c);
    if (px.x() < margin_px || px.x() > K.width - 1 - margin_px || px.y() < margin_px ||
        px.y() > max_v_fraction * K.height)
      return false;
  }
  return true;
}

Pose flange_of(const robot::RobotModel& model, control::ArmKinematics& kin,
               const control::JointVector& q) {
  return kin.tool_at(q) * model.T_flange_tool.inverse();
}

control::JointVector measured_q(CellBackend& b) {
  const control::RobotState s = b.core().state();
  control::JointVector q;
  for (int i = 0; i < control::kDof; ++i) q[i] = s.q[i];
  return q;
}

// the joint-space line qa -> qb stays clear of the cell and of the arm itself (the core's safety
// geometry with 2 cm more margin), checked at 2 deg steps of the largest joint
bool path_clear(control::SafetyMonitor& monitor, control::ArmKinematics& kin,
                const control::JointVector& qa, const control::JointVector& qb) {
  const int n =
      std::max(2, static_cast<int>(std::ceil((qb - qa).cwiseAbs().maxCoeff() / (2 * kDeg))));
  constexpr std::uint32_t kGeometry =
      control::kCollision | control::kSelfCollision | control::kWorkspace | control::kPositionLimit;
  for (int k = 0; k <= n; ++k) {
    control::SafetyInput in;
    in.meas.q = qa + (qb - qa) * (static_cast<double>(k) / n);
    kin.arm_points_at(in.meas.q, in.points);
    if ((monitor.check(in).flags & kGeometry) != 0) return false;
  }
  return true;
}

}  // namespace

CalibCamera parse_calib_camera(const std::string& text) {
  if (text == "kinect") return CalibCamera::kinect;
  if (text == "webcam") return CalibCamera::webcam;
  throw Error("camera: '" + text + "' is not kinect or webcam");
}

Pose gripper_board_pose(const perception::Board& b) {
  // board x along the tool axis (beyond the finger tips), y along the tool y, the face toward +x
  Pose T = Pose::Identity();
  T.linear().col(0) = Eigen::Vector3d::UnitZ();
  T.linear().col(1) = Eigen::Vector3d::UnitY();
  T.linear().col(2) = -Eigen::Vector3d::UnitX();
  const double margin = 0.015;
  T.translation() =
      Eigen::Vector3d(0.0, -0.5 * (b.rows - 1) * b.square_m, 0.035 + b.square_m + margin);
  return T;
}

Pose belt_board_pose(const model::CellConfig& cell, const perception::Board& b,
                     double x_along_belt_m) {
  // face up: board z down; board x along the belt, y across it; plate resting on the belt top
  Pose T = Pose::Identity();
  T.linear().col(0) = Eigen::Vector3d::UnitX();
  T.linear().col(1) = -Eigen::Vector3d::UnitY();
  T.linear().col(2) = -Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d centre(cell.conveyor.center_xy.x() + x_along_belt_m,
                               cell.conveyor.center_xy.y(), cell.conveyor.top_height_m + 0.0032);
  T.translation() = centre - T.linear() * Eigen::Vector3d(0.5 * (b.cols - 1) * b.square_m,
                                                          0.5 * (b.rows - 1) * b.square_m, 0.0);
  return T;
}

model::CellConfig with_calibration_board(model::CellConfig cell, CalibCamera camera,
                                         const perception::Board& board) {
  model::CalibrationBoardConfig bc;
  bc.cols = board.cols;
  bc.rows = board.rows;
  bc.square_m = board.square_m;
  bc.mount = camera == CalibCamera::kinect ? "gripper" : "world";
  bc.T_mount_board =
      camera == CalibCamera::kinect ? gripper_board_pose(board) : belt_board_pose(cell, board);
  cell.calibration_board = bc;
  cell.spawner.enabled = false;
  cell.conveyor.start_running = false;
  // 4x MSAA: a real lens blurs edges over a pixel; aliased stair-step edges bias the corners
  cell.antialias = true;
  model::validate(cell);
  return cell;
}

namespace {

// a feasible board pose of the capture: its configuration and where the board shows
struct PlannedView {
  control::JointVector q;
  Eigen::Vector4d
      feature;  // board centre in the image (fractions), board normal x, y in the camera
};

// the `n` most different of `plan` (farthest-point selection on the features, from the view
// nearest the image centre)
std::vector<PlannedView> most_different(std::vector<PlannedView> plan, int n) {
  std::vector<PlannedView> picked;
  std::vector<double> gap(plan.size(), 1e9);
  std::size_t next = 0;
  for (std::size_t i = 1; i < plan.size(); ++i)
    if ((plan[i].feature.head<2>() - Eigen::Vector2d(0.5, 0.5)).norm() <
        (plan[next].feature.head<2>() - Eigen::Vector2d(0.5, 0.5)).norm())
      next = i;
  while (static_cast<int>(picked.size()) < n) {
    picked.push_back(plan[next]);
    for (std::size_t i = 0; i < plan.size(); ++i)
      gap[i] = std::min(gap[i], (plan[i].feature - plan[next].feature).norm());
    next = static_cast<std::size_t>(std::max_element(gap.begin(), gap.end()) - gap.begin());
  }
  return picked;
}

// the views in the order they are visited: nearest first in joint space from `q_start`
std::vector<PlannedView> nearest_first(std::vector<PlannedView> plan,
                                       const control::JointVector& q_start) {
  std::vector<PlannedView> order;
  control::JointVector at = q_start;
  while (!plan.empty()) {
    auto it =
        std::min_element(plan.begin(), plan.end(), [&](const PlannedView& a, const PlannedView& b) {
          return (a.q - at).cwiseAbs().maxCoeff() < (b.q - at).cwiseAbs().maxCoeff();
        });
    at = it->q;
    order.push_back(*it);
    plan.erase(it);
  }
  return order;
}

}  // namespace

CaptureReport capture_board_views(CellBackend& backend, CalibCamera camera,
                                  const perception::Board& board, const CaptureOptions& o) {
  if (o.views < 3 || o.views > 200) throw Error(fmt::format("views: {} outside [3, 200]", o.views));
  const robot::RobotModel& model = backend.model();
  control::ArmKinematics kin(model);
  const bool kinect = camera == CalibCamera::kinect;
  const perception::Intrinsics K =
      kinect ? backend.kinect().intrinsics() : backend.webcam().intrinsics();
  if (K.width <= 0 || K.fx <= 0)
    throw Error("calibration: the camera reports no intrinsics (is it configured?)");
  const Pose T_base_kinect = backend.T_base_kinect(), T_flange_webcam = backend.T_flange_webcam();
  const Eigen::Vector3d centre_board(0.5 * (board.cols - 1) * board.square_m,
                                     0.5 * (board.rows - 1) * board.square_m, 0.0);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto uni = [&](double lo, double hi) { return lo + (hi - lo) * U(rng); };

  CaptureReport rep;
  std::vector<PlannedView> plan;
  if (o.move_to_start) {
    const MoveReport mr = move_joints(backend, o.q_start, o.speed);
    if (mr.status != control::SkillStatus::done)
      throw Error("calibration: the move to the start configuration failed: " + mr.error);
  }
  const control::JointVector q_start = measured_q(backend);
  control::SafetyConfig planning_safety = backend.core().config().safety;
  planning_safety.collision_margin += 0.02;
  control::SafetyMonitor monitor(planning_safety);
  auto low_ok = [&](const Pose& T_base_board, const Pose& T_base_tool) {
    if (T_base_tool.translation().z() < o.min_height_base_m + 0.05) return false;
    for (const auto& p : outer_corners(board))
      if ((T_base_board * p).z() < o.min_height_base_m) return false;
    return true;
  };
  // a pool of feasible poses, then the most different ones (farthest-point selection)
  const int pool = std::max(6 * o.views, 60);
  while (static_cast<int>(plan.size()) < pool && rep.candidates_tried < 8000) {
    ++rep.candidates_tried;
    Pose T_base_tool;
    Pose T_camera_board;
    if (kinect) {
      // board centre on a ray through the middle of the image, facing the camera, tilted
      const double u = uni(0.2, 0.8) * K.width, v = uni(0.2, 0.8) * K.height, d = uni(0.6, 0.95);
      const Eigen::Vector3d ray =
          Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0).normalized();
      const Eigen::Matrix3d R =
          frame_with_z(ray, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(uni(-25, 25) * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
          Eigen::AngleAxisd(uni(-50, 50) * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix() *
          Eigen::AngleAxisd(uni(-50, 50) * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
      T_camera_board = Pose::Identity();
      T_camera_board.linear() = R;
      T_camera_board.translation() = d * ray - R * centre_board;
      const Pose T_base_board = T_base_kinect * T_camera_board;
      T_base_tool = T_base_board * o.T_nominal_board.inverse();
      if (!shows_board(K, T_camera_board, board, 15, 0.97) || !low_ok(T_base_board, T_base_tool))
        continue;
    } else {
      // the webcam above the board, tilted and turned, the board centre at a sampled pixel of the
      // upper image (the fingers fill the lower image)
      const Eigen::Vector3d up = -o.T_nominal_board.linear().col(2);  // out of the printed face
      const double tilt = uni(0, 25) * kDeg, az = uni(-M_PI, M_PI), d = uni(0.15, 0.3);
      const Eigen::Vector3d tilt_axis = frame_with_z(up, Eigen::Vector3d::UnitX()) *
                                        Eigen::Vector3d(std::cos(az), std::sin(az), 0);
      const Eigen::Vector3d view = Eigen::AngleAxisd(tilt, tilt_axis) * (-up);
      Pose T_base_webcam = Pose::Identity();
      T_base_webcam.linear() =
          frame_with_z(view, Eigen::AngleAxisd(uni(-M_PI, M_PI), up) * Eigen::Vector3d::UnitX());
      const double u = uni(0.3, 0.7) * K.width, v = uni(0.2, 0.35) * K.height;
      const Eigen::Vector3d ray =
          Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0).normalized();
      T_base_webcam.translation() =
          o.T_nominal_board * centre_board - T_base_webcam.linear() * (d * ray);
      T_camera_board = T_base_webcam.inverse() * o.T_nominal_board;
      T_base_tool = T_base_webcam * T_flange_webcam.inverse() * model.T_flange_tool;
      // the fingers fill the lower image: keep the board in its upper 60 %
      if (!shows_board(K, T_camera_board, board, 15, 0.6) ||
          T_base_tool.translation().z() < o.min_height_base_m)
        continue;
    }
    control::JointVector q;
    if (!solve_via_point(kin, model, T_base_tool, q_start, q, 5 * kDeg) ||
        (q - q_start).cwiseAbs().maxCoeff() > o.max_joint_offset_rad ||
        !path_clear(monitor, kin, q_start, q)) {
      ++rep.unreachable;
      continue;
    }
    const Eigen::Vector2d c = perception::project_point(K, {}, T_camera_board * centre_board);
    const Eigen::Vector3d n = T_camera_board.linear().col(2);
    plan.push_back({q, Eigen::Vector4d(c.x() / K.width, c.y() / K.height, n.x(), n.y())});
  }
  if (static_cast<int>(plan.size()) > o.views) plan = most_different(std::move(plan), o.views);
  if (static_cast<int>(plan.size()) < o.views)
    throw Error(fmt::format(
        "calibration: only {} of {} board poses are reachable and show the whole board ({} tried)",
        plan.size(), o.views, rep.candidates_tried));
  const std::vector<PlannedView> order = nearest_first(std::move(plan), q_start);
  if (!o.save_dir.empty()) std::filesystem::create_directories(o.save_dir);
  const double t0 = backend.time_s();
  (void)backend.kinect().deactivate();  // look only when asked
  (void)backend.webcam().deactivate();
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::string name = fmt::format("view_{:02d}", i);
    if (!path_clear(monitor, kin, measured_q(backend),
                    order[i].q)) {  // the direct line is not clear: via the start
      const MoveReport back = move_joints(backend, q_start, o.speed);
      if (back.status != control::SkillStatus::done)
        throw Error("calibration: the move back to the start failed: " + back.error);
    }
    const MoveReport mr = move_joints(backend, order[i].q, o.speed);
    if (mr.status != control::SkillStatus::done) {
      rep.failed_moves.push_back(name + ": " + mr.error);
      if (backend.core().faults() != 0)
        throw Error("calibration: the arm faulted moving to " + name + ": " + mr.error);
      continue;
    }
    backend.advance(0.2);  // settle
    CalibrationView view;
    view.name = name;
    hal::RgbImage rgb;
    bool got = false;
    if (kinect) {
      hal::RgbdFrame f;
      got = wait_for_fresh_frame(backend, backend.kinect(), f, 1.0);
      rgb = std::move(f.rgb);
    } else {
      hal::RgbFrame f;
      got = wait_for_fresh_frame(backend, backend.webcam(), f, 1.0);
      rgb = std::move(f.rgb);
    }
    if (!got) {
      rep.failed_moves.push_back(name + ": no camera frame");
      continue;
    }
    view.T_base_flange = flange_of(model, kin, measured_q(backend));
    view.image = to_grey(rgb, name);
    view.found = perception::find_board_corners(view.image, board, view.corners);
    if (!o.save_dir.empty())
      write_png((std::filesystem::path(o.save_dir) / (name + ".png")).string(), rgb);
    rep.views.push_back(std::move(view));
  }
  rep.cell_time_s = backend.time_s() - t0;
  return rep;
}

ExtrinsicsResult solve_extrinsics(CalibCamera camera, const std::vector<CalibrationView>& views,
                                  const perception::Board& board, const perception::Intrinsics& K,
                                  const std::vector<double>& dist) {
  std::vector<Pose> flange, cam_board;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  for (const auto& v : views) {
    if (!v.found) continue;
    Pose T;
    if (!perception::board_pose(v.image, board, K, dist, T)) continue;
    flange.push_back(v.T_base_flange);
    cam_board.push_back(T);
    corners.push_back(v.corners);
  }
  if (flange.size() < 3)
    throw Error(fmt::format("extrinsics: the board was found in {} views (need 3)", flange.size()));
  ExtrinsicsResult r;
  r.views_used = static_cast<int>(flange.size());
  std::vector<Pose> M;
  if (camera == CalibCamera::kinect) {
    perception::solve_robot_world_hand_eye(flange, cam_board, r.T_parent_camera, r.T_board);
    M = flange;
  } else {
    r.T_parent_camera = perception::solve_eye_in_hand(flange, cam_board);
    // the fixed board in the base frame, averaged over the views (translation mean, rotation via
    // quaternion mean)
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    Eigen::Vector4d q = Eigen::Vector4d::Zero();
    Eigen::Quaterniond q0;
    for (std::size_t i = 0; i < flange.size(); ++i) {
      const Pose T = flange[i] * r.T_parent_camera * cam_board[i];
      t += T.translation();
      Eigen::Quaterniond qi(T.linear());
      if (i == 0) q0 = qi;
      if (qi.coeffs().dot(q0.coeffs()) < 0) qi.coeffs() *= -1;
      q += qi.coeffs();
    }
    r.T_board = Pose::Identity();
    r.T_board.translation() = t / static_cast<double>(flange.size());
    r.T_board.linear() = Eigen::Quaterniond(q.normalized()).toRotationMatrix();
    for (const auto& T : flange) M.push_back(T.inverse());
  }
  r.T_parent_camera_closed_form = r.T_parent_camera;
  r.rms_px = perception::refine_hand_eye(M, corners, board, K, dist, r.T_parent_camera, r.T_board);
  return r;
}

PoseError pose_error(const Pose& a, const Pose& b) {
  PoseError e;
  e.position_m = (a.translation() - b.translation()).norm();
  e.angle_rad = Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle();
  return e;
}

}  // namespace trackpick::cell
