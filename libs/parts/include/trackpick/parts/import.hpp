#pragma once
/// @file A user's part from its mesh file: `trackpick parts add` (docs/parts.md). The mesh
/// (STL, PLY, OBJ, read by assimp) must be one closed solid; it is scaled to metres and moved
/// into the part frame (origin on the bottom face, in the middle of the footprint; the file's
/// axes kept). From it: volume, mass, centre of mass and inertia; the stable poses with the
/// probability of each under a random drop; the rotational symmetry; the convex pieces the
/// simulator collides. The part is then checked against what the cell can handle.
#include <optional>
#include <string>
#include <vector>

#include "trackpick/model/part_check.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/parts/decompose.hpp"
#include "trackpick/perception/mesh.hpp"

namespace trackpick::parts {

struct ImportOptions {
  perception::MeshUnits units = perception::MeshUnits::millimetres;
  std::optional<double> density_kg_m3;  ///< the material; or
  std::optional<double> mass_kg;        ///< the part's weighed mass (density follows)
  std::string name;                     ///< empty: the file's stem
  DecomposeOptions decompose;
};

/// Aluminium [kg/m^3], assumed when neither a density nor a mass is given (as for the built-in
/// parts).
inline constexpr double kDefaultDensity = 2700.0;

struct ImportedPart {
  model::PartType part;  ///< ready for model::add_part (mesh_file = <name>.stl)
  model::TriMesh mesh;   ///< welded, metres, part frame
  double volume_m3 = 0.0;
  Decomposition collision;
  std::vector<std::string> notes;  ///< assumptions made (density), warnings (ungraspable poses)
};

/// A part name: 1-40 characters of a-z, 0-9, '_' and '-', starting with a letter.
/// @throws Error naming the name otherwise.
void check_part_name(const std::string& name);
/// The file's stem made into a part name (lower case, other characters as '_').
std::string name_from_file(const std::string& path);

/// Read and analyse the mesh. @throws Error naming the file and the problem (unreadable, open or
/// non-manifold, wrong units, density or mass out of range).
ImportedPart import_part(const std::string& file, const ImportOptions& options);

/// The same from a mesh in memory (metres, any frame); `what` names it in errors.
ImportedPart import_mesh(const model::TriMesh& mesh, const std::string& name,
                         const std::string& what, const ImportOptions& options);

/// @throws Error "NAME cannot be handled by this cell: REASON; REASON" when
/// model::handling_problems finds any; notes the poses the gripper cannot grasp.
void check_handling(ImportedPart& imported, const model::HandlingLimits& limits);

}  // namespace trackpick::parts
