// Grasp verifier commands (thesis §6.3.3, §7.3.2):
//   trackpick dataset grasp --per-class N --out DIR [--seed S] [--renderer sim|synthetic-opencv]
//   trackpick train-verifier --data DIR --out MODEL
//   trackpick verify --model MODEL IMAGE [--type T] [--pose P]
//   trackpick eval verifier --data DIR [--json FILE]
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "command.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/loo_eval.hpp"
#include "trackpick/grasp/skew_estimator.hpp"
#include "trackpick/grasp/svm_model.hpp"
#include "trackpick/grasp/verifier_dataset.hpp"
#include "trackpick/grasp/verifier_pipeline.hpp"
#include "trackpick/grasp/verifier_synthetic.hpp"
#include "trackpick/simcell/sim_grasp_renderer.hpp"

namespace {
namespace g = trackpick::grasp;

using trackpick::app::group;

void progress_line(const char* what, int done, int total) {
  if (done == total || done % 50 == 0)
    std::fprintf(stderr, "%s %d/%d\r%s", what, done, total, done == total ? "\n" : "");
}

// "hexbar poses 0,1,2" (a classifier's or regressor's part type and pose class)
std::string with_poses(const std::string& type, const std::vector<int>& poses) {
  std::string out = type;
  for (std::size_t k = 0; k < poses.size(); ++k)
    out += (k ? "," : " poses ") + std::to_string(poses[k]);
  return out;
}

struct DatasetArgs {
  int per_class = 240;
  std::string out;
  std::uint64_t seed = 1;
  std::string renderer = "sim";
  std::string config;
};

struct TrainArgs {
  std::string data, out, kernel;
  int folds = 5;
  std::uint64_t seed = 1;
};

struct VerifyArgs {
  std::string model, image, type;
  int pose = -1;
};

struct EvalArgs {
  std::string data, json;
  std::string kernel = "linear";
  double C = 10;  // chosen by 5-fold CV (train-verifier) on a sim dataset of another seed
                  // (docs/verifier.md)
  double gamma = 1.0;
  bool no_single = false;
  std::string params_from;
};

const trackpick::app::CommandRegistrar reg(400, [](CLI::App& root) {
  // "sim": real grasps in the simulated cell; the synthetic OpenCV drawing for tests
  trackpick::simcell::register_sim_grasp_renderer();
  g::register_grasp_renderer("synthetic-opencv", [](const std::string&) {
    return std::make_unique<g::SyntheticGraspRenderer>();
  });

  auto* ds = group(root, "dataset", "render training datasets");
  auto da = std::make_shared<DatasetArgs>();
  auto* dg = ds->add_subcommand(
      "grasp", "render labelled wrist-webcam grasp images (correct / cw / ccw / negative)");
  dg->add_option("--per-class", da->per_class, "images per part type (thesis: 240)")
      ->check(CLI::Range(8, 100000));
  dg->add_option("--out", da->out, "output folder: images and manifest.json")->required();
  dg->add_option("--seed", da->seed, "seed of the grasps and noise")->capture_default_str();
  dg->add_option("--renderer", da->renderer,
                 "sim (simulated cell) or synthetic-opencv (test drawing)")
      ->capture_default_str();
  dg->add_option("--config", da->config, "cell file for the sim renderer (default data/cell.yaml)");
  dg->footer(
      "Examples:\n"
      "  trackpick dataset grasp --per-class 24 --seed 7 --out vds_small\n"
      "  trackpick dataset grasp --per-class 240 --seed 7 --out vds      # the default set");
  dg->callback([da] {
    auto renderer = g::make_grasp_renderer(da->renderer, da->config);
    g::GraspDatasetSpec spec;
    spec.per_type = da->per_class;
    spec.seed = da->seed;
    const trackpick::Stopwatch sw;
    const g::GraspDataset d = g::render_grasp_dataset(
        *renderer, spec, da->out, [](int a, int b) { progress_line("rendered", a, b); });
    std::printf("wrote %zu images (%zu part types, generator %s%s) to %s in %.1f s\n",
                d.samples.size(), d.part_types().size(), d.generator.c_str(),
                d.synthetic ? ", SYNTHETIC" : "", da->out.c_str(), sw.seconds());
    for (const auto& k : d.skipped) std::printf("skipped (not realised): %s\n", k.c_str());
  });

  auto ta = std::make_shared<TrainArgs>();
  auto* tr = root.add_subcommand("train-verifier", "train the HOG + LibSVM grasp verifier");
  tr->add_option("--data", ta->data, "dataset folder (manifest.json)")->required();
  tr->add_option("--out", ta->out,
                 "output folder: grasp_verifier.model and grasp_verifier.model.skew")
      ->required();
  tr->add_option("--folds", ta->folds, "cross-validation folds for model selection")
      ->check(CLI::Range(2, 50));
  tr->add_option("--kernel", ta->kernel,
                 "select among this kernel's candidates only (linear | rbf; default: both)");
  tr->add_option("--seed", ta->seed, "fold-assignment seed")->capture_default_str();
  tr->footer(
      "Examples:\n"
      "  trackpick train-verifier --data vds --out model\n"
      "  trackpick train-verifier --data vds --kernel linear --folds 5 --out model_linear");
  tr->callback([ta] {
    std::filesystem::create_directories(ta->out);
    const std::string model_path =
        (std::filesystem::path(ta->out) / "grasp_verifier.model").string();
    const g::GraspDataset d = g::load_grasp_dataset(ta->data);
    const trackpick::Stopwatch sw;
    const g::DatasetFeatures f =
        g::extract_features(d, {}, [](int a, int b) { progress_line("HOG", a, b); });
    const double hog_s = sw.seconds();
    const Eigen::MatrixXd gram = g::linear_gram(f.X);
    g::TrainOptions opt;
    if (!ta->kernel.empty()) {
      const g::KernelType k = g::parse_kernel(ta->kernel);
      std::erase_if(opt.grid, [k](const g::SvmParams& p) { return p.kernel != k; });
    }
    opt.folds = ta->folds;
    opt.seed = ta->seed;
    g::TrainReport rep;
    const g::VerifierModel model = g::train_verifier(f, gram, opt, &rep);
    model.save(model_path);
    std::printf("%s%zu images, HOG %zu values, features %.1f s, training + %d-fold CV %.1f s\n",
                d.synthetic ? "SYNTHETIC dataset: " : "", d.samples.size(), f.layout.size(), hog_s,
                ta->folds, rep.seconds);
    for (std::size_t i = 0; i < rep.chosen.size(); ++i) {
      const auto& c = rep.chosen[i];
      std::printf("  %-22s %-26s cv accuracy %.2f%%  (%d train, %d SV)\n",
                  with_poses(c.part_type, c.stable_poses).c_str(), g::describe(c.params).c_str(),
                  100 * c.cv_accuracy, c.n_train, c.n_sv);
      std::string grid;
      for (const auto& s : rep.scores[i]) {
        char b[64];
        std::snprintf(b, sizeof b, " [%s: %.2f%%]", g::describe(s.params).c_str(),
                      100 * s.accuracy);
        grid += b;
      }
      std::printf("      cv:%s\n", grid.c_str());
    }
    std::printf("model written to %s\n", model_path.c_str());
    // how far a skewed part is turned (the cell's yaw correction): ridge regression on the same HOG
    std::vector<double> skew;
    for (const auto& s : d.samples) skew.push_back(s.skew_deg);
    const g::SkewEstimator est = g::SkewEstimator::train(f, gram, skew);
    const std::string est_path = g::skew_estimator_path(model_path);
    est.save(est_path);
    for (const auto& r : est.regressors()) {
      std::printf(
          "  skew %-22s ridge lambda %.3g on %d held images (|skew| <= %.1f deg): LOO RMSE %.2f "
          "deg, max %.2f deg\n",
          with_poses(r.part_type, r.stable_poses).c_str(), r.lambda, r.n_train, r.range_deg,
          r.loo_rmse_deg, r.loo_max_deg);
      if (r.outline)
        std::printf(
            "  skew %-22s outline variant %d (slope %.3f, bias %+.2f deg): LOO RMSE %.2f deg, "
            "max %.2f deg; labels: correct <= %.2f deg < skewed\n",
            with_poses(r.part_type, r.stable_poses).c_str(), r.outline->variant, r.outline->slope,
            r.outline->bias, r.outline->loo_rmse_deg, r.outline->loo_max_deg,
            r.label_threshold_deg());
    }
    std::printf("skew estimator written to %s\n", est_path.c_str());
  });

  auto va = std::make_shared<VerifyArgs>();
  auto* ve = root.add_subcommand(
      "verify", "classify a 640x480 wrist-webcam image: correct / cw / ccw / negative");
  ve->add_option("--model", va->model, "model file from train-verifier")->required();
  ve->add_option("IMAGE", va->image, "webcam image")->required();
  ve->add_option("--type", va->type, "part type (default: the pooled classifier)");
  ve->add_option("--pose", va->pose,
                 "stable pose the part was grasped in (parts.yaml index; default: the type's "
                 "first classifier)");
  ve->footer(
      "Examples:\n"
      "  trackpick verify --model data/verifier/grasp_verifier.model frame.png\n"
      "  trackpick verify --model model/grasp_verifier.model --type hexbar --pose 0 frame.png");
  ve->callback([va] {
    const g::VerifierModel model = g::VerifierModel::load(va->model);
    const g::Image8 img = g::load_image(va->image);
    const g::VerifierVerdict v = model.classify(img.view(), va->type, va->pose);
    std::printf("class %s score %.3f (classifier %s, HOG %.2f ms, predict %.3f ms)\n",
                std::string(g::to_string(v.label)).c_str(), v.score,
                with_poses(v.classifier, v.stable_poses).c_str(), v.hog_ms, v.predict_ms);
    // the skew estimate when the model has an estimator for the type (MODEL.skew)
    const std::string skew_path = g::skew_estimator_path(va->model);
    if (!va->type.empty() && std::filesystem::exists(skew_path)) {
      const g::SkewEstimator est = g::SkewEstimator::load(skew_path);
      if (const g::SkewRegressor* r = est.find(va->type, va->pose)) {
        std::vector<float> hog;
        g::HogExtractor(model.hog_layout()).compute(img.view(), hog);
        const std::optional<double> o =
            img.channels == 3 ? est.outline_estimate_deg(img.view(), va->type, va->pose)
                              : std::nullopt;
        if (o) {
          std::printf("skew estimate %+.2f deg (outline)", *o);
          if (v.label != g::GraspLabel::negative)
            std::printf(": held %s", std::string(g::to_string(g::label_of(*o, *r))).c_str());
          std::printf("\n");
        } else {
          std::printf("skew estimate %+.2f deg\n", est.estimate_deg(hog, va->type, va->pose));
        }
      }
    }
  });

  auto* ev = group(root, "eval", "evaluations that print figures");
  auto ea = std::make_shared<EvalArgs>();
  auto* evv = ev->add_subcommand(
      "verifier",
      "leave-one-out evaluation of the grasp verifier (the thesis's tables 7-1 to 7-3)");
  evv->add_option("--data", ea->data, "dataset folder (manifest.json)")->required();
  evv->add_option("--json", ea->json, "write the results as JSON to this file");
  evv->add_option("--kernel", ea->kernel, "linear or rbf");
  evv->add_option("--C", ea->C, "SVM C")->check(CLI::PositiveNumber);
  evv->add_option("--gamma", ea->gamma, "RBF gamma")->check(CLI::PositiveNumber);
  evv->add_option(
      "--params-from", ea->params_from,
      "take kernel/C/gamma from the pooled classifier of a model trained on another dataset");
  evv->add_flag("--no-single", ea->no_single, "skip the single-class (table 7-1) evaluation");
  evv->footer(
      "Examples:\n"
      "  trackpick eval verifier --data vds\n"
      "  trackpick eval verifier --data vds --params-from model/grasp_verifier.model --json "
      "eval.json");
  evv->callback([ea] {
    g::SvmParams params;
    params.kernel = g::parse_kernel(ea->kernel);
    params.C = ea->C;
    params.gamma = ea->gamma;
    if (!ea->params_from.empty()) {
      const g::VerifierModel m = g::VerifierModel::load(ea->params_from);
      params = m.classifiers().back().params;
      for (const auto& c : m.classifiers())
        if (c.part_type == "*") params = c.params;
      std::printf("parameters from %s: %s\n", ea->params_from.c_str(), g::describe(params).c_str());
    }
    const g::GraspDataset d = g::load_grasp_dataset(ea->data);
    const g::DatasetFeatures f =
        g::extract_features(d, {}, [](int a, int b) { progress_line("HOG", a, b); });
    const trackpick::Stopwatch sw;
    const Eigen::MatrixXd gram = g::linear_gram(f.X);
    const double gram_s = sw.seconds();
    g::LooOptions lo{!ea->no_single, true, {}, {}};
    for (const auto& s : d.samples) lo.skew_deg.push_back(s.skew_deg);
    // the outline variant per class from the other model's estimator (else chosen on this set)
    const std::string skew_path =
        ea->params_from.empty() ? std::string() : g::skew_estimator_path(ea->params_from);
    if (!skew_path.empty() && std::filesystem::exists(skew_path)) {
      const g::SkewEstimator est = g::SkewEstimator::load(skew_path);
      for (const g::FeatureGroup& grp : g::grouping(f).groups) {
        const g::SkewRegressor* r =
            est.find(f.types[static_cast<std::size_t>(grp.type)],
                     grp.stable_poses.empty() ? -1 : grp.stable_poses.front());
        lo.outline_variant_of_group.push_back(r && r->outline ? r->outline->variant : -1);
      }
      std::printf("outline variants per class from %s\n", skew_path.c_str());
    }
    g::VerifierEvaluation e = g::evaluate_loo(
        f, gram, params, lo, [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); });
    e.gram_s = gram_s;
    e.synthetic = d.synthetic;
    e.generator = d.generator;
    std::printf("%s", g::format_tables(e).c_str());
    std::printf("Gram matrix (%zu x %zu, once) %.1f s\n", d.samples.size(), d.samples.size(),
                gram_s);
    // the wrong exact labels with what the manifest knows about them (to find out why)
    const std::pair<const std::vector<g::VerifierEvaluation::Miss>*, const char*> lists[] = {
        {&e.intra_misses, "intra"},
        {&e.inter_misses, "inter"},
        {&e.intra_angle_misses, "intra (outline angle)"},
        {&e.inter_angle_misses, "inter (outline angle)"}};
    for (const auto& [list, name] : lists)
      for (const auto& m : *list) {
        const g::GraspSample& s = d.samples[static_cast<std::size_t>(m.sample)];
        const double est = e.angle_estimate.empty()
                               ? std::numeric_limits<double>::quiet_NaN()
                               : e.angle_estimate[static_cast<std::size_t>(m.sample)];
        std::printf(
            "%s miss: %s %s -> %s (skew %.2f deg, estimated %.2f, offset %.1f/%.1f mm, light "
            "%.2f, noise %.1f)\n",
            name, s.file.c_str(), std::string(g::to_string(m.truth)).c_str(),
            std::string(g::to_string(m.predicted)).c_str(), s.skew_deg, est, 1e3 * s.offset_x_m,
            1e3 * s.offset_y_m, s.light, s.noise_sigma);
      }
    if (!ea->json.empty()) {
      std::ofstream out(ea->json);
      out << g::evaluation_json(e) << "\n";
      if (!out) throw trackpick::Error(ea->json + ": cannot write JSON");
    }
  });
});
}  // namespace
