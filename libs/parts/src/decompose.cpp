#include "trackpick/parts/decompose.hpp"

#include <hacdHACD.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "trackpick/common/error.hpp"

namespace trackpick::parts {
namespace {

model::PartPiece mesh_piece(std::vector<Eigen::Vector3d> vertices) {
  model::PartPiece p;
  p.kind = model::PartPiece::Kind::kMesh;
  p.vertices = std::move(vertices);
  return p;
}

// the piece's hull as a triangle mesh (part frame)
model::TriMesh hull_of(const model::PartPiece& piece) {
  model::PartType one;
  one.pieces = {piece};
  return model::part_mesh(one);
}

// keep only the hull's corners: the loader and MuJoCo need no interior points
model::PartPiece hull_piece(const std::vector<Eigen::Vector3d>& points) {
  const model::TriMesh h = hull_of(mesh_piece(points));
  std::vector<Eigen::Vector3d> corners;
  corners.reserve(h.vertices.size());
  for (const auto& v : h.vertices) corners.push_back(v.cast<double>());
  return mesh_piece(std::move(corners));
}

// how far `p` lies outside the convex hull `h` (0 inside): the largest signed distance to the
// planes of its faces
double outside(const model::TriMesh& h, const Eigen::Vector3d& p) {
  double d = -1e9;
  for (const auto& t : h.triangles) {
    const Eigen::Vector3d a = h.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = h.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = h.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (len < 1e-18) continue;
    d = std::max(d, n.dot(p - a) / len);
  }
  return std::max(d, 0.0);
}

}  // namespace

Decomposition decompose(const model::TriMesh& mesh, const std::string& what,
                        const DecomposeOptions& options) {
  Decomposition out;
  out.mesh_volume_m3 = model::mesh_mass_properties(mesh).volume_m3;
  if (out.mesh_volume_m3 <= 0) throw Error(what + ": the mesh encloses no volume");
  std::vector<Eigen::Vector3d> all;
  all.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) all.push_back(v.cast<double>());
  const model::PartPiece whole = hull_piece(all);
  out.hull_volume_m3 = model::mesh_mass_properties(hull_of(whole)).volume_m3;
  if (out.hull_volume_m3 <= out.mesh_volume_m3 * (1.0 + options.convex_tolerance)) {
    out.method = "convex hull";
    out.pieces = {whole};
    out.pieces_volume_m3 = out.hull_volume_m3;
    return out;
  }

  // HACD works on the mesh scaled to a bounding-box diagonal of 2 x scale; the concavity is
  // given in those units
  Eigen::Vector3d lo = all.front(), hi = all.front();
  for (const auto& p : all) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double diag = (hi - lo).norm();
  constexpr double kScale = 1000.0;
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
  points.reserve(all.size());
  for (const auto& p : all) points.emplace_back(p.x(), p.y(), p.z());
  for (const auto& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetScaleFactor(kScale);
  hacd.SetCompacityWeight(0.0001);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(1);
  hacd.SetNVerticesPerCH(static_cast<std::size_t>(options.max_vertices_per_piece));
  hacd.SetConcavity(options.concavity_m / diag * 2.0 * kScale);
  hacd.SetAddExtraDistPoints(true);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(true);
  if (!hacd.Compute())
    throw Error(what + ": the convex decomposition (HACD) failed; simplify or mend the mesh");
  const std::size_t n = hacd.GetNClusters();
  if (n == 0 || n > static_cast<std::size_t>(options.max_pieces))
    throw Error(fmt::format(
        "{}: the convex decomposition gave {} pieces (at most {}): raise the concavity or "
        "simplify the part",
        what, n, options.max_pieces));
  out.method = "HACD";
  for (std::size_t c = 0; c < n; ++c) {
    std::vector<HACD::Vec3<HACD::Real>> cp(hacd.GetNPointsCH(c));
    std::vector<HACD::Vec3<long>> ct(hacd.GetNTrianglesCH(c));
    if (cp.size() < 4 || !hacd.GetCH(c, cp.data(), ct.data())) continue;
    std::vector<Eigen::Vector3d> v;
    for (const auto& p : cp) v.emplace_back(p.X(), p.Y(), p.Z());
    try {
      out.pieces.push_back(hull_piece(v));
    } catch (const Error&) {
      // a flat cluster (one planar patch of the surface) encloses nothing: its neighbours cover it
    }
  }
  if (out.pieces.empty()) throw Error(what + ": the convex decomposition gave no solid piece");
  std::vector<model::TriMesh> hulls;
  for (const auto& p : out.pieces) {
    hulls.push_back(hull_of(p));
    out.pieces_volume_m3 += model::mesh_mass_properties(hulls.back()).volume_m3;
  }
  for (const auto& p : all) {
    double best = 1e9;
    for (const auto& h : hulls) best = std::min(best, outside(h, p));
    out.max_uncovered_m = std::max(out.max_uncovered_m, best);
  }
  return out;
}

}  // namespace trackpick::parts
