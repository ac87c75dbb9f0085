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
#include <sstream>

#include "json_number.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {
namespace {

constexpr const char* kMagic = "trackpick-skew 1";

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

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

void SkewEstimator::save(const std::string& path) const {
  std::string payload;
  for (const auto& r : regressors_)
    payload.append(reinterpret_cast<const char*>(r.w.data()), r.w.size() * sizeof(float));
  nlohmann::json h;
  h["feature_size"] = dim_;
  h["scale"] = scale_;
  h["payload_bytes"] = payload.size();
  h["fnv1a64"] = std::to_string(fnv1a(payload.data(), payload.size()));
  h["regressors"] = nlohmann::json::array();
  for (const auto& r : regressors_)
    h["regressors"].push_back({{"part_type", r.part_type},
                               {"stable_poses", r.stable_poses},
                               {"bias", r.bias},
                               {"lambda", r.lambda},
                               {"n_train", r.n_train},
                               {"loo_rmse_deg", r.loo_rmse_deg},
                               {"loo_max_deg", r.loo_max_deg},
                               {"range_deg", r.range_deg}});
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
  if (magic != kMagic)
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
      if (est.dim_ > (bytes - off) / sizeof(float))  // (off <= bytes; no product to wrap)
        throw Error("skew estimator " + path + ": payload shorter than its regressors");
      r.w.resize(est.dim_);
      std::memcpy(r.w.data(), payload.data() + off, est.dim_ * sizeof(float));
      off += est.dim_ * sizeof(float);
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
