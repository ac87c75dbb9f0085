#pragma once
// MJCF generation for the cell (internal).
#include <optional>
#include <string>
#include <vector>

#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/sim/arm_description.hpp"

namespace trackpick::sim {

/// Mesh bytes to be placed in the VFS under `name`.
struct VfsFile {
  std::string name;
  std::string bytes;
};

struct MjcfOutput {
  std::string xml;
  std::vector<VfsFile> files;            // generated meshes (collision pieces)
  std::vector<std::string> disk_meshes;  // part visual STL files to add from the parts dir
  model::GripperGeometry gripper;
  int pool_size = 0;
  std::vector<int> pool_types;  // part type per pool slot
};

MjcfOutput build_mjcf(const model::CellConfig& cfg, const std::vector<model::PartType>& parts,
                      const std::optional<ArmDescription>& arm);

/// Parking position of pool slot i (out of every camera's view, touching nothing).
Eigen::Vector3d park_position(int slot);

}  // namespace trackpick::sim
