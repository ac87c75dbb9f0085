// Perception subcommands: build-db, recognize, eval recognition (calibrate: cmd_calibrate.cpp).
#include <nlohmann/json.hpp>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "command.hpp"
#include "sim_scenes.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/evaluation.hpp"
#include "trackpick/perception/image_io.hpp"
#include "trackpick/perception/model_db.hpp"
#include "trackpick/perception/overlay.hpp"
#include "trackpick/perception/recognizer.hpp"
#include "trackpick/perception/scene_source.hpp"
#include "trackpick/perception/snapshot.hpp"

namespace tp = trackpick::perception;

namespace {

// one placed part, as `recognize` and `synth-snapshot` print it
void print_part(const char* label, const tp::PlacedPart& p) {
  const Eigen::Vector3d t = p.T_base_part.translation(),
                        r = trackpick::rotation_vector(p.T_base_part.linear());
  std::printf(
      "%-6s %-16s stable pose %d p = (%.4f, %.4f, %.4f) m rotvec = (%.4f, %.4f, %.4f) rad\n", label,
      p.type.c_str(), p.stable_pose_id, t.x(), t.y(), t.z(), r.x(), r.y(), r.z());
}

// one-line progress bar on stderr
void progress_bar(std::size_t done, std::size_t total, const std::string& label) {
  const int width = 30;
  const int filled = total > 0 ? static_cast<int>(width * done / total) : width;
  std::fprintf(stderr, "\r%-16.16s [%s%s] %zu/%zu", label.c_str(),
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw trackpick::Error(path + ": cannot write");
  f << text << "\n";
}

struct BuildDbArgs {
  std::string models, out, units = "mm", descriptor = "vfh";
  double radius = 1.0, step = 20.0;
};

struct RecognizeArgs {
  std::string db, snapshot, overlay, json, cell;
  bool sim = false, no_belt_prior = false;
  std::uint64_t seed = 1;
  std::size_t index = 0;
  int min_parts = 1, max_parts = 1;
};

struct EvalArgs {
  std::string db, models, units = "mm", json;
  std::size_t scenes = 200, index = 0;
  std::uint64_t seed = 1;
  int min_parts = 1, max_parts = 3;
  bool sim = false, no_belt_prior = false;
  std::string cell;
};

void run_build_db(const BuildDbArgs& a) {
  tp::DbParams p;
  p.radius_m = a.radius;
  p.step_deg = a.step;
  p.units = tp::parse_units(a.units);
  p.descriptor = tp::parse_descriptor(a.descriptor);
  if (!(a.radius > 0.2 && a.radius < 5.0))
    throw trackpick::Error("radius: " + std::to_string(a.radius) + " m outside (0.2, 5)");
  const tp::ModelDb db = tp::build_model_db(
      a.models, p,
      [](std::size_t d, std::size_t n, const std::string& name) { progress_bar(d, n, name); });
  tp::save_model_db(a.out, db);
  std::size_t views = 0;
  for (const auto& m : db.models) {
    views += m.views.size();
    std::printf("%-20s %zu views, %zu stable poses (p = ", m.name.c_str(), m.views.size(),
                m.stable_poses.size());
    for (std::size_t i = 0; i < m.stable_poses.size() && i < 6; ++i)
      std::printf("%s%.2f", i ? " " : "", m.stable_poses[i].probability);
    std::printf("%s), %zu discrete symmetries%s\n", m.stable_poses.size() > 6 ? " ..." : "",
                m.symmetry.discrete.size(), m.symmetry.continuous ? " + continuous axis" : "");
  }
  std::printf(
      "wrote %s: %zu models, %zu views, descriptor %s, radius %.3f m, spacing %.1f deg (requested "
      "%.1f)\n",
      a.out.c_str(), db.models.size(), views, tp::descriptor_name(p.descriptor), p.radius_m,
      db.realised_step_deg, p.step_deg);
}

void run_recognize(const RecognizeArgs& a) {
  const tp::ModelDb db = tp::load_model_db(a.db);
  namespace fs = std::filesystem;
  tp::RgbdFrame frame;
  tp::RecognizerConfig cfg;
  fs::path dir;
  if (a.sim) {
    trackpick::app::SimSceneConfig sc;
    sc.cell_file = a.cell;
    sc.min_parts = a.min_parts;
    sc.max_parts = std::max(a.min_parts, a.max_parts);
    trackpick::app::SimSceneSource source(db.models, sc, a.seed);
    const tp::LabelledScene s = source.scene(a.index);
    for (const auto& p : s.parts) print_part("placed", p);
    frame = s.frame;
    cfg = source.recognizer_config();
    dir = fs::current_path();
  } else {
    if (a.snapshot.empty()) throw trackpick::Error("recognize: give --snapshot DIR or --sim");
    dir = fs::path(a.snapshot);
    const tp::Snapshot snap = tp::read_snapshot(a.snapshot);
    frame = snap.frame;
    if (snap.has_working_area) {
      cfg.area_min = snap.area_min;
      cfg.area_max = snap.area_max;
    }
    for (const auto& p : snap.truth) print_part("truth", p);
  }
  cfg.belt_prior = !a.no_belt_prior;
  tp::Recognizer rec(db, cfg);
  const tp::RecognitionResult res = rec.recognize(frame, true);
  std::printf("%zu detections in %.1f ms wall, %.1f ms CPU (segmentation %.1f ms, belt plane %s)\n",
              res.detections.size(), res.processing_time_ms, res.cpu_time_ms,
              res.segmentation_time_ms, res.plane_found ? "found" : "not found");
  nlohmann::json jd = nlohmann::json::array();
  for (std::size_t i = 0; i < res.detections.size(); ++i) {
    const tp::Detection& d = res.detections[i];
    const Eigen::Vector3d p = d.T_base_part.translation();
    const Eigen::Vector3d r = trackpick::rotation_vector(d.T_base_part.linear());
    std::printf(
        "  [%zu] %-16s conf %.2f (inliers %.2f, explained %.2f) stable pose %d  p = (%.4f, %.4f, "
        "%.4f) m  rotvec = (%.4f, %.4f, %.4f) rad  %d pts\n",
        i, d.type.c_str(), d.confidence, d.inlier_ratio, d.explained_ratio, d.stable_pose_id, p.x(),
        p.y(), p.z(), r.x(), r.y(), r.z(), d.cluster_points);
    jd.push_back({{"type", d.type},
                  {"confidence", d.confidence},
                  {"stable_pose_id", d.stable_pose_id},
                  {"position_m", {p.x(), p.y(), p.z()}},
                  {"rotvec_rad", {r.x(), r.y(), r.z()}},
                  {"inlier_ratio", d.inlier_ratio},
                  {"explained_ratio", d.explained_ratio}});
  }
  const std::string overlay =
      a.overlay.empty() ? (dir / "recognition_overlay.png").string() : a.overlay;
  tp::write_recognition_overlay(overlay, frame, res, db);
  std::printf("overlay: %s (blue: segmented scene points, red: recognized model surface)\n",
              overlay.c_str());
  if (!a.json.empty())
    write_text(
        a.json,
        nlohmann::json{{"detections", jd}, {"processing_time_ms", res.processing_time_ms}}.dump(2));
}

void print_metrics(const char* name, const tp::RecognitionMetrics& m) {
  std::printf(
      "%-16s parts %4zu  type acc %.4f (unknown %zu, wrong %zu, missed %zu)  stable pose ok %zu  t "
      "err p50 %.2f p99 %.2f mm  R err p50 %.2f p99 %.2f deg\n",
      name, m.parts, m.type_accuracy, m.unknown, m.wrong_type, m.missed, m.stable_pose_correct,
      m.translation_error_mm.p50, m.translation_error_mm.p99, m.rotation_error_deg.p50,
      m.rotation_error_deg.p99);
}

void run_eval(const EvalArgs& a) {
  const tp::ModelDb db = tp::load_model_db(a.db);
  const tp::MeshUnits units = tp::parse_units(a.units);
  if (!a.sim && units != db.params.units) {
    std::fprintf(stderr, "note: DB was built with --units %s, scenes use --units %s\n",
                 tp::units_name(db.params.units), a.units.c_str());
  }
  std::unique_ptr<tp::SceneSource> source;
  tp::RecognizerConfig cfg;
  if (a.sim) {
    trackpick::app::SimSceneConfig sc;
    sc.cell_file = a.cell;
    sc.min_parts = a.min_parts;
    sc.max_parts = a.max_parts;
    auto sim = std::make_unique<trackpick::app::SimSceneSource>(db.models, sc, a.seed);
    cfg = sim->recognizer_config();
    source = std::move(sim);
  } else {
    if (a.models.empty())
      throw trackpick::Error("eval recognition: give --models DIR (synthetic scenes) or --sim");
    tp::SyntheticSceneConfig sc;
    sc.min_parts = a.min_parts;
    sc.max_parts = a.max_parts;
    source =
        std::make_unique<tp::SyntheticSceneSource>(tp::scene_models(a.models, units), sc, a.seed);
  }
  cfg.belt_prior = !a.no_belt_prior;
  tp::Recognizer rec(db, cfg);
  const tp::EvaluationReport rep = tp::evaluate_recognition(
      rec, *source, a.scenes, [](std::size_t d, std::size_t n) { progress_bar(d, n, "scenes"); });
  std::printf("source: %s\nscenes: %zu, descriptor %s, belt prior %s\n", rep.source.c_str(),
              rep.scenes, tp::descriptor_name(db.params.descriptor), cfg.belt_prior ? "on" : "off");
  print_metrics("all", rep.overall);
  for (const auto& [name, m] : rep.per_type) print_metrics(name.c_str(), m);
  std::printf(
      "latency per frame: p50 %.1f ms, p99 %.1f ms, max %.1f ms wall; CPU p50 %.1f ms, p99 %.1f ms "
      "(single thread); segmentation p50 %.1f ms wall\n",
      rep.latency_ms.p50, rep.latency_ms.p99, rep.latency_ms.max, rep.cpu_ms.p50, rep.cpu_ms.p99,
      rep.segmentation_ms.p50);
  if (!a.json.empty()) write_text(a.json, rep.json());
}

const trackpick::app::CommandRegistrar reg(300, [](CLI::App& root) {
  {
    auto out = std::make_shared<std::string>();
    auto* c = root.add_subcommand(
        "make-test-parts", "write three simple test parts (box, L-bracket, cylinder) as STL in mm");
    c->add_option("--out", *out, "output folder: one STL file per part")->required();
    c->footer("Examples:\n  trackpick make-test-parts --out meshes");
    c->callback([out] {
      std::filesystem::create_directories(*out);
      for (const auto& [name, mesh] : tp::test_parts()) {
        const std::string path = (std::filesystem::path(*out) / (name + ".stl")).string();
        tp::write_stl(path, mesh, tp::MeshUnits::millimetres);
        std::printf("wrote %s (%zu triangles)\n", path.c_str(), mesh.triangles.size());
      }
    });
  }
  {
    auto args = std::make_shared<BuildDbArgs>();
    auto* c = root.add_subcommand(
        "build-db", "build the recognition model DB from a folder of CAD meshes (STL/PLY/OBJ)");
    c->add_option("--models", args->models, "folder of meshes")->required();
    c->add_option("--out", args->out, "output folder: parts.db")->required();
    c->add_option("--units", args->units, "mesh units: mm | m")->check(CLI::IsMember({"mm", "m"}));
    c->add_option("--radius", args->radius, "viewpoint sphere radius [m]");
    c->add_option("--step-deg", args->step, "viewpoint spacing [deg]");
    c->add_option("--descriptor", args->descriptor, "vfh | cvfh | our-cvfh | esf")
        ->check(CLI::IsMember({"vfh", "cvfh", "our-cvfh", "esf"}));
    c->footer(
        "Examples:\n"
        "  trackpick build-db --models data/parts --units m --out db        # db/parts.db\n"
        "  trackpick build-db --models meshes --units mm --descriptor cvfh --out db_cvfh");
    c->callback([args] {
      std::filesystem::create_directories(args->out);
      BuildDbArgs a = *args;
      a.out = (std::filesystem::path(args->out) / "parts.db").string();
      run_build_db(a);
    });
  }
  {
    auto args = std::make_shared<EvalArgs>();
    auto* c = root.add_subcommand(
        "synth-snapshot",
        "write one synthetic Kinect snapshot (rasterized, Kinect v1 noise) for `recognize`");
    c->add_option("--models", args->models, "folder of meshes to place")->required();
    c->add_option("--units", args->units, "mesh units: mm | m")->check(CLI::IsMember({"mm", "m"}));
    c->add_option("--out", args->json, "snapshot folder to create")->required();
    c->add_option("--seed", args->seed, "scene seed")->required();
    c->add_option("--index", args->index,
                  "scene index (with --min-parts 1: `eval recognition --models DIR --seed S` scene "
                  "N is --seed S --index N; default 0)");
    args->min_parts = 2;
    c->add_option("--min-parts", args->min_parts, "parts per scene, minimum (default 2)");
    c->add_option("--max-parts", args->max_parts, "parts per scene, maximum (default 3)");
    c->footer(
        "Examples:\n"
        "  trackpick synth-snapshot --models data/parts --units m --seed 1 --out snap\n"
        "  trackpick synth-snapshot --models set --units mm --seed 1 --index 42 --min-parts 1 "
        "--out snap42\n"
        "  trackpick recognize --db db/parts.db --snapshot snap");
    c->callback([args] {
      tp::SyntheticSceneConfig sc;
      sc.min_parts = args->min_parts;
      sc.max_parts = std::max(args->min_parts, args->max_parts);
      tp::SyntheticSceneSource source(tp::scene_models(args->models, tp::parse_units(args->units)),
                                      sc, args->seed);
      const tp::LabelledScene s = source.scene(args->index);
      const std::filesystem::path dir(args->json);
      tp::Snapshot snap;
      snap.frame = s.frame;
      const tp::RecognizerConfig rc;
      snap.has_working_area = true;
      snap.area_min = rc.area_min;
      snap.area_max = rc.area_max;
      snap.truth = s.parts;
      for (const auto& p : s.parts) print_part("placed", p);
      tp::write_snapshot(dir.string(), snap);
      std::printf("wrote %s (synthetic: kinect_depth.png, camera.yaml, truth.txt)\n",
                  dir.string().c_str());
    });
  }
  {
    auto args = std::make_shared<RecognizeArgs>();
    auto* c = root.add_subcommand("recognize",
                                  "recognize parts in a Kinect snapshot (kinect_depth.png, "
                                  "kinect_rgb.png, camera.yaml) or in the simulated cell");
    c->add_option("--db", args->db, "model DB")->required();
    auto* snap = c->add_option("--snapshot", args->snapshot, "snapshot folder");
    auto* simf = c->add_flag("--sim", args->sim,
                             "render a scene in the simulated cell (MuJoCo Kinect) instead");
    snap->excludes(simf);
    c->add_option("--seed", args->seed, "scene seed (--sim)");
    c->add_option("--parts", args->min_parts, "parts on the belt (--sim; default 1)")
        ->check(CLI::Range(1, 3));
    c->add_option("--index", args->index,
                  "scene index (--sim; `eval recognition --sim --seed S` scene N is --seed S "
                  "--index N --parts 1 --max-parts 3)");
    c->add_option("--max-parts", args->max_parts, "up to this many parts (--sim; default --parts)")
        ->check(CLI::Range(1, 3));
    c->add_option("--config", args->cell, "cell file (--sim; default data/cell.yaml)");
    trackpick::app::renamed_option(c, "--cell", "--config");
    c->add_flag("--no-belt-prior", args->no_belt_prior,
                "descriptor hypotheses only (no stable-pose search on the belt)");
    c->add_option("--overlay", args->overlay,
                  "overlay PNG file (default SNAPSHOT/recognition_overlay.png)");
    c->add_option("--json", args->json, "write detections as JSON to this file");
    c->footer(
        "Examples:\n"
        "  trackpick recognize --db db/parts.db --sim --seed 3\n"
        "  trackpick recognize --db db/parts.db --snapshot snap --json detections.json");
    c->callback([args] { run_recognize(*args); });
  }
  {
    auto* ev = trackpick::app::group(root, "eval", "evaluations");
    auto args = std::make_shared<EvalArgs>();
    auto* c =
        ev->add_subcommand("recognition", "recognition accuracy and latency on rendered scenes");
    c->add_option("--db", args->db, "model DB")->required();
    c->add_option("--models", args->models,
                  "folder of the meshes to place in the synthetic scenes");
    c->add_flag("--sim", args->sim,
                "render the scenes in the simulated cell (MuJoCo Kinect, the cell's parts)");
    c->add_option("--config", args->cell, "cell file (--sim; default data/cell.yaml)");
    trackpick::app::renamed_option(c, "--cell", "--config");
    c->add_flag("--no-belt-prior", args->no_belt_prior,
                "descriptor hypotheses only (no stable-pose search on the belt)");
    c->add_option("--units", args->units, "mesh units: mm | m")->check(CLI::IsMember({"mm", "m"}));
    c->add_option("--scenes", args->scenes, "number of scenes")->required();
    c->add_option("--seed", args->seed, "scene seed")->required();
    c->add_option("--min-parts", args->min_parts, "parts per scene, minimum");
    c->add_option("--max-parts", args->max_parts, "parts per scene, maximum");
    c->add_option("--json", args->json, "write the report as JSON to this file");
    c->footer(
        "Examples:\n"
        "  trackpick eval recognition --db db/parts.db --sim --scenes 50 --seed 1\n"
        "  trackpick eval recognition --db db/parts.db --models data/parts --units m --scenes 100 "
        "--seed 1");
    c->callback([args] { run_eval(*args); });
  }
});

}  // namespace
