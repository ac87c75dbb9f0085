#pragma once
/// @file Grasp-verifier dataset folder (images + manifest.json) and the rendering interface the
/// simulated cell implements (`trackpick dataset grasp`). Thesis §6.3.3: 240 images per part
/// type, correct / clockwise / counter-clockwise poses and negatives (tables 7-2, 7-3).
///
/// Folder: DIR/manifest.json and the images it names (paths relative to DIR). manifest.json:
/// ```
/// { "format": "trackpick-grasp-dataset", "version": 1, "generator": "sim", "synthetic": false,
///   "seed": 7, "image_width": 640, "image_height": 480,
///   "samples": [ { "file": "type0/cw_0003.png", "part_type": "type0", "label": "cw",
///                  "skew_deg": 12.4, "offset_m": [0.0012, -0.0031], "light": 0.93,
///                  "noise_sigma": 3.1, "seed": 1234567 }, ... ] }
/// ```
/// label: negative | correct | cw | ccw. skew_deg: true yaw of the part in the gripper relative
/// to the taught grasp about the webcam's optical axis, positive = clockwise in the image;
/// null for negatives. cw needs skew_deg > 0, ccw skew_deg < 0.
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/grasp/verifier_types.hpp"

namespace trackpick::grasp {

/// One labelled webcam image of a dataset.
struct GraspSample {
  std::string file;       ///< relative to the dataset folder
  std::string part_type;  ///< part type name (the cell's part types)
  /// the stable pose the part was grasped in (parts.yaml index; for negatives the grasp that was
  /// tried) and its class (poses equal up to symmetry); -1: not recorded (one class per type)
  int stable_pose = -1;
  int pose_class = -1;
  GraspLabel label = GraspLabel::negative;
  double skew_deg = 0;     ///< true skew [deg], + = clockwise in the image; NaN for negatives
  double offset_x_m = 0;   ///< part offset in the gripper along image x [m]
  double offset_y_m = 0;   ///< part offset in the gripper along image y [m]
  double light = 1;        ///< light intensity factor used
  double noise_sigma = 0;  ///< pixel noise sigma [8-bit levels] used
  std::uint64_t seed = 0;  ///< per-image seed
  /// physical renderers (sim): the yaw misalignment the gripper closed with [deg] (NaN: none)
  double commanded_skew_deg = std::numeric_limits<double>::quiet_NaN();
  double tilt_deg = std::numeric_limits<double>::quiet_NaN();  ///< held part tilt off the tool axis
  double grip_force = std::numeric_limits<double>::quiet_NaN();  ///< force register share 0..1
};

/// A dataset folder.
struct GraspDataset {
  std::string dir;
  std::string generator;   ///< "sim" or "synthetic-opencv"
  bool synthetic = false;  ///< true: OpenCV-drawn test images, not the simulated cell
  std::uint64_t seed = 0;
  std::vector<GraspSample> samples;
  /// requests the renderer could not realise in any of its draws (rendering only; not read back)
  std::vector<std::string> skipped;

  /// Distinct part types in first-appearance order.
  std::vector<std::string> part_types() const;
  std::string image_path(std::size_t i) const;
};

/// Reads and validates DIR/manifest.json (format, labels, skew signs, image files present).
/// Throws ConfigError naming the file and field.
GraspDataset load_grasp_dataset(const std::string& dir);
/// Writes DIR/manifest.json for `dataset` (creates DIR).
void save_grasp_manifest(const GraspDataset& dataset);

/// Why a negative image shows no held part.
enum class NegativeKind { empty_gripper, part_outside_fingers };

/// What one dataset image must show. Frames: image x right, y down, as seen by the webcam.
struct GraspRenderRequest {
  std::string part_type;
  int stable_pose = -1;  ///< the stable pose grasped (-1: the renderer's only one)
  int equivalent = 0;    ///< which of the grasp's equivalent tool yaws (symmetry order)
  GraspLabel label = GraspLabel::correct;
  NegativeKind negative = NegativeKind::empty_gripper;  ///< for label negative only
  double skew_rad = 0;    ///< part yaw in the gripper vs the taught grasp, + = clockwise in image
  double offset_x_m = 0;  ///< part translation in the gripper [m]
  double offset_y_m = 0;
  double light = 1;         ///< light intensity factor (1 = nominal)
  double belt_phase_m = 0;  ///< belt travel [m]: the belt texture seen behind the part
  std::uint64_t seed = 0;   ///< for any other randomness of the renderer
  /// the label thresholds of the dataset: |skew| <= correct_max is correct, >= skew_min skewed
  double correct_max_rad = 2.0 * 3.14159265358979323846 / 180.0;
  double skew_min_rad = 5.0 * 3.14159265358979323846 / 180.0;
  double skew_max_rad =
      25.0 * 3.14159265358979323846 / 180.0;  ///< largest |skew| of a skewed image
};

/// What a physical renderer really showed: the held part's measured skew and offset can differ
/// from the request (the fingers move the part while closing).
struct GraspRenderTruth {
  GraspLabel label = GraspLabel::correct;
  double skew_rad = 0;  ///< measured, + = clockwise in the image (poses only)
  double offset_x_m = 0, offset_y_m = 0;
  double commanded_skew_rad = 0;  ///< the misalignment the gripper closed with
  double tilt_rad = 0;
  double grip_force = 0;  ///< force register share 0..1
};

/// Renders a wrist-webcam frame of the gripper holding (or not) a part. The simulated cell
/// implements this (libs/sim, MuJoCo offscreen); SyntheticGraspRenderer is the OpenCV test one.
class GraspImageRenderer {
 public:
  virtual ~GraspImageRenderer() = default;
  /// Part types the renderer can show.
  virtual std::vector<std::string> part_types() const = 0;
  /// "sim" or "synthetic-opencv": written to the manifest.
  virtual std::string name() const = 0;
  virtual bool synthetic() const = 0;
  /// A 640x480 RGB frame (kWebcamWidth x kWebcamHeight). Throws Error on an unknown part type.
  virtual Image8 render(const GraspRenderRequest& request) = 0;
  /// After render(): what the image really shows, when the renderer measures it (the sim);
  /// false (default): the request is the truth.
  virtual bool last_truth(GraspRenderTruth& /*truth*/) const { return false; }
  /// True when the part is a solid of revolution about the grasp axis (the sim's hub): its yaw
  /// in the fingers changes neither the image nor the placing, so every held image of it is
  /// "correct" and the dataset renders it at the full skew range under that label.
  virtual bool yaw_symmetric(const std::string& /*part_type*/, int /*stable_pose*/ = -1) const {
    return false;
  }
  /// The stable poses the renderer grasps `part_type` in, grouped by pose class (poses equal up
  /// to the part's symmetry look the same in the hand). Empty (default): one unnamed pose.
  virtual std::vector<std::vector<int>> pose_classes(const std::string& /*part_type*/) const {
    return {};
  }
  /// The class index of a stable pose (pose_classes' numbering of the part file), -1 unknown.
  virtual int pose_class(const std::string& /*part_type*/, int /*stable_pose*/) const { return -1; }
  /// Equivalent tool yaws of the grasp of (type, pose) (its symmetry order; 1: one).
  virtual int equivalents(const std::string& /*part_type*/, int /*stable_pose*/) const { return 1; }
};

/// Builds a renderer; `config` is the cell configuration file (may be empty: the default cell).
using GraspRendererFactory =
    std::function<std::unique_ptr<GraspImageRenderer>(const std::string& config)>;
/// Registers a renderer under `name` ("sim" for the simulated cell; replaces an earlier one).
void register_grasp_renderer(const std::string& name, GraspRendererFactory factory);
/// Builds the renderer registered as `name`; throws Error naming the registered ones otherwise.
std::unique_ptr<GraspImageRenderer> make_grasp_renderer(const std::string& name,
                                                        const std::string& config);

/// Dataset composition and the ranges parameters are drawn from (uniformly).
struct GraspDatasetSpec {
  int per_type = 240;  ///< images per part type (§6.3.3: 240 per element)
  /// share of negatives: 30 of 240 (assumed from tables 7-2/7-3: TN+FP = 30..32 of 240..242)
  double negative_fraction = 0.125;
  double correct_max_deg =
      2.0;                    ///< |skew| of "correct" (assumed: within the fingers' self-centring)
  double skew_min_deg = 5.0;  ///< |skew| of skewed grasps (assumed: smallest yaw error worth a fix)
  double skew_max_deg = 25.0;   ///< (assumed: beyond this the 3-finger grasp fails outright)
  double offset_max_m = 0.004;  ///< per axis (assumed: a few mm of grasp translation error)
  double light_min = 0.7, light_max = 1.3;  ///< assumed: workshop lighting variation
  double noise_min = 1.0, noise_max = 6.0;  ///< webcam noise sigma [8-bit levels] (assumed)
  std::uint64_t seed = 1;
};

/// Renders spec.per_type images per part type of `renderer` into `out_dir` (PNG) with Gaussian
/// pixel noise added here, and writes the manifest. `progress(done, total)` may be empty.
GraspDataset render_grasp_dataset(GraspImageRenderer& renderer, const GraspDatasetSpec& spec,
                                  const std::string& out_dir,
                                  const std::function<void(int, int)>& progress = {});

}  // namespace trackpick::grasp
