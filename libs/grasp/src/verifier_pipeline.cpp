// Dataset features and verifier training with model selection by cross-validation.
#include "trackpick/grasp/verifier_pipeline.hpp"

#include <algorithm>
#include <ctime>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {

double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

DatasetFeatures extract_features(const GraspDataset& ds, const HogLayout& layout,
                                 const std::function<void(int, int)>& progress) {
  DatasetFeatures f;
  f.layout = layout;
  f.types = ds.part_types();
  f.scale = hog_scale_factor(layout);
  const HogExtractor hog(layout);
  const int n = static_cast<int>(ds.samples.size());
  f.X.resize(n, static_cast<Eigen::Index>(layout.size()));
  std::vector<float> d;
  std::vector<int> pose_class_of;
  for (int i = 0; i < n; ++i) {
    const GraspSample& s = ds.samples[i];
    const std::string path = ds.image_path(i);
    const Image8 img = load_image(path);
    check_webcam_frame(img.view(), path);
    const double cpu0 = process_cpu_ms();
    const Stopwatch sw;
    hog.compute(img.view(), d);
    f.hog_ms.push_back(sw.micros() * 1e-3);
    f.hog_cpu_ms.push_back(process_cpu_ms() - cpu0);
    auto& outline = f.outlines.emplace_back();
    for (int v = 0; v < kOutlineVariants; ++v)
      if (img.channels == 3)
        outline[static_cast<std::size_t>(v)] = outline_histogram(img.view(), outline_variant(v));
      else
        outline[static_cast<std::size_t>(v)].fill(0.0f);
    f.X.row(i) =
        Eigen::Map<const Eigen::RowVectorXf>(d.data(), static_cast<Eigen::Index>(d.size())) *
        static_cast<float>(f.scale);
    f.labels.push_back(static_cast<int>(s.label));
    f.type_of.push_back(
        static_cast<int>(std::find(f.types.begin(), f.types.end(), s.part_type) - f.types.begin()));
    f.stable_pose_of.push_back(s.stable_pose);
    pose_class_of.push_back(s.pose_class);
    if (progress) progress(i + 1, n);
  }
  assign_groups(f, pose_class_of);
  return f;
}

void assign_groups(DatasetFeatures& f, const std::vector<int>& pose_class_of) {
  const std::size_t n = f.type_of.size();
  if (pose_class_of.size() != n || (!f.stable_pose_of.empty() && f.stable_pose_of.size() != n))
    throw Error("verifier features: per-sample pose lists of the wrong length");
  if (f.stable_pose_of.empty()) f.stable_pose_of.assign(n, -1);
  f.groups.clear();
  f.group_of.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const int t = f.type_of[i], c = pose_class_of[i];
    auto it = std::find_if(f.groups.begin(), f.groups.end(),
                           [&](const FeatureGroup& g) { return g.type == t && g.pose_class == c; });
    if (it == f.groups.end()) {
      f.groups.push_back({t, c, {}});
      it = f.groups.end() - 1;
    }
    f.group_of[i] = static_cast<int>(it - f.groups.begin());
    const int p = f.stable_pose_of[i];
    if (p >= 0 &&
        std::find(it->stable_poses.begin(), it->stable_poses.end(), p) == it->stable_poses.end())
      it->stable_poses.push_back(p);
  }
  for (auto& g : f.groups) std::sort(g.stable_poses.begin(), g.stable_poses.end());
}

Grouping grouping(const DatasetFeatures& f) {
  if (f.group_of.size() == f.type_of.size() && !f.groups.empty()) return {f.group_of, f.groups};
  Grouping G;
  for (std::size_t t = 0; t < f.types.size(); ++t)
    G.groups.push_back({static_cast<int>(t), -1, {}});
  G.group_of = f.type_of;
  return G;
}

std::vector<int> group_subset(const DatasetFeatures& f, const Grouping& G, int g, int without) {
  const FeatureGroup& grp = G.groups.at(static_cast<std::size_t>(g));
  std::vector<int> out;
  for (std::size_t i = 0; i < f.type_of.size(); ++i) {
    if (static_cast<int>(i) == without || f.type_of[i] != grp.type) continue;
    if (G.group_of[i] == g || f.labels[i] == static_cast<int>(GraspLabel::negative))
      out.push_back(static_cast<int>(i));
  }
  return out;
}

void add_classifier(VerifierModel& model, const DatasetFeatures& f, const Eigen::MatrixXd& gram,
                    const std::vector<int>& subset, const std::string& part_type,
                    const SvmParams& params, double cv_accuracy,
                    const std::vector<int>& stable_poses) {
  const KernelProblem problem(gram, params.kernel, params.gamma);
  const SvmSolution s = problem.train(subset, f.labels, params.C, params.eps);
  ClassifierInfo info;
  info.part_type = part_type;
  info.stable_poses = stable_poses;
  info.params = params;
  info.cv_accuracy = cv_accuracy;
  info.n_train = static_cast<int>(subset.size());
  info.n_sv = s.n_sv;
  if (params.kernel == KernelType::linear)
    model.add_linear(info, collapse_linear(s, f.X));
  else
    model.add_kernel(info, s, f.X);
}

VerifierModel train_verifier(const DatasetFeatures& f, const Eigen::MatrixXd& gram,
                             const TrainOptions& opt, TrainReport* report) {
  const Stopwatch sw;
  if (f.labels.empty()) throw Error("train-verifier: no samples");
  if (opt.grid.empty()) throw Error("train-verifier: empty parameter grid");
  struct Job {
    std::string type;
    std::vector<int> poses, subset;
  };
  std::vector<Job> jobs;
  const Grouping G = grouping(f);
  if (opt.per_type)
    for (std::size_t g = 0; g < G.groups.size(); ++g)
      jobs.push_back({f.types[static_cast<std::size_t>(G.groups[g].type)], G.groups[g].stable_poses,
                      group_subset(f, G, static_cast<int>(g))});
  if (opt.pooled) {
    std::vector<int> all(f.labels.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    jobs.push_back({"*", {}, std::move(all)});
  }
  VerifierModel model;
  TrainReport rep;
  for (const Job& job : jobs) {
    const std::vector<CvScore> scores =
        cross_validate(gram, f.labels, job.subset, opt.grid, opt.folds, opt.seed);
    const CvScore best = best_of(scores);
    add_classifier(model, f, gram, job.subset, job.type, best.params, best.accuracy, job.poses);
    rep.scores.push_back(scores);
  }
  rep.chosen = model.classifiers();
  rep.seconds = sw.seconds();
  if (report) *report = std::move(rep);
  return model;
}

}  // namespace trackpick::grasp
