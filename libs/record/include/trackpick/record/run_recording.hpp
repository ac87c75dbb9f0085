#pragma once
/// @file The recording of one run: OUT/run.mcap and, on request, the live view, fed by one
/// session (recorder.hpp). The control core's data arrives through control_sink() on the
/// control logger thread; the cell publishes its own channels (scene, events, outcomes, camera
/// frames, detections, part states) through the methods here, on the cell thread; scene() draws
/// the cell's parts and belt.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/hal/camera.hpp"
#include "trackpick/record/control_channels.hpp"
#include "trackpick/record/recorder.hpp"

namespace trackpick::record {

class LiveServer;

/// Which camera frames go into the recording.
struct ImageRecordOptions {
  bool enabled = true;
  /// Frames per second per camera, of the frames the cell grabs (simulated time, from the
  /// frames' capture stamps); 0: every grabbed frame.
  double rate_hz = 5.0;
  int jpeg_quality = 90;  ///< RGB as JPEG (foxglove.CompressedImage), 1..100
};

/// Frames a camera handed to the cell, and those the recording kept.
struct CameraFrameCounts {
  std::uint64_t grabbed = 0;
  std::uint64_t recorded = 0;
};

/// One detection of a recognized Kinect frame (poses in the base frame).
struct DetectionRecord {
  std::string type;  ///< model name or "unknown"
  int model_index = -1;
  Eigen::Isometry3d T_base_part = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_part = Eigen::Isometry3d::Identity();
  int stable_pose = -1;
  double confidence = 0, inlier_ratio = 0, explained_ratio = 0, rms_m = 0;
  int cluster_points = 0;
  Eigen::Vector3d cluster_centroid_base = Eigen::Vector3d::Zero();
  Eigen::Vector3d size{0.05, 0.05, 0.05};  ///< the model's box [m] (the 3-D view)
  bool chosen = false;                     ///< the one the cell picks
  bool has_box = false;                    ///< the cluster's box in the image [px]
  double u0 = 0, v0 = 0, u1 = 0, v1 = 0;
};

/// One part located in a Kinect frame of the eye-to-hand tracking (tracking::Detection).
struct LocalizationRecord {
  Eigen::Vector3d p_base = Eigen::Vector3d::Zero();  ///< [m]
  double height_m = 0;                               ///< top above the belt [m]
  double area_m2 = 0;                                ///< footprint [m²]
  double u = 0, v = 0;                               ///< centroid in the image [px]
  double radius_px = 0;                              ///< of a disc of the footprint's area [px]
  int valid_px = 0;
  bool target = true;  ///< a part (false: something else the localizer kept, e.g. the hand)
};

/// One eye-in-hand look of the wrist webcam at the part it tracks.
struct SightingRecord {
  double roi_u = 0, roi_v = 0, roi_w = 0, roi_h = 0;  ///< the search region [px]
  bool located = false, measured = false, edge = false;
  Eigen::Vector3d p_base_part = Eigen::Vector3d::Zero();
  double belt_yaw_rad = 0;
  double blob_u = 0, blob_v = 0, blob_area_px = 0;
  double silhouette_u = 0, silhouette_v = 0, silhouette_area_px = 0;
};

/// One period of a tracking interception (poses in the base frame): the filter's estimate of
/// the part's origin, the point the tool is sent to (moving with the part) and when it gets
/// there.
struct InterceptionRecord {
  int part = 0;       ///< the part's number in the run
  std::string phase;  ///< tracking::to_string(InterceptPhase): "approach", "close", ...
  bool estimate_valid = false;
  Eigen::Vector3d p_estimate = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d v_estimate = Eigen::Vector3d::Zero();  ///< [m/s]
  Eigen::Vector3d p_target = Eigen::Vector3d::Zero();    ///< the tool's target [m]
  Eigen::Vector3d v_target = Eigen::Vector3d::Zero();    ///< [m/s]
  double time_to_go_s = 0;  ///< the strategy's estimate of the time to the meeting [s]
  bool close_gripper = false;
};
/// A part's state change, with the parts not yet finished (the queue).
struct PartStateRecord {
  struct Entry {
    int part = 0;
    std::string state, type;
  };
  int part = 0;
  std::string state;   ///< "arrived", "recognized", ... (PartRegistry's states)
  int state_code = 0;  ///< its number (a plot's y value)
  double t_s = 0;
  std::string type, outcome, cause;
  bool forgotten = false;  ///< the record was dropped (a sensor edge that was no part)
  std::vector<Entry> queue;
};

struct RunRecordingOptions {
  std::string mcap_path;  ///< "" : no file
  ControlChannelOptions control;
  ImageRecordOptions images;
  int live_port = -1;  ///< -1: no live view; 0: a free port
  std::string live_host = "127.0.0.1";
};

/// One part as the scene draws it (poses in the robot base frame).
struct SceneItem {
  std::string id;     ///< "part_3"
  std::string label;  ///< "hexbar (on belt)"
  Eigen::Isometry3d T_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size{0.05, 0.05, 0.05};  ///< box size [m]
  float r = 0.8f, g = 0.5f, b = 0.1f, a = 1.0f;
};

/// Told what the recording is told, typed (a bridge to another middleware, e.g. DDS): called on
/// the thread that calls RunRecording (the cell's), after the recording's own channels.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void on_detections(std::uint64_t /*t_ns*/, const std::string& /*frame_id*/, int /*part*/,
                             int /*look*/, const std::vector<DetectionRecord>& /*dets*/) {}
  virtual void on_part_state(std::uint64_t /*t_ns*/, const PartStateRecord& /*s*/) {}
  /// A camera frame the recording keeps (its image rate): `camera` "kinect" (rgb and depth) or
  /// "webcam" (rgb, depth nullptr), with the camera's intrinsics.
  virtual void on_camera_frame(const std::string& /*camera*/, std::uint64_t /*t_ns*/,
                               const std::string& /*frame_id*/, const hal::Intrinsics& /*K*/,
                               const hal::RgbImage& /*rgb*/, const hal::DepthImage* /*depth*/) {}
};

class RunRecording {
 public:
  /// @throws Error naming the file or the address when either cannot be opened.
  explicit RunRecording(const RunRecordingOptions& options);
  ~RunRecording();
  RunRecording(const RunRecording&) = delete;
  RunRecording& operator=(const RunRecording&) = delete;

  Recorder& recorder() { return *session_; }
  /// Hand to control::Logger::set_sink before the logger starts.
  control::LogSink* control_sink() { return control_.get(); }
  /// The live view's port (0: none).
  std::uint16_t live_port() const;
  /// Publish the scene (TF base -> each item, and a box per item) at `t_ns`.
  void scene(std::uint64_t t_ns, const std::vector<SceneItem>& items);
  /// An event line (/events, foxglove.Log): level 2 info, 3 warning, 4 error.
  void event(std::uint64_t t_ns, int level, const std::string& text);
  /// One part done (/parts/outcome).
  void outcome(std::uint64_t t_ns, int part, const std::string& type, const std::string& outcome,
               bool placed, double translation_error_mm);
  /// A Kinect frame the cell grabbed: RGB as JPEG (/kinect/rgb, foxglove.CompressedImage), depth
  /// as foxglove.RawImage 16UC1 in mm (0 = no depth), the calibration and the camera's frame in
  /// /tf_cameras (`T_base_camera`, the pose the cell uses). Copies the frame and returns; the
  /// encoding runs on the writer thread. Rate-limited as the options say; a frame the limit left
  /// out is recorded after all when detections() or sighting() names its stamp next (every
  /// frame the cell recognized or tracked from is in the recording).
  void kinect_frame(const hal::RgbdFrame& frame, const Eigen::Isometry3d& T_base_camera);
  /// A webcam frame the cell grabbed (/webcam/image, JPEG), its calibration, and its frame on the
  /// tool (`T_tool_camera`, parent control.tool_frame).
  void webcam_frame(const hal::RgbFrame& frame, const Eigen::Isometry3d& T_tool_camera);
  CameraFrameCounts kinect_counts() const { return kinect_; }
  CameraFrameCounts webcam_counts() const { return webcam_; }
  /// A recognition of the Kinect frame captured at `t_ns`: /kinect/detections (every detection),
  /// /kinect/annotations (the clusters' boxes and labels on the image) and /detections/scene
  /// (recognized poses as boxes in the 3-D view, cyan, apart from the truth's /scene).
  void detections(std::uint64_t t_ns, const std::string& frame_id, int part, int look,
                  double processing_ms, const std::vector<DetectionRecord>& dets);
  /// An eye-in-hand look of the webcam frame captured at `t_ns` (/webcam/sightings and the ROI
  /// and the blob on /webcam/annotations).
  void sighting(std::uint64_t t_ns, const std::string& frame_id, const SightingRecord& s);
  /// The parts located in the Kinect frame captured at `t_ns` by the eye-to-hand tracking
  /// (/kinect/localizations, and a circle per blob on /kinect/annotations). Unlike detections(),
  /// it does not bring a frame the rate limit left out into the recording (the tracking looks at
  /// every frame).
  void localizations(std::uint64_t t_ns, const std::string& frame_id,
                     const std::vector<LocalizationRecord>& blobs);
  /// One period of an interception (/tracking/interception) and, in the 3-D view
  /// (/tracking/scene), the estimated part, the tool's target and the predicted rendezvous (the
  /// target carried on by its velocity for the time to go).
  void interception(std::uint64_t t_ns, const InterceptionRecord& r);
  /// The grasp verifier's verdict (/grasp/verdict).
  void grasp_verdict(std::uint64_t t_ns, const std::string& type, int stable_pose,
                     const std::string& verdict, const std::string& action,
                     double skew_estimate_rad, double calculation_ms);
  /// A part's state change (/parts/state).
  void part_state(std::uint64_t t_ns, const PartStateRecord& s);
  /// Also tell `observer` (not owned; it outlives the recording) of the detections and the part
  /// states.
  void add_observer(RunObserver* observer) {
    if (observer) observers_.push_back(observer);
  }
  /// Finish the file and stop the live view (idempotent). @throws Error when the file failed.
  void close();
  RecordStats stats() const { return session_->stats(); }
  /// CPU time of the control channels' formatting on the logger thread [s].
  double control_cpu_s() const { return control_->cpu_s(); }
  const std::string& mcap_path() const { return options_.mcap_path; }

 private:
  RunRecordingOptions options_;
  std::unique_ptr<RecordSession> session_;
  std::shared_ptr<LiveServer> live_;
  std::unique_ptr<ControlChannels> control_;
  bool keep(CameraFrameCounts& c, std::int64_t& last_ns, std::int64_t stamp_ns);
  void publish_kinect(const hal::RgbdFrame& f, const Eigen::Isometry3d& T_base_camera);
  void publish_webcam(const hal::RgbFrame& f, const Eigen::Isometry3d& T_tool_camera);
  void camera_tf(std::uint64_t t_ns, const std::string& parent, const std::string& child,
                 const Eigen::Isometry3d& T);
  void calibration(ChannelId id, std::uint64_t t_ns, const std::string& frame_id,
                   const hal::Intrinsics& K, int width, int height);
  ChannelId tf_ = 0, scene_ = 0, events_ = 0, outcomes_ = 0;
  ChannelId kinect_rgb_ = 0, kinect_depth_ = 0, kinect_cal_ = 0, webcam_rgb_ = 0, webcam_cal_ = 0,
            camera_tf_ = 0, detections_ = 0, kinect_ann_ = 0, det_scene_ = 0, sightings_ = 0,
            localizations_ = 0, webcam_ann_ = 0, verdicts_ = 0, part_states_ = 0,
            interceptions_ = 0, intercept_scene_ = 0;
  CameraFrameCounts kinect_, webcam_;
  std::vector<RunObserver*> observers_;
  std::int64_t kinect_last_ns_ = -1, webcam_last_ns_ = -1;
  // the last frame the rate limit left out, recorded after all when the cell recognizes it
  hal::RgbdFrame kinect_held_;
  hal::RgbFrame webcam_held_;
  Eigen::Isometry3d T_kinect_held_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_webcam_held_ = Eigen::Isometry3d::Identity();
  bool kinect_held_ok_ = false, webcam_held_ok_ = false;
};

}  // namespace trackpick::record
