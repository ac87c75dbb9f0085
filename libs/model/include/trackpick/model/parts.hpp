#pragma once
/// @file The part types of the cell: data/parts/parts.yaml (the source of truth, extended by
/// `trackpick parts add`) and the meshes beside it. The three thesis parts (§4.1: 225-350 g;
/// Table 4-4: 20-155 mm) are also built in (`design_parts()`, convex primitives); a user's part
/// comes from its own mesh, with convex mesh pieces for collision. Mass properties, stable
/// resting poses with their drop probability, and the check against the gripper and arm.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <string>
#include <vector>

namespace trackpick::model {

/// A convex piece of a part, in the part frame. Box: half extents; cylinder: radius, half
/// length (axis = piece z); hex prism: across-flats/2 as radius, half length (axis = piece z);
/// mesh: the convex hull of `vertices` (piece frame; a convex decomposition's piece).
struct PartPiece {
  enum class Kind { kBox, kCylinder, kHexPrism, kMesh };
  Kind kind = Kind::kBox;
  Eigen::Vector3d size =
      Eigen::Vector3d::Zero();  ///< box: half extents; cyl/hex: (r, half length, 0) [m]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< piece centre in the part frame [m]
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  std::vector<Eigen::Vector3d> vertices;  ///< mesh: hull points in the piece frame [m]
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
  /// Probability of coming to rest in this pose when dropped in a uniformly random orientation
  /// (quasi-static: the solid angle of the hull facets seen from the COM that roll into it);
  /// 0 when not computed.
  double drop_probability = 0.0;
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
  /// Inertia about the COM, part axes [kg m^2]; zero: the simulator derives it from the pieces
  /// (exact for the built-in parts, whose primitives do not overlap; a decomposition's hulls do).
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  /// Rotations about the COM mapping the part's surface onto itself, identity included (1: none;
  /// 0: a continuous symmetry); informative, from the mesh.
  int symmetry_order = 1;
};

/// True when a piece is a mesh hull: the part came from the user's mesh file (written once by
/// `parts add` and never regenerated), not from the built-in primitives.
bool has_mesh_pieces(const PartType& part);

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
/// stable when the COM projects inside it by at least `min_margin_m`), each with its drop
/// probability.
std::vector<StablePose> compute_stable_poses(const PartType& part, double min_margin_m = 0.002);
/// The same for any point set (a mesh's vertices) and centre of mass, in the part frame.
/// `what` names the part in errors. @throws Error when the hull is degenerate (flat or empty).
std::vector<StablePose> compute_stable_poses(const std::vector<Eigen::Vector3d>& points,
                                             const Eigen::Vector3d& com, const std::string& what,
                                             double min_margin_m = 0.002);

/// Volume, centre of mass and inertia of a closed solid mesh at uniform density.
struct MeshMass {
  double volume_m3 = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_per_density = Eigen::Matrix3d::Zero();  ///< about the COM [m^5]
};
/// Mass properties by the divergence theorem over signed tetrahedra (exact for a closed mesh;
/// an inward-oriented mesh is flipped). @pre the mesh is closed (see check_closed_mesh).
MeshMass mesh_mass_properties(const TriMesh& mesh);
/// @throws Error naming `what` when the mesh is open, non-manifold or inconsistently oriented
/// (every edge must be shared by exactly two triangles traversing it in opposite directions),
/// or has degenerate triangles. Vertices are welded within `weld_m` first.
void check_closed_mesh(const TriMesh& mesh, const std::string& what, double weld_m = 1e-7);
/// The mesh with vertices closer than `weld_m` merged and zero-area triangles dropped.
TriMesh weld_vertices(const TriMesh& mesh, double weld_m = 1e-7);

/// Write the parts: <dir>/<name>.stl (binary STL, metres; only for the built-in designs, a
/// user's mesh is left as it is) and <dir>/parts.yaml.
void write_parts(const std::vector<PartType>& parts, const std::string& dir);
/// The YAML list entry of one part (as write_parts writes it, "  - name: ..." lines).
std::string part_yaml_entry(const PartType& part);
/// Read <dir>/parts.yaml (strict). @throws ConfigError naming the field.
std::vector<PartType> load_parts(const std::string& dir);

/// Called by add_part() at each stage ("mesh written", "mesh in place", "parts file in place");
/// a test throws from it to check that a failure leaves the folder as it was.
using StoreFault = std::function<void(const std::string& stage)>;
/// Add `part` to the parts folder `dir`: its mesh as <dir>/<part.mesh_file> (binary STL,
/// metres, part frame) and its entry appended to parts.yaml (the rest of the file, comments
/// included, kept). All or nothing: the files are written beside their targets and renamed into
/// place, the result is loaded back, and on any failure the folder is restored.
/// @throws Error naming the clash (a part of that name or a file of that name exists) or the
/// failure.
void add_part(const std::string& dir, const PartType& part, const TriMesh& mesh,
              const StoreFault& fault = {});
/// Binary STL I/O. @throws Error naming the file.
void write_stl(const TriMesh& mesh, const std::string& path, const std::string& header);
TriMesh read_stl(const std::string& path);

}  // namespace trackpick::model
