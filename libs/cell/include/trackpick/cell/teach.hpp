#pragma once
/// @file A hand-guiding session driven by a script of pushes at the tool (`trackpick teach`):
/// the operator of thesis §4.4.1 replaced by forces and torques over time, applied through the
/// backend's Disturbance (simulation only). The HandGuide skill follows them; `record` steps
/// save the pose where the arm came to rest under a name.
///
/// Script (YAML):
///   mode: translation              # initial guiding mode: translation | rotation
///   steps:                         # run in order
///     - {push: [fx, fy, fz], for_s: 0.5}          # force at the tool [N], base frame
///     - {twist: [tx, ty, tz], for_s: 0.4}         # torque at the tool [N m], base frame
///     - {wait_s: 1.0}                             # nothing touches the arm
///     - {mode: rotation}                          # switch mode (stop, then guide again)
///     - {record: above_belt}                      # wait for rest, record the pose
/// A step may give push and twist together. Errors name the file, the step and its line.
#include <functional>
#include <string>
#include <vector>

#include "trackpick/cell/backend.hpp"
#include "trackpick/control/hand_guide.hpp"

namespace trackpick::cell {

/// One step of a teach script.
struct TeachStep {
  enum class Kind : std::uint8_t { push, wait, mode, record } kind = Kind::wait;
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();    ///< push: force at the tool, base frame
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();  ///< push: torque at the tool, base frame
  double duration_s = 0;                                ///< push, wait
  control::GuideMode mode = control::GuideMode::translation;  ///< mode
  std::string name;                                           ///< record
  int line = 0;                                               ///< line in the script (1-based)
};

/// A parsed teach script.
struct TeachScript {
  std::string source;
  control::GuideMode mode = control::GuideMode::translation;
  std::vector<TeachStep> steps;
};

/// Parse a script. @throws ConfigError naming the file, the step (`steps[i]`), its line and the
/// field for malformed input (unknown keys, non-numbers, NaN, forces over 200 N, torques over
/// 20 N m, durations outside (0, 60] s, a record without a name).
TeachScript load_teach_script(const std::string& path);
TeachScript parse_teach_script(const std::string& text, const std::string& origin);

/// What the session did.
struct TeachResult {
  control::TeachDb db;            ///< the recorded poses
  double duration_s = 0;          ///< cell time of the session
  double max_push_speed_mps = 0;  ///< largest measured tool speed
  std::string faults;             ///< safety faults raised ("none")
};

/// Run `script` on `backend` (needs a Disturbance: the simulated cell). `progress` gets one
/// line per step. @throws Error when the backend has no Disturbance, the core faults (naming
/// the fault and the step) or the guiding skill fails.
TeachResult run_teach(CellBackend& backend, const TeachScript& script,
                      const control::HandGuideConfig& guide,
                      const std::function<void(const std::string&)>& progress = {});

/// HandGuide settings for the backend's arm (static friction compensation: half the model's).
control::HandGuideConfig default_guide_config(const CellBackend& backend);

}  // namespace trackpick::cell
