// End to end on SYNTHETIC (OpenCV-drawn) images: train, classify held-out clear skews, model
// file round trip and the errors for wrong frames and missing/corrupt models.
#include "trackpick/grasp/svm_model.hpp"

#include <algorithm>
#include <cstring>

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "support/seed.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/grasp_check.hpp"
#include "trackpick/grasp/loo_eval.hpp"
#include "trackpick/grasp/verifier_pipeline.hpp"
#include "trackpick/grasp/verifier_synthetic.hpp"

namespace tg = trackpick::grasp;
namespace fs = std::filesystem;
using tg::GraspLabel;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const trackpick::Error& e) {
    return e.what();
  }
  return "";
}

// HOG-sized toy features (no rendering): 32 samples of the four labels, each label owning a
// block of the descriptor, plus seeded clutter
tg::DatasetFeatures toy_features() {
  tg::DatasetFeatures f;
  f.types = {"toy"};
  const int n = 32, dim = static_cast<int>(f.layout.size());
  f.scale = tg::hog_scale_factor(f.layout);
  f.X = tg::FeatureMatrix::Zero(n, dim);
  std::mt19937_64 rng(trackpick::test::test_seed(4));
  std::uniform_real_distribution<float> u(0.0f, 0.01f);
  const int lab[4] = {-1, 1, 2, 3};
  for (int i = 0; i < n; ++i) {
    f.labels.push_back(lab[i % 4]);
    f.type_of.push_back(0);
    f.hog_ms.push_back(0);
    for (int d = 0; d < dim; d += 97) f.X(i, d) = u(rng);
    for (int d = 0; d < 200; ++d) f.X(i, 1000 * (i % 4) + d) += 0.02f;
  }
  return f;
}

class VerifierModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("trackpick_verifier_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    tg::SyntheticGraspRenderer renderer(1);
    tg::GraspDatasetSpec spec;
    spec.per_type = 80;  // 10 negatives, 70 poses
    spec.seed = trackpick::test::test_seed(21);
    const tg::GraspDataset ds = tg::render_grasp_dataset(renderer, spec, (dir_ / "data").string());
    features_ = new tg::DatasetFeatures(tg::extract_features(ds));
    gram_ = new Eigen::MatrixXd(tg::linear_gram(features_->X));
    tg::TrainOptions opt;
    opt.grid = {{tg::KernelType::linear, 10, 0, 1e-3}, {tg::KernelType::linear, 100, 0, 1e-3}};
    opt.folds = 3;
    model_ = new tg::VerifierModel(tg::train_verifier(*features_, *gram_, opt, nullptr));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete gram_;
    delete features_;
    fs::remove_all(dir_);
  }
  static tg::Image8 frame(GraspLabel label, double skew_deg, std::uint64_t seed) {
    tg::SyntheticGraspRenderer r(1);
    tg::GraspRenderRequest rq;
    rq.part_type = "synthetic0";
    rq.label = label;
    rq.skew_rad = skew_deg * M_PI / 180;
    rq.offset_x_m = 0.001;
    rq.offset_y_m = -0.002;
    rq.light = 0.9;
    rq.belt_phase_m = 0.37;
    rq.seed = seed;
    return r.render(rq);
  }
  static inline fs::path dir_;
  static inline tg::DatasetFeatures* features_ = nullptr;
  static inline Eigen::MatrixXd* gram_ = nullptr;
  static inline tg::VerifierModel* model_ = nullptr;
};

TEST_F(VerifierModelTest, ClassifiesHeldOutClearSkews) {
  const auto info = model_->classifiers();
  ASSERT_EQ(info.size(), 2u);  // synthetic0 and pooled "*"
  EXPECT_EQ(info[0].part_type, "synthetic0");
  EXPECT_EQ(info[1].part_type, "*");
  EXPECT_EQ(info[0].labels.size(), 4u);
  int k = 0;
  // held-out images: seeds the training set never used
  for (const auto& [label, skew] :
       std::vector<std::pair<GraspLabel, double>>{{GraspLabel::clockwise, 15},
                                                  {GraspLabel::clockwise, 18},
                                                  {GraspLabel::counter_clockwise, -15},
                                                  {GraspLabel::counter_clockwise, -18},
                                                  {GraspLabel::correct, 0},
                                                  {GraspLabel::correct, 1},
                                                  {GraspLabel::negative, 0}}) {
    const tg::Image8 img = frame(label, skew, 900000 + k++);
    for (const std::string type : {"synthetic0", ""}) {
      const tg::VerifierVerdict v = model_->classify(img.view(), type);
      EXPECT_EQ(v.label, label) << "skew " << skew << " classifier '" << type << "'";
      EXPECT_GT(v.score, 0.0);
      EXPECT_GT(v.hog_ms, 0.0);
    }
  }
}

// the cell's API: one hal::RgbFrame -> correct / skewed_cw / skewed_ccw / no_part
TEST_F(VerifierModelTest, GraspCheckMapsWebcamFramesToTheFourResultsAndRejectsBadFrames) {
  const std::string path = (dir_ / "check.verifier").string();
  model_->save(path);
  const tg::GraspVerifier v = tg::GraspVerifier::load(path);
  ASSERT_EQ(v.part_types(), std::vector<std::string>{"synthetic0"});
  auto rgb = [](const tg::Image8& img) {
    trackpick::hal::RgbFrame f;
    f.frame_id = "webcam";
    f.rgb.resize(img.width, img.height);
    std::memcpy(f.rgb.data.data(), img.pixels.data(), img.pixels.size());
    return f;
  };
  const struct {
    GraspLabel label;
    double skew_deg;
    tg::GraspCheckResult want;
  } cases[] = {{GraspLabel::correct, 0.5, tg::GraspCheckResult::correct},
               {GraspLabel::clockwise, 17, tg::GraspCheckResult::skewed_cw},
               {GraspLabel::counter_clockwise, -17, tg::GraspCheckResult::skewed_ccw},
               {GraspLabel::negative, 0, tg::GraspCheckResult::no_part}};
  int k = 0;
  for (const auto& c : cases) {
    const trackpick::hal::RgbFrame f = rgb(frame(c.label, c.skew_deg, 950000 + k++));
    const tg::GraspCheck r = v.check(f, "synthetic0");
    EXPECT_EQ(r.result, c.want) << tg::to_string(r.result);
    EXPECT_EQ(r.classifier, "synthetic0");
    EXPECT_GT(r.calculation_ms, 0.0);
    EXPECT_EQ(v.check(f, "not_in_the_model").classifier, "*");  // falls back to the pooled one
  }
  EXPECT_STREQ(tg::to_string(tg::GraspCheckResult::skewed_ccw), "skewed_ccw");
  trackpick::hal::RgbFrame small;
  small.rgb.resize(320, 240);
  EXPECT_NE(error_of([&] { (void)v.check(small, "synthetic0"); }).find("640x480"),
            std::string::npos);
  trackpick::hal::RgbFrame torn = rgb(frame(GraspLabel::correct, 0, 1));
  torn.rgb.data.resize(100);
  EXPECT_NE(error_of([&] { (void)v.check(torn, "synthetic0"); }).find("bytes"), std::string::npos);
  EXPECT_THROW(tg::GraspVerifier::load((dir_ / "missing.verifier").string()), trackpick::Error);
}

TEST_F(VerifierModelTest, FileRoundTripKeepsVerdictsAndIsCompact) {
  const std::string path = (dir_ / "m.verifier").string();
  model_->save(path);
  // 2 classifiers x 6 one-vs-one weight rows x 45,900 float32 + header
  const auto bytes = fs::file_size(path);
  EXPECT_LT(bytes, 2u * 6 * 45900 * 4 + 8192);
  EXPECT_GT(bytes, 2u * 6 * 45900 * 4);
  const tg::VerifierModel back = tg::VerifierModel::load(path);
  for (std::uint64_t s = 0; s < 4; ++s) {
    const tg::Image8 img = frame(s % 2 ? GraspLabel::clockwise : GraspLabel::counter_clockwise,
                                 s % 2 ? 12 : -12, 777 + s);
    const auto a = model_->classify(img.view(), "synthetic0");
    const auto b = back.classify(img.view(), "synthetic0");
    EXPECT_EQ(a.label, b.label);
    EXPECT_NEAR(a.score, b.score, 1e-9);
  }
  EXPECT_NEAR(back.scale_factor(), 1.0 / std::sqrt(25.0 * 51.0), 1e-15);
}

class VerifierModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("trackpick_verifier_file_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    features_ = toy_features();
    gram_ = tg::linear_gram(features_.X);
    for (int i = 0; i < static_cast<int>(features_.labels.size()); ++i) all_.push_back(i);
    tg::add_classifier(model_, features_, gram_, all_, "*", {tg::KernelType::linear, 100, 0, 1e-3},
                       0);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  tg::DatasetFeatures features_;
  Eigen::MatrixXd gram_;
  std::vector<int> all_;
  tg::VerifierModel model_;
  const tg::VerifierModel* model() const { return &model_; }
};

TEST_F(VerifierModelFile, WrongFrameSizeAndUnknownTypeAreClearErrors) {
  const tg::VerifierModel* model_ = model();
  const tg::Image8 small(320, 240, 3);
  EXPECT_NE(error_of([&] { (void)model_->classify(small.view()); }).find("expected a 640x480"),
            std::string::npos);
  const tg::Image8 portrait(480, 640, 3);
  EXPECT_NE(error_of([&] { (void)model_->classify(portrait.view()); }).find("480x640"),
            std::string::npos);
  const tg::Image8 ok(640, 480, 3);
  EXPECT_NE(error_of([&] {
              (void)model_->classify(ok.view(), "gearbox");
            }).find("no classifier for part type 'gearbox'"),
            std::string::npos);
  EXPECT_NE(
      error_of([&] { (void)model_->classify_hog(std::vector<float>(100), ""); }).find("100 values"),
      std::string::npos);
}

TEST_F(VerifierModelFile, MissingOrCorruptModelIsAClearError) {
  const tg::VerifierModel* model_ = model();
  const std::string path = (dir_ / "c.verifier").string();
  EXPECT_NE(
      error_of([&] { (void)tg::VerifierModel::load(path); }).find("cannot open verifier model"),
      std::string::npos);
  std::ofstream(path) << "hello\n";
  EXPECT_NE(
      error_of([&] { (void)tg::VerifierModel::load(path); }).find("not a trackpick verifier model"),
      std::string::npos);
  model_->save(path);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::string flipped = bytes;
  flipped[flipped.size() - 1000] ^= 0x40;
  std::ofstream(path, std::ios::binary) << flipped;
  EXPECT_NE(error_of([&] { (void)tg::VerifierModel::load(path); }).find("checksum"),
            std::string::npos);
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 4);
  EXPECT_NE(error_of([&] { (void)tg::VerifierModel::load(path); }).find("truncated"),
            std::string::npos);
  std::string header = bytes;
  header[bytes.find('{') + 3] = '#';
  std::ofstream(path, std::ios::binary) << header;
  EXPECT_NE(
      error_of([&] { (void)tg::VerifierModel::load(path); }).find("corrupt verifier model header"),
      std::string::npos);
}

// tests/fuzz/regression/verifier_model/ubsan_from_json.bin: a count stored as a float (or an
// integer beyond the field's type) went through nlohmann's plain cast, undefined behaviour
// (UBSan); every number of the header is now type- and range-checked
TEST_F(VerifierModelFile, ANumberOfTheWrongKindOrRangeIsRefusedNotConverted) {
  const std::string path = (dir_ / "n.verifier").string();
  model()->save(path);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto with = [&](const std::string& key, const std::string& value) {
    const std::string tag = "\"" + key + "\":";
    const std::size_t at = bytes.find(tag);
    EXPECT_NE(at, std::string::npos) << key;
    const std::size_t from = at + tag.size();
    const std::size_t to = bytes.find_first_of(",}", from);
    std::ofstream(path, std::ios::binary | std::ios::trunc)
        << bytes.substr(0, from) + value + bytes.substr(to);
    return error_of([&] { (void)tg::VerifierModel::load(path); });
  };
  std::string e = with("payload_floats", "1e300");
  EXPECT_NE(e.find("expected an integer"), std::string::npos) << e;
  EXPECT_NE(e.find(path), std::string::npos) << e;
  e = with("n_train", "4294967296");
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  e = with("bins", "9.5");
  EXPECT_NE(e.find("expected an integer"), std::string::npos) << e;
  e = with("C", "\"100\"");
  EXPECT_NE(e.find("expected a number, got string"), std::string::npos) << e;
}

TEST_F(VerifierModelFile, RbfClassifierRoundTripsThroughLibsvmFormat) {
  const tg::DatasetFeatures* features_ = &this->features_;
  const Eigen::MatrixXd* gram_ = &this->gram_;
  const std::vector<int>& subset = all_;
  const tg::SvmParams p{tg::KernelType::rbf, 10, 1.0, 1e-3};
  tg::VerifierModel m;
  tg::add_classifier(m, *features_, *gram_, subset, "toy", p, 0);
  const std::string path = (dir_ / "rbf.verifier").string();
  m.save(path);
  ASSERT_TRUE(fs::exists(path + ".0.libsvm"));
  const tg::VerifierModel back = tg::VerifierModel::load(path);
  // same labels as the precomputed-kernel solution it came from
  const tg::KernelProblem problem(*gram_, tg::KernelType::rbf, 1.0);
  const tg::SvmSolution s = problem.train(subset, features_->labels, 10);
  std::vector<float> raw(features_->X.cols());
  for (int i = 0; i < static_cast<int>(features_->labels.size()); ++i) {
    for (Eigen::Index d = 0; d < features_->X.cols(); ++d)
      raw[d] = features_->X(i, d) / static_cast<float>(features_->scale);
    double ref_score = 0;
    const int ref = problem.predict(s, i, &ref_score);
    for (const tg::VerifierModel* mm : {static_cast<const tg::VerifierModel*>(&m), &back}) {
      const auto v = mm->classify_hog(raw, "toy");
      EXPECT_EQ(static_cast<int>(v.label), ref);
      EXPECT_NEAR(v.score, ref_score, 1e-4);
    }
  }
  std::ofstream(path + ".0.libsvm", std::ios::app) << "x";
  EXPECT_NE(error_of([&] { (void)tg::VerifierModel::load(path); }).find("corrupt libsvm model"),
            std::string::npos);
}

}  // namespace

namespace {

// two stable-pose classes of one type whose views differ: in class 0 (poses 0) label k lights
// block k, in class 1 (poses 3, 4) block (k + 2) mod 4, so a label's look depends on the pose
tg::DatasetFeatures two_pose_features() {
  tg::DatasetFeatures f;
  f.types = {"toy"};
  const int n = 64, dim = static_cast<int>(f.layout.size());
  f.scale = tg::hog_scale_factor(f.layout);
  f.X = tg::FeatureMatrix::Zero(n, dim);
  std::mt19937_64 rng(trackpick::test::test_seed(9));
  std::uniform_real_distribution<float> u(0.0f, 0.01f);
  const int lab[4] = {-1, 1, 2, 3};
  std::vector<int> pose_class;
  for (int i = 0; i < n; ++i) {
    const int k = i % 4, cls = (i / 4) % 2;
    f.labels.push_back(lab[k]);
    f.type_of.push_back(0);
    f.hog_ms.push_back(0);
    f.stable_pose_of.push_back(cls == 0 ? 0 : 3 + (i / 8) % 2);
    pose_class.push_back(cls);
    for (int d = 0; d < dim; d += 97) f.X(i, d) = u(rng);
    const int block = k == 0 ? 0 : (cls == 0 ? k : 1 + (k + 1) % 3);
    for (int d = 0; d < 200; ++d) f.X(i, 1000 * block + 5000 * cls + d) += 0.02f;
  }
  tg::assign_groups(f, pose_class);
  return f;
}

}  // namespace

TEST(VerifierPoseClasses, OneClassifierPerStablePoseClassChosenByThePose) {
  const tg::DatasetFeatures f = two_pose_features();
  ASSERT_EQ(f.groups.size(), 2u);
  EXPECT_EQ(f.groups[0].stable_poses, (std::vector<int>{0}));
  EXPECT_EQ(f.groups[1].stable_poses, (std::vector<int>{3, 4}));
  // a group's training set: its held images and every negative of the type, never the held-out
  const tg::Grouping G = tg::grouping(f);
  for (const tg::LooFold& fold : tg::intra_class_folds(f, G)) {
    EXPECT_EQ(std::count(fold.train.begin(), fold.train.end(), fold.test), 0);
    for (int j : fold.train)
      EXPECT_TRUE(G.group_of[j] == G.group_of[fold.test] || f.labels[j] == -1) << j;
  }
  const Eigen::MatrixXd gram = tg::linear_gram(f.X);
  tg::TrainOptions opt;
  opt.grid = {{tg::KernelType::linear, 10, 0, 1e-3}};
  opt.folds = 2;
  opt.pooled = false;
  const tg::VerifierModel m = tg::train_verifier(f, gram, opt, nullptr);
  ASSERT_EQ(m.classifiers().size(), 2u);
  EXPECT_TRUE(m.knows("toy", 0));
  EXPECT_TRUE(m.knows("toy", 4));
  EXPECT_FALSE(m.knows("toy", 2));
  const std::string path =
      (fs::temp_directory_path() / ("trackpick_poses_" + std::to_string(::getpid()))).string();
  m.save(path);
  const tg::VerifierModel back = tg::VerifierModel::load(path);
  fs::remove(path);
  EXPECT_EQ(back.classifiers()[1].stable_poses, (std::vector<int>{3, 4}));
  std::vector<float> raw(f.X.cols());
  for (int i = 0; i < static_cast<int>(f.labels.size()); ++i) {
    for (Eigen::Index d = 0; d < f.X.cols(); ++d) raw[d] = f.X(i, d) / static_cast<float>(f.scale);
    const auto v = back.classify_hog(raw, "toy", f.stable_pose_of[i]);
    EXPECT_EQ(static_cast<int>(v.label), f.labels[i]) << "sample " << i;
    EXPECT_EQ(v.stable_poses, f.groups[f.group_of[i]].stable_poses);
  }
  EXPECT_NE(error_of([&] { (void)back.classify_hog(raw, "toy", 2); }).find("stable pose 2"),
            std::string::npos);
}
