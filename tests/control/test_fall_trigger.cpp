// The fall trigger (control/fall_trigger.hpp): each source edge by edge, the displacement's
// integration and leak, stale inputs held, bad parameters named.
#include "walker/control/fall_trigger.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace walker::control {
namespace {

FallTriggerParams only(double displacement, double gap = 0.0, double lean = 0.0) {
  FallTriggerParams p;
  p.lstm = false;
  p.displacement_m = displacement;
  p.speed_gap_mps = gap;
  p.lean_rad = lean;
  return p;
}

FallTriggerInput walking(const Vec3& walker_v, const Vec3& patient_v) {
  FallTriggerInput in;
  in.dt_s = 0.01;
  in.patient_fresh = true;
  in.walker_fresh = true;
  in.walker_velocity = walker_v;
  in.patient_velocity = patient_v;
  return in;
}

TEST(FallTrigger, APatientWhoKeepsPaceNeverTriggers) {
  FallTrigger t(only(0.12, 0.1));
  for (int k = 0; k < 6000; ++k)
    EXPECT_EQ(t.update(walking(Vec3(0.3, 0.1, 0.0), Vec3(0.3, 0.1, 0.0))), 0);
  EXPECT_NEAR(t.displacement().norm(), 0.0, 1e-12);
}

TEST(FallTrigger, ALaggingPatientTriggersWhenTheIntegratedGapPassesTheThreshold) {
  FallTriggerParams p = only(0.12);
  FallTrigger t(p);
  // The patient 0.1 m/s slower than the walker: 0.12 m after 1.2 s.
  int k = 0;
  while (t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.2, 0.0, 0.0))) == 0 && k < 1000)
    ++k;
  EXPECT_EQ(t.sources(), kSourceDisplacement);
  // 0.12 m is passed on the 120th or 121st cycle of 1 mm (rounding of the sum decides).
  EXPECT_GE(k + 1, 120);
  EXPECT_LE(k + 1, 121);
  EXPECT_NEAR(t.lag(), 0.12, 0.0011);
  EXPECT_NEAR(t.displacement().x(), -t.lag(), 1e-12);
}

TEST(FallTrigger, WithoutALeakALastingLagIsNeverForgotten) {
  FallTrigger t(only(0.12));
  for (int k = 0; k < 100; ++k)  // 0.1 m behind …
    t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.2, 0.0, 0.0)));
  for (int k = 0; k < 6000; ++k)  // … then a minute at the same speed: still 0.1 m behind
    t.update(walking(Vec3(0.1, 0.0, 0.0), Vec3(0.1, 0.0, 0.0)));
  EXPECT_NEAR(t.lag(), 0.1, 1e-9);
}

TEST(FallTrigger, TheLeakForgetsAConstantBiasAtABoundedValue) {
  FallTriggerParams p = only(0.12);
  p.displacement_leak_s = 10.0;
  FallTrigger t(p);
  // A 5 mm/s IR bias: the estimate settles at bias × leak = 0.05 m, below the threshold.
  for (int k = 0; k < 20000; ++k)
    EXPECT_EQ(t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.305, 0.0, 0.0))), 0);
  EXPECT_NEAR(t.displacement().x(), 0.05, 1e-3);
  EXPECT_EQ(t.lag(), 0.0);  // ahead of the support point is no lag
}

TEST(FallTrigger, TheSupportPointMovesWithTheWalkersRotation) {
  FallTriggerParams p = only(0.12);
  p.support_point_body = Vec2(-0.3, 0.0);  // 0.3 m behind the walker's centre
  FallTrigger t(p);
  // Turning on the spot at 0.5 rad/s moves that point at 0.15 m/s sideways; a patient who
  // moves with it stays put relative to it.
  FallTriggerInput in = walking(Vec3(0.0, 0.0, 0.5), Vec3(0.0, -0.15, 0.0));
  in.walker_pose = Vec3(0.0, 0.0, 0.0);
  for (int k = 0; k < 100; ++k)
    t.update(in);
  EXPECT_NEAR(t.displacement().norm(), 0.0, 1e-12);
}

TEST(FallTrigger, StaleVelocitiesHoldTheEstimate) {
  FallTriggerParams p = only(0.12);
  FallTrigger t(p);
  for (int k = 0; k < 100; ++k)
    t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.2, 0.0, 0.0)));
  const double before = t.displacement().x();
  FallTriggerInput stale = walking(Vec3(0.3, 0.0, 0.0), Vec3(0.0, 0.0, 0.0));
  stale.patient_fresh = false;
  for (int k = 0; k < 100; ++k)
    t.update(stale);
  EXPECT_EQ(t.displacement().x(), before);
  stale.patient_fresh = true;
  stale.walker_fresh = false;
  t.update(stale);
  EXPECT_EQ(t.displacement().x(), before);
}

TEST(FallTrigger, ResetStartsASessionAtTheSupportPoint) {
  FallTriggerParams p = only(0.12);
  FallTrigger t(p);
  for (int k = 0; k < 200; ++k)
    t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.2, 0.0, 0.0)));
  ASSERT_TRUE(t.active());
  t.reset();
  EXPECT_FALSE(t.active());
  EXPECT_EQ(t.displacement().norm(), 0.0);
  EXPECT_EQ(t.lag(), 0.0);
}

TEST(FallTrigger, TheSpeedGapTriggersOnlyWhenItLasts) {
  FallTrigger t(only(0.0, 0.1));
  // A gait's 0.045 m/s oscillation never does.
  for (int k = 0; k < 1000; ++k) {
    const double wobble = 0.045 * std::sin(2.0 * M_PI * 1.9 * k * 0.01);
    EXPECT_EQ(t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.3 + wobble, 0.0, 0.0))), 0);
  }
  // A lasting 0.2 m/s gap does, once the 0.3 s filter has passed half of it.
  int k = 0;
  while (t.update(walking(Vec3(0.3, 0.0, 0.0), Vec3(0.1, 0.0, 0.0))) == 0 && k < 1000)
    ++k;
  EXPECT_EQ(t.sources(), kSourceSpeedGap);
  EXPECT_GT(k, 10);
  EXPECT_LT(k, 40);
}

TEST(FallTrigger, TheLeanTriggersOnTheTrunksTilt) {
  FallTrigger t(only(0.0, 0.0, 0.3));
  FallTriggerInput in;
  in.lean_fresh = true;
  in.lean_rad = 0.1;  // an upright walker's trunk
  for (int k = 0; k < 100; ++k)
    EXPECT_EQ(t.update(in), 0);
  in.lean_rad = 0.353;
  for (int k = 0; k < 100; ++k)
    t.update(in);
  EXPECT_EQ(t.sources(), kSourceLean);
  EXPECT_NEAR(t.lean(), 0.353, 1e-3);
  in.lean_fresh = false;  // a stale tilt is not used: the lean holds
  in.lean_rad = 0.0;
  for (int k = 0; k < 100; ++k)
    t.update(in);
  EXPECT_EQ(t.sources(), kSourceLean);
  in.lean_fresh = true;  // nor is a tilt that is not a number (a predictor just reset)
  in.lean_rad = std::numeric_limits<double>::quiet_NaN();
  t.update(in);
  EXPECT_NEAR(t.lean(), 0.353, 1e-3);
}

TEST(FallTrigger, TheLstmSourceFollowsTheAlarmWhenEnabled) {
  FallTriggerParams p = only(0.0);
  p.lstm = true;
  FallTrigger t(p);
  FallTriggerInput in;
  in.lstm_alarm = true;
  EXPECT_EQ(t.update(in), kSourceLstm);
  in.lstm_alarm = false;
  EXPECT_EQ(t.update(in), 0);
  p.lstm = false;
  FallTrigger off(p);
  in.lstm_alarm = true;
  EXPECT_EQ(off.update(in), 0);
}

TEST(FallTrigger, SourcesCombine) {
  FallTriggerParams p = only(0.05, 0.05);
  p.lstm = true;
  FallTrigger t(p);
  FallTriggerInput in = walking(Vec3(0.3, 0.0, 0.0), Vec3(0.0, 0.0, 0.0));
  in.lstm_alarm = true;
  for (int k = 0; k < 100; ++k)
    t.update(in);
  EXPECT_EQ(t.sources(), kSourceLstm | kSourceDisplacement | kSourceSpeedGap);
}

TEST(FallTrigger, BadParametersAreNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto message = [](const FallTriggerParams& p) {
    try {
      FallTrigger t(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  FallTriggerParams p;
  p.displacement_m = -0.1;
  EXPECT_EQ(message(p), "trigger.displacement_m must be >= 0 (0: off), got -0.1");
  p = {};
  p.lean_rad = nan;
  EXPECT_NE(message(p).find("lean_rad"), std::string::npos);
  p = {};
  p.displacement_leak_s = -1.0;
  EXPECT_NE(message(p).find("displacement_leak_s must be >= 0 (0: no leak)"), std::string::npos);
  p = {};
  p.support_point_body = Vec2(nan, 0.0);
  EXPECT_NE(message(p).find("support_point"), std::string::npos);
}

TEST(FallTrigger, NonFiniteVelocitiesMarkedFreshDoNotPoisonTheEstimate) {
  // The cycle marks a velocity fresh only when it is finite; a non-finite period passed is
  // guarded against by dt alone.
  FallTrigger t(only(0.12));
  FallTriggerInput in = walking(Vec3(0.3, 0.0, 0.0), Vec3(0.3, 0.0, 0.0));
  in.dt_s = std::numeric_limits<double>::quiet_NaN();
  t.update(in);
  EXPECT_TRUE(t.displacement().allFinite());
}

}  // namespace
}  // namespace walker::control
