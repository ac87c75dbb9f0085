#include "trackpick/parts/import.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/stable_poses.hpp"

namespace trackpick::parts {
namespace {

// the loader's density range (model::load_parts): foams to tungsten
constexpr double kMinDensity = 100.0, kMaxDensity = 20000.0;

perception::TriangleMesh to_perception(const model::TriMesh& m) {
  perception::TriangleMesh p;
  p.vertices = m.vertices;
  p.triangles = m.triangles;
  return p;
}

// a colour of its own for each name (hue from the name's hash), saturated enough to tell from
// the grey belt
Eigen::Vector3f name_colour(const std::string& name) {
  std::uint32_t h = 2166136261u;
  for (unsigned char c : name) h = (h ^ c) * 16777619u;
  const float hue = static_cast<float>(h % 360u) / 60.0f;
  const float x = 1.0f - std::abs(std::fmod(hue, 2.0f) - 1.0f);
  Eigen::Vector3f rgb;
  switch (static_cast<int>(hue)) {
    case 0:
      rgb = {1, x, 0};
      break;
    case 1:
      rgb = {x, 1, 0};
      break;
    case 2:
      rgb = {0, 1, x};
      break;
    case 3:
      rgb = {0, x, 1};
      break;
    case 4:
      rgb = {x, 0, 1};
      break;
    default:
      rgb = {1, 0, x};
      break;
  }
  return Eigen::Vector3f::Constant(0.15f) + 0.8f * rgb;
}

}  // namespace

void check_part_name(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 40 &&
                  std::islower(static_cast<unsigned char>(name[0])) &&
                  std::all_of(name.begin(), name.end(), [](char c) {
                    return std::islower(static_cast<unsigned char>(c)) ||
                           std::isdigit(static_cast<unsigned char>(c)) || c == '_' || c == '-';
                  });
  if (!ok)
    throw Error("part name '" + name +
                "': use 1-40 characters of a-z, 0-9, '_' and '-', starting with a letter");
}

std::string name_from_file(const std::string& path) {
  std::string s = std::filesystem::path(path).stem().string();
  for (char& c : s) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
  }
  if (s.size() > 40) s.resize(40);
  if (s.empty() || !std::islower(static_cast<unsigned char>(s[0]))) s = "part_" + s;
  return s.substr(0, 40);
}

ImportedPart import_part(const std::string& file, const ImportOptions& options) {
  if (!std::filesystem::is_regular_file(file)) throw Error(file + ": no such file");
  const perception::TriangleMesh m = perception::load_mesh(file, options.units);
  model::TriMesh mesh;
  mesh.vertices = m.vertices;
  mesh.triangles = m.triangles;
  return import_mesh(mesh, options.name.empty() ? name_from_file(file) : options.name, file,
                     options);
}

ImportedPart import_mesh(const model::TriMesh& input, const std::string& name,
                         const std::string& what, const ImportOptions& options) {
  check_part_name(name);
  ImportedPart out;
  model::check_closed_mesh(input, what);
  out.mesh = model::weld_vertices(input);
  // the part frame: origin on the bottom face, in the middle of the footprint
  Eigen::Vector3f lo = out.mesh.vertices.front(), hi = lo;
  for (const auto& v : out.mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Eigen::Vector3f shift(-0.5f * (lo.x() + hi.x()), -0.5f * (lo.y() + hi.y()), -lo.z());
  for (auto& v : out.mesh.vertices) v += shift;
  const model::MeshMass mm = model::mesh_mass_properties(out.mesh);
  out.volume_m3 = mm.volume_m3;
  if (!(mm.volume_m3 > 1e-9))
    throw Error(
        fmt::format("{}: the mesh encloses {:.3g} mm^3, no solid part", what, mm.volume_m3 * 1e9));

  model::PartType& p = out.part;
  p.name = name;
  p.mesh_file = name + ".stl";
  if (options.mass_kg && options.density_kg_m3)
    throw Error(what + ": give either a density or a mass, not both");
  if (options.mass_kg) {
    if (!(*options.mass_kg > 0.0)) throw Error(fmt::format("{}: mass must be > 0 kg", what));
    p.density_kg_m3 = *options.mass_kg / mm.volume_m3;
    if (p.density_kg_m3 < kMinDensity || p.density_kg_m3 > kMaxDensity)
      throw Error(fmt::format(
          "{}: a mass of {:.4g} kg in {:.4g} cm^3 is a density of {:.0f} kg/m^3, outside "
          "[{:.0f}, {:.0f}]: check the mass and --units",
          what, *options.mass_kg, mm.volume_m3 * 1e6, p.density_kg_m3, kMinDensity, kMaxDensity));
  } else if (options.density_kg_m3) {
    p.density_kg_m3 = *options.density_kg_m3;
    if (!(p.density_kg_m3 >= kMinDensity && p.density_kg_m3 <= kMaxDensity))
      throw Error(fmt::format("{}: density {:.4g} kg/m^3 is outside [{:.0f}, {:.0f}]", what,
                              p.density_kg_m3, kMinDensity, kMaxDensity));
  } else {
    p.density_kg_m3 = kDefaultDensity;
    out.notes.push_back(fmt::format(
        "density assumed {:.0f} kg/m^3 (aluminium): give --density or --mass", kDefaultDensity));
  }
  p.mass_kg = p.density_kg_m3 * mm.volume_m3;
  p.com = mm.com;
  p.inertia = p.density_kg_m3 * mm.inertia_per_density;
  p.extent = (hi - lo).cast<double>();
  p.rgb = name_colour(name);

  std::vector<Eigen::Vector3d> pts;
  pts.reserve(out.mesh.vertices.size());
  for (const auto& v : out.mesh.vertices) pts.push_back(v.cast<double>());
  p.stable_poses = model::compute_stable_poses(pts, p.com, what);
  if (p.stable_poses.empty())
    throw Error(what + ": no stable resting pose (every hull face tips over)");

  const perception::Symmetry sym = perception::find_symmetries(to_perception(out.mesh));
  p.symmetry_order = sym.continuous ? 0 : static_cast<int>(sym.discrete.size());

  out.collision = decompose(out.mesh, what, options.decompose);
  p.pieces = out.collision.pieces;
  return out;
}

void check_handling(ImportedPart& imported, const model::HandlingLimits& limits) {
  const auto why = model::handling_problems(imported.part, limits);
  if (!why.empty()) {
    std::string text;
    for (const auto& w : why) text += (text.empty() ? "" : "; ") + w;
    throw Error("part '" + imported.part.name + "' cannot be handled by this cell: " + text);
  }
  const auto grips = model::pose_grips(imported.part, limits);
  for (std::size_t k = 0; k < grips.size(); ++k)
    if (!grips[k].graspable)
      imported.notes.push_back(fmt::format(
          "stable pose {} ({:.0f} % of drops): no grip width in {:.0f}-{:.0f} mm, the cell "
          "cannot pick the part resting so",
          k, 100.0 * imported.part.stable_poses[k].drop_probability, limits.min_grip_m * 1e3,
          limits.max_grip_m * 1e3));
}

}  // namespace trackpick::parts
