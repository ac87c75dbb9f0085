#pragma once
/// @file Recognition of part type and 6-DoF pose in one RGB-D frame (§5.4, Fig. 7.3).
#include <memory>
#include <string>
#include <vector>

#include "trackpick/hal/camera.hpp"
#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/model_db.hpp"

namespace trackpick::perception {

/// Recognizer settings; distances in metres. Defaults are assumed values tuned on the synthetic
/// Kinect v1 scenes (noise σ ≈ 1.5 mm at 1 m) and say so.
struct RecognizerConfig {
  Eigen::Vector3d area_min{-0.4, -0.3, -0.05};  ///< working area in the base frame (assumed)
  Eigen::Vector3d area_max{0.4, 0.3, 0.4};
  int stride =
      2;  ///< pixel stride when back-projecting (assumed: ~3.8 mm at 1 m, like the 3 mm voxel)
  double plane_threshold_m = 0.006;    ///< RANSAC inlier band of the belt (assumed: 4σ at 1 m)
  double plane_keep_above_m = 0.006;   ///< points this far above the plane are part candidates
  double cluster_tolerance_m = 0.008;  ///< Euclidean clustering distance (assumed)
  /// Fewest points of a cluster at stride 1 (divided by stride² at the stride); lowered to a
  /// third of what the smallest model's smallest footprint on the belt gives (at least 3).
  int min_cluster_points = 60;
  /// Height above the belt counts at this scale in the clustering distance: a part's top and its
  /// lower faces behind a depth step (a channel's walls and its floor, a bracket's upright and its
  /// plate) stay one cluster, while something 10 cm above a part stays apart (assumed: a 60 mm
  /// step bridges at 0.25).
  double cluster_height_scale = 0.25;
  /// A cluster of fewer points (at the stride) is back-projected again at every pixel of its
  /// image region: small and thin parts get 4× the points at stride 2 (assumed: ~40 cm² at 1 m).
  int fine_cluster_points = 300;
  int max_cluster_points = 200000;
  int k_views = 5;         ///< nearest views per part type and descriptor
  int rolls_per_view = 3;  ///< roll candidates per view
  int icp_coarse_iterations = 12;
  int icp_fine_iterations = 30;
  double icp_max_distance_m = 0.02;
  double inlier_distance_m = 0.004;  ///< scene point explained by the model (assumed: ~2.5σ)
  double depth_tolerance_m = 0.008;  ///< rendered model pixel explained by the scene depth
  double min_confidence = 0.8;  ///< below: "unknown" (assumed: rather unknown than a wrong guess)
  bool snap_to_stable_pose = true;  ///< refine within the part's stable poses when on the belt
  /// Hypotheses from the belt prior: a part resting on the belt has one of its stable poses, so
  /// only (stable pose, yaw, x, y) is searched (planar ICP from `belt_yaw_seeds` yaws) among the
  /// stable poses whose top height matches the cluster's. When it finds nothing confident (or no
  /// belt plane), the descriptor path (k-NN views, roll, 6-DoF ICP) runs.
  bool belt_prior = true;
  int belt_yaw_seeds = 24;  ///< initial yaws, evenly spaced (assumed: 15° apart; 30° leaves local
                            ///< minima on the bracket)
  double belt_height_tolerance_m = 0.008;  ///< cluster top vs stable-pose top (assumed: ~5σ at 1 m)
  /// A stable pose is searched only when the cluster's length seen from above is at most its
  /// outline's diameter plus this, and at least a third of it less this (assumed: noise and the
  /// mixed pixels at a part's edges).
  double footprint_margin_m = 0.01;
  double voxel_m = 0.003;  ///< downsampling of a cluster for the belt search (assumed)
  /// Smaller clusters (after the voxel grid) stay unknown (assumed: ~4.5 cm²); lowered to half
  /// the voxels of the smallest model's smallest footprint on the belt (at least 8).
  int min_voxel_points = 50;
  int coarse_points = 120;    ///< points of the coarse (hypothesis ranking) ICP
  int fine_icp_points = 600;  ///< at most this many of the fine ICP (assumed: a 3 mm voxel each)
  int belt_refine = 6;  ///< hypotheses refined and verified per cluster (≤ 2 per stable pose)
  Eigen::Vector3d belt_normal_base = Eigen::Vector3d::UnitZ();  ///< expected plane normal
  /// A cluster with at least this fraction of its points within `inlier_distance_m` of the model
  /// surface of a known detection from a larger cluster is a fragment of that part: merged into it,
  /// not reported again (assumed: a neighbouring part touches another's surface with few of its
  /// points).
  double fragment_on_surface = 0.6;
  /// Two "unknown" clusters whose closest points are at most this far apart, together no longer
  /// than the largest model, are recognized again as one cluster: a part seen as two fragments
  /// neither of which is recognized alone (a bracket with most of its plate hidden behind its
  /// upright: the upright and the plate's far end). 0: never; at or below the clustering distance
  /// (`cluster_tolerance_m` × `stride`) nothing is joined (assumed: the cell's bracket was seen
  /// with 5.1 cm between its upright and its plate's far end).
  double union_gap_m = 0.06;
};

/// Settings for a belt: the working area is the box over the belt top (belt frame: origin at the
/// centre of the top surface, x along travel, z up) from `x_min_m` to `x_max_m` along the belt,
/// `half_width_m` across it, from 3 cm below the top (the belt plane must be in view for RANSAC)
/// to `max_height_m` above it; the expected plane normal is the belt's z axis.
RecognizerConfig belt_recognizer_config(const Pose& T_base_belt, double x_min_m, double x_max_m,
                                        double half_width_m, double max_height_m = 0.2);

/// One recognized part.
struct Detection {
  std::string type;      ///< model name or "unknown"
  int model_index = -1;  ///< index in the DB, -1 for unknown
  Pose T_base_part = Pose::Identity();
  Pose T_camera_part = Pose::Identity();
  int stable_pose_id = -1;  ///< index into the model's stable poses (-1 when not resting on one)
  double confidence = 0;    ///< min(scene inlier ratio, model explained ratio) in [0, 1]
  double inlier_ratio = 0;
  double explained_ratio = 0;
  double rms_m = 0;  ///< ICP point-to-surface RMS of the inliers
  int cluster_points = 0;
  Eigen::Vector3d cluster_centroid_base = Eigen::Vector3d::Zero();
};

/// All detections of a frame and the time it took.
struct RecognitionResult {
  std::vector<Detection> detections;
  double processing_time_ms = 0;  ///< wall time of recognize()
  double cpu_time_ms = 0;  ///< CPU time of the calling thread in recognize() (load-independent)
  double segmentation_time_ms = 0;
  bool plane_found = false;
  std::vector<std::vector<Eigen::Vector3f>> clusters_base;  ///< filled when asked (overlay)
};

/// Recognizer over a loaded DB. Builds per-model search structures on construction.
class Recognizer {
 public:
  Recognizer(const ModelDb& db, RecognizerConfig config);
  ~Recognizer();
  Recognizer(const Recognizer&) = delete;
  Recognizer& operator=(const Recognizer&) = delete;

  /// Recognize the parts in one frame. Empty, all-invalid or part-free frames give no detections.
  RecognitionResult recognize(const RgbdFrame& frame, bool keep_clusters = false);
  /// Recognize in a device frame; `T_base_kinect` is the camera's extrinsics (optical frame in the
  /// robot base frame). Copies the frame into a reused buffer (not thread-safe per Recognizer).
  RecognitionResult recognize(const hal::RgbdFrame& frame, const Pose& T_base_kinect,
                              bool keep_clusters = false);

  const ModelDb& db() const;
  const RecognizerConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trackpick::perception
