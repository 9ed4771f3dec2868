// Per-trial scoring and the totals of eval-fall, at every edge of the 3 s window.
#include <gtest/gtest.h>

#include "walker/predict/fall_metrics.hpp"

namespace walker::predict {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

TEST(ScoreTrial, AnAlarmInsideTheThreeSecondsBeforeImpactIsATruePositive) {
  const TrialScore s = scoreTrial(true, 7 * kS, 8 * kS);
  EXPECT_EQ(s.outcome, TrialOutcome::kTruePositive);
  EXPECT_DOUBLE_EQ(s.lead_s, 1.0);
}

TEST(ScoreTrial, TheWindowIncludesExactlyThreeSecondsAndExcludesTheImpactItself) {
  EXPECT_EQ(scoreTrial(true, 5 * kS, 8 * kS).outcome, TrialOutcome::kTruePositive);
  EXPECT_EQ(scoreTrial(true, 5 * kS - 1, 8 * kS).outcome, TrialOutcome::kFalsePositive);
  EXPECT_EQ(scoreTrial(true, 8 * kS, 8 * kS).outcome, TrialOutcome::kFalseNegative);
  EXPECT_EQ(scoreTrial(true, 8 * kS - 1, 8 * kS).outcome, TrialOutcome::kTruePositive);
}

TEST(ScoreTrial, NoAlarmOrOnlyAfterImpactIsAMissedFall) {
  EXPECT_EQ(scoreTrial(true, std::nullopt, 8 * kS).outcome, TrialOutcome::kFalseNegative);
  EXPECT_EQ(scoreTrial(true, 9 * kS, 8 * kS).outcome, TrialOutcome::kFalseNegative);
}

TEST(ScoreTrial, AnyAlarmInAnAdlIsAFalsePositive) {
  EXPECT_EQ(scoreTrial(false, 1, std::nullopt).outcome, TrialOutcome::kFalsePositive);
  EXPECT_EQ(scoreTrial(false, std::nullopt, std::nullopt).outcome, TrialOutcome::kTrueNegative);
}

TEST(FallMetrics, RatiosFollowTheDocumentedDefinitions) {
  FallMetricsAccumulator acc;
  acc.add(true, scoreTrial(true, 7 * kS, 8 * kS));          // TP, lead 1.0
  acc.add(true, scoreTrial(true, 7'500'000'000, 8 * kS));   // TP, lead 0.5
  acc.add(true, scoreTrial(true, 1 * kS, 8 * kS));          // FP (too early)
  acc.add(true, scoreTrial(true, std::nullopt, 8 * kS));    // FN
  acc.add(false, scoreTrial(false, 2 * kS, std::nullopt));  // FP
  for (int i = 0; i < 3; ++i)
    acc.add(false, scoreTrial(false, std::nullopt, std::nullopt));  // TN
  const FallMetrics m = acc.summary();
  EXPECT_EQ(m.trials, 8);
  EXPECT_EQ(m.falls, 4);
  EXPECT_EQ(m.adls, 4);
  EXPECT_EQ(m.tp, 2);
  EXPECT_EQ(m.fp, 2);
  EXPECT_EQ(m.fn, 1);
  EXPECT_EQ(m.tn, 3);
  EXPECT_DOUBLE_EQ(m.precision, 0.5);
  EXPECT_DOUBLE_EQ(m.sensitivity, 0.5);  // TP / fall trials: the early alarm is no prediction
  EXPECT_DOUBLE_EQ(m.specificity, 0.75);
  EXPECT_DOUBLE_EQ(m.f1, 0.5);
  EXPECT_DOUBLE_EQ(m.lead_time_s.mean, 0.75);
  EXPECT_DOUBLE_EQ(m.lead_time_s.median, 0.75);  // even count: mean of the middle two
  EXPECT_DOUBLE_EQ(m.lead_time_s.min, 0.5);
}

TEST(FallMetrics, LeadTimePercentilesInterpolateBetweenOrderStatistics) {
  FallMetricsAccumulator acc;
  constexpr std::int64_t kMs = 1'000'000;
  const std::int64_t impact = 10'000 * kMs;
  for (const std::int64_t lead_ms : {500, 100, 400, 200, 300})  // added out of order
    acc.add(true, scoreTrial(true, impact - lead_ms * kMs, impact));
  const LeadTimeSummary l = acc.summary().lead_time_s;
  // Positions (n − 1)·q = 4q in 0.1 … 0.5 s: 0.4 → 0.14, 1 → 0.2, 3 → 0.4, 3.6 → 0.46.
  EXPECT_NEAR(l.p10, 0.14, 1e-12);
  EXPECT_NEAR(l.p25, 0.20, 1e-12);
  EXPECT_NEAR(l.median, 0.30, 1e-12);
  EXPECT_NEAR(l.p75, 0.40, 1e-12);
  EXPECT_NEAR(l.p90, 0.46, 1e-12);
  EXPECT_NEAR(l.min, 0.10, 1e-12);
}

TEST(FallMetrics, EmptyDenominatorsGiveZeroNotNan) {
  const FallMetrics m = FallMetricsAccumulator{}.summary();
  EXPECT_EQ(m.precision, 0.0);
  EXPECT_EQ(m.f1, 0.0);
  EXPECT_EQ(m.lead_time_s.mean, 0.0);
}

TEST(ImpactIndex, TheFirstOfEqualPeaksIsTheImpact) {
  const std::vector<std::int64_t> sq{1, 5, 9, 9, 2};
  EXPECT_EQ(impactIndex(sq), 2u);
}

}  // namespace
}  // namespace walker::predict
