// `trackpick parts add|list|show`: the cell's part types, and a user's own part from its mesh
// file (docs/parts.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "command.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/part_check.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/parts/import.hpp"
#include "trackpick/robot/model.hpp"

namespace {

using namespace trackpick;
namespace fs = std::filesystem;

struct DataArgs {
  std::string data;  // the data folder (empty: the cell's)
  std::string dir() const { return data.empty() ? model::default_data_dir() : data; }
  model::CellConfig cell() const {
    const std::string d = dir();
    const fs::path cell_file = fs::path(d) / "cell.yaml";
    if (!fs::exists(cell_file))
      throw Error("--data " + d + ": no cell.yaml (not a trackpick data folder)");
    return model::load_cell_config(cell_file.string(), d);
  }
  std::string parts_dir(const model::CellConfig& c) const {
    return (fs::path(c.data_dir) / c.parts_dir).string();
  }
};

void add_data_option(CLI::App* cmd, DataArgs& a) {
  cmd->add_option("--data", a.data,
                  "data folder (cell.yaml, parts/, grasps.yaml); default: the cell's, as set by "
                  "--data-dir or $TRACKPICK_DATA")
      ->type_name("DIR");
}

model::HandlingLimits limits_of(const model::CellConfig& c) {
  double payload = 0.0;
  if (!c.robot_file.empty())
    payload = robot::load_robot((fs::path(c.data_dir) / c.robot_file).string()).max_payload;
  return model::handling_limits(c, payload);
}

std::string mm3(const Eigen::Vector3d& v) {
  return fmt::format("{:.1f} x {:.1f} x {:.1f} mm", v.x() * 1e3, v.y() * 1e3, v.z() * 1e3);
}

std::string symmetry_text(int order) {
  if (order == 0) return "continuous (a solid of revolution)";
  if (order == 1) return "none";
  return fmt::format("{} rotations onto itself (identity included)", order);
}

// the properties of one part, as `parts show` and `parts add` print them
void print_part(const model::PartType& p, const model::HandlingLimits& limits) {
  std::printf("%s  (mesh %s)\n", p.name.c_str(), p.mesh_file.c_str());
  std::printf("  mass          %.1f g  (density %.0f kg/m^3, volume %.2f cm^3)\n", p.mass_kg * 1e3,
              p.density_kg_m3, p.mass_kg / p.density_kg_m3 * 1e6);
  std::printf("  extent        %s\n", mm3(p.extent).c_str());
  std::printf("  centre of mass (%.2f, %.2f, %.2f) mm, part frame\n", p.com.x() * 1e3,
              p.com.y() * 1e3, p.com.z() * 1e3);
  if (!p.inertia.isZero(0.0)) {
    const Eigen::Matrix3d& I = p.inertia;
    std::printf("  inertia       [%.3e %.3e %.3e; %.3e %.3e %.3e] kg m^2 (xx yy zz; xy xz yz)\n",
                I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
  }
  std::printf("  symmetry      %s\n", model::has_mesh_pieces(p)
                                          ? symmetry_text(p.symmetry_order).c_str()
                                          : "not recorded for the built-in parts");
  int meshes = 0, prims = 0;
  for (const auto& q : p.pieces) (q.kind == model::PartPiece::Kind::kMesh ? meshes : prims)++;
  std::printf("  collision     %d convex mesh piece(s), %d primitive(s)\n", meshes, prims);
  const auto grips = model::pose_grips(p, limits);
  std::printf("  stable poses  %zu\n", p.stable_poses.size());
  std::printf("    %-3s %-5s %-9s %-12s %-10s %-18s %s\n", "#", "class", "drop p", "COM height",
              "margin", "grip widths", "graspable");
  for (std::size_t k = 0; k < p.stable_poses.size(); ++k) {
    const auto& s = p.stable_poses[k];
    const auto& g = grips[k];
    std::printf("    %-3zu %-5d %-9s %6.1f mm    %5.1f mm   %5.1f-%5.1f mm     %s\n", k,
                s.pose_class,
                s.drop_probability > 0 ? fmt::format("{:.3f}", s.drop_probability).c_str() : "-",
                s.com_height_m * 1e3, s.stability_margin_m * 1e3, g.min_width_m * 1e3,
                g.max_width_m * 1e3, g.graspable ? "yes" : "no");
  }
  const auto why = model::handling_problems(p, limits);
  if (why.empty())
    std::printf("  handling      within the arm's payload and the gripper's %.0f-%.0f mm\n",
                limits.min_grip_m * 1e3, limits.max_grip_m * 1e3);
  for (const auto& w : why) std::printf("  NOT HANDLED   %s\n", w.c_str());
}

struct AddArgs {
  std::string file, units, name;
  std::optional<double> density, mass;
  bool dry_run = false;
};

void parts_add(const AddArgs& a, const DataArgs& d) {
  const model::CellConfig cell = d.cell();
  parts::ImportOptions o;
  o.units = perception::parse_units(a.units);
  o.density_kg_m3 = a.density;
  o.mass_kg = a.mass;
  o.name = a.name;
  parts::ImportedPart imp = parts::import_part(a.file, o);
  const model::HandlingLimits limits = limits_of(cell);
  parts::check_handling(imp, limits);
  const std::string dir = d.parts_dir(cell);
  const auto& c = imp.collision;
  print_part(imp.part, limits);
  std::printf(
      "  collision     %s: %zu piece(s), %.1f %% of the part's volume (its hull %.1f %%), "
      "surface within %.2f mm\n",
      c.method.c_str(), c.pieces.size(), 100.0 * c.pieces_volume_m3 / c.mesh_volume_m3,
      100.0 * c.hull_volume_m3 / c.mesh_volume_m3, c.max_uncovered_m * 1e3);
  for (const auto& n : imp.notes) std::printf("  note          %s\n", n.c_str());
  if (a.dry_run) {
    std::printf("dry run: nothing written to %s\n", dir.c_str());
    return;
  }
  model::add_part(dir, imp.part, imp.mesh);
  std::printf("added '%s' to %s (%s, parts.yaml)\n", imp.part.name.c_str(), dir.c_str(),
              imp.part.mesh_file.c_str());
}

void parts_list(const DataArgs& d) {
  const model::CellConfig cell = d.cell();
  const model::HandlingLimits limits = limits_of(cell);
  const auto parts = model::load_parts(d.parts_dir(cell));
  std::printf("%-16s %9s  %-26s %6s %8s %7s  %s\n", "name", "mass", "extent", "poses", "classes",
              "pieces", "handled");
  for (const auto& p : parts) {
    int classes = 0;
    for (const auto& s : p.stable_poses) classes = std::max(classes, s.pose_class + 1);
    std::printf("%-16s %7.1f g  %-26s %6zu %8d %7zu  %s\n", p.name.c_str(), p.mass_kg * 1e3,
                mm3(p.extent).c_str(), p.stable_poses.size(), classes, p.pieces.size(),
                model::handling_problems(p, limits).empty() ? "yes" : "NO (parts show NAME)");
  }
}

void parts_show(const std::string& name, const DataArgs& d) {
  const model::CellConfig cell = d.cell();
  const auto parts = model::load_parts(d.parts_dir(cell));
  std::string names;
  for (const auto& p : parts) {
    if (p.name == name) {
      print_part(p, limits_of(cell));
      const fs::path grasps = fs::path(cell.data_dir) / "grasps.yaml";
      if (fs::exists(grasps)) {
        const auto db = grasp::OperationDb::load(grasps.string());
        int taught = 0;
        for (std::size_t k = 0; k < p.stable_poses.size(); ++k)
          taught += db.find(p.name, static_cast<int>(k)) != nullptr;
        std::printf("  grasps        %d of %zu stable poses in %s\n", taught, p.stable_poses.size(),
                    grasps.string().c_str());
      }
      return;
    }
    names += (names.empty() ? "" : ", ") + p.name;
  }
  throw Error("parts show: no part '" + name + "' (the parts are " + names + ")");
}

const trackpick::app::CommandRegistrar reg(45, [](CLI::App& root) {
  auto* grp = trackpick::app::group(root, "parts", "the cell's part types; add your own part");
  static DataArgs data;
  {
    static AddArgs a;
    auto* add =
        grp->add_subcommand("add", "add a part from its mesh file (STL, PLY, OBJ) to the cell");
    add->add_option("FILE", a.file, "the part's mesh: one closed solid")
        ->required()
        ->check(CLI::ExistingFile);
    add->add_option("--units", a.units, "length unit of the file: mm | m")
        ->required()
        ->check(CLI::IsMember({"mm", "m"}));
    auto* density =
        add->add_option("--density", a.density, "material density [kg/m^3] (default 2700)");
    auto* mass = add->add_option("--mass", a.mass, "the part's mass [kg] (density follows)");
    density->excludes(mass);
    add->add_option("--name", a.name, "part type name (default: the file's name)");
    add->add_flag("--dry-run", a.dry_run, "analyse and print, write nothing");
    add_data_option(add, data);
    add->footer(
        "Examples:\n"
        "  trackpick parts add bracket_v2.stl --units mm --density 7850\n"
        "  trackpick parts add cover.obj --units mm --mass 0.31 --name cover --data my_cell\n"
        "  trackpick parts add pin.ply --units m --dry-run\n"
        "Writes DATA/parts/NAME.stl (metres, part frame) and its parts.yaml entry; a part the "
        "gripper or the arm cannot handle is refused with the reason.");
    add->callback([] {
      // the options live on between parses (the CLI tests parse several command lines)
      const AddArgs args = std::exchange(a, AddArgs{});
      parts_add(args, std::exchange(data, DataArgs{}));
    });
  }
  {
    auto* list = grp->add_subcommand("list", "the cell's part types");
    add_data_option(list, data);
    list->footer(
        "Examples:\n"
        "  trackpick parts list\n"
        "  trackpick parts list --data my_cell");
    list->callback([] { parts_list(std::exchange(data, DataArgs{})); });
  }
  {
    static std::string name;
    auto* show = grp->add_subcommand("show", "one part's properties and stable poses");
    show->add_option("NAME", name, "part type name")->required();
    add_data_option(show, data);
    show->footer(
        "Examples:\n"
        "  trackpick parts show bracket\n"
        "  trackpick parts show cover --data my_cell");
    show->callback([] { parts_show(name, std::exchange(data, DataArgs{})); });
  }
});

}  // namespace
