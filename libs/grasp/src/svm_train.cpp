// C-SVC training on a precomputed Gram matrix with libsvm; collapse of linear solutions.
#include "trackpick/grasp/svm_train.hpp"

#include <libsvm/svm.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include "trackpick/common/check.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {
namespace {

void quiet(const char*) {}

struct ModelDeleter {
  void operator()(svm_model* m) const { svm_free_and_destroy_model(&m); }
};
using ModelPtr = std::unique_ptr<svm_model, ModelDeleter>;

svm_parameter make_param(double C, double eps) {
  svm_parameter p{};
  p.svm_type = C_SVC;
  p.kernel_type = PRECOMPUTED;
  p.C = C;
  p.eps = eps;
  p.cache_size = 64;  // MB; the kernel is a table lookup, the cache only saves the copy
  p.shrinking = 1;
  p.probability = 0;
  p.nr_weight = 0;
  return p;
}

}  // namespace

std::string_view to_string(KernelType kernel) {
  return kernel == KernelType::linear ? "linear" : "rbf";
}

KernelType parse_kernel(std::string_view text) {
  if (text == "linear") return KernelType::linear;
  if (text == "rbf") return KernelType::rbf;
  throw Error("unknown kernel '" + std::string(text) + "' (expected linear or rbf)");
}

std::string describe(const SvmParams& params) {
  char buf[96];
  if (params.kernel == KernelType::linear)
    std::snprintf(buf, sizeof buf, "linear C=%g", params.C);
  else
    std::snprintf(buf, sizeof buf, "rbf C=%g gamma=%g", params.C, params.gamma);
  return buf;
}

Eigen::MatrixXd linear_gram(const FeatureMatrix& X) {
  // float GEMM (SIMD) then widen: 45,900 products of values <= 1 keep ~1e-6 relative error
  Eigen::MatrixXf g(X.rows(), X.rows());
  g.setZero();
  g.selfadjointView<Eigen::Lower>().rankUpdate(X);
  Eigen::MatrixXd out = g.cast<double>();
  out.triangularView<Eigen::StrictlyUpper>() = out.transpose();
  return out;
}

int ovo_vote(std::span<const int> labels, std::span<const double> decisions, double* score) {
  const int k = static_cast<int>(labels.size());
  TP_DEMAND(k >= 1, "a solution has at least one label");
  if (k == 1) {
    if (score) *score = 0;
    return labels[0];
  }
  int votes[16] = {};
  TP_DEMAND(k <= 16 && static_cast<int>(decisions.size()) == k * (k - 1) / 2,
            "one decision per pair");
  int p = 0;
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j, ++p) ++votes[decisions[p] > 0 ? i : j];
  int win = 0;
  for (int i = 1; i < k; ++i)
    if (votes[i] > votes[win]) win = i;
  if (score) {
    double sum = 0;
    int n = 0;
    p = 0;
    for (int i = 0; i < k; ++i)
      for (int j = i + 1; j < k; ++j, ++p) {
        if (i == win) sum += decisions[p], ++n;
        if (j == win) sum -= decisions[p], ++n;
      }
    *score = sum / n;
  }
  return labels[win];
}

struct KernelProblem::Impl {
  int n = 0;
  // row i: [0] = {0, i+1} (libsvm's sample serial), [k] = {k, K(i, k-1)}, [n+1] = {-1, 0}
  std::vector<std::vector<svm_node>> rows;
};

KernelProblem::KernelProblem(const Eigen::MatrixXd& g, KernelType kernel, double gamma)
    : impl_(std::make_unique<Impl>()) {
  if (g.rows() != g.cols() || g.rows() == 0)
    throw Error("kernel problem: Gram matrix must be square and non-empty");
  const int n = static_cast<int>(g.rows());
  impl_->n = n;
  impl_->rows.resize(n);
  for (int i = 0; i < n; ++i) {
    auto& r = impl_->rows[i];
    r.resize(n + 2);
    r[0] = {0, double(i + 1)};
    for (int k = 0; k < n; ++k) {
      double v = g(i, k);
      if (kernel == KernelType::rbf)
        v = std::exp(-gamma * std::max(0.0, g(i, i) + g(k, k) - 2 * v));
      r[k + 1] = {k + 1, v};
    }
    r[n + 1] = {-1, 0};
  }
  svm_set_print_string_function(&quiet);
}

KernelProblem::~KernelProblem() = default;

int KernelProblem::size() const { return impl_->n; }

double KernelProblem::kernel(int i, int j) const { return impl_->rows[i][j + 1].value; }

namespace {
struct Problem {
  std::vector<double> y;
  std::vector<svm_node*> x;
  svm_problem prob{};
};

Problem make_problem(const std::vector<std::vector<svm_node>>& rows, std::span<const int> train,
                     std::span<const int> labels) {
  const int n = static_cast<int>(rows.size());
  if (train.empty()) throw Error("svm training: empty training set");
  if (static_cast<int>(labels.size()) != n)
    throw Error("svm training: one label per sample needed");
  Problem p;
  p.y.reserve(train.size());
  p.x.reserve(train.size());
  std::vector<char> seen(n, 0);
  for (int idx : train) {
    if (idx < 0 || idx >= n) throw Error("svm training: sample index out of range");
    if (seen[idx]) throw Error("svm training: sample " + std::to_string(idx) + " listed twice");
    seen[idx] = 1;
    p.y.push_back(labels[idx]);
    p.x.push_back(const_cast<svm_node*>(rows[idx].data()));
  }
  p.prob.l = static_cast<int>(train.size());
  p.prob.y = p.y.data();
  p.prob.x = p.x.data();
  return p;
}
}  // namespace

SvmSolution KernelProblem::train(std::span<const int> train, std::span<const int> labels, double C,
                                 double eps) const {
  // one label only (e.g. a part type whose poses all count as correct, in a fold without its
  // negatives): nothing to separate, and libsvm leaves its per-class arrays unset then
  if (!train.empty() && std::all_of(train.begin(), train.end(),
                                    [&](int i) { return labels[i] == labels[train[0]]; })) {
    SvmSolution s;
    s.labels = {labels[train[0]]};
    return s;
  }
  Problem p = make_problem(impl_->rows, train, labels);
  const svm_parameter param = make_param(C, eps);
  if (const char* err = svm_check_parameter(&p.prob, &param))
    throw Error(std::string("libsvm: ") + err);
  ModelPtr m(svm_train(&p.prob, &param));
  if (!m) throw Error("libsvm: training failed");
  SvmSolution s;
  const int k = m->nr_class;
  s.labels.assign(m->label, m->label + k);
  s.n_sv = m->l;
  auto global = [&](int sv) { return static_cast<int>(m->SV[sv][0].value) - 1; };
  // support vectors per class from their own labels (libsvm groups them by class in label
  // order): Debian's libsvm 3.24 leaves model->nSV unset on some small precomputed problems
  std::vector<int> count(k, 0), start(k, 0);
  for (int a = 0; a < m->l; ++a)
    for (int i = 0; i < k; ++i)
      if (labels[global(a)] == m->label[i]) ++count[i];
  for (int i = 1; i < k; ++i) start[i] = start[i - 1] + count[i - 1];
  int pi = 0;
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j, ++pi) {
      OvoPair pair;
      pair.pos_label = m->label[i];
      pair.neg_label = m->label[j];
      pair.rho = m->rho[pi];
      for (int a = start[i]; a < start[i] + count[i]; ++a)
        if (m->sv_coef[j - 1][a] != 0)
          pair.sv.push_back(global(a)), pair.coef.push_back(m->sv_coef[j - 1][a]);
      for (int a = start[j]; a < start[j] + count[j]; ++a)
        if (m->sv_coef[i][a] != 0)
          pair.sv.push_back(global(a)), pair.coef.push_back(m->sv_coef[i][a]);
      s.pairs.push_back(std::move(pair));
    }
  return s;
}

void KernelProblem::decisions(const SvmSolution& s, int sample, std::vector<double>& out) const {
  TP_DEMAND(sample >= 0 && sample < impl_->n, "sample index in range");
  const auto& row = impl_->rows[sample];
  out.resize(s.pairs.size());
  for (std::size_t p = 0; p < s.pairs.size(); ++p) {
    double d = -s.pairs[p].rho;
    for (std::size_t a = 0; a < s.pairs[p].sv.size(); ++a)
      d += s.pairs[p].coef[a] * row[s.pairs[p].sv[a] + 1].value;
    out[p] = d;
  }
}

int KernelProblem::predict(const SvmSolution& s, int sample, double* score) const {
  std::vector<double> d;
  decisions(s, sample, d);
  return ovo_vote(s.labels, d, score);
}

int KernelProblem::predict_libsvm(std::span<const int> train, std::span<const int> labels, double C,
                                  int sample) const {
  Problem p = make_problem(impl_->rows, train, labels);
  const svm_parameter param = make_param(C, 1e-3);
  ModelPtr m(svm_train(&p.prob, &param));
  return static_cast<int>(svm_predict(m.get(), impl_->rows[sample].data()));
}

int LinearOvo::predict(std::span<const float> x, double* score) const {
  TP_DEMAND(static_cast<Eigen::Index>(x.size()) == W.cols(), "feature size matches the model");
  const Eigen::Map<const Eigen::VectorXf> v(x.data(), static_cast<Eigen::Index>(x.size()));
  double d[16];
  TP_DEMAND(W.rows() <= 16, "at most 16 pairs");
  for (Eigen::Index p = 0; p < W.rows(); ++p) d[p] = double(W.row(p).dot(v)) - rho[p];
  return ovo_vote(labels, std::span<const double>(d, static_cast<std::size_t>(W.rows())), score);
}

LinearOvo collapse_linear(const SvmSolution& s, const FeatureMatrix& X) {
  LinearOvo lin;
  lin.labels = s.labels;
  lin.W = FeatureMatrix::Zero(static_cast<Eigen::Index>(s.pairs.size()), X.cols());
  lin.rho.resize(static_cast<Eigen::Index>(s.pairs.size()));
  for (std::size_t p = 0; p < s.pairs.size(); ++p) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(X.cols());  // accumulate in double
    for (std::size_t a = 0; a < s.pairs[p].sv.size(); ++a)
      w += s.pairs[p].coef[a] * X.row(s.pairs[p].sv[a]).transpose().cast<double>();
    lin.W.row(static_cast<Eigen::Index>(p)) = w.cast<float>().transpose();
    lin.rho[static_cast<Eigen::Index>(p)] = s.pairs[p].rho;
    lin.pair_labels.emplace_back(s.pairs[p].pos_label, s.pairs[p].neg_label);
  }
  return lin;
}

std::vector<CvScore> cross_validate(const Eigen::MatrixXd& g, std::span<const int> labels,
                                    std::span<const int> subset,
                                    std::span<const SvmParams> candidates, int folds,
                                    std::uint64_t seed) {
  if (folds < 2) throw Error("cross-validation needs at least 2 folds");
  // stratified fold assignment: shuffle each label's samples, deal them round-robin
  std::mt19937_64 rng(seed);
  std::vector<int> fold_of(subset.size());
  std::vector<int> distinct;
  for (int idx : subset) distinct.push_back(labels[idx]);
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  int deal = 0;
  for (int lab : distinct) {
    std::vector<std::size_t> members;
    for (std::size_t k = 0; k < subset.size(); ++k)
      if (labels[subset[k]] == lab) members.push_back(k);
    std::shuffle(members.begin(), members.end(), rng);
    for (std::size_t m : members) fold_of[m] = deal++ % folds;
  }
  std::vector<CvScore> out;
  std::unique_ptr<KernelProblem> problem;
  double problem_gamma = -1;
  KernelType problem_kernel = KernelType::linear;
  for (const SvmParams& c : candidates) {
    if (!problem || c.kernel != problem_kernel ||
        (c.kernel == KernelType::rbf && c.gamma != problem_gamma)) {
      problem = std::make_unique<KernelProblem>(g, c.kernel, c.gamma);
      problem_kernel = c.kernel;
      problem_gamma = c.gamma;
    }
    int right = 0;
    for (int f = 0; f < folds; ++f) {
      std::vector<int> train, test;
      for (std::size_t k = 0; k < subset.size(); ++k)
        (fold_of[k] == f ? test : train).push_back(subset[k]);
      if (test.empty() || train.empty()) continue;
      const SvmSolution s = problem->train(train, labels, c.C, c.eps);
      for (int t : test) right += problem->predict(s, t) == labels[t];
    }
    out.push_back({c, double(right) / double(subset.size())});
  }
  return out;
}

std::vector<SvmParams> default_param_grid() {
  std::vector<SvmParams> grid;
  for (double C : {0.1, 1.0, 10.0, 100.0, 1000.0}) grid.push_back({KernelType::linear, C, 0, 1e-3});
  for (double gamma : {0.25, 1.0, 4.0})
    for (double C : {1.0, 10.0, 100.0}) grid.push_back({KernelType::rbf, C, gamma, 1e-3});
  return grid;
}

CvScore best_of(std::span<const CvScore> scores) {
  TP_DEMAND(!scores.empty(), "at least one score");
  CvScore best = scores[0];
  for (const CvScore& s : scores) {
    const bool better = s.accuracy > best.accuracy + 1e-12;
    const bool tie = std::abs(s.accuracy - best.accuracy) <= 1e-12;
    const bool simpler =
        (s.params.kernel == KernelType::linear && best.params.kernel != KernelType::linear) ||
        (s.params.kernel == best.params.kernel && s.params.C < best.params.C);
    if (better || (tie && simpler)) best = s;
  }
  return best;
}

}  // namespace trackpick::grasp
