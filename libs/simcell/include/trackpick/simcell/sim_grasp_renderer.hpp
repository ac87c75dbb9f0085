#pragma once
/// @file The simulated cell as the grasp-verifier dataset renderer (`trackpick dataset grasp
/// --renderer sim`): grasp::GraspImageRenderer on top of sim::GraspScene. A request for a
/// correct / cw / ccw image is realised by a real grasp; when the fingers leave the part at a
/// skew of another class than requested, the closing misalignment is rescaled and the grasp
/// redone (at most kMaxAttempts), so every label matches the measured skew.
#include <memory>
#include <string>
#include <vector>

#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/grasp/verifier_dataset.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/sim/grasp_scene.hpp"

namespace trackpick::simcell {

/// Attempts per image before the renderer gives up with an Error naming the request.
inline constexpr int kMaxGraspAttempts = 8;

/// A renderer over the given cell (its webcam pose, gripper and parts) performing every grasp of
/// the operation database `grasps_file` (empty: the cell's data dir grasps.yaml): one image
/// class per (part type, stable-pose class).
std::unique_ptr<grasp::GraspImageRenderer> make_sim_grasp_renderer(
    const model::CellConfig& config, const std::string& grasps_file = {});
/// The operation database's grasps as the grasp scene performs them (the gripper mode of each).
std::vector<sim::SceneGrasp> scene_grasps(const grasp::OperationDb& db);
/// The same from a cell file (empty: $TRACKPICK_DATA/cell.yaml).
std::unique_ptr<grasp::GraspImageRenderer> make_sim_grasp_renderer(const std::string& config_path);
/// Registers make_sim_grasp_renderer as grasp renderer "sim".
void register_sim_grasp_renderer();

/// The poses of the class the grasp scene grasps by default (sim::grasp_scene_stable_pose), per
/// type from the cell's parts: what a model trained on a one-pose-per-type dataset knows.
std::vector<std::pair<std::string, std::vector<int>>> verified_stable_poses(
    const model::CellConfig& cell);

}  // namespace trackpick::simcell
