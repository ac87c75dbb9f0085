#include "trackpick/cell/eye_in_hand_cell.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "trackpick/cell/cell_recording.hpp"
#include "trackpick/cell/cell_task.hpp"
#include "trackpick/cell/eye_in_hand_intercept.hpp"
#include "trackpick/cell/grasp_check.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/tracking/belt_edge.hpp"
#include "trackpick/tracking/pose_modification.hpp"
#include "trackpick/tracking/webcam_tracker.hpp"

namespace trackpick::cell {

namespace {
constexpr std::size_t kMaxPartPoints = 400;  // mesh vertices projected for the ROI
constexpr int kMaxFramesWritten = 300;       // diagnostics
}  // namespace

/// The wrist webcam's pipeline (the WristPartSensor of the cell's interceptions): segmentation
/// of the part against the belt in a region of interest around where its mesh projects, its
/// position from the blob centroid on the plane of its top, the Hough conveyor edge's yaw.
class EyeInHandCell::WebcamSensor final : public WristPartSensor {
 public:
  WebcamSensor(CellBackend& backend, const EyeInHandConfig& eih, const tracking::BeltFrame& belt)
      : b_(backend), eih_(eih), belt_(belt), seg_(eih.webcam), edge_(eih.edge) {}
  /// The part tracked next: its mesh (the model database's; null when unknown).
  void set_part(const perception::TriangleMesh* mesh, std::vector<Eigen::Vector3d> points) {
    mesh_ = mesh;
    points_ = std::move(points);
  }
  tracking::CameraIntrinsics intrinsics() const override {
    const hal::Intrinsics in = b_.webcam().intrinsics();
    tracking::CameraIntrinsics K;
    K.fx = in.fx, K.fy = in.fy, K.cx = in.cx, K.cy = in.cy, K.width = in.width,
    K.height = in.height;
    return K;
  }
  bool activate_sensor() override {
    K_ = intrinsics();
    hal::RgbCamera& cam = b_.webcam();
    return cam.active() || cam.activate() == hal::Result::kOk;
  }
  void deactivate_sensor() override { (void)b_.webcam().deactivate(); }
  bool next_frame(double t_min, double& t_frame) override;
  WristSighting look(const WristView& view) override;
  void fused(bool used) override;

 private:
  void measure(const WristView& view, const Pose& T_webcam_base, const cv::Rect& inside,
               const cv::Mat& rgb, WristSighting& seen);
  void belt_edge(const WristView& view, const Pose& T_webcam_base, const cv::Mat& rgb,
                 WristSighting& seen);
  /// Centroid [px] of the part's mesh silhouette at T_base_part as the webcam sees it, rendered
  /// into `roi`, and its area [px]. False when a vertex is behind the camera or nothing falls
  /// inside.
  bool silhouette_centroid(const Pose& T_webcam_base, const Pose& T_base_part, const cv::Rect& roi,
                           Eigen::Vector2d& centroid_px, double& area_px);

  CellBackend& b_;
  const EyeInHandConfig& eih_;
  const tracking::BeltFrame& belt_;
  tracking::WebcamSegmenter seg_;
  tracking::BeltEdgeDetector edge_;
  tracking::CameraIntrinsics K_;
  hal::RgbFrame frame_;
  std::vector<Eigen::Vector3d> points_;             // mesh vertices of the part, part frame
  const perception::TriangleMesh* mesh_ = nullptr;  // its mesh
  cv::Mat silhouette_;
  cv::Rect inside_;      // the last look's ROI (diagnostics)
  bool looked_ = false;  // the last look got as far as the frame record
  int frames_written_ = 0;
};

bool EyeInHandCell::WebcamSensor::next_frame(double t_min, double& t_frame) {
  hal::RgbCamera& cam = b_.webcam();
  for (hal::FrameResult r = cam.grab(frame_); r != hal::FrameResult::kNoNewFrame;
       r = cam.grab(frame_)) {
    if (r == hal::FrameResult::kFault) {
      spdlog::warn("webcam fault: {}", cam.fault_message());
      (void)cam.reset_fault();
      (void)cam.activate();
      return false;
    }
    if (r != hal::FrameResult::kNewFrame) return false;
    const double tf = static_cast<double>(frame_.stamp_ns) * 1e-9;
    if (tf >= t_min && frame_.rgb.width == K_.width && frame_.rgb.height == K_.height) {
      t_frame = tf;
      return true;
    }
  }
  return false;
}

// the ROI of the part's projected mesh; the part located in it when it is wholly in view; the
// belt edge in the upper image
WristSighting EyeInHandCell::WebcamSensor::look(const WristView& view) {
  WristSighting seen;
  looked_ = false;
  const Pose T_webcam_base = view.T_base_webcam.inverse();
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const auto& p : points_) {
    const Eigen::Vector3d pc = T_webcam_base * (view.T_base_part * p);
    if (pc.z() < 0.02) return seen;
    const Eigen::Vector2d uv = K_.project(pc);
    u0 = std::min(u0, uv.x()), v0 = std::min(v0, uv.y()), u1 = std::max(u1, uv.x()),
    v1 = std::max(v1, uv.y());
  }
  const double m = eih_.roi_margin_px;
  const cv::Rect roi(static_cast<int>(std::floor(u0 - m)), static_cast<int>(std::floor(v0 - m)),
                     static_cast<int>(std::ceil(u1 - u0 + 2 * m)),
                     static_cast<int>(std::ceil(v1 - v0 + 2 * m)));
  inside_ = roi & cv::Rect(0, 0, K_.width, K_.height);
  const cv::Mat rgb(K_.height, K_.width, CV_8UC3, frame_.rgb.data.data());
  // the whole part in view (a cut part's centroid moves with the image border)
  if (inside_.area() >= 0.95 * roi.area() && inside_.area() > 0)
    measure(view, T_webcam_base, inside_, rgb, seen);
  belt_edge(view, T_webcam_base, rgb, seen);
  record_sighting(b_, frame_.stamp_ns, inside_.x, inside_.y, inside_.width, inside_.height, seen);
  looked_ = true;
  return seen;
}

// the part's blob in the ROI, located on the plane of its top
void EyeInHandCell::WebcamSensor::measure(const WristView& view, const Pose& T_webcam_base,
                                          const cv::Rect& inside, const cv::Mat& rgb,
                                          WristSighting& seen) {
  seg_.set_roi(inside);
  tracking::WebcamBlob blob;
  tracking::Detection d;
  if (seg_.segment(rgb, blob) != tracking::WebcamStatus::kOk ||
      tracking::locate_from_webcam(blob, K_, view.T_base_flange, b_.T_flange_webcam(),
                                   belt_.surface_z, view.part_height, view.t_frame,
                                   d) != tracking::WebcamStatus::kOk)
    return;
  seen.located = true;
  seen.blob_area_px = blob.area_px;
  seen.blob_px = blob.centroid_px;
  // where the blob's point sits on the part: the part's mesh as the webcam sees it at the
  // predicted pose (its silhouette's centroid on the same plane); the vector to the origin does
  // not depend on the prediction's error, only on the view
  Eigen::Vector2d c_px;
  Eigen::Vector3d p_blob;
  double sil_area = 0;
  // a blob far from the area the part's silhouette has there is a part of it (the segment of an
  // edge, a part cut by the fingers' shadow): its centroid is not the part's (seed 1 part 8 at
  // ratio 1.2: 358 px against ~10^4, 30 mm off)
  const bool sil = silhouette_centroid(T_webcam_base, view.T_base_part, inside, c_px, sil_area);
  seen.silhouette_area_px = sil_area;
  if (sil && blob.area_px >= eih_.blob_area_ratio * sil_area &&
      blob.area_px * eih_.blob_area_ratio <= sil_area &&
      tracking::intersect_plane(K_, view.T_base_webcam, c_px.x(), c_px.y(), view.top_z, p_blob)) {
    const Eigen::Vector3d offset = view.T_base_part.translation() - p_blob;
    if (!offset.allFinite()) return;
    seen.measured = true;
    seen.silhouette_px = c_px;
    seen.p_base_part = d.p_base + offset;
  }
}

// moving calibration: the belt direction in the image as the cell file has it, to pick the
// conveyor edge among the Hough lines; its yaw in the base frame
void EyeInHandCell::WebcamSensor::belt_edge(const WristView& view, const Pose& T_webcam_base,
                                            const cv::Mat& rgb, WristSighting& seen) {
  const double s_part = belt_.s_of(view.T_base_part.translation());
  const Eigen::Vector3d a = T_webcam_base * belt_.point_at(s_part);
  const Eigen::Vector3d b = T_webcam_base * belt_.point_at(s_part + 0.1);
  if (!(a.z() > 0.02 && b.z() > 0.02)) return;
  const Eigen::Vector2d du = K_.project(b) - K_.project(a);
  edge_.params().expected_angle_rad = tracking::wrap_line_angle(std::atan2(du.y(), du.x()));
  tracking::BeltEdge edge;
  double yaw = 0;
  if (edge_.detect(rgb, edge) != tracking::BeltEdgeStatus::kOk ||
      !tracking::belt_yaw_from_edge(edge, K_, view.T_base_webcam, belt_.surface_z, yaw))
    return;
  seen.edge = true;
  seen.belt_yaw_rad = yaw;
}

// diagnostics: every tracking frame with its ROI (green: the update was fused)
void EyeInHandCell::WebcamSensor::fused(bool used) {
  if (!looked_ || eih_.frame_dir.empty() || frames_written_ >= kMaxFramesWritten) return;
  const cv::Mat rgb(K_.height, K_.width, CV_8UC3, frame_.rgb.data.data());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::rectangle(bgr, inside_, used ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 1);
  cv::imwrite(
      (std::filesystem::path(eih_.frame_dir) / fmt::format("track_{:04d}.png", frames_written_++))
          .string(),
      bgr);
}

tracking::KalmanParams eye_in_hand_kalman(const tracking::KalmanParams& base,
                                          const EyeInHandConfig& eih) {
  tracking::KalmanParams kp = base;
  kp.sigma_v0_lateral_mps = eih.sigma_v_lateral_mps;
  kp.q_lateral = std::min(kp.q_lateral, eih.sigma_v_lateral_mps * eih.sigma_v_lateral_mps);
  return kp;
}

EyeInHandCell::EyeInHandCell(CellBackend& backend, perception::Recognizer& recognizer,
                             PickPlace& pick_place, TrackingCellConfig config, EyeInHandConfig eih)
    : TrackingCell(backend, recognizer, pick_place, std::move(config)), eih_(std::move(eih)) {
  if (!(eih_.roi_margin_px >= 0) || !(eih_.sigma_webcam_m > 0) ||
      !(eih_.max_yaw_correction_deg > 0) || !(eih_.view_tol_m > 0) ||
      !(eih_.sigma_recognized_m > 0) || !(eih_.sigma_v_lateral_mps > 0) ||
      !(eih_.follow_lead_m >= 0) || !(eih_.finger_clearance_m >= 0) ||
      !(eih_.blob_area_ratio > 0 && eih_.blob_area_ratio <= 1) || eih_.policy.min_updates < 1 ||
      !(eih_.close_speed_tol_mps > 0) || !(eih_.close_wait_s >= 0))
    throw Error(
        "eye-in-hand cell: roi_margin_px >= 0, sigma_webcam_m > 0, max_yaw_correction_deg > 0, "
        "view_tol_m > 0, "
        "sigma_recognized_m > 0, sigma_v_lateral_mps > 0, follow_lead_m >= 0, finger_clearance_m "
        ">= 0, blob_area_ratio in (0, 1], policy.min_updates >= 1, "
        "close_speed_tol_mps > 0, close_wait_s >= 0");
  if (!eih_.frame_dir.empty()) std::filesystem::create_directories(eih_.frame_dir);
  webcam_ = std::make_unique<WebcamSensor>(backend, eih_, this->config().belt);
}

EyeInHandCell::~EyeInHandCell() = default;

TrackingCell::InterceptRun EyeInHandCell::intercept_task(int part, const Pose& T_base_part,
                                                         const grasp::GraspChoice& choice,
                                                         const ReachWindow& window) {
  last_grasp_valid_ = false;
  EyeInHandJob job;
  job.part = part;
  job.T_base_part = T_base_part;
  job.choice = choice;
  job.s_exit = window.s_exit;  // its window begins where it is: waits_for_reach() is false
  job.belt_running = config().continuous.enabled;
  job.t_pose_s = backend().time_s();
  // the part's mesh (the ROI, the silhouette, the view planning)
  const perception::TriangleMesh* mesh = nullptr;
  for (const auto& m : recognizer().db().models) {
    if (m.name != choice.grasp->part) continue;
    mesh = &m.mesh;
    const std::size_t stride = std::max<std::size_t>(1, m.mesh.vertices.size() / kMaxPartPoints);
    for (std::size_t i = 0; i < m.mesh.vertices.size(); i += stride)
      job.part_points.push_back(m.mesh.vertices[i].cast<double>());
  }
  webcam_->set_part(mesh, job.part_points);
  const bool verbose = config().base.verbose;
  const bool line = job.belt_running;  // the continuous line's looker sorts the edges out
  EyeInHandEnv env{backend(),
                   kinematics(),
                   config(),
                   eih_,
                   pick_place(),
                   [this, verbose, line](double t_own) {
                     // the light-sensor edges this part makes itself as the rest of it passes the
                     // beam (a bracket's legs break it twice) are no arrivals
                     poll_arrivals();
                     while (!line && !arrivals().empty() && arrivals().front().t < t_own) {
                       if (verbose)
                         spdlog::info("  light-sensor edge at {:.2f} s: the tracked part itself",
                                      arrivals().front().t);
                       arrivals().pop_front();
                     }
                   },
                   &encoder_trail()};
  auto task = std::make_unique<EyeInHandIntercept>(std::move(env), *webcam_, std::move(job));
  const EyeInHandIntercept* t = task.get();
  return {std::move(task),
          [this, t] {
            if (const PostPickContext* ctx = t->grasp_context()) {  // for the grasp check
              last_grasp_ = *ctx;
              last_grasp_valid_ = true;
            }
            return t->outcome();
          },
          [t] { return t->phase(); }};
}

bool EyeInHandCell::WebcamSensor::silhouette_centroid(const Pose& T_webcam_base,
                                                      const Pose& T_base_part, const cv::Rect& roi,
                                                      Eigen::Vector2d& centroid_px,
                                                      double& area_px) {
  if (!mesh_ || roi.area() <= 0) return false;
  silhouette_.create(roi.height, roi.width, CV_8UC1);
  silhouette_.setTo(0);
  const Pose T = T_webcam_base * T_base_part;
  cv::Point tri[3];
  for (const auto& f : mesh_->triangles) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d pc = T * mesh_->vertices[static_cast<std::size_t>(f[k])].cast<double>();
      if (pc.z() < 0.02) return false;
      const Eigen::Vector2d uv = K_.project(pc);
      tri[k] = cv::Point(static_cast<int>(std::lround(uv.x())) - roi.x,
                         static_cast<int>(std::lround(uv.y())) - roi.y);
    }
    cv::fillConvexPoly(silhouette_, tri, 3, cv::Scalar(255));
  }
  const cv::Moments m = cv::moments(silhouette_, true);
  if (m.m00 <= 0) return false;
  centroid_px = {m.m10 / m.m00 + roi.x, m.m01 / m.m00 + roi.y};
  area_px = m.m00;
  return true;
}

namespace {

// the grasp check of a part lifted off the belt, its result into the record once it finished
class RecordedCheck final : public CellTask {
 public:
  RecordedCheck(std::unique_ptr<CellTask> check, PartRecord& rec, PickOutcome& out,
                RunSummary& summary)
      : check_(std::move(check)), rec_(rec), out_(out), summary_(summary) {}

 private:
  Step step() override {
    const double wait = check_->tick();
    if (!check_->finished()) return Step::wait(wait);
    record_grasp_check(out_, rec_, summary_);
    return Step::done();
  }
  std::unique_ptr<CellTask> check_;
  PartRecord& rec_;
  PickOutcome& out_;
  RunSummary& summary_;
};

}  // namespace

std::unique_ptr<CellTask> EyeInHandCell::check_held_task(PartRecord& rec,
                                                         PickPlace::PlacePlan& plan,
                                                         PickOutcome& out, RunSummary& summary) {
  if (!last_grasp_valid_) return nullptr;
  last_grasp_valid_ = false;
  std::unique_ptr<CellTask> check = pick_place().check_held_task(last_grasp_, plan, out);
  if (!check) return nullptr;
  return std::make_unique<RecordedCheck>(std::move(check), rec, out, summary);
}

}  // namespace trackpick::cell
