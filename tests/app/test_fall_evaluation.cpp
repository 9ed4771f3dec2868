// walkerctl eval-fall's per-trial scoring with the daemon's tier logic (app/fall_evaluation.hpp):
// FALL_GUARD's and CAUTION's onsets from the predictor's two alarms and the trunk's lean, at the
// control rate, on synthetic SisFall-format trials (the real data: tests/cli, with the dataset).
#include "walker/app/fall_evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "walker/predict/imu_mounting.hpp"

namespace walker::app {
namespace {

/// A standing (or, with `tilt_rad`, leaning forward) subject for `seconds`: SisFall's belt axes
/// (y down, z forward), the ADXL345's 256 counts per g.
SisFallTrial standing(const char* activity, double seconds, double tilt_rad = 0.0) {
  SisFallTrial t;
  t.subject = "SA99";
  t.activity = activity;
  t.file = std::string(activity) + "_SA99_R01.txt";
  const auto n = static_cast<std::size_t>(seconds * 200.0);
  const auto y = static_cast<std::int32_t>(std::lround(-256.0 * std::cos(tilt_rad)));
  const auto z = static_cast<std::int32_t>(std::lround(256.0 * std::sin(tilt_rad)));
  t.counts.assign(n, {0, y, z, 0, 0, 0});
  return t;
}

/// A model whose P is σ(bias) at every step, whatever the input (all weights 0 but the output
/// bias), with FALL_GUARD's point at 0.6 and CAUTION's at 0.3, no debounce.
predict::FallModel constantModel(float log_odds) {
  predict::FallModel m;
  m.weights.assign(predict::ShippedFallNetwork::Weights::kCount, 0.0F);
  // The last value of each member's block is its class-1 bias: the members' sum is the log-odds.
  const std::size_t per = predict::FallMemberNetwork::Weights::kCount;
  for (std::size_t k = 1; k <= static_cast<std::size_t>(predict::kFallMembers); ++k)
    m.weights[k * per - 1] = log_odds / static_cast<float>(predict::kFallMembers);
  m.guard = {0.6, 0.0, 0.3, 1.0};
  m.caution = {0.3, 0.0, 0.15, 1.0};
  return m;
}

predict::FallPredictor sisfallPredictor(const predict::FallModel& m) {
  predict::FallPredictorConfig cfg;
  cfg.body_from_sensor = predict::bodyFromSensor(predict::sisfallAxisMap(), Vec3::Zero());
  return predict::FallPredictor(m, cfg);
}

TEST(FallEvaluation, APBetweenTheTwoThresholdsIsCautionOnly) {
  auto p = sisfallPredictor(constantModel(0.0F));  // P = 0.5
  const FallTrialResult r = evaluateTrial(p, standing("D07", 5.0));
  EXPECT_TRUE(r.alarm_onsets_s.empty());
  ASSERT_EQ(r.caution_onsets_s.size(), 1u);
  // The first model step is decided when the second 20 ms period begins: a cycle boundary.
  EXPECT_NEAR(r.caution_onsets_s[0], 0.020, 1e-12);
  EXPECT_EQ(r.score.outcome, predict::TrialOutcome::kTrueNegative);
  EXPECT_EQ(r.caution_score.outcome, predict::TrialOutcome::kFalsePositive);
}

TEST(FallEvaluation, APAboveBothIsBothTiersAtTheSameStep) {
  auto p = sisfallPredictor(constantModel(5.0F));  // P = 0.993
  const FallTrialResult r = evaluateTrial(p, standing("D07", 5.0));
  ASSERT_EQ(r.alarm_onsets_s.size(), 1u);
  ASSERT_EQ(r.caution_onsets_s.size(), 1u);
  EXPECT_DOUBLE_EQ(r.alarm_onsets_s[0], r.caution_onsets_s[0]);
  EXPECT_EQ(r.score.outcome, predict::TrialOutcome::kFalsePositive);
}

TEST(FallEvaluation, ALowPRaisesNeitherTier) {
  auto p = sisfallPredictor(constantModel(-5.0F));
  const FallTrialResult r = evaluateTrial(p, standing("D07", 5.0));
  EXPECT_TRUE(r.alarm_onsets_s.empty());
  EXPECT_TRUE(r.caution_onsets_s.empty());
  EXPECT_EQ(r.caution_score.outcome, predict::TrialOutcome::kTrueNegative);
}

TEST(FallEvaluation, TheLeanRaisesTheTiersTheConfigurationEnables) {
  auto p = sisfallPredictor(constantModel(-5.0F));
  const SisFallTrial leaning = standing("D07", 5.0, 1.0);  // 1 rad forward
  TierLogic logic;
  logic.trigger.lean_rad = 0.8;  // FALL_GUARD's lean
  FallTrialResult r = evaluateTrial(p, leaning, logic);
  ASSERT_EQ(r.alarm_onsets_s.size(), 1u);
  EXPECT_EQ(r.caution_onsets_s.size(), 1u);  // FALL_GUARD's evidence is CAUTION or higher
  EXPECT_LT(r.alarm_onsets_s[0], 0.1);
  logic = {};
  logic.caution.lean_rad = 0.8;  // CAUTION's lean only
  r = evaluateTrial(p, leaning, logic);
  EXPECT_TRUE(r.alarm_onsets_s.empty());
  EXPECT_EQ(r.caution_onsets_s.size(), 1u);
  EXPECT_TRUE(evaluateTrial(p, standing("D07", 5.0), logic).caution_onsets_s.empty());
}

TEST(FallEvaluation, EachCautionEpisodeIsAnOnsetOnceItsDwellIsOver) {
  // CAUTION's lean source held for 2 s, released for 3 s, three times.
  auto p = sisfallPredictor(constantModel(-5.0F));
  SisFallTrial t = standing("D07", 12.0);
  const SisFallTrial lean = standing("D07", 12.0, 1.0);
  for (std::size_t i = 0; i < t.counts.size(); ++i)
    if ((i / 200) % 5 < 2) t.counts[i] = lean.counts[i];
  TierLogic logic;
  logic.caution.lean_rad = 0.8;
  logic.caution.min_dwell_s = 0.5;
  const FallTrialResult r = evaluateTrial(p, t, logic);
  EXPECT_EQ(r.caution_onsets_s.size(), 3u);  // 0–2 s, 5–7 s, 10–12 s
}

}  // namespace
}  // namespace walker::app
