#pragma once
/// @file The three industrial parts (thesis §4.1: 225-350 g; sizes within the gripper's
/// 20-155 mm, Table 4-4): their construction from convex pieces, the STL meshes written to
/// data/parts/, mass properties, and stable resting poses. The generator is the one source of
/// the parts; the simulator and perception read what it wrote (parts.yaml + *.stl).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace trackpick::model {

/// A convex piece of a part, in the part frame. Box: half extents; cylinder: radius, half
/// length (axis = piece z); hex prism: across-flats/2 as radius, half length (axis = piece z).
struct PartPiece {
  enum class Kind { kBox, kCylinder, kHexPrism };
  Kind kind = Kind::kBox;
  Eigen::Vector3d size =
      Eigen::Vector3d::Zero();  ///< box: half extents; cyl/hex: (r, half length, 0) [m]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< piece centre in the part frame [m]
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

/// A stable resting pose: the part lies on a plane with `R_rest_part` (z up in the rest frame,
/// plane at z = 0) and its frame origin at height `origin_height_m`.
struct StablePose {
  Eigen::Quaterniond R_rest_part = Eigen::Quaterniond::Identity();
  double origin_height_m = 0.0;     ///< part origin above the plane [m]
  double com_height_m = 0.0;        ///< centre of mass above the plane [m]
  double support_area_m2 = 0.0;     ///< area of the contact facet [m^2]
  double stability_margin_m = 0.0;  ///< distance of the COM projection to the facet border [m]
  int pose_class = 0;               ///< poses equal up to the part's symmetry share a class
};

/// One part type.
struct PartType {
  std::string name;       ///< e.g. "bracket"
  std::string mesh_file;  ///< STL file name inside the parts directory
  double density_kg_m3 = 0.0;
  std::vector<PartPiece> pieces;
  double mass_kg = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();            ///< in the part frame [m]
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();         ///< bounding box size [m]
  Eigen::Vector3f rgb = Eigen::Vector3f(0.7f, 0.7f, 0.7f);  ///< colour for rendering
  std::vector<StablePose> stable_poses;
};

/// A triangle mesh (vertices [m], triangles as vertex indices).
struct TriMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// The built-in part designs (geometry and material; mass and stable poses filled in).
std::vector<PartType> design_parts();
/// Triangle mesh of a part (union of its pieces' surfaces), in the part frame.
TriMesh part_mesh(const PartType& part, int cylinder_segments = 64);
/// Mass [kg] and centre of mass of the pieces (pieces must not overlap).
void compute_mass_properties(PartType& part);
/// Stable poses from the convex hull of the part and its COM (quasi-static: a hull facet is
/// stable when the COM projects inside it by at least `min_margin_m`).
std::vector<StablePose> compute_stable_poses(const PartType& part, double min_margin_m = 0.002);

/// Write the parts: <dir>/<name>.stl (binary STL, metres) and <dir>/parts.yaml.
void write_parts(const std::vector<PartType>& parts, const std::string& dir);
/// Read <dir>/parts.yaml (strict). @throws ConfigError naming the field.
std::vector<PartType> load_parts(const std::string& dir);
/// Binary STL I/O. @throws Error naming the file.
void write_stl(const TriMesh& mesh, const std::string& path, const std::string& header);
TriMesh read_stl(const std::string& path);

}  // namespace trackpick::model
