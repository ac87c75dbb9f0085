// Leave-one-out folds never leak the test image; table statistics as thesis §7.3.2 defines them.
#include "trackpick/grasp/loo_eval.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

namespace tg = trackpick::grasp;
using tg::GraspLabel;

TEST(LooEval, IntraClassFoldsStayInTheTypeAndNeverHoldTheTestSample) {
  const std::vector<int> type_of{0, 0, 1, 2, 1, 0, 2, 2, 1, 0};
  const auto folds = tg::intra_class_folds(type_of);
  ASSERT_EQ(folds.size(), type_of.size());
  for (std::size_t i = 0; i < folds.size(); ++i) {
    const auto& f = folds[i];
    EXPECT_EQ(f.test, static_cast<int>(i));
    EXPECT_EQ(std::count(f.train.begin(), f.train.end(), f.test), 0)
        << "test sample leaked into training";
    const auto same = std::count(type_of.begin(), type_of.end(), type_of[i]);
    EXPECT_EQ(static_cast<long>(f.train.size()), same - 1);
    for (int j : f.train) EXPECT_EQ(type_of[j], type_of[i]);
    EXPECT_TRUE(std::is_sorted(f.train.begin(), f.train.end()));
    EXPECT_EQ(std::adjacent_find(f.train.begin(), f.train.end()), f.train.end());
  }
}

TEST(LooEval, InterClassFoldsTrainOnEverythingElse) {
  const auto folds = tg::inter_class_folds(9);
  ASSERT_EQ(folds.size(), 9u);
  for (const auto& f : folds) {
    EXPECT_EQ(f.train.size(), 8u);
    EXPECT_EQ(std::count(f.train.begin(), f.train.end(), f.test), 0)
        << "test sample leaked into training";
    for (int j = 0; j < 9; ++j)
      if (j != f.test) {
        EXPECT_EQ(std::count(f.train.begin(), f.train.end(), j), 1);
      }
  }
}

TEST(LooEval, StatisticsReproduceThesisTable7_2Type2) {
  // table 7-2, type 2: TP 203, TN 29, FP 1, FN 7, NS 3, total 240 ->
  // precision 99.51%, recall 96.67%, TNR 96.67%, substitution 1.48%, accuracy 96.67%
  tg::PoseStats s;
  for (int i = 0; i < 200; ++i) s.add(GraspLabel::clockwise, GraspLabel::clockwise);
  for (int i = 0; i < 3; ++i)
    s.add(GraspLabel::correct, GraspLabel::counter_clockwise);  // substitutions
  for (int i = 0; i < 7; ++i) s.add(GraspLabel::correct, GraspLabel::negative);
  for (int i = 0; i < 29; ++i) s.add(GraspLabel::negative, GraspLabel::negative);
  s.add(GraspLabel::negative, GraspLabel::correct);
  EXPECT_EQ(s.tp, 203);
  EXPECT_EQ(s.tn, 29);
  EXPECT_EQ(s.fp, 1);
  EXPECT_EQ(s.fn, 7);
  EXPECT_EQ(s.ns, 3);
  EXPECT_EQ(s.total, 240);
  EXPECT_NEAR(s.precision(), 0.9951, 5e-5);
  EXPECT_NEAR(s.recall(), 0.9667, 5e-5);
  EXPECT_NEAR(s.true_negative_rate(), 0.9667, 5e-5);
  EXPECT_NEAR(s.substitution_rate(), 0.0148, 5e-5);
  EXPECT_NEAR(s.accuracy(), 0.9667, 5e-5);
  EXPECT_NEAR(s.strict_accuracy(), (200.0 + 29) / 240, 1e-12);  // substitutions count as wrong
}

TEST(LooEval, EvaluationCountsEverySampleOnceAndWritesTheJsonKeys) {
  // 2 types x 16 samples of the 4 labels; each label owns a feature, plus shared clutter
  tg::DatasetFeatures f;
  f.types = {"a", "b"};
  const int dim = 40, n = 32;
  f.X = tg::FeatureMatrix::Zero(n, dim);
  const int lab[4] = {-1, 1, 2, 3};
  for (int i = 0; i < n; ++i) {
    f.labels.push_back(lab[i % 4]);
    f.type_of.push_back(i / 16);
    f.X(i, (i % 4) * 5 + i / 16) = 0.8f;
    f.X(i, 30 + i % 7) = 0.3f;
    f.hog_ms.push_back(1.0);
  }
  const Eigen::MatrixXd gram = tg::linear_gram(f.X);
  const tg::VerifierEvaluation ev =
      tg::evaluate_loo(f, gram, {tg::KernelType::linear, 10, 1, 1e-3}, {true, false, {}, {}});
  ASSERT_EQ(ev.intra.size(), 2u);
  // 32 intra + 32 inter + 3 x 32 single-class trainings, one per fold
  EXPECT_EQ(ev.trainings, 32 + 32 + 96);
  for (int t = 0; t < 2; ++t) {
    for (const tg::PoseStats* s : {&ev.intra[t], &ev.inter[t]}) {
      EXPECT_EQ(s->total, 16);
      EXPECT_EQ(s->tp + s->tn + s->fp + s->fn, 16);
      EXPECT_DOUBLE_EQ(s->strict_accuracy(), 1.0);  // separable by construction
      EXPECT_EQ(s->tn, 4);
    }
    for (const auto& r : ev.single[t]) {
      EXPECT_EQ(r.total, 16);
      EXPECT_DOUBLE_EQ(r.rate(), 1.0);
    }
  }
  const auto j = nlohmann::json::parse(tg::evaluation_json(ev));
  for (const char* key : {"TP", "TN", "FP", "FN", "NS", "total", "precision", "recall",
                          "true_negative_rate", "substitution_error_rate", "accuracy"}) {
    EXPECT_TRUE(j["intra"]["a"].contains(key)) << key;
    EXPECT_TRUE(j["inter"]["b"].contains(key)) << key;
  }
  EXPECT_TRUE(j["single_class"]["a"].contains("correct"));
  EXPECT_TRUE(j["single_class"]["a"].contains("skewed"));
  EXPECT_NE(tg::format_tables(ev).find("Substitution error (NS)"), std::string::npos);
}
