// Pick-and-place sweep of the simulated cell: every part type in every stable pose (or the ones
// asked for) across the feeder's lateral range and a grid of yaws, picked from the stopped belt at
// the light sensor with the TRUE part pose (no recognition), placed on the type's platform.
// Prints one line per case and a table of success per (type, pose). No asserts: it finds the
// (lateral, yaw) corners the 2-yaw pick/place test does not visit.
//
//   build/bin/pick_sweep [--types bracket,hub] [--poses 3] [--laterals -0.05,0,0.05] [--yaws 8]
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include "sim_test_cell.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/simcell/sim_backend.hpp"

using namespace trackpick;
using namespace trackpick::cell;

namespace {

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

std::vector<std::string> parse_names(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(item);
  return v;
}

struct Cell {
  std::unique_ptr<simcell::SimBackend> b;
  std::unique_ptr<PickPlace> pp;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pick-and-place sweep over lateral offsets and yaws (true poses)"};
  std::string types_s, poses_s, laterals_s = "-0.05,0,0.05";
  int yaws = 6;
  bool show_collisions = false;
  std::string grasps = model::default_data_dir() + "/grasps.yaml";
  app.add_option("--types", types_s, "part types (default all)");
  app.add_option("--poses", poses_s, "stable pose indices (default all)");
  app.add_option("--laterals", laterals_s, "lateral offsets from the belt centre [m]");
  app.add_option("--yaws", yaws, "yaws per (pose, lateral), evenly in [-pi, pi)")
      ->check(CLI::Range(1, 64));
  app.add_flag("--collisions", show_collisions, "list every arm contact");
  app.add_option("--grasps", grasps, "operation database");
  CLI11_PARSE(app, argc, argv);

  const model::CellConfig cell = test::quiet_cell();
  const grasp::OperationDb db = grasp::OperationDb::load(grasps);
  const SequenceConfig seq = load_sequence_config(test::cell_file(), cell);
  Cell c;
  auto fresh = [&] {
    c.pp.reset();
    c.b = std::make_unique<simcell::SimBackend>(cell, test::options());
    c.pp = std::make_unique<PickPlace>(*c.b, db, seq, c.b->cell_config(),
                                       part_stable_up(c.b->cell_config()));
    std::string why;
    if (!c.pp->go_initial(&why)) {
      std::fprintf(stderr, "cannot reach the initial point: %s\n", why.c_str());
      std::exit(1);
    }
  };
  fresh();
  const std::vector<double> laterals = parse_list(laterals_s);
  const std::vector<std::string> want_types = parse_names(types_s);
  const std::vector<double> want_poses = parse_list(poses_s);
  std::map<std::string, std::pair<int, int>> table;  // "type pose" -> (ok, total)
  int ok_all = 0, total_all = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::vector<model::PartType> part_types =
      c.b->world().part_types();  // a copy: fresh() replaces the world
  for (const auto& pt : part_types) {
    if (!want_types.empty() &&
        std::find(want_types.begin(), want_types.end(), pt.name) == want_types.end())
      continue;
    for (int pose = 0; pose < static_cast<int>(pt.stable_poses.size()); ++pose) {
      if (!want_poses.empty() &&
          std::find(want_poses.begin(), want_poses.end(), pose) == want_poses.end())
        continue;
      if (!db.find(pt.name, pose)) continue;  // no taught grasp for this pose
      for (const double lat : laterals) {
        for (int k = 0; k < yaws; ++k) {
          const double yaw = -M_PI + 2 * M_PI * k / yaws;
          simcell::SimBackend& b = *c.b;
          b.world().clear_platforms();
          const int type = b.world().part_type_index(pt.name);
          const int collisions0 = b.collisions();
          const std::size_t events0 = b.collision_events().size();
          const int slot =
              b.world().spawn_part(type, cell.conveyor.light_sensor_x_m, lat, yaw, pose);
          b.advance(1.0);
          TruePart before;
          for (const TruePart& p : b.parts())
            if (p.id == slot) before = p;
          PickOutcome o;
          bool placed = false;
          const char* phase = "?";
          if (before.phase == TruePart::Phase::on_belt && show_collisions) {
            const grasp::GraspChoice ch = c.pp->select_grasp(pt.name, before.T_base_part, -1);
            if (ch.grasp) {
              const Eigen::Vector3d p = ch.T_tool.translation(), x = ch.T_tool.linear().col(0),
                                    y = ch.T_tool.linear().col(1);
              std::printf(
                  "    part at (%.3f, %.3f, %.3f); tool at (%.3f, %.3f, %.3f) x (%.2f, %.2f, %.2f) "
                  "y (%.2f, %.2f, %.2f), mode %s\n",
                  before.T_base_part.translation().x(), before.T_base_part.translation().y(),
                  before.T_base_part.translation().z(), p.x(), p.y(), p.z(), x.x(), x.y(), x.z(),
                  y.x(), y.y(), y.z(), grasp::to_string(ch.grasp->mode));
            }
          }
          if (before.phase == TruePart::Phase::on_belt) {
            o = c.pp->run(pt.name, before.T_base_part);
            b.advance(0.5);
            for (const TruePart& p : b.parts())
              if (p.id == slot) {
                placed = p.phase == TruePart::Phase::on_platform;
                const char* names[] = {"parked", "on_belt", "held", "on_platform", "missed"};
                phase = names[static_cast<int>(p.phase)];
              }
          } else {
            o.reason = "did not settle on the belt";
          }
          const int coll = b.collisions() - collisions0;
          const bool ok = o.success && placed && coll == 0 && b.core().faults() == 0;
          std::printf(
              "%-7s pose %d lateral %+.3f yaw %+6.1f deg: %s%s%s%s, collisions %d, peak tool %.2f "
              "m/s, part %s\n",
              pt.name.c_str(), pose, lat, yaw * 180 / M_PI, ok ? "ok" : "FAILED",
              o.success
                  ? ""
                  : fmt::format(" ({} at {})", to_string(o.failure), to_string(o.reached)).c_str(),
              o.reason.empty() ? "" : ": ", o.reason.c_str(), coll, o.peak_tool_speed_mps, phase);
          if (show_collisions || !ok)
            for (std::size_t e = events0; e < b.collision_events().size(); ++e)
              std::printf("    contact at %.3f s: %s - %s\n", b.collision_events()[e].t_s,
                          b.collision_events()[e].arm_body.c_str(),
                          b.collision_events()[e].other.c_str());
          std::fflush(stdout);
          auto& row = table[fmt::format("{} pose {}", pt.name, pose)];
          row.first += ok;
          ++row.second;
          ok_all += ok;
          ++total_all;
          if (!ok)
            fresh();  // a clean cell for the next case (a failed case may leave the arm stuck)
        }
      }
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("\n%-16s %s\n", "type pose", "ok / cases");
  for (const auto& [k, v] : table) std::printf("%-16s %d / %d\n", k.c_str(), v.first, v.second);
  std::printf("all              %d / %d   (%.0f s wall)\n", ok_all, total_all, wall);
  return 0;
}
