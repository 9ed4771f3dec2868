// The risk tier (control/risk_tier.hpp): every edge of NONE ⇄ CAUTION and into FALL_GUARD, its
// sources, its dwell, stale input and the counters (docs/supervisor.md, "Risk tiers").
#include "walker/control/risk_tier.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace walker::control {
namespace {

constexpr double kDt = 0.01;

/// TRACK, a fresh IMU, nothing wrong.
RiskInput tracking() {
  RiskInput in;
  in.dt_s = kDt;
  in.acting = true;
  in.imu_fresh = true;
  in.lean_rad = 0.1;
  in.lean_valid = true;
  return in;
}

int cyclesFor(double s) {
  return static_cast<int>(std::lround(s / kDt));
}

TEST(RiskTier, NothingRaisesNoTier) {
  RiskTier r(CautionParams{});
  for (int k = 0; k < 1000; ++k)
    EXPECT_EQ(r.update(tracking()), Tier::kNone);
  EXPECT_EQ(r.sources(), 0);
  EXPECT_EQ(r.cautionEntries(), 0u);
}

TEST(RiskTier, NoneToCautionOnThePredictorsCautionAlarm) {
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.caution_alarm = true;
  EXPECT_EQ(r.update(in), Tier::kCaution);
  EXPECT_EQ(r.sources(), kSourceLstm);
  EXPECT_EQ(r.cautionEntries(), 1u);
  // Held while the alarm holds, however long.
  for (int k = 0; k < 500; ++k)
    EXPECT_EQ(r.update(in), Tier::kCaution);
  EXPECT_EQ(r.cautionEntries(), 1u);
}

TEST(RiskTier, CautionLastsItsMinimumDwellThenEndsByItself) {
  CautionParams p;
  p.min_dwell_s = 1.0;
  RiskTier r(p);
  RiskInput in = tracking();
  in.caution_alarm = true;
  r.update(in);  // raised at t = 0
  in.caution_alarm = false;
  // The alarm went at once: CAUTION stays until it has lasted 1 s.
  for (int k = 1; k < cyclesFor(1.0); ++k)
    ASSERT_EQ(r.update(in), Tier::kCaution) << "cycle " << k;
  EXPECT_EQ(r.sources(), kSourceLstm);  // the last sources stay named while it dwells
  EXPECT_EQ(r.update(in), Tier::kNone);
  EXPECT_EQ(r.sources(), 0);
  EXPECT_EQ(r.cautionExits(), 1u);
  // A new alarm is a new entry.
  in.caution_alarm = true;
  EXPECT_EQ(r.update(in), Tier::kCaution);
  EXPECT_EQ(r.cautionEntries(), 2u);
}

TEST(RiskTier, CautionPastItsDwellEndsTheCycleItsLastSourceEnds) {
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.caution_alarm = true;
  for (int k = 0; k < 300; ++k)
    r.update(in);
  in.caution_alarm = false;
  EXPECT_EQ(r.update(in), Tier::kNone);
}

TEST(RiskTier, AStaleOrNonFiniteImuEndsCautionAtOnce) {
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.caution_alarm = true;
  r.update(in);
  in.imu_fresh = false;  // the cycle saw a NaN sample, or none within the timeout
  EXPECT_EQ(r.update(in), Tier::kNone);
  EXPECT_EQ(r.sources(), 0);
  // Nor can it be raised without a fresh IMU, even by a source that is not the IMU's.
  CautionParams p;
  p.lag_m = 0.05;
  RiskTier lag(p);
  in.lag_m = 0.2;
  EXPECT_EQ(lag.update(in), Tier::kNone);
}

TEST(RiskTier, OutsideTrackAndActiveNothingIsRaised) {
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.caution_alarm = true;
  in.acting = false;  // IDLE, SAFE_STOP, or a stop phase
  EXPECT_EQ(r.update(in), Tier::kNone);
  in.acting = true;
  EXPECT_EQ(r.update(in), Tier::kCaution);
  in.acting = false;  // a stop while in CAUTION: the tier ends with the mode
  EXPECT_EQ(r.update(in), Tier::kNone);
  EXPECT_EQ(r.cautionExits(), 1u);
}

TEST(RiskTier, EachContextSourceRaisesCautionAtItsOwnThreshold) {
  CautionParams p;
  p.lstm = false;
  p.lag_m = 0.05;
  p.speed_gap_mps = 0.08;
  p.lean_rad = 0.4;
  struct Case {
    double lag, gap, lean;
    std::uint8_t want;
  };
  for (const Case c :
       {Case{0.04, 0.0, 0.1, 0}, Case{0.06, 0.0, 0.1, kSourceDisplacement},
        Case{0.0, 0.09, 0.1, kSourceSpeedGap}, Case{0.0, 0.0, 0.41, kSourceLean},
        Case{0.06, 0.09, 0.41, kSourceDisplacement | kSourceSpeedGap | kSourceLean}}) {
    RiskTier r(p);
    RiskInput in = tracking();
    in.caution_alarm = true;  // disabled: not a source
    in.lag_m = c.lag;
    in.speed_gap_mps = c.gap;
    in.lean_rad = c.lean;
    r.update(in);
    EXPECT_EQ(r.cautionSources(), c.want) << c.lag << " " << c.gap << " " << c.lean;
    EXPECT_EQ(r.tier(), c.want ? Tier::kCaution : Tier::kNone);
  }
}

TEST(RiskTier, AThresholdOfZeroDisablesItsSourceAndAnInvalidLeanIsNoLean) {
  RiskTier r(CautionParams{});  // lag, gap and lean off by default
  RiskInput in = tracking();
  in.lag_m = 1.0;
  in.speed_gap_mps = 1.0;
  in.lean_rad = 1.5;
  EXPECT_EQ(r.update(in), Tier::kNone);
  CautionParams p;
  p.lean_rad = 0.3;
  RiskTier lean(p);
  in.lean_valid = false;  // a predictor just reset: its tilt is not known
  EXPECT_EQ(lean.update(in), Tier::kNone);
}

TEST(RiskTier, InActiveTheLagAndTheSpeedGapRaiseNoTier) {
  CautionParams p;
  p.lag_m = 0.05;
  p.speed_gap_mps = 0.05;
  RiskTier r(p);
  RiskInput in = tracking();
  in.leading = true;  // ACTIVE: the patient leads
  in.lag_m = 0.5;
  in.speed_gap_mps = 0.5;
  in.guard_sources = kSourceDisplacement;  // nor does the trigger's lag
  EXPECT_EQ(r.update(in), Tier::kNone);
  in.caution_alarm = true;  // the predictor does
  EXPECT_EQ(r.update(in), Tier::kCaution);
  EXPECT_EQ(r.sources(), kSourceLstm);
}

TEST(RiskTier, FallGuardsEvidenceWithoutFallGuardIsAtLeastCaution) {
  // supervisor.fall_guard = false: the trigger fires, the mode stays TRACK; the walker eases.
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.guard_sources = kSourceLstm;
  EXPECT_EQ(r.update(in), Tier::kCaution);
  EXPECT_EQ(r.sources(), kSourceLstm);
}

TEST(RiskTier, TheFallGuardModeIsTheFallGuardTierCountedBySource) {
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.caution_alarm = true;
  r.update(in);  // CAUTION first, as a fall usually comes
  in.guard_mode = true;
  in.guard_sources = kSourceLstm | kSourceDisplacement;
  EXPECT_EQ(r.update(in), Tier::kFallGuard);
  EXPECT_EQ(r.sources(), kSourceLstm | kSourceDisplacement);
  EXPECT_EQ(r.fallGuardEntries(), 1u);
  EXPECT_EQ(r.cautionExits(), 1u);
  // It stays while the mode does, whatever the sources do.
  in.guard_sources = 0;
  in.caution_alarm = false;
  in.imu_fresh = false;
  for (int k = 0; k < 100; ++k)
    EXPECT_EQ(r.update(in), Tier::kFallGuard);
  EXPECT_EQ(r.fallGuardEntries(), 1u);
  const auto& by = r.fallGuardEntriesBySource();
  EXPECT_EQ(by[0], 1u);  // lstm
  EXPECT_EQ(by[1], 1u);  // displacement
  EXPECT_EQ(by[2], 0u);
  EXPECT_EQ(by[3], 0u);
  // The session ends (IDLE): no tier.
  in.guard_mode = false;
  in.acting = false;
  EXPECT_EQ(r.update(in), Tier::kNone);
}

TEST(RiskTier, ResetStartsASessionWithNoTierAndKeepsTheCounters) {
  RiskTier r(CautionParams{});
  RiskInput in = tracking();
  in.caution_alarm = true;
  r.update(in);
  r.reset();
  EXPECT_EQ(r.tier(), Tier::kNone);
  EXPECT_EQ(r.sources(), 0);
  EXPECT_EQ(r.cautionEntries(), 1u);
}

TEST(RiskTier, BadParametersAreRefusedNamingTheField) {
  auto message = [](const CautionParams& p) {
    try {
      RiskTier r(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CautionParams p;
  p.lag_m = -0.1;
  EXPECT_NE(message(p).find("caution.lag_m"), std::string::npos);
  p = {};
  p.speed_gap_mps = nan;
  EXPECT_NE(message(p).find("caution.speed_gap_mps"), std::string::npos);
  p = {};
  p.lean_rad = -1.0;
  EXPECT_NE(message(p).find("caution.lean_rad"), std::string::npos);
  p = {};
  p.min_dwell_s = 100.0;
  EXPECT_NE(message(p).find("caution.min_dwell_s"), std::string::npos);
  EXPECT_EQ(toString(Tier::kCaution), std::string("caution"));
  EXPECT_EQ(toString(Tier::kFallGuard), std::string("fall_guard"));
}

}  // namespace
}  // namespace walker::control
