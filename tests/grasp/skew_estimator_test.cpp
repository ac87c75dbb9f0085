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

// A class whose frames show a coloured part gets the outline estimator beside the ridge; it is
// saved with its reference histogram and used when the frame is given; a file of format 1 (no
// outline estimators) still loads.
TEST(SkewEstimatorFile, TheOutlineEstimatorRoundTripsAndFormatOneStillLoads) {
  const fs::path dir =
      fs::temp_directory_path() / ("trackpick_skew_outline_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // 30 held frames of an orange plate turned by its skew over grey, 4 HOG-like values each
  auto draw = [](double turn_deg) {
    tg::Image8 img(tg::kWebcamWidth, tg::kWebcamHeight, 3);
    const double c = std::cos(turn_deg * M_PI / 180), s = std::sin(turn_deg * M_PI / 180);
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const double u = x - 320, v = y - 300, pu = c * u + s * v, pv = -s * u + c * v;
        const bool part = std::abs(pu) <= 100 && std::abs(pv) <= 60;
        std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(y) * img.width + x) * 3];
        p[0] = part ? 220 : 90;
        p[1] = part ? 100 : 92;
        p[2] = part ? 40 : 95;
      }
    return img;
  };
  tg::DatasetFeatures f;
  f.types = {"plate"};
  f.X.resize(30, 4);
  std::vector<double> skew;
  for (int i = 0; i < 30; ++i) {
    const int kind = i % 3;
    const double sk = kind == 0 ? 0.1 * (i % 7) - 0.3 : (kind == 1 ? 1 : -1) * (6.0 + i % 11);
    skew.push_back(sk);
    f.labels.push_back(static_cast<int>(kind == 0   ? tg::GraspLabel::correct
                                        : kind == 1 ? tg::GraspLabel::clockwise
                                                    : tg::GraspLabel::counter_clockwise));
    f.type_of.push_back(0);
    for (int d = 0; d < 4; ++d) f.X(i, d) = static_cast<float>(std::sin(1.7 * i + d));
    const tg::Image8 img = draw(sk);
    auto& o = f.outlines.emplace_back();
    for (int v = 0; v < tg::kOutlineVariants; ++v)
      o[static_cast<std::size_t>(v)] = tg::outline_histogram(img.view(), tg::outline_variant(v));
  }
  const tg::SkewEstimator est = tg::SkewEstimator::train(f, tg::linear_gram(f.X), skew);
  ASSERT_EQ(est.regressors().size(), 1u);
  const tg::SkewRegressor& r = est.regressors()[0];
  ASSERT_TRUE(r.outline.has_value());  // four random values cannot follow the skew; the outline can
  EXPECT_LT(r.outline->loo_rmse_deg, r.loo_rmse_deg);
  EXPECT_NEAR(r.label_threshold_deg(), 0.5 * (0.3 + 6.0), 1e-9);
  EXPECT_EQ(tg::label_of(2.0, r), tg::GraspLabel::correct);
  EXPECT_EQ(tg::label_of(-4.0, r), tg::GraspLabel::counter_clockwise);

  const std::string path = (dir / "m.skew").string();
  est.save(path);
  const tg::SkewEstimator back = tg::SkewEstimator::load(path);
  ASSERT_TRUE(back.regressors()[0].outline.has_value());
  EXPECT_EQ(back.regressors()[0].outline->reference, r.outline->reference);
  EXPECT_EQ(back.regressors()[0].outline->variant, r.outline->variant);
  const tg::Image8 fresh = draw(-11.5);
  const std::vector<float> hog = {0.1f, 0.2f, 0.3f, 0.4f};
  const double e = back.estimate_deg(hog, fresh.view(), "plate");
  EXPECT_NEAR(e, est.estimate_deg(hog, fresh.view(), "plate"), 1e-12);
  EXPECT_NEAR(e, -11.5, 1.0);
  EXPECT_EQ(tg::label_of(e, back.regressors()[0]), tg::GraspLabel::counter_clockwise);

  // format 1: the same header without skew ranges or outline, the weights only
  {
    std::ofstream out((dir / "v1.skew").string(), std::ios::binary);
    const std::string payload(4 * sizeof(float), '\0');
    std::uint64_t h = 1469598103934665603ull;
    for (const char ch : payload) {
      h ^= static_cast<unsigned char>(ch);
      h *= 1099511628211ull;
    }
    out << "trackpick-skew 1\n{\"feature_size\": 4, \"scale\": 1.0, \"payload_bytes\": 16, "
           "\"fnv1a64\": \""
        << h
        << "\", \"regressors\": [{\"part_type\": \"plate\", \"bias\": 1.5, \"lambda\": 1, "
           "\"n_train\": 3, \"loo_rmse_deg\": 2, \"loo_max_deg\": 3, \"range_deg\": 9}]}\n"
        << payload;
  }
  const tg::SkewEstimator v1 = tg::SkewEstimator::load((dir / "v1.skew").string());
  ASSERT_EQ(v1.regressors().size(), 1u);
  EXPECT_FALSE(v1.regressors()[0].outline.has_value());
  EXPECT_DOUBLE_EQ(v1.estimate_deg(hog, fresh.view(), "plate"), 1.5);  // the ridge: 0 * x + bias
  fs::remove_all(dir);
}
