#pragma once
/// @file Recognition scenes rendered by the simulated cell (sim::World's Kinect with its depth
/// sensor model): parts of the DB placed at random positions, yaws and stable poses on the belt
/// in the working area around the light sensor. Lives in the app so that libs/perception stays
/// free of sim/MuJoCo.
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "trackpick/model/cell_config.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/perception/scene_source.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::app {

struct SimSceneConfig {
  std::string cell_file;  ///< "" = $TRACKPICK_DATA/cell.yaml
  int min_parts = 1, max_parts = 3;
  /// Part COM range along the belt from its centre [m]: around the light sensor (x = -0.15) where
  /// the static case stops the part; assumed ±0.12 m, inside the Kinect's view of the belt.
  double x_min_m = -0.27, x_max_m = -0.03;
  double lateral_m =
      0.08;  ///< |offset across the belt| of the COM (belt half width 0.15, assumed margin)
  double min_gap_m = 0.02;  ///< clearance between parts' bounding circles (assumed)
};

/// The simulated cell as a scene source. Ground truth poses are in the robot base frame.
class SimSceneSource final : public perception::SceneSource {
 public:
  /// `models`: the DB's models (names matched to the cell's part types; stable pose ids mapped to
  /// the DB's by the face that rests on the belt). @throws Error when no DB model is a cell part.
  SimSceneSource(const std::vector<perception::ModelEntry>& models, SimSceneConfig config,
                 std::uint64_t seed);
  ~SimSceneSource() override;
  perception::LabelledScene scene(std::size_t index) override;
  std::string describe() const override;

  sim::World& world() { return *world_; }
  Pose T_base_world() const { return T_base_world_; }
  /// The Kinect mounting the recognition uses: the cell file's calibration when it names one
  /// (cell::load_camera_extrinsics, as every cell scenario), else the sim's true mounting. The
  /// ground truth of the scenes stays in the true base frame, so a calibration's error shows.
  Pose T_base_kinect() const { return T_base_kinect_; }
  Pose true_T_base_kinect() const {
    return T_base_world_ * world_->T_world_camera(sim::CameraId::kKinect);
  }
  /// Where T_base_kinect() comes from: the calibration file, or "nominal" (the true mounting).
  const std::string& kinect_source() const { return kinect_source_; }
  /// The cell's recognizer settings (the tuning file's) over this cell's working area (the belt
  /// top).
  perception::RecognizerConfig recognizer_config() const;

 private:
  std::vector<perception::ModelEntry> models_;
  SimSceneConfig config_;
  std::uint64_t seed_;
  model::CellConfig cell_;
  std::unique_ptr<sim::World> world_;
  Pose T_base_world_ = Pose::Identity();
  Pose T_base_kinect_ = Pose::Identity();
  std::string kinect_source_ = "nominal";
  std::vector<int> model_of_type_;  ///< DB model index per sim part type (-1: not in the DB)
  hal::RgbdFrame hal_frame_;
};

}  // namespace trackpick::app
