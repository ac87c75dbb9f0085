#pragma once
/// @file Scene sources for evaluation: a frame plus ground truth. The simulated cell implements
/// this in libs/sim; here a synthetic source built on the CPU rasterizer and the Kinect noise
/// model.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/depth_renderer.hpp"
#include "trackpick/perception/kinect_noise.hpp"
#include "trackpick/perception/model_db.hpp"

namespace trackpick::perception {

/// Ground truth of one placed part.
struct PlacedPart {
  std::string type;      ///< model name
  int model_index = -1;  ///< index in the source's models
  Pose T_base_part = Pose::Identity();
  int stable_pose_id = -1;
};

/// A frame and what is really in it.
struct LabelledScene {
  RgbdFrame frame;
  std::vector<PlacedPart> parts;
};

/// Produces labelled scenes one at a time.
class SceneSource {
 public:
  virtual ~SceneSource() = default;
  /// Scene `index` (deterministic for the source's seed and the index).
  virtual LabelledScene scene(std::size_t index) = 0;
  /// Short description for reports ("synthetic: ...", "sim: ...").
  virtual std::string describe() const = 0;
};

/// Settings of the synthetic cell: a belt plane z = 0 in the base frame and a Kinect above it.
struct SyntheticSceneConfig {
  Intrinsics camera = kKinectV1Intrinsics;
  Pose T_base_camera = Pose::Identity();  ///< default set by default_synthetic_camera()
  Eigen::Vector2d area_min{-0.25, -0.18}, area_max{0.25, 0.18};  ///< part COM range on the belt
  int min_parts = 1, max_parts = 3;
  double min_gap_m = 0.02;  ///< clearance between parts' bounding circles (assumed)
  KinectNoiseModel noise;
  bool add_noise = true;
};
/// Scene models of every mesh in `dir` (mesh, mass, stable poses, symmetry; no views).
std::vector<ModelEntry> scene_models(const std::string& dir, MeshUnits units);

/// Kinect 1.0 m above the belt, looking down with a 10° tilt (assumed layout, not in the thesis).
Pose default_synthetic_camera();

/// Synthetic source: random parts of the DB at random positions, yaws and stable poses
/// (drawn with the stable poses' probabilities), rendered with RasterDepthRenderer + noise.
class SyntheticSceneSource final : public SceneSource {
 public:
  /// `models` need mesh, mass, stable poses (views are not used); see scene_models().
  SyntheticSceneSource(std::vector<ModelEntry> models, SyntheticSceneConfig config,
                       std::uint64_t seed);
  LabelledScene scene(std::size_t index) override;
  std::string describe() const override;

 private:
  std::vector<ModelEntry> models_;
  SyntheticSceneConfig config_;
  std::uint64_t seed_;
  RasterDepthRenderer renderer_;
  TriangleMesh belt_;
};

}  // namespace trackpick::perception
