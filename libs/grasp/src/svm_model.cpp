// The verifier model file: linear classifiers as collapsed weight rows, RBF ones in libsvm format.
#include "trackpick/grasp/svm_model.hpp"

#include <libsvm/svm.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "json_number.hpp"
#include "trackpick/common/check.hpp"
#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::grasp {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr const char* kMagic = "trackpick-verifier 1";

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 0xcbf29ce484222325ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  return h;
}

std::string hex(std::uint64_t v) {
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

// The HOG geometry of a model file, checked before anything divides by it or sizes a buffer
// from it: positive sizes up to a 4096 px window, block inside the window, cells tiling blocks
// and strides tiling the window.
void check_layout(const HogLayout& L, const std::string& path) {
  auto bad = [&](const std::string& what) {
    throw Error(path + ": corrupt verifier model (HOG layout: " + what + ")");
  };
  for (const auto& [name, v] : {std::pair<const char*, int>{"win_width", L.win_width},
                                {"win_height", L.win_height},
                                {"block", L.block},
                                {"stride", L.stride},
                                {"cell", L.cell}})
    if (v < 1 || v > 4096) bad(std::string(name) + " " + std::to_string(v) + " not in 1..4096");
  if (L.bins < 1 || L.bins > 180) bad("bins " + std::to_string(L.bins) + " not in 1..180");
  if (L.block > L.win_width || L.block > L.win_height) bad("block larger than the window");
  if (L.block % L.cell != 0 || (L.win_width - L.block) % L.stride != 0 ||
      (L.win_height - L.block) % L.stride != 0)
    bad("window, block, stride and cell sizes do not tile");
  if (L.size() > (std::size_t{1} << 24))
    bad("descriptor of " + std::to_string(L.size()) + " values");
}

std::string read_all(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open " + what + " (missing?)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

double hog_scale_factor(const HogLayout& layout) {
  return 1.0 / std::sqrt(static_cast<double>(layout.blocks_x()) * layout.blocks_y());
}

struct LibsvmDeleter {
  void operator()(svm_model* m) const {
    if (m) svm_free_and_destroy_model(&m);
  }
};

// an RBF classifier: libsvm model, either loaded (libsvm owns it) or built from a solution
struct KernelClassifier {
  // storage for a model built here (free_sv = 0 -> libsvm frees nothing of ours)
  std::vector<std::vector<svm_node>> sv_nodes;
  std::vector<svm_node*> sv_ptrs;
  std::vector<std::vector<double>> coef_rows;
  std::vector<double*> coef_ptrs;
  std::vector<double> rho;
  std::vector<int> label, nsv;
  svm_model built{};
  std::unique_ptr<svm_model, LibsvmDeleter> loaded;
  const svm_model* model() const { return loaded ? loaded.get() : &built; }
};

struct Classifier {
  ClassifierInfo info;
  LinearOvo linear;                          // kernel == linear
  std::shared_ptr<KernelClassifier> kernel;  // kernel == rbf
};

struct VerifierModel::Impl {
  HogLayout layout;
  HogExtractor hog{layout};
  double scale = hog_scale_factor(layout);
  std::vector<Classifier> classifiers;

  const Classifier* lookup(const std::string& type, int pose) const {
    const std::string key = type.empty() ? "*" : type;
    if (pose >= 0)
      for (const auto& c : classifiers)
        if (c.info.part_type == key &&
            std::find(c.info.stable_poses.begin(), c.info.stable_poses.end(), pose) !=
                c.info.stable_poses.end())
          return &c;
    for (const auto& c : classifiers)
      if (c.info.part_type == key && c.info.stable_poses.empty()) return &c;
    if (pose < 0)  // no pose given: the type's first classifier
      for (const auto& c : classifiers)
        if (c.info.part_type == key) return &c;
    return nullptr;
  }
  const Classifier& find(const std::string& type, int pose) const {
    if (const Classifier* c = lookup(type, pose)) return *c;
    std::string msg = "verifier model has no classifier for part type '";
    msg += type.empty() ? std::string("*") : type;
    msg += '\'';
    if (pose >= 0) {
      msg += " stable pose ";
      msg += std::to_string(pose);
    }
    msg += " (has:";
    for (const auto& c : classifiers) {
      msg += ' ';
      msg += c.info.part_type;
      for (std::size_t k = 0; k < c.info.stable_poses.size(); ++k) {
        msg += k ? "," : " poses ";
        msg += std::to_string(c.info.stable_poses[k]);
      }
      msg += ';';
    }
    msg += ')';
    throw Error(msg);
  }
};

VerifierModel::VerifierModel() : impl_(std::make_unique<Impl>()) {}
VerifierModel::~VerifierModel() = default;
VerifierModel::VerifierModel(VerifierModel&&) noexcept = default;
VerifierModel& VerifierModel::operator=(VerifierModel&&) noexcept = default;

const HogLayout& VerifierModel::hog_layout() const { return impl_->layout; }
double VerifierModel::scale_factor() const { return impl_->scale; }

std::vector<ClassifierInfo> VerifierModel::classifiers() const {
  std::vector<ClassifierInfo> out;
  for (const auto& c : impl_->classifiers) out.push_back(c.info);
  return out;
}

void VerifierModel::add_linear(const ClassifierInfo& info, const LinearOvo& weights) {
  if (weights.W.cols() != static_cast<Eigen::Index>(impl_->layout.size()))
    throw Error("verifier model: linear weights do not match the HOG size");
  Classifier c;
  c.info = info;
  c.info.params.kernel = KernelType::linear;
  c.info.labels = weights.labels;
  c.linear = weights;
  impl_->classifiers.push_back(std::move(c));
}

namespace {
// a libsvm model of `s` whose support vectors are rows of X: SVs grouped by class as libsvm
// stores them, the class of each read from the sign of its coefficient (alpha_i y_i)
std::shared_ptr<KernelClassifier> build_libsvm(const SvmSolution& s, const FeatureMatrix& X,
                                               int kernel_type, double gamma, double C) {
  auto kc = std::make_shared<KernelClassifier>();
  const int k = static_cast<int>(s.labels.size());
  std::map<int, int> class_of;  // global sample -> class position
  for (const auto& pr : s.pairs) {
    const int pi = static_cast<int>(std::find(s.labels.begin(), s.labels.end(), pr.pos_label) -
                                    s.labels.begin());
    const int nj = static_cast<int>(std::find(s.labels.begin(), s.labels.end(), pr.neg_label) -
                                    s.labels.begin());
    for (std::size_t a = 0; a < pr.sv.size(); ++a) class_of[pr.sv[a]] = pr.coef[a] > 0 ? pi : nj;
  }
  std::vector<std::vector<int>> by_class(k);
  for (const auto& [g, c] : class_of) by_class[c].push_back(g);
  std::vector<int> order;
  std::map<int, int> pos;
  for (int c = 0; c < k; ++c)
    for (int g : by_class[c]) pos[g] = static_cast<int>(order.size()), order.push_back(g);
  const int l = static_cast<int>(order.size());
  kc->coef_rows.assign(std::max(1, k - 1), std::vector<double>(l, 0.0));
  int p = 0;
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j, ++p) {
      const auto& pr = s.pairs[p];
      for (std::size_t a = 0; a < pr.sv.size(); ++a) {
        const int at = pos[pr.sv[a]];
        // libsvm: an SV of class i keeps its (i,j) coefficient in row j-1, one of class j in row i
        if (class_of[pr.sv[a]] == i)
          kc->coef_rows[j - 1][at] = pr.coef[a];
        else
          kc->coef_rows[i][at] = pr.coef[a];
      }
      kc->rho.push_back(pr.rho);
    }
  kc->sv_nodes.resize(l);
  for (int a = 0; a < l; ++a) {
    auto& nodes = kc->sv_nodes[a];
    const auto row = X.row(order[a]);
    for (Eigen::Index d = 0; d < row.size(); ++d)
      if (row[d] != 0.0f) nodes.push_back({static_cast<int>(d + 1), double(row[d])});
    nodes.push_back({-1, 0});
    kc->sv_ptrs.push_back(nodes.data());
  }
  for (auto& r : kc->coef_rows) kc->coef_ptrs.push_back(r.data());
  kc->label = s.labels;
  for (int c = 0; c < k; ++c) kc->nsv.push_back(static_cast<int>(by_class[c].size()));
  svm_model& m = kc->built;
  m.param.svm_type = C_SVC;
  m.param.kernel_type = kernel_type;
  m.param.gamma = gamma;
  m.param.C = C;
  m.nr_class = k;
  m.l = l;
  m.SV = kc->sv_ptrs.data();
  m.sv_coef = kc->coef_ptrs.data();
  m.rho = kc->rho.data();
  m.label = kc->label.data();
  m.nSV = kc->nsv.data();
  m.free_sv = 0;
  return kc;
}
}  // namespace

std::size_t write_libsvm_model(const std::string& path, const SvmSolution& solution,
                               const FeatureMatrix& X, const SvmParams& params) {
  const auto kc = build_libsvm(solution, X, params.kernel == KernelType::linear ? LINEAR : RBF,
                               params.gamma, params.C);
  if (svm_save_model(path.c_str(), kc->model()) != 0)
    throw Error(path + ": cannot write libsvm model");
  return static_cast<std::size_t>(fs::file_size(path));
}

void VerifierModel::add_kernel(const ClassifierInfo& info, const SvmSolution& s,
                               const FeatureMatrix& X) {
  if (info.params.kernel != KernelType::rbf)
    throw Error("verifier model: add_kernel needs an RBF classifier");
  Classifier c;
  c.info = info;
  c.info.labels = s.labels;
  c.kernel = build_libsvm(s, X, RBF, info.params.gamma, info.params.C);
  c.info.n_sv = c.kernel->built.l;
  impl_->classifiers.push_back(std::move(c));
}

void VerifierModel::save(const std::string& path) const {
  std::vector<float> payload;
  json cls = json::array();
  for (std::size_t i = 0; i < impl_->classifiers.size(); ++i) {
    const Classifier& c = impl_->classifiers[i];
    json o;
    o["part_type"] = c.info.part_type;
    if (!c.info.stable_poses.empty()) o["stable_poses"] = c.info.stable_poses;
    o["kernel"] = std::string(to_string(c.info.params.kernel));
    o["C"] = c.info.params.C;
    o["gamma"] = c.info.params.gamma;
    o["cv_accuracy"] = c.info.cv_accuracy;
    o["n_train"] = c.info.n_train;
    o["n_sv"] = c.info.n_sv;
    o["labels"] = c.info.labels;
    if (c.info.params.kernel == KernelType::linear) {
      json pairs = json::array();
      for (Eigen::Index p = 0; p < c.linear.W.rows(); ++p) {
        pairs.push_back({{"pos", c.linear.pair_labels[p].first},
                         {"neg", c.linear.pair_labels[p].second},
                         {"rho", c.linear.rho[p]},
                         {"offset", payload.size()}});
        payload.insert(payload.end(), c.linear.W.row(p).data(),
                       c.linear.W.row(p).data() + c.linear.W.cols());
      }
      o["pairs"] = std::move(pairs);
    } else {
      const std::string side = path + "." + std::to_string(i) + ".libsvm";
      if (svm_save_model(side.c_str(), c.kernel->model()) != 0)
        throw Error(side + ": cannot write libsvm model");
      const std::string bytes = read_all(side, "libsvm model");
      o["libsvm_file"] = fs::path(side).filename().string();
      o["libsvm_bytes"] = bytes.size();
      o["libsvm_fnv1a64"] = hex(fnv1a(bytes.data(), bytes.size()));
    }
    cls.push_back(std::move(o));
  }
  const HogLayout& L = impl_->layout;
  json h;
  h["hog"] = {{"win_width", L.win_width}, {"win_height", L.win_height},
              {"block", L.block},         {"stride", L.stride},
              {"cell", L.cell},           {"bins", L.bins},
              {"size", L.size()}};
  h["frame"] = {{"width", kWebcamWidth}, {"height", kWebcamHeight}};
  h["scaling"] = {{"kind", "uniform"}, {"factor", impl_->scale}};
  h["classifiers"] = std::move(cls);
  h["payload_floats"] = payload.size();
  h["payload_fnv1a64"] = hex(fnv1a(payload.data(), payload.size() * sizeof(float)));
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(path + ": cannot write verifier model");
  out << kMagic << "\n" << h.dump() << "\n";
  out.write(reinterpret_cast<const char*>(payload.data()),
            static_cast<std::streamsize>(payload.size() * sizeof(float)));
  if (!out) throw Error(path + ": write failed");
}

VerifierModel VerifierModel::load(const std::string& path) {
  // every number through json_number: nlohmann's own conversion of an out-of-range float is UB
  using detail::json_number;
  using detail::json_numbers;
  const std::string all = read_all(path, "verifier model");
  const std::size_t l1 = all.find('\n');
  if (l1 == std::string::npos || all.compare(0, l1, kMagic) != 0)
    throw Error(path + ": not a trackpick verifier model (expected first line '" +
                std::string(kMagic) + "')");
  const std::size_t l2 = all.find('\n', l1 + 1);
  if (l2 == std::string::npos) throw Error(path + ": corrupt verifier model (header truncated)");
  json h;
  try {
    h = json::parse(all.substr(l1 + 1, l2 - l1 - 1));
  } catch (const json::exception& e) {
    throw Error(path + ": corrupt verifier model header: " + e.what());
  }
  VerifierModel m;
  try {
    const json& hg = h.at("hog");
    HogLayout L;
    L.win_width = json_number<int>(hg.at("win_width"));
    L.win_height = json_number<int>(hg.at("win_height"));
    L.block = json_number<int>(hg.at("block"));
    L.stride = json_number<int>(hg.at("stride"));
    L.cell = json_number<int>(hg.at("cell"));
    L.bins = json_number<int>(hg.at("bins"));
    check_layout(L, path);
    if (json_number<std::size_t>(hg.at("size")) != L.size())
      throw Error(path + ": corrupt verifier model (HOG size mismatch)");
    if (h.at("frame").at("width") != kWebcamWidth || h.at("frame").at("height") != kWebcamHeight)
      throw Error(path + ": model made for another frame size");
    m.impl_->layout = L;
    try {
      m.impl_->hog = HogExtractor(L);
    } catch (const std::exception& e) {
      throw Error(path + ": corrupt verifier model (" + e.what() + ")");
    }
    m.impl_->scale = json_number<double>(h.at("scaling").at("factor"));
    if (h.at("scaling").at("kind") != "uniform" || !(m.impl_->scale > 0))
      throw Error(path + ": corrupt verifier model (bad scaling)");
    const std::size_t nf = json_number<std::size_t>(h.at("payload_floats"));
    const std::size_t payload_bytes = all.size() - (l2 + 1);
    // compared by division: nf * sizeof(float) wraps for a huge count and could match
    if (payload_bytes % sizeof(float) != 0 || payload_bytes / sizeof(float) != nf)
      throw Error(path + ": corrupt verifier model (payload is " +
                  std::to_string(all.size() - l2 - 1) + " bytes, header says " +
                  std::to_string(nf * sizeof(float)) + "; truncated?)");
    const char* payload = all.data() + l2 + 1;
    if (hex(fnv1a(payload, nf * sizeof(float))) != h.at("payload_fnv1a64").get<std::string>())
      throw Error(path + ": corrupt verifier model (payload checksum mismatch)");
    const std::size_t dim = L.size();
    for (const json& o : h.at("classifiers")) {
      ClassifierInfo info;
      info.part_type = o.at("part_type");
      if (o.contains("stable_poses")) info.stable_poses = json_numbers<int>(o.at("stable_poses"));
      try {
        info.params.kernel = parse_kernel(o.at("kernel").get<std::string>());
      } catch (const Error& e) {  // the kernel's own message names no file
        throw Error(path + ": corrupt verifier model (" + e.what() + ")");
      }
      info.params.C = json_number<double>(o.at("C"));
      info.params.gamma = json_number<double>(o.at("gamma"));
      info.cv_accuracy = json_number<double>(o.at("cv_accuracy"));
      info.n_train = json_number<int>(o.at("n_train"));
      info.n_sv = json_number<int>(o.at("n_sv"));
      info.labels = json_numbers<int>(o.at("labels"));
      const int k = static_cast<int>(info.labels.size());
      if (k < 1 || k > 4) throw Error(path + ": corrupt verifier model (label count)");
      for (int lab : info.labels)
        if (lab != -1 && (lab < 1 || lab > 3))
          throw Error(path + ": corrupt verifier model (label " + std::to_string(lab) + ")");
      if (info.params.kernel == KernelType::linear) {
        LinearOvo lin;
        lin.labels = info.labels;
        const json& pairs = o.at("pairs");
        if (static_cast<int>(pairs.size()) != k * (k - 1) / 2)
          throw Error(path + ": corrupt verifier model (pair count)");
        lin.W.resize(static_cast<Eigen::Index>(pairs.size()), static_cast<Eigen::Index>(dim));
        lin.rho.resize(static_cast<Eigen::Index>(pairs.size()));
        for (std::size_t p = 0; p < pairs.size(); ++p) {
          const auto off = json_number<std::size_t>(pairs[p].at("offset"));
          if (off > nf || dim > nf - off)  // (off + dim would wrap for a huge offset)
            throw Error(path + ": corrupt verifier model (weight offset out of range)");
          std::memcpy(lin.W.row(static_cast<Eigen::Index>(p)).data(), payload + off * sizeof(float),
                      dim * sizeof(float));
          lin.rho[static_cast<Eigen::Index>(p)] = json_number<double>(pairs[p].at("rho"));
          lin.pair_labels.emplace_back(json_number<int>(pairs[p].at("pos")),
                                       json_number<int>(pairs[p].at("neg")));
        }
        Classifier c{info, std::move(lin), nullptr};
        m.impl_->classifiers.push_back(std::move(c));
      } else {
        const std::string side =
            (fs::path(path).parent_path() / o.at("libsvm_file").get<std::string>()).string();
        const std::string bytes = read_all(side, "libsvm sidecar of " + path);
        if (bytes.size() != json_number<std::size_t>(o.at("libsvm_bytes")) ||
            hex(fnv1a(bytes.data(), bytes.size())) != o.at("libsvm_fnv1a64").get<std::string>())
          throw Error(side + ": corrupt libsvm model (size/checksum mismatch)");
        auto kc = std::make_shared<KernelClassifier>();
        kc->loaded.reset(svm_load_model(side.c_str()));
        if (!kc->loaded) throw Error(side + ": libsvm cannot read the model");
        Classifier c;
        c.info = info;
        c.kernel = std::move(kc);
        m.impl_->classifiers.push_back(std::move(c));
      }
    }
    if (m.impl_->classifiers.empty()) throw Error(path + ": verifier model has no classifiers");
  } catch (const json::exception& e) {
    throw Error(path + ": corrupt verifier model header: " + e.what());
  }
  return m;
}

bool VerifierModel::knows(const std::string& part_type, int stable_pose) const {
  const Classifier* c = impl_->lookup(part_type, stable_pose);
  return c && (stable_pose < 0 || c->info.stable_poses.empty() ||
               std::find(c->info.stable_poses.begin(), c->info.stable_poses.end(), stable_pose) !=
                   c->info.stable_poses.end());
}

VerifierVerdict VerifierModel::classify(const ImageView& frame, const std::string& part_type,
                                        int stable_pose) const {
  check_webcam_frame(frame, "verify");
  const Stopwatch sw;
  std::vector<float> hog;
  impl_->hog.compute(frame, hog);
  const double hog_ms = sw.micros() * 1e-3;
  VerifierVerdict v = classify_hog(hog, part_type, stable_pose);
  v.hog_ms = hog_ms;
  return v;
}

VerifierVerdict VerifierModel::classify_hog(std::span<const float> hog,
                                            const std::string& part_type, int stable_pose) const {
  if (hog.size() != impl_->layout.size())
    throw Error("verify: HOG descriptor has " + std::to_string(hog.size()) +
                " values, model expects " + std::to_string(impl_->layout.size()));
  const Classifier& c = impl_->find(part_type, stable_pose);
  const Stopwatch sw;
  VerifierVerdict v;
  v.classifier = c.info.part_type;
  v.stable_poses = c.info.stable_poses;
  int label = 0;
  if (c.info.params.kernel == KernelType::linear) {
    // scaling folded in: w . (s x) = s (w . x)
    const Eigen::Map<const Eigen::VectorXf> x(hog.data(), static_cast<Eigen::Index>(hog.size()));
    double d[16];
    const Eigen::Index np = c.linear.W.rows();
    for (Eigen::Index p = 0; p < np; ++p)
      d[p] = impl_->scale * double(c.linear.W.row(p).dot(x)) - c.linear.rho[p];
    label = ovo_vote(c.linear.labels, std::span<const double>(d, static_cast<std::size_t>(np)),
                     &v.score);
  } else {
    std::vector<svm_node> nodes;
    nodes.reserve(hog.size() + 1);
    for (std::size_t d = 0; d < hog.size(); ++d)
      if (hog[d] != 0.0f) nodes.push_back({static_cast<int>(d + 1), impl_->scale * hog[d]});
    nodes.push_back({-1, 0});
    const svm_model* m = c.kernel->model();
    std::vector<double> dec(static_cast<std::size_t>(m->nr_class * (m->nr_class - 1) / 2));
    svm_predict_values(m, nodes.data(), dec.data());
    label = ovo_vote(std::span<const int>(m->label, static_cast<std::size_t>(m->nr_class)), dec,
                     &v.score);
  }
  v.predict_ms = sw.micros() * 1e-3;
  v.label = static_cast<GraspLabel>(label);
  return v;
}

}  // namespace trackpick::grasp
