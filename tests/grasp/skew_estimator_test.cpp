// The skew estimator on SYNTHETIC (OpenCV-drawn) images: trained on a small set, it estimates the
// angle of held-out clear skews; its file round-trips and a corrupt or missing file is refused.
#include "trackpick/grasp/skew_estimator.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "support/seed.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/grasp/verifier_synthetic.hpp"

namespace tg = trackpick::grasp;
namespace fs = std::filesystem;

namespace {

class SkewEstimatorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("trackpick_skew_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    tg::SyntheticGraspRenderer renderer(1);
    tg::GraspDatasetSpec spec;
    spec.per_type = 80;  // 10 negatives, 70 held (correct, cw, ccw)
    spec.seed = trackpick::test::test_seed(23);
    const tg::GraspDataset ds = tg::render_grasp_dataset(renderer, spec, (dir_ / "data").string());
    const tg::DatasetFeatures f = tg::extract_features(ds);
    std::vector<double> skew;
    for (const auto& s : ds.samples) skew.push_back(s.skew_deg);
    est_ = new tg::SkewEstimator(tg::SkewEstimator::train(f, tg::linear_gram(f.X), skew));
  }
  static void TearDownTestSuite() {
    delete est_;
    fs::remove_all(dir_);
  }
  static double estimate(const tg::SkewEstimator& e, double skew_deg, std::uint64_t seed) {
    tg::SyntheticGraspRenderer r(1);
    tg::GraspRenderRequest rq;
    rq.part_type = "synthetic0";
    rq.label = skew_deg > 2    ? tg::GraspLabel::clockwise
               : skew_deg < -2 ? tg::GraspLabel::counter_clockwise
                               : tg::GraspLabel::correct;
    rq.skew_rad = skew_deg * M_PI / 180;
    rq.offset_x_m = 0.001;
    rq.light = 0.95;
    rq.belt_phase_m = 0.21;
    rq.seed = seed;
    const tg::Image8 img = r.render(rq);
    tg::HogExtractor hog;
    std::vector<float> d;
    hog.compute(img.view(), d);
    return e.estimate_deg(d, "synthetic0");
  }
  static inline fs::path dir_;
  static inline tg::SkewEstimator* est_ = nullptr;
};

TEST_F(SkewEstimatorTest, EstimatesTheAngleOfHeldOutSkews) {
  ASSERT_EQ(est_->regressors().size(), 1u);
  const tg::SkewRegressor& r = est_->regressors()[0];
  EXPECT_EQ(r.part_type, "synthetic0");
  EXPECT_EQ(r.n_train, 70);
  EXPECT_GE(r.range_deg, 20.0);
  std::printf("LOO RMSE %.2f deg (max %.2f), lambda %.3g\n", r.loo_rmse_deg, r.loo_max_deg,
              r.lambda);
  // 70 drawn images are little to learn from (measured: LOO RMSE 3.6 deg, held-out estimates off
  // by +3.3..+5.3 deg): the estimate still follows the skew; the sim cell's figures (LOO RMSE
  // 1.15 / 1.75 deg on 210 held images per type) are in docs/verifier.md
  EXPECT_LT(r.loo_rmse_deg, 4.0);
  int k = 0;
  double last = -1e9;
  for (const double skew : {-18.0, -9.0, 0.0, 8.0, 15.0}) {
    const double e = estimate(*est_, skew, 700000 + k++);
    std::printf("skew %+.1f deg -> estimate %+.2f deg\n", skew, e);
    EXPECT_NEAR(e, skew, 6.0);
    EXPECT_GT(e, last + 3.0);  // follows the skew
    last = e;
  }
}

TEST_F(SkewEstimatorTest, FileRoundTripsAndBadFilesAreRefused) {
  const std::string path = (dir_ / "m.skew").string();
  est_->save(path);
  const tg::SkewEstimator back = tg::SkewEstimator::load(path);
  ASSERT_EQ(back.regressors().size(), 1u);
  EXPECT_EQ(back.regressors()[0].w, est_->regressors()[0].w);
  EXPECT_DOUBLE_EQ(back.regressors()[0].bias, est_->regressors()[0].bias);
  EXPECT_EQ(back.find("hub"), nullptr);
  EXPECT_NEAR(estimate(back, 12.0, 5), estimate(*est_, 12.0, 5), 1e-9);

  auto error_of = [](const std::string& p) {
    try {
      (void)tg::SkewEstimator::load(p);
    } catch (const trackpick::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of((dir_ / "missing.skew").string()).find("cannot open"), std::string::npos);
  // one flipped payload byte: the checksum catches it
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-100, std::ios::end);
    f.put('\x7f');
  }
  EXPECT_NE(error_of(path).find("checksum"), std::string::npos) << error_of(path);
  // truncated
  fs::resize_file(path, fs::file_size(path) - 1000);
  EXPECT_NE(error_of(path).find("truncated"), std::string::npos) << error_of(path);
}

}  // namespace

// tests/fuzz/regression/verifier_model/ubsan_from_json.bin: a feature size of 4.6e19 (beyond
// uint64, so a float to nlohmann) was cast to size_t, undefined behaviour (UBSan)
TEST(SkewEstimatorFile, ANumberOutOfRangeIsRefusedNotConverted) {
  const std::string path =
      (fs::temp_directory_path() / ("trackpick_skew_range_" + std::to_string(::getpid()))).string();
  std::ofstream(path, std::ios::binary)
      << "trackpick-skew 1\n"
         "{\"feature_size\": 46116806018427387905, \"scale\": 1.0, \"payload_bytes\": 16, "
         "\"fnv1a64\": \"0\", \"regressors\": []}\n"
      << std::string(16, '\0');
  std::string what;
  try {
    (void)tg::SkewEstimator::load(path);
  } catch (const trackpick::Error& e) {
    what = e.what();
  }
  EXPECT_NE(what.find("bad header field"), std::string::npos) << what;
  EXPECT_NE(what.find("expected an integer"), std::string::npos) << what;
  EXPECT_NE(what.find(path), std::string::npos) << what;
  fs::remove(path);
}
