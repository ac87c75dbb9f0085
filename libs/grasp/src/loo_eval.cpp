// Leave-one-out evaluation (thesis §7.3.2) on one precomputed Gram matrix.
#include "trackpick/grasp/loo_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "trackpick/common/check.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/skew_estimator.hpp"

namespace trackpick::grasp {

std::vector<LooFold> intra_class_folds(std::span<const int> type_of) {
  std::vector<LooFold> folds;
  folds.reserve(type_of.size());
  for (std::size_t i = 0; i < type_of.size(); ++i) {
    LooFold f;
    f.test = static_cast<int>(i);
    for (std::size_t j = 0; j < type_of.size(); ++j)
      if (j != i && type_of[j] == type_of[i]) f.train.push_back(static_cast<int>(j));
    folds.push_back(std::move(f));
  }
  return folds;
}

std::vector<LooFold> intra_class_folds(const DatasetFeatures& f, const Grouping& G) {
  std::vector<LooFold> folds(f.type_of.size());
  for (std::size_t i = 0; i < folds.size(); ++i) {
    folds[i].test = static_cast<int>(i);
    folds[i].train = group_subset(f, G, G.group_of[i], static_cast<int>(i));
  }
  return folds;
}

std::vector<LooFold> inter_class_folds(std::size_t n) {
  std::vector<LooFold> folds(n);
  for (std::size_t i = 0; i < n; ++i) {
    folds[i].test = static_cast<int>(i);
    folds[i].train.reserve(n - 1);
    for (std::size_t j = 0; j < n; ++j)
      if (j != i) folds[i].train.push_back(static_cast<int>(j));
  }
  return folds;
}

void PoseStats::add(GraspLabel truth, GraspLabel predicted) {
  ++total;
  exact += truth == predicted;
  if (is_pose(truth)) {
    if (is_pose(predicted)) {
      ++tp;
      ns += predicted != truth;
    } else {
      ++fn;
    }
  } else {
    if (is_pose(predicted))
      ++fp;
    else
      ++tn;
  }
}

namespace {
double ratio(int a, int b) { return b ? double(a) / b : 0.0; }
}  // namespace
double PoseStats::precision() const { return ratio(tp, tp + fp); }
double PoseStats::recall() const { return ratio(tp, tp + fn); }
double PoseStats::true_negative_rate() const { return ratio(tn, tn + fp); }
double PoseStats::substitution_rate() const { return ratio(ns, tp); }
double PoseStats::accuracy() const { return ratio(tp + tn, tp + tn + fp + fn); }
double PoseStats::strict_accuracy() const { return ratio(exact, total); }

namespace {

// the held images of group g with a measured skew
std::vector<int> held_of_group(const DatasetFeatures& f, const Grouping& G, int g,
                               const std::vector<double>& skew) {
  std::vector<int> S;
  for (std::size_t i = 0; i < f.labels.size(); ++i)
    if (G.group_of[i] == g && static_cast<GraspLabel>(f.labels[i]) != GraspLabel::negative &&
        std::isfinite(skew[i]))
      S.push_back(static_cast<int>(i));
  return S;
}

// leave-one-out estimates of the held images S by outline variant v, each NaN where its match
// is below the least of the other images' leave-one-out matches less the margin (the fit
// without it would not estimate it); all NaN where no fit can be made
std::vector<double> outline_loo(const DatasetFeatures& f, const std::vector<int>& S,
                                const std::vector<double>& skew, int v) {
  std::vector<OutlineHistogram> h;
  std::vector<double> y;
  const std::unique_ptr<bool[]> ref(new bool[S.size()]);
  for (std::size_t k = 0; k < S.size(); ++k) {
    const auto i = static_cast<std::size_t>(S[k]);
    h.push_back(f.outlines[i][static_cast<std::size_t>(v)]);
    y.push_back(skew[i]);
    ref[k] = static_cast<GraspLabel>(f.labels[i]) == GraspLabel::correct;
  }
  std::vector<double> est(S.size(), std::numeric_limits<double>::quiet_NaN());
  try {
    const OutlineLoo loo = outline_angle_loo(h, y, std::span<const bool>(ref.get(), S.size()), v);
    for (std::size_t k = 0; k < S.size(); ++k) {
      double least = 1;
      for (std::size_t m = 0; m < S.size(); ++m)
        if (m != k) least = std::min(least, loo.match[m]);
      if (loo.match[k] >= least - kOutlineMatchMargin) est[k] = loo.estimate_deg[k];
    }
  } catch (const Error&) {
  }
  return est;
}

double rmse_of(const std::vector<double>& est, const std::vector<int>& S,
               const std::vector<double>& skew) {
  double sse = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < S.size(); ++k) {
    if (!std::isfinite(est[k])) continue;  // no estimate (no match): the classifier's label
    const double e = est[k] - skew[static_cast<std::size_t>(S[k])];
    sse += e * e;
    ++n;
  }
  return n == 0 ? std::numeric_limits<double>::infinity() : std::sqrt(sse / static_cast<double>(n));
}

// the label a held image gets from its estimate: the threshold midway between the largest |skew|
// called correct and the smallest called skewed among the class's other held images
GraspLabel angle_label(const DatasetFeatures& f, const std::vector<int>& S,
                       const std::vector<double>& skew, std::size_t k, double estimate) {
  double correct_max = 0, skewed_min = std::numeric_limits<double>::infinity();
  for (std::size_t m = 0; m < S.size(); ++m) {
    if (m == k) continue;
    const auto i = static_cast<std::size_t>(S[m]);
    if (static_cast<GraspLabel>(f.labels[i]) == GraspLabel::correct)
      correct_max = std::max(correct_max, std::abs(skew[i]));
    else
      skewed_min = std::min(skewed_min, std::abs(skew[i]));
  }
  SkewRegressor r;
  r.correct_max_deg = correct_max;
  r.skewed_min_deg = std::isfinite(skewed_min) ? skewed_min : correct_max;
  return label_of(estimate, r);
}

void angle_tallies(const DatasetFeatures& f, const Grouping& G, const LooOptions& o,
                   const std::vector<int>& intra_pred, const std::vector<int>& inter_pred,
                   VerifierEvaluation& ev) {
  const std::size_t n = f.labels.size();
  if (o.skew_deg.size() != n)
    throw Error("eval verifier: " + std::to_string(o.skew_deg.size()) + " skews for " +
                std::to_string(n) + " samples");
  if (!o.outline_variant_of_group.empty() && o.outline_variant_of_group.size() != G.groups.size())
    throw Error("eval verifier: outline variants for " +
                std::to_string(o.outline_variant_of_group.size()) + " classes, the set has " +
                std::to_string(G.groups.size()));
  ev.with_angle = true;
  ev.intra_angle.assign(f.types.size(), {});
  ev.inter_angle.assign(f.types.size(), {});
  ev.angle_variant_by_group.assign(G.groups.size(), -1);
  ev.angle_rmse_by_group.assign(G.groups.size(), 0.0);
  ev.angle_estimate.assign(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<GraspLabel> by_angle(n, GraspLabel::negative);
  std::vector<bool> has(n, false);
  for (std::size_t g = 0; g < G.groups.size() && f.outlines.size() == n; ++g) {
    const std::vector<int> S = held_of_group(f, G, static_cast<int>(g), o.skew_deg);
    bool skewed = false;
    for (const int i : S)
      skewed |=
          static_cast<GraspLabel>(f.labels[static_cast<std::size_t>(i)]) != GraspLabel::correct;
    if (!skewed) continue;  // a yaw-symmetric part: the classifier's label stands
    int v = o.outline_variant_of_group.empty() ? -2 : o.outline_variant_of_group[g];
    std::vector<double> est;
    double rmse = std::numeric_limits<double>::infinity();
    for (int c = 0; c < kOutlineVariants; ++c) {
      if (v != -2 && c != v) continue;
      std::vector<double> e = outline_loo(f, S, o.skew_deg, c);
      const double r = rmse_of(e, S, o.skew_deg);
      if (r < rmse) {
        rmse = r;
        est = std::move(e);
        ev.angle_variant_by_group[g] = c;
      }
    }
    if (est.empty()) continue;
    ev.angle_rmse_by_group[g] = rmse;
    for (std::size_t k = 0; k < S.size(); ++k) {
      const auto i = static_cast<std::size_t>(S[k]);
      if (!std::isfinite(est[k])) continue;
      ev.angle_estimate[i] = est[k];
      by_angle[i] = angle_label(f, S, o.skew_deg, k, est[k]);
      has[i] = true;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto truth = static_cast<GraspLabel>(f.labels[i]);
    for (const bool intra : {true, false}) {
      auto pred = static_cast<GraspLabel>(intra ? intra_pred[i] : inter_pred[i]);
      if (pred != GraspLabel::negative && has[i]) pred = by_angle[i];
      (intra ? ev.intra_angle : ev.inter_angle)[static_cast<std::size_t>(f.type_of[i])].add(truth,
                                                                                            pred);
      if (pred != truth)
        (intra ? ev.intra_angle_misses : ev.inter_angle_misses)
            .push_back({static_cast<int>(i), truth, pred});
    }
  }
}

}  // namespace

VerifierEvaluation evaluate_loo(const DatasetFeatures& f, const Eigen::MatrixXd& gram,
                                const SvmParams& params, const LooOptions& options,
                                const std::function<void(const std::string&)>& log) {
  const int n = static_cast<int>(f.labels.size());
  if (n < 2 || gram.rows() != n)
    throw Error("eval verifier: features and Gram matrix disagree or too few samples");
  VerifierEvaluation ev;
  ev.params = params;
  ev.types = f.types;
  const std::size_t nt = f.types.size();
  ev.intra.assign(nt, {});
  ev.inter.assign(nt, {});
  ev.single.assign(nt, {});
  const KernelProblem problem(gram, params.kernel, params.gamma);
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  auto run = [&](const std::vector<LooFold>& folds, std::span<const int> labels,
                 const std::function<void(int, int)>& record) {
    std::vector<double> dec;
    for (std::size_t k = 0; k < folds.size(); ++k) {
      const LooFold& fold = folds[k];
      // the held-out image never enters training: checked on every fold, also in Release
      TP_DEMAND(std::find(fold.train.begin(), fold.train.end(), fold.test) == fold.train.end(),
                "leave-one-out fold trains on its test sample");
      const SvmSolution s = problem.train(fold.train, labels, params.C, params.eps);
      ++ev.trainings;
      record(fold.test, problem.predict(s, fold.test));
      if (log && (k + 1) % 100 == 0) {
        char line[64];
        std::snprintf(line, sizeof line, "  %zu/%zu folds", k + 1, folds.size());
        say(line);
      }
    }
  };
  const Grouping G = grouping(f);
  for (const FeatureGroup& g : G.groups) {
    std::string name = f.types[static_cast<std::size_t>(g.type)];
    for (std::size_t k = 0; k < g.stable_poses.size(); ++k)
      name += (k ? "," : " poses ") + std::to_string(g.stable_poses[k]);
    ev.groups.push_back(name);
  }
  ev.intra_by_group.assign(G.groups.size(), {});
  const std::vector<LooFold> intra_folds = intra_class_folds(f, G);
  std::vector<int> intra_pred(static_cast<std::size_t>(n), 0),
      inter_pred(static_cast<std::size_t>(n), 0);
  Stopwatch sw;
  say("intra-class leave-one-out (" + std::to_string(n) + " folds)");
  run(intra_folds, f.labels, [&](int i, int pred) {
    intra_pred[static_cast<std::size_t>(i)] = pred;
    ev.intra[f.type_of[i]].add(static_cast<GraspLabel>(f.labels[i]), static_cast<GraspLabel>(pred));
    ev.intra_by_group[static_cast<std::size_t>(G.group_of[i])].add(
        static_cast<GraspLabel>(f.labels[i]), static_cast<GraspLabel>(pred));
    if (pred != f.labels[i])
      ev.intra_misses.push_back(
          {i, static_cast<GraspLabel>(f.labels[i]), static_cast<GraspLabel>(pred)});
  });
  ev.intra_s = sw.seconds();
  sw.reset();
  say("inter-class leave-one-out (" + std::to_string(n) + " folds)");
  run(inter_class_folds(f.labels.size()), f.labels, [&](int i, int pred) {
    inter_pred[static_cast<std::size_t>(i)] = pred;
    ev.inter[f.type_of[i]].add(static_cast<GraspLabel>(f.labels[i]), static_cast<GraspLabel>(pred));
    if (pred != f.labels[i])
      ev.inter_misses.push_back(
          {i, static_cast<GraspLabel>(f.labels[i]), static_cast<GraspLabel>(pred)});
  });
  ev.inter_s = sw.seconds();
  if (!options.skew_deg.empty()) {
    say("outline angle, leave-one-out per class");
    angle_tallies(f, G, options, intra_pred, inter_pred, ev);
  }
  sw.reset();
  if (options.single_class) {
    const auto& folds = intra_folds;
    for (int p = 0; p < 3; ++p) {
      const int pose = static_cast<int>(kPoseLabels[p]);
      std::vector<int> bin(f.labels.size());
      for (std::size_t i = 0; i < bin.size(); ++i) bin[i] = f.labels[i] == pose ? 1 : -1;
      say("single-class leave-one-out, " + std::string(to_string(kPoseLabels[p])) + " vs rest");
      run(folds, bin, [&](int i, int pred) {
        auto& r = ev.single[f.type_of[i]][p];
        ++r.total;
        r.right += pred == bin[i];
      });
    }
  }
  ev.single_s = sw.seconds();

  // time per image: HOG (measured at extraction) + prediction with the final per-group classifier
  std::vector<double> pred_ms, total_ms, pred_cpu, total_cpu;
  for (std::size_t g = 0; g < G.groups.size() && options.time_per_image; ++g) {
    const FeatureGroup& grp = G.groups[g];
    const std::string& type = f.types[static_cast<std::size_t>(grp.type)];
    VerifierModel model;
    add_classifier(model, f, gram, group_subset(f, G, static_cast<int>(g)), type, params, 0.0,
                   grp.stable_poses);
    std::vector<float> raw(f.X.cols());
    for (int i = 0; i < n; ++i) {
      if (G.group_of[i] != static_cast<int>(g)) continue;
      for (Eigen::Index d = 0; d < f.X.cols(); ++d)
        raw[d] = f.X(i, d) / static_cast<float>(f.scale);
      const double cpu0 = process_cpu_ms();
      const VerifierVerdict v =
          model.classify_hog(raw, type, grp.stable_poses.empty() ? -1 : grp.stable_poses.front());
      const double cpu = process_cpu_ms() - cpu0;
      pred_ms.push_back(v.predict_ms);
      total_ms.push_back(v.predict_ms + f.hog_ms[i]);
      pred_cpu.push_back(cpu);
      total_cpu.push_back(cpu +
                          (i < static_cast<int>(f.hog_cpu_ms.size()) ? f.hog_cpu_ms[i] : 0.0));
    }
  }
  ev.hog_ms = summarize(f.hog_ms);
  ev.predict_ms = summarize(pred_ms);
  ev.total_ms = summarize(total_ms);
  ev.hog_cpu_ms = summarize(f.hog_cpu_ms);
  ev.predict_cpu_ms = summarize(pred_cpu);
  ev.total_cpu_ms = summarize(total_cpu);
  return ev;
}

namespace {
std::string pct(double v) {
  char b[16];
  std::snprintf(b, sizeof b, "%.2f%%", 100.0 * v);
  return b;
}

std::string table(const char* title, const std::vector<std::string>& types,
                  const std::vector<PoseStats>& st) {
  std::string out = std::string(title) + "\n";
  char b[256];
  auto row = [&](const char* name, auto get) {
    std::snprintf(b, sizeof b, "  %-26s", name);
    out += b;
    for (std::size_t t = 0; t < types.size(); ++t) {
      std::snprintf(b, sizeof b, " %12s", get(st[t]).c_str());
      out += b;
    }
    out += "\n";
  };
  auto num = [](int v) { return std::to_string(v); };
  row("Type", [&](const PoseStats& s) { return types[&s - st.data()]; });
  row("TP", [&](const PoseStats& s) { return num(s.tp); });
  row("TN", [&](const PoseStats& s) { return num(s.tn); });
  row("FP", [&](const PoseStats& s) { return num(s.fp); });
  row("FN", [&](const PoseStats& s) { return num(s.fn); });
  row("Substitution error (NS)", [&](const PoseStats& s) { return num(s.ns); });
  row("Total", [&](const PoseStats& s) { return num(s.total); });
  row("Precision", [&](const PoseStats& s) { return pct(s.precision()); });
  row("Recall", [&](const PoseStats& s) { return pct(s.recall()); });
  row("True negative rate", [&](const PoseStats& s) { return pct(s.true_negative_rate()); });
  row("Substitution error rate", [&](const PoseStats& s) { return pct(s.substitution_rate()); });
  row("Accuracy", [&](const PoseStats& s) { return pct(s.accuracy()); });
  row("Strict accuracy (ours)", [&](const PoseStats& s) { return pct(s.strict_accuracy()); });
  return out;
}

nlohmann::json stats_json(const std::vector<std::string>& types, const std::vector<PoseStats>& st) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t t = 0; t < types.size(); ++t) {
    const PoseStats& s = st[t];
    j[types[t]] = {{"TP", s.tp},
                   {"TN", s.tn},
                   {"FP", s.fp},
                   {"FN", s.fn},
                   {"NS", s.ns},
                   {"total", s.total},
                   {"precision", s.precision()},
                   {"recall", s.recall()},
                   {"true_negative_rate", s.true_negative_rate()},
                   {"substitution_error_rate", s.substitution_rate()},
                   {"accuracy", s.accuracy()},
                   {"strict_accuracy", s.strict_accuracy()}};
  }
  return j;
}
}  // namespace

std::string format_tables(const VerifierEvaluation& ev) {
  std::string out;
  char b[512];
  if (ev.synthetic)
    out += "NOTE: dataset generator '" + ev.generator +
           "' is SYNTHETIC (OpenCV drawing), not the simulated cell\n";
  out += "classifier: " + describe(ev.params) + ", HOG 208x416 (w x h), " +
         std::to_string(ev.trainings) + " libsvm trainings\n\n";
  out += "Single-class Lib-SVM recognition result (cf. table 7-1), intra-class leave-one-out\n";
  std::snprintf(b, sizeof b, "  %-26s", "Probability");
  out += b;
  for (const auto& t : ev.types) std::snprintf(b, sizeof b, " %12s", t.c_str()), out += b;
  out += "\n";
  const char* names[] = {"Correct", "Skewed (cw+ccw)", "  clockwise", "  counter-clockwise"};
  for (int r = 0; r < 4; ++r) {
    std::snprintf(b, sizeof b, "  %-26s", names[r]);
    out += b;
    for (std::size_t t = 0; t < ev.types.size(); ++t) {
      const auto& s = ev.single[t];
      double v = 0;
      if (r == 0) v = s[0].rate();
      if (r == 1)
        v = (s[1].total + s[2].total) ? double(s[1].right + s[2].right) / (s[1].total + s[2].total)
                                      : 0;
      if (r == 2) v = s[1].rate();
      if (r == 3) v = s[2].rate();
      std::snprintf(b, sizeof b, " %12s", pct(v).c_str());
      out += b;
    }
    out += "\n";
  }
  out += '\n';
  out += table("Intra-class statistics (cf. table 7-2)", ev.types, ev.intra);
  out += '\n';
  out += table("Inter-class statistics (cf. table 7-3)", ev.types, ev.inter);
  if (ev.groups.size() > ev.types.size()) {
    out += "\nIntra-class per stable-pose class (one classifier each):\n";
    for (std::size_t g = 0; g < ev.groups.size(); ++g) {
      const PoseStats& s = ev.intra_by_group[g];
      std::snprintf(
          b, sizeof b,
          "  %-24s total %3d  TP %3d TN %3d FP %2d FN %2d NS %2d  accuracy %s  strict %s\n",
          ev.groups[g].c_str(), s.total, s.tp, s.tn, s.fp, s.fn, s.ns, pct(s.accuracy()).c_str(),
          pct(s.strict_accuracy()).c_str());
      out += b;
    }
  }
  if (ev.with_angle) {
    out +=
        "\nWith the outline angle: held or not by the classifier, correct / cw / ccw by the\n"
        "leave-one-out skew estimate of the part's outline (outline_angle.hpp)\n";
    for (std::size_t g = 0; g < ev.groups.size() && g < ev.angle_variant_by_group.size(); ++g) {
      if (ev.angle_variant_by_group[g] < 0) continue;
      std::snprintf(b, sizeof b, "  %-24s outline variant %d, skew LOO RMSE %.2f deg\n",
                    ev.groups[g].c_str(), ev.angle_variant_by_group[g], ev.angle_rmse_by_group[g]);
      out += b;
    }
    out += '\n';
    out += table("Intra-class statistics with the outline angle", ev.types, ev.intra_angle);
    out += '\n';
    out += table("Inter-class statistics with the outline angle", ev.types, ev.inter_angle);
  }
  std::snprintf(
      b, sizeof b,
      "\ntime per image [ms]: HOG p50 %.2f p99 %.2f max %.2f | predict p50 %.3f p99 %.3f | "
      "HOG+predict p50 %.2f p99 %.2f max %.2f\n",
      ev.hog_ms.p50, ev.hog_ms.p99, ev.hog_ms.max, ev.predict_ms.p50, ev.predict_ms.p99,
      ev.total_ms.p50, ev.total_ms.p99, ev.total_ms.max);
  out += b;
  std::snprintf(b, sizeof b,
                "CPU time per image [ms]: HOG p50 %.2f p99 %.2f | predict p50 %.3f p99 %.3f | "
                "HOG+predict p50 %.2f p99 %.2f max %.2f\n",
                ev.hog_cpu_ms.p50, ev.hog_cpu_ms.p99, ev.predict_cpu_ms.p50, ev.predict_cpu_ms.p99,
                ev.total_cpu_ms.p50, ev.total_cpu_ms.p99, ev.total_cpu_ms.max);
  out += b;
  std::snprintf(b, sizeof b,
                "leave-one-out runtime [s]: intra %.1f, inter %.1f, single-class %.1f\n",
                ev.intra_s, ev.inter_s, ev.single_s);
  out += b;
  return out;
}

std::string evaluation_json(const VerifierEvaluation& ev) {
  nlohmann::json j;
  j["generator"] = ev.generator;
  j["synthetic"] = ev.synthetic;
  j["classifier"] = {{"kernel", std::string(to_string(ev.params.kernel))},
                     {"C", ev.params.C},
                     {"gamma", ev.params.gamma}};
  j["intra"] = stats_json(ev.types, ev.intra);
  j["inter"] = stats_json(ev.types, ev.inter);
  if (ev.with_angle) {
    j["intra_angle"] = stats_json(ev.types, ev.intra_angle);
    j["inter_angle"] = stats_json(ev.types, ev.inter_angle);
    nlohmann::json classes = nlohmann::json::object();
    for (std::size_t g = 0; g < ev.groups.size() && g < ev.angle_variant_by_group.size(); ++g)
      if (ev.angle_variant_by_group[g] >= 0)
        classes[ev.groups[g]] = {{"outline_variant", ev.angle_variant_by_group[g]},
                                 {"skew_loo_rmse_deg", ev.angle_rmse_by_group[g]}};
    j["angle_classes"] = classes;
  }
  j["intra_by_pose_class"] = stats_json(ev.groups, ev.intra_by_group);
  nlohmann::json sc = nlohmann::json::object();
  for (std::size_t t = 0; t < ev.types.size(); ++t) {
    const auto& s = ev.single[t];
    sc[ev.types[t]] = {{"correct", s[0].rate()},
                       {"skewed", (s[1].total + s[2].total)
                                      ? double(s[1].right + s[2].right) / (s[1].total + s[2].total)
                                      : 0.0},
                       {"clockwise", s[1].rate()},
                       {"counter_clockwise", s[2].rate()}};
  }
  j["single_class"] = sc;
  auto summ = [](const Summary& s) {
    return nlohmann::json{
        {"mean", s.mean}, {"p50", s.p50}, {"p99", s.p99}, {"max", s.max}, {"n", s.n}};
  };
  j["time_per_image_ms"] = {{"hog", summ(ev.hog_ms)},
                            {"predict", summ(ev.predict_ms)},
                            {"hog_plus_predict", summ(ev.total_ms)}};
  j["cpu_time_per_image_ms"] = {{"hog", summ(ev.hog_cpu_ms)},
                                {"predict", summ(ev.predict_cpu_ms)},
                                {"hog_plus_predict", summ(ev.total_cpu_ms)}};
  j["runtime_s"] = {{"intra", ev.intra_s},
                    {"inter", ev.inter_s},
                    {"single_class", ev.single_s},
                    {"gram", ev.gram_s}};
  j["trainings"] = ev.trainings;
  auto misses = [](const std::vector<VerifierEvaluation::Miss>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& m : v)
      a.push_back({{"sample", m.sample},
                   {"label", std::string(to_string(m.truth))},
                   {"predicted", std::string(to_string(m.predicted))}});
    return a;
  };
  j["misses"] = {{"intra", misses(ev.intra_misses)}, {"inter", misses(ev.inter_misses)}};
  return j.dump(2);
}

}  // namespace trackpick::grasp
