#pragma once
/// @file The collision model of a part: convex pieces the simulator collides (MuJoCo collides
/// the convex hull of each mesh geom, so a part with recesses needs several). A convex part is
/// its own hull; otherwise the mesh is split by HACD (hierarchical approximate convex
/// decomposition, Mamou & Ghorbel 2009; Debian's libbullet-extras-dev).
#include <string>
#include <vector>

#include "trackpick/model/parts.hpp"

namespace trackpick::parts {

struct DecomposeOptions {
  /// Largest allowed concavity of a piece [m]: how deep a recess a piece may bridge.
  double concavity_m = 0.002;
  /// The part counts as convex when its hull exceeds its volume by less than this fraction.
  double convex_tolerance = 0.02;
  int max_vertices_per_piece = 48;
  int max_pieces = 32;
};

struct Decomposition {
  std::vector<model::PartPiece> pieces;  ///< kMesh pieces, vertices in the part frame
  double mesh_volume_m3 = 0.0;
  double hull_volume_m3 = 0.0;    ///< the whole part's convex hull
  double pieces_volume_m3 = 0.0;  ///< sum over the pieces (overlaps counted twice)
  /// Largest distance of a surface vertex of the part outside every piece [m]: how much of the
  /// part the collision model misses.
  double max_uncovered_m = 0.0;
  std::string method;  ///< "convex hull" or "HACD"
};

/// @pre `mesh` is closed (model::check_closed_mesh). @throws Error naming `what` when no
/// usable decomposition is found.
Decomposition decompose(const model::TriMesh& mesh, const std::string& what,
                        const DecomposeOptions& options = {});

}  // namespace trackpick::parts
