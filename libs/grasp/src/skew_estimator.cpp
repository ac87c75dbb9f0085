// Skew regression on the verifier's HOG features (see skew_estimator.hpp).
#include "trackpick/grasp/skew_estimator.hpp"

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <sstream>

#include "json_number.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {
namespace {

constexpr const char* kMagic = "trackpick-skew 2";
constexpr const char* kMagicV1 = "trackpick-skew 1";

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

// the labels' skew ranges of the held images S: largest |skew| called correct, smallest skewed
void skew_ranges(const DatasetFeatures& f, const std::vector<int>& S,
                 const std::vector<double>& skew_deg, SkewRegressor& r) {
  double correct_max = 0, skewed_min = std::numeric_limits<double>::infinity();
  for (const int i : S) {
    const double a = std::abs(skew_deg[static_cast<std::size_t>(i)]);
    if (static_cast<GraspLabel>(f.labels[static_cast<std::size_t>(i)]) == GraspLabel::correct)
      correct_max = std::max(correct_max, a);
    else
      skewed_min = std::min(skewed_min, a);
  }
  r.correct_max_deg = correct_max;
  r.skewed_min_deg = std::isfinite(skewed_min) ? skewed_min : correct_max;
}

// the outline estimator of the held images S, kept when its leave-one-out error beats the HOG
// regression's (r.loo_rmse_deg); the variant with the smaller error of the two
void fit_outline(const DatasetFeatures& f, const std::vector<int>& S,
                 const std::vector<double>& skew_deg, SkewRegressor& r) {
  if (f.outlines.size() != f.labels.size()) return;  // hand-built features: no outlines
  std::vector<double> y;
  std::vector<bool> ref_flags;
  for (const int i : S) {
    y.push_back(skew_deg[static_cast<std::size_t>(i)]);
    ref_flags.push_back(static_cast<GraspLabel>(f.labels[static_cast<std::size_t>(i)]) ==
                        GraspLabel::correct);
  }
  const std::unique_ptr<bool[]> ref(new bool[ref_flags.size()]);
  std::copy(ref_flags.begin(), ref_flags.end(), ref.get());
  const std::span<const bool> refs(ref.get(), ref_flags.size());
  if (std::count(ref_flags.begin(), ref_flags.end(), true) < 2) return;
  for (int v = 0; v < kOutlineVariants; ++v) {
    std::vector<OutlineHistogram> h;
    for (const int i : S)
      h.push_back(f.outlines[static_cast<std::size_t>(i)][static_cast<std::size_t>(v)]);
    double sse = 0, worst = 0, least_match = 1;
    try {
      const OutlineLoo loo = outline_angle_loo(h, y, refs, v);
      for (std::size_t k = 0; k < y.size(); ++k) {
        const double e = loo.estimate_deg[k] - y[k];
        sse += e * e;
        worst = std::max(worst, std::abs(e));
        least_match = std::min(least_match, loo.match[k]);
      }
    } catch (const Error&) {
      continue;  // no turn to fit (the outlines do not change): this variant cannot estimate
    }
    const double rmse = std::sqrt(sse / static_cast<double>(y.size()));
    const double to_beat = r.outline ? r.outline->loo_rmse_deg : r.loo_rmse_deg;
    if (!(rmse < to_beat)) continue;
    OutlineAngle a = fit_outline_angle(h, y, refs, v);
    a.loo_rmse_deg = rmse;
    a.loo_max_deg = worst;
    a.min_match = std::max(0.0, least_match - kOutlineMatchMargin);
    r.outline = a;
  }
}

}  // namespace

GraspLabel label_of(double skew_deg, const SkewRegressor& r) {
  if (!(std::abs(skew_deg) > r.label_threshold_deg())) return GraspLabel::correct;
  return skew_deg > 0 ? GraspLabel::clockwise : GraspLabel::counter_clockwise;
}

SkewEstimator SkewEstimator::train(const DatasetFeatures& f, const Eigen::MatrixXd& gram,
                                   const std::vector<double>& skew_deg,
                                   const std::vector<double>& lambdas) {
  const auto n_all = static_cast<std::size_t>(f.X.rows());
  if (skew_deg.size() != n_all || gram.rows() != f.X.rows())
    throw Error("skew estimator: " + std::to_string(skew_deg.size()) + " skews and a " +
                std::to_string(gram.rows()) + "-row Gram matrix for " + std::to_string(n_all) +
                " samples");
  if (lambdas.empty()) throw Error("skew estimator: no ridge weights to choose from");
  SkewEstimator est;
  est.scale_ = f.scale;
  est.dim_ = static_cast<std::size_t>(f.X.cols());
  const Grouping G = grouping(f);
  for (std::size_t g = 0; g < G.groups.size(); ++g) {
    const std::size_t t = static_cast<std::size_t>(G.groups[g].type);
    std::vector<int> S;
    bool skewed = false;
    for (std::size_t i = 0; i < n_all; ++i) {
      if (G.group_of[i] != static_cast<int>(g) || !std::isfinite(skew_deg[i])) continue;
      const auto label = static_cast<GraspLabel>(f.labels[i]);
      if (label == GraspLabel::negative) continue;
      skewed |= label == GraspLabel::clockwise || label == GraspLabel::counter_clockwise;
      S.push_back(static_cast<int>(i));
    }
    if (!skewed || S.size() < 4) continue;  // no skew to learn (yaw-symmetric part) or too few
    const auto n = static_cast<Eigen::Index>(S.size());
    Eigen::MatrixXd K(n, n);
    Eigen::VectorXd y(n);
    for (Eigen::Index a = 0; a < n; ++a) {
      y[a] = skew_deg[static_cast<std::size_t>(S[static_cast<std::size_t>(a)])];
      for (Eigen::Index b = 0; b < n; ++b)
        K(a, b) = gram(S[static_cast<std::size_t>(a)], S[static_cast<std::size_t>(b)]);
    }
    // the intercept is not penalised: centre the features (kernel) and the targets
    const double y_mean = y.mean();
    const Eigen::VectorXd yc = y.array() - y_mean;
    const Eigen::VectorXd row_mean = K.rowwise().mean();
    const double all_mean = K.mean();
    Eigen::MatrixXd Kc = K;
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = 0; b < n; ++b)
        Kc(a, b) = K(a, b) - row_mean[a] - row_mean[b] + all_mean;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kc);
    const Eigen::MatrixXd& V = eig.eigenvectors();
    const Eigen::VectorXd d = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::VectorXd Vty = V.transpose() * yc;
    const double scale = d.sum() / static_cast<double>(n);  // lambdas are relative to it
    SkewRegressor best;
    best.loo_rmse_deg = std::numeric_limits<double>::infinity();
    Eigen::VectorXd best_alpha;
    for (const double rel : lambdas) {
      const double lambda = rel * scale;
      const Eigen::VectorXd shrink = d.array() / (d.array() + lambda);
      const Eigen::VectorXd fit = V * (shrink.asDiagonal() * Vty);  // centred fitted values
      // exact leave-one-out residuals: r_i / (1 - H_ii), H = 11^T/n + Kc (Kc + lambda I)^-1
      double sse = 0, worst = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const double h = 1.0 / static_cast<double>(n) +
                         (V.row(i).array().square() * shrink.transpose().array()).sum();
        const double e = (yc[i] - fit[i]) / std::max(1e-9, 1.0 - h);
        sse += e * e;
        worst = std::max(worst, std::abs(e));
      }
      const double rmse = std::sqrt(sse / static_cast<double>(n));
      if (rmse < best.loo_rmse_deg) {
        best.loo_rmse_deg = rmse;
        best.loo_max_deg = worst;
        best.lambda = lambda;
        best_alpha = V * ((d.array() + lambda).inverse().matrix().asDiagonal() * Vty);
      }
    }
    // w = sum alpha_i (x_i - mean x) = X_S^T alpha (alpha sums to zero), bias = y_mean - w . mean x
    Eigen::VectorXf w = Eigen::VectorXf::Zero(f.X.cols());
    Eigen::VectorXf x_mean = Eigen::VectorXf::Zero(f.X.cols());
    for (Eigen::Index a = 0; a < n; ++a) {
      const auto row = f.X.row(S[static_cast<std::size_t>(a)]);
      w += static_cast<float>(best_alpha[a]) * row.transpose();
      x_mean += row.transpose();
    }
    x_mean /= static_cast<float>(n);
    best.part_type = f.types[t];
    best.stable_poses = G.groups[g].stable_poses;
    best.w.assign(w.data(), w.data() + w.size());
    best.bias = y_mean - static_cast<double>(w.dot(x_mean));
    best.n_train = static_cast<int>(n);
    best.range_deg = y.cwiseAbs().maxCoeff();
    skew_ranges(f, S, skew_deg, best);
    fit_outline(f, S, skew_deg, best);
    est.regressors_.push_back(std::move(best));
  }
  return est;
}

const SkewRegressor* SkewEstimator::find(const std::string& part_type, int stable_pose) const {
  if (stable_pose >= 0)
    for (const auto& r : regressors_)
      if (r.part_type == part_type && std::find(r.stable_poses.begin(), r.stable_poses.end(),
                                                stable_pose) != r.stable_poses.end())
        return &r;
  for (const auto& r : regressors_)
    if (r.part_type == part_type && (stable_pose < 0 || r.stable_poses.empty())) return &r;
  return nullptr;
}

double SkewEstimator::estimate_deg(std::span<const float> hog, const std::string& part_type,
                                   int stable_pose) const {
  const SkewRegressor* r = find(part_type, stable_pose);
  if (!r)
    throw Error("skew estimator: no regressor for part type '" + part_type + "'" +
                (stable_pose >= 0 ? " stable pose " + std::to_string(stable_pose) : ""));
  if (hog.size() != r->w.size())
    throw Error("skew estimator: HOG of " + std::to_string(hog.size()) +
                " values, the regressor has " + std::to_string(r->w.size()));
  double s = 0;
  for (std::size_t i = 0; i < hog.size(); ++i) s += static_cast<double>(hog[i]) * r->w[i];
  return s * scale_ + r->bias;
}

std::optional<double> SkewEstimator::outline_estimate_deg(const ImageView& frame,
                                                          const std::string& part_type,
                                                          int stable_pose) const {
  const SkewRegressor* r = find(part_type, stable_pose);
  if (!r || !r->outline) return std::nullopt;
  const double s =
      r->outline->estimate_deg(outline_histogram(frame, outline_variant(r->outline->variant)));
  if (!std::isfinite(s)) return std::nullopt;
  return s;
}

double SkewEstimator::estimate_deg(std::span<const float> hog, const ImageView& frame,
                                   const std::string& part_type, int stable_pose) const {
  if (const std::optional<double> s = outline_estimate_deg(frame, part_type, stable_pose))
    return *s;
  return estimate_deg(hog, part_type, stable_pose);
}

void SkewEstimator::save(const std::string& path) const {
  std::string payload;
  for (const auto& r : regressors_) {
    payload.append(reinterpret_cast<const char*>(r.w.data()), r.w.size() * sizeof(float));
    if (r.outline)
      payload.append(reinterpret_cast<const char*>(r.outline->reference.data()),
                     r.outline->reference.size() * sizeof(float));
  }
  nlohmann::json h;
  h["feature_size"] = dim_;
  h["scale"] = scale_;
  h["payload_bytes"] = payload.size();
  h["fnv1a64"] = std::to_string(fnv1a(payload.data(), payload.size()));
  h["regressors"] = nlohmann::json::array();
  for (const auto& r : regressors_) {
    nlohmann::json j = {{"part_type", r.part_type},
                        {"stable_poses", r.stable_poses},
                        {"bias", r.bias},
                        {"lambda", r.lambda},
                        {"n_train", r.n_train},
                        {"loo_rmse_deg", r.loo_rmse_deg},
                        {"loo_max_deg", r.loo_max_deg},
                        {"range_deg", r.range_deg},
                        {"correct_max_deg", r.correct_max_deg},
                        {"skewed_min_deg", r.skewed_min_deg}};
    if (r.outline)
      j["outline"] = {{"variant", r.outline->variant},
                      {"slope", r.outline->slope},
                      {"bias", r.outline->bias},
                      {"n_train", r.outline->n_train},
                      {"loo_rmse_deg", r.outline->loo_rmse_deg},
                      {"loo_max_deg", r.outline->loo_max_deg},
                      {"min_match", r.outline->min_match}};
    h["regressors"].push_back(std::move(j));
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error("cannot write skew estimator " + path);
  out << kMagic << "\n" << h.dump() << "\n";
  out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  if (!out.flush()) throw Error("cannot write skew estimator " + path + " (disk full?)");
}

SkewEstimator SkewEstimator::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error("skew estimator " + path +
                ": cannot open (make it with `trackpick train-verifier`)");
  std::string magic, header;
  std::getline(in, magic);
  if (magic != kMagic && magic != kMagicV1)
    throw Error("skew estimator " + path + ": not a skew estimator file (line 1 is not '" + kMagic +
                "')");
  std::getline(in, header);
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(header);
  } catch (const std::exception& e) {
    throw Error("skew estimator " + path + ": corrupt header (" + e.what() + ")");
  }
  SkewEstimator est;
  using detail::json_number;  // type-checked: nlohmann's own cast of an out-of-range float is UB
  using detail::json_numbers;
  try {
    est.dim_ = json_number<std::size_t>(h.at("feature_size"));
    est.scale_ = json_number<double>(h.at("scale"));
    const auto bytes = json_number<std::size_t>(h.at("payload_bytes"));
    // the rest of the file, then its size compared: a header claiming terabytes allocates nothing
    const std::string payload((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    if (payload.size() != bytes)
      throw Error("skew estimator " + path + ": payload truncated or of the wrong size");
    if (std::to_string(fnv1a(payload.data(), bytes)) != h.at("fnv1a64").get<std::string>())
      throw Error("skew estimator " + path + ": checksum mismatch (corrupt file)");
    std::size_t off = 0;
    // the next n float32 of the payload into dst (off <= bytes; no product to wrap)
    auto take = [&](float* dst, std::size_t n, const char* what) {
      if (n > (bytes - off) / sizeof(float))
        throw Error("skew estimator " + path + ": payload shorter than its " + what);
      std::memcpy(dst, payload.data() + off, n * sizeof(float));
      off += n * sizeof(float);
    };
    for (const auto& j : h.at("regressors")) {
      SkewRegressor r;
      r.part_type = j.at("part_type").get<std::string>();
      if (j.contains("stable_poses")) r.stable_poses = json_numbers<int>(j.at("stable_poses"));
      r.bias = json_number<double>(j.at("bias"));
      r.lambda = json_number<double>(j.at("lambda"));
      r.n_train = json_number<int>(j.at("n_train"));
      r.loo_rmse_deg = json_number<double>(j.at("loo_rmse_deg"));
      r.loo_max_deg = json_number<double>(j.at("loo_max_deg"));
      r.range_deg = json_number<double>(j.at("range_deg"));
      if (j.contains("correct_max_deg")) {
        r.correct_max_deg = json_number<double>(j.at("correct_max_deg"));
        r.skewed_min_deg = json_number<double>(j.at("skewed_min_deg"));
      }
      if (est.dim_ > bytes / sizeof(float))
        throw Error("skew estimator " + path + ": payload shorter than its regressors");
      r.w.resize(est.dim_);
      take(r.w.data(), est.dim_, "regressors");
      if (j.contains("outline")) {
        const auto& o = j.at("outline");
        OutlineAngle a;
        a.variant = json_number<int>(o.at("variant"));
        if (a.variant < 0 || a.variant >= kOutlineVariants)
          throw Error("skew estimator " + path + ": outline variant " + std::to_string(a.variant) +
                      " unknown");
        a.slope = json_number<double>(o.at("slope"));
        a.bias = json_number<double>(o.at("bias"));
        a.n_train = json_number<int>(o.at("n_train"));
        a.loo_rmse_deg = json_number<double>(o.at("loo_rmse_deg"));
        a.loo_max_deg = json_number<double>(o.at("loo_max_deg"));
        a.min_match = json_number<double>(o.at("min_match"));
        take(a.reference.data(), a.reference.size(), "outline references");
        r.outline = a;
      }
      est.regressors_.push_back(std::move(r));
    }
    if (off != bytes)
      throw Error("skew estimator " + path + ": payload longer than its regressors");
  } catch (const nlohmann::json::exception& e) {
    throw Error("skew estimator " + path + ": bad header field (" + e.what() + ")");
  }
  return est;
}

std::string skew_estimator_path(const std::string& model_path) { return model_path + ".skew"; }

}  // namespace trackpick::grasp
