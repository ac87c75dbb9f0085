// `trackpick parts add|list|show`: the cell's part types, and a user's own part from its mesh
// file (docs/parts.md).
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "command.hpp"
#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/grasp_reach.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/part_check.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/parts/grasp_gen.hpp"
#include "trackpick/parts/import.hpp"
#include "trackpick/robot/model.hpp"
#include "trackpick/sim/grasp_trial.hpp"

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

// ---- grasp generation (docs/parts.md): candidates from the geometry, each pose's best tried in
// the simulator, the first that holds kept in DATA/grasps.yaml

std::string grasps_file(const model::CellConfig& c) {
  return (fs::path(c.data_dir) / "grasps.yaml").string();
}

std::string read_text(const std::string& path) {
  if (!fs::exists(path)) return {};
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// the pads' centre below the flange on the cell's arm (the carrier's default without one)
double tool_depth(const model::CellConfig& c) {
  if (c.robot_file.empty()) return model::GripperGeometry{}.tcp;
  const Pose T = robot::load_robot((fs::path(c.data_dir) / c.robot_file).string()).T_flange_tool;
  return (T.rotation().transpose() * T.translation()).z();
}

hal::GripperMode hal_mode_of(grasp::GraspMode m) {
  switch (m) {
    case grasp::GraspMode::pinch:
      return hal::GripperMode::kPinch;
    case grasp::GraspMode::wide:
      return hal::GripperMode::kWide;
    case grasp::GraspMode::scissor:
      return hal::GripperMode::kScissor;
    case grasp::GraspMode::basic:
      break;
  }
  return hal::GripperMode::kBasic;
}

struct GraspRun {
  std::vector<parts::PoseGrasp> poses;
  std::vector<grasp::Grasp> chosen;  // the generated grasps to keep
  std::string missing;               // missing_grasps_report
  bool any = false;                  // some pose has a grasp (taught or generated)
};

// the arm's reach check where the static job picks, for a cell with a robot file (none without)
std::unique_ptr<cell::GraspReachCheck> reach_check(const model::CellConfig& c) {
  if (c.robot_file.empty()) return nullptr;
  const robot::RobotModel m = robot::load_robot((fs::path(c.data_dir) / c.robot_file).string());
  cell::SequenceConfig seq =
      cell::load_sequence_config((fs::path(c.data_dir) / "cell.yaml").string(), c);
  cell::load_cell_settings(c).sequence.apply(seq);
  return std::make_unique<cell::GraspReachCheck>(m, seq, c,
                                                 cell::static_placements(c, m.T_world_base));
}

// generate and check the grasps of `part` (its mesh `mesh`); `sim_cell`: a cell whose data folder
// holds the part (the trial's world loads it from there); `arm_cell`: the cell whose arm must
// reach the grasps; `db`: the grasps known (taught ones win)
GraspRun generate_and_check(const model::PartType& part, const model::TriMesh& mesh,
                            const model::CellConfig& sim_cell, const model::CellConfig& arm_cell,
                            double depth, const grasp::OperationDb& db, int max_trials) {
  parts::GraspGenOptions o;
  o.gripper = sim_cell.gripper;
  // a heavy part is squeezed harder: its weight held twice over by the pads' friction
  o.force_n = model::grip_force_n(part, limits_of(arm_cell), o.force_n);
  o.geometry.tcp = depth;
  const std::unique_ptr<cell::GraspReachCheck> reach = reach_check(arm_cell);
  if (reach) {
    o.reach = [&](const grasp::Grasp& g, std::string* why) {
      const cell::GraspReach r = reach->check(part, g);
      if (why) *why = r.why;
      return r.fraction();
    };
  }
  const auto candidates = parts::generate_grasps(part, mesh, o);
  model::CellConfig cell = sim_cell;
  cell.robot_file.clear();
  cell.carrier.tool_depth_m = depth;
  const parts::GraspTrial trial = [&](const grasp::Grasp& g) {
    sim::TrialGrasp t;
    t.part_type = part.name;
    t.stable_pose = g.stable_pose;
    t.T_part_tool = g.T_part_tool;
    t.mode = hal_mode_of(g.mode);
    t.opening_m = g.opening_m;
    t.force_n = g.force_n;
    t.approach_m = g.approach_m;
    const sim::TrialResult r = sim::run_grasp_trial(cell, t);
    parts::TrialVerdict v;
    v.held = r.held;
    v.why = r.why;
    v.facts = fmt::format("slip {:.1f} mm {:.1f} deg, {:.0f} m/s^2", r.slip_m * 1e3,
                          r.turn_rad * 180 / M_PI, r.peak_accel);
    return v;
  };
  const auto taught = [&](int k) {
    const grasp::Grasp* g = db.find(part.name, k);
    return g && !g->generated;
  };
  GraspRun out;
  out.poses = parts::check_grasps(candidates, trial, taught, max_trials);
  for (const auto& pg : out.poses) {
    out.any |= pg.taught || pg.found;
    if (pg.found) out.chosen.push_back(pg.chosen.grasp);
  }
  out.missing = parts::missing_grasps_report(part.name, out.poses);
  std::printf(
      "  grasps        generated per stable pose, each checked in the simulator (close, "
      "lift, shake)\n");
  std::printf("    %-3s %-8s %-7s %-9s %-9s %-10s %-7s %-6s %-6s %s\n", "#", "mode", "yaw", "width",
              "open", "COM off", "score", "reach", "trials", "simulated");
  for (const auto& pg : out.poses) {
    if (pg.taught) {
      std::printf("    %-3d taught grasp (kept)\n", pg.stable_pose);
    } else if (pg.found) {
      const auto& c = pg.chosen;
      std::printf(
          "    %-3d %-8s %5.0f   %5.1f mm  %5.1f mm  %5.1f mm   %5.2f   %3.0f %%  %-6d held: "
          "%s%s\n",
          pg.stable_pose, grasp::to_string(c.grasp.mode), c.yaw_deg, c.width_m * 1e3,
          c.grasp.opening_m * 1e3, c.com_offset_m * 1e3, c.score, 100.0 * c.reach, pg.trials,
          pg.verdict.facts.c_str(), c.grasp.symmetry_order == 2 ? ", also turned 180" : "");
      if (c.reach < 1.0)
        std::printf("        the arm misses it at some placements, e.g. %s\n", c.reach_why.c_str());
    } else {
      std::printf("    %-3d NONE     %s\n", pg.stable_pose, pg.why_none.c_str());
    }
  }
  return out;
}

// the share of drops that land in a pose without a grasp
double ungraspable_share(const model::PartType& p, const GraspRun& g) {
  double s = 0.0;
  for (const auto& pg : g.poses)
    if (!pg.taught && !pg.found)
      s += p.stable_poses[static_cast<std::size_t>(pg.stable_pose)].drop_probability;
  return s;
}

// writes `text` beside `path` (renamed into place by commit_text)
std::string stage_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".new" + std::to_string(::getpid());
  std::ofstream out(tmp, std::ios::binary);
  out << text;
  out.close();
  if (!out) {
    fs::remove(tmp);
    throw Error("cannot write " + tmp);
  }
  return tmp;
}

void commit_text(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp);
    throw Error("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

struct AddArgs {
  std::string file, units, name;
  std::optional<double> density, mass;
  bool dry_run = false;
  bool no_grasps = false;
  int trials = 4;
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
  // a name or file clash refused before the simulated trials (add_part checks again)
  for (const auto& p : model::load_parts(dir))
    if (p.name == imp.part.name)
      throw Error("parts: " + (fs::path(dir) / "parts.yaml").string() +
                  " already has a part named '" + p.name + "'");
  if (fs::exists(fs::path(dir) / imp.part.mesh_file))
    throw Error("parts: " + (fs::path(dir) / imp.part.mesh_file).string() + " exists already");
  // grasps: the part alone in a scratch data folder for the simulated trials
  const std::string gfile = grasps_file(cell);
  const std::string old_text = read_text(gfile);
  std::string new_text;
  if (!a.no_grasps) {
    const grasp::OperationDb db =
        old_text.empty() ? grasp::OperationDb{} : grasp::OperationDb::parse(old_text, gfile);
    const fs::path scratch = fs::temp_directory_path() / ("trackpick_grasps_" + imp.part.name +
                                                          "_" + std::to_string(::getpid()));
    fs::remove_all(scratch);
    fs::create_directories(scratch / "parts");
    GraspRun g;
    try {
      model::write_parts({imp.part}, (scratch / "parts").string());
      model::write_stl(imp.mesh, (scratch / "parts" / imp.part.mesh_file).string(),
                       "trackpick part " + imp.part.name + " [m]");
      model::CellConfig sim_cell = cell;
      const double depth = tool_depth(cell);
      sim_cell.data_dir = scratch.string();
      sim_cell.parts_dir = "parts";
      g = generate_and_check(imp.part, imp.mesh, sim_cell, cell, depth, db, a.trials);
    } catch (...) {
      fs::remove_all(scratch);
      throw;
    }
    fs::remove_all(scratch);
    if (!g.any)
      throw Error("part '" + imp.part.name + "' cannot be grasped by this cell: " + g.missing);
    if (!g.missing.empty())
      std::printf("  note          %s: %.1f %% of drops land in a pose without a grasp\n",
                  g.missing.c_str(), 100.0 * ungraspable_share(imp.part, g));
    new_text = grasp::with_generated_grasps(old_text, gfile, imp.part.name, g.chosen);
  }
  if (a.dry_run) {
    std::printf("dry run: nothing written to %s\n", dir.c_str());
    return;
  }
  // all or nothing: the grasps file staged beside its target, the part added (itself all or
  // nothing), then the grasps renamed into place
  const std::string staged = a.no_grasps ? std::string() : stage_text(gfile, new_text);
  try {
    model::add_part(dir, imp.part, imp.mesh);
  } catch (...) {
    if (!staged.empty()) fs::remove(staged);
    throw;
  }
  if (!staged.empty()) commit_text(staged, gfile);
  std::printf("added '%s' to %s (%s, parts.yaml%s)\n", imp.part.name.c_str(), dir.c_str(),
              imp.part.mesh_file.c_str(), a.no_grasps ? "" : ", grasps.yaml");
}

struct GraspArgs {
  std::string name;
  bool dry_run = false;
  int trials = 4;
};

// `parts grasps NAME`: generate and check again, replacing NAME's generated grasps
void parts_grasps(const GraspArgs& a, const DataArgs& d) {
  const model::CellConfig cell = d.cell();
  const std::string dir = d.parts_dir(cell);
  const auto parts = model::load_parts(dir);
  const model::PartType* part = nullptr;
  std::string names;
  for (const auto& p : parts) {
    if (p.name == a.name) part = &p;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  if (!part) throw Error("parts grasps: no part '" + a.name + "' (the parts are " + names + ")");
  const model::TriMesh mesh = model::read_stl((fs::path(dir) / part->mesh_file).string());
  const std::string gfile = grasps_file(cell);
  const std::string old_text = read_text(gfile);
  const grasp::OperationDb db =
      old_text.empty() ? grasp::OperationDb{} : grasp::OperationDb::parse(old_text, gfile);
  std::printf("%s  (%zu stable poses)\n", part->name.c_str(), part->stable_poses.size());
  const GraspRun g = generate_and_check(*part, mesh, cell, cell, tool_depth(cell), db, a.trials);
  if (!g.missing.empty())
    std::printf("  note          %s: %.1f %% of drops land in a pose without a grasp\n",
                g.missing.c_str(), 100.0 * ungraspable_share(*part, g));
  const std::string text = grasp::with_generated_grasps(old_text, gfile, part->name, g.chosen);
  if (a.dry_run) {
    std::printf("dry run: nothing written to %s\n", gfile.c_str());
    return;
  }
  commit_text(stage_text(gfile, text), gfile);
  std::printf("wrote %zu generated grasp(s) of '%s' to %s\n", g.chosen.size(), part->name.c_str(),
              gfile.c_str());
  if (!g.any) throw Error("part '" + part->name + "' cannot be grasped by this cell: " + g.missing);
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
        // where the arm reaches each where the static job picks
        const std::unique_ptr<cell::GraspReachCheck> reach = reach_check(cell);
        for (std::size_t k = 0; reach && k < p.stable_poses.size(); ++k) {
          const grasp::Grasp* g = db.find(p.name, static_cast<int>(k));
          if (!g) continue;
          const cell::GraspReach r = reach->check(p, *g);
          std::printf("    %-3zu %-8s %-9s reached in %d of %d placements%s%s\n", k,
                      grasp::to_string(g->mode), g->generated ? "generated" : "taught", r.reached,
                      r.placements, r.why.empty() ? "" : "; first miss ", r.why.c_str());
        }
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
    add->add_flag("--no-grasps", a.no_grasps,
                  "add the part without generating its grasps (see parts grasps)");
    add->add_option("--trials", a.trials,
                    "simulated grasps tried per stable pose before giving up (default 4)")
        ->check(CLI::Range(1, 20));
    add_data_option(add, data);
    add->footer(
        "Examples:\n"
        "  trackpick parts add bracket_v2.stl --units mm --density 7850\n"
        "  trackpick parts add cover.obj --units mm --mass 0.31 --name cover --data my_cell\n"
        "  trackpick parts add pin.ply --units m --dry-run\n"
        "Writes DATA/parts/NAME.stl (metres, part frame) and its parts.yaml entry, and the grasps "
        "generated per stable pose (each checked in the simulator) into DATA/grasps.yaml; a part "
        "the gripper or the arm cannot handle, or cannot grasp in any pose, is refused with the "
        "reason.");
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
  {
    static GraspArgs a;
    auto* gr = grp->add_subcommand(
        "grasps", "generate a part's grasps again (each checked in the simulator)");
    gr->add_option("NAME", a.name, "part type name")->required();
    gr->add_flag("--dry-run", a.dry_run, "generate, check and print, write nothing");
    gr->add_option("--trials", a.trials,
                   "simulated grasps tried per stable pose before giving up (default 4)")
        ->check(CLI::Range(1, 20));
    add_data_option(gr, data);
    gr->footer(
        "Examples:\n"
        "  trackpick parts grasps cover\n"
        "  trackpick parts grasps cover --data my_cell --dry-run\n"
        "Replaces NAME's generated grasps in DATA/grasps.yaml; a taught grasp (an entry without "
        "`source: generated`) of a stable pose is kept and nothing is generated for that pose.");
    gr->callback([] {
      const GraspArgs args = std::exchange(a, GraspArgs{});
      parts_grasps(args, std::exchange(data, DataArgs{}));
    });
  }
});

}  // namespace
