// The FALL_PREDICTED alarm, edge by edge: threshold, debounce, hysteresis, reset.
#include <gtest/gtest.h>

#include "walker/predict/fall_alarm.hpp"

namespace walker::predict {
namespace {

FallAlarm alarmWith(double thr, double debounce_s, double release, double release_s) {
  return FallAlarm(FallAlarmParams{thr, debounce_s, release, release_s}, 50.0);
}

TEST(FallAlarm, StepsForCountsTheStepThatCompletesTheTime) {
  EXPECT_EQ(stepsFor(0.0, 50.0), 1);
  EXPECT_EQ(stepsFor(0.1, 50.0), 6);
  EXPECT_EQ(stepsFor(0.02, 50.0), 2);
  EXPECT_EQ(stepsFor(1.0, 50.0), 51);
}

TEST(FallAlarm, WithoutDebounceTheFirstStepAtThresholdRaisesIt) {
  FallAlarm a = alarmWith(0.6, 0.0, 0.3, 0.0);
  EXPECT_FALSE(a.update(0.59F).active);
  const auto e = a.update(0.6F);  // at the threshold counts (P ≥ threshold)
  EXPECT_TRUE(e.active);
  EXPECT_TRUE(e.onset);
  EXPECT_FALSE(a.update(0.9F).onset);  // one onset per episode
}

TEST(FallAlarm, DebounceNeedsConsecutiveStepsAndADipRestartsTheCount) {
  FallAlarm a = alarmWith(0.6, 0.04, 0.3, 0.0);  // 1 + 2 = 3 steps
  EXPECT_EQ(a.onSteps(), 3);
  EXPECT_FALSE(a.update(0.7F).active);
  EXPECT_FALSE(a.update(0.7F).active);
  EXPECT_FALSE(a.update(0.5F).active);  // dip: count restarts
  EXPECT_FALSE(a.update(0.7F).active);
  EXPECT_FALSE(a.update(0.7F).active);
  EXPECT_TRUE(a.update(0.7F).onset);  // third consecutive step
}

TEST(FallAlarm, HysteresisHoldsTheAlarmBetweenTheTwoThresholds) {
  FallAlarm a = alarmWith(0.6, 0.0, 0.3, 0.04);  // release: 3 steps below 0.3
  ASSERT_TRUE(a.update(0.8F).onset);
  for (int i = 0; i < 100; ++i)
    ASSERT_TRUE(a.update(0.31F).active);  // below the threshold, above the release: held
  EXPECT_TRUE(a.update(0.29F).active);
  EXPECT_TRUE(a.update(0.29F).active);
  EXPECT_TRUE(a.update(0.35F).active);  // back above release: the release count restarts
  EXPECT_TRUE(a.update(0.29F).active);
  EXPECT_TRUE(a.update(0.29F).active);
  const auto e = a.update(0.0F);
  EXPECT_FALSE(e.active);
  EXPECT_TRUE(e.released);
  EXPECT_TRUE(a.update(0.7F).onset);  // a second episode
  EXPECT_EQ(a.onsets(), 2u);
}

TEST(FallAlarm, ResetClearsAnActiveAlarmAndTheDebounceCount) {
  FallAlarm a = alarmWith(0.6, 0.02, 0.3, 1.0);
  a.update(0.9F);
  a.reset();
  EXPECT_FALSE(a.active());
  EXPECT_FALSE(a.update(0.9F).active);  // the count started again
  EXPECT_TRUE(a.update(0.9F).active);
}

TEST(FallAlarmParams, OutOfRangeValuesAreNamed) {
  auto error = [](double thr, double debounce, double release, double release_s) {
    return FallAlarmParams{thr, debounce, release, release_s}.validate();
  };
  EXPECT_NE(error(1.0, 0, 0.5, 1).find("threshold"), std::string::npos);
  EXPECT_NE(error(0.5, 0, 0.6, 1).find("release threshold"), std::string::npos);
  EXPECT_NE(error(0.5, -1, 0.2, 1).find("debounce"), std::string::npos);
  EXPECT_EQ(FallAlarmParams{}.validate(), "");
}

}  // namespace
}  // namespace walker::predict
