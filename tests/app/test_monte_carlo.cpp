// Monte-Carlo fall-prevention runs (app/monte_carlo.hpp): the summary's counts edge by edge on
// made-up runs, and a few real runs on the simulated walker — the same patient whatever the
// controller, the tracking-only walker letting him fall, the shipped controller not, the forces
// within their limits at every cycle.
#include "walker/app/monte_carlo.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace walker::app {
namespace {

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

FallRun made(const std::string& event, double alarm_s, bool fell, double onset_s = kNoTime) {
  FallRun r;
  r.event = event;
  r.event_s = event == "none" ? kNoTime : 10.0;
  r.alarm_s = alarm_s;
  r.fell = fell;
  r.onset_s = onset_s;
  return r;
}

TEST(MonteCarlo, TheSummaryCountsFallsPreventionsAndAlarms) {
  const std::vector<FallRun> runs = {made("fatigue", 11.0, false),     // prevented, alarm
                                     made("stumble", kNoTime, false),  // prevented without an alarm
                                     made("fatigue", 12.0, true, 13.0),  // alarm, fell anyway
                                     made("none", 5.0, false),           // a false alarm
                                     made("none", kNoTime, false)};
  const FallSummary s = summarize(runs, {}, "", 1);
  EXPECT_EQ(s.runs, 5);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_EQ(s.falls, 1);
  EXPECT_EQ(s.prevented, 2);
  EXPECT_EQ(s.alarms, 3);
  EXPECT_EQ(s.false_alarms, 1);
  EXPECT_DOUBLE_EQ(s.mean_lead_s, 1.0);  // without a baseline: before its own loss of balance
  EXPECT_TRUE(s.baseline.empty());
}

TEST(MonteCarlo, AgainstABaselineLeadsAreTakenBeforeItsLossOfBalance) {
  const std::vector<FallRun> runs = {made("fatigue", 11.0, false), made("fatigue", 12.0, false),
                                     made("stumble", kNoTime, true, 20.0),
                                     made("none", kNoTime, false)};
  const std::vector<FallRun> base = {made("fatigue", kNoTime, true, 12.0),
                                     made("fatigue", kNoTime, true, 12.5),
                                     made("stumble", kNoTime, false), made("none", kNoTime, false)};
  const FallSummary s = summarize(runs, base, "tracking", 0);
  EXPECT_EQ(s.baseline_falls, 2);
  EXPECT_EQ(s.prevented_of_baseline_falls, 2);
  EXPECT_EQ(s.caused_falls, 1);
  EXPECT_EQ(s.leads, 2);
  EXPECT_DOUBLE_EQ(s.lead_median_s, 0.75);  // leads 1.0 and 0.5
  EXPECT_DOUBLE_EQ(s.lead_p5_s, 0.525);     // linear between the order statistics
  EXPECT_DOUBLE_EQ(s.mean_lead_s, 0.75);
}

TEST(MonteCarlo, RecordedRunsAreJudgedAtTheImpactAndActivitiesByFallGuard) {
  std::vector<FallRun> runs(4);
  runs[0].source = runs[1].source = runs[2].source = runs[3].source = "SA03 …";
  runs[0].event = runs[1].event = "recorded";
  runs[0].displacement_at_impact_m = 0.05;
  runs[1].displacement_at_impact_m = 0.30;  // beyond the 0.25 m radius
  runs[3].guard_s = 3.0;                    // an activity that entered FALL_GUARD
  const FallSummary s = summarize(runs, {}, "", 0, 0.25);
  EXPECT_EQ(s.impact_runs, 2);
  EXPECT_EQ(s.within_radius, 1);
  EXPECT_DOUBLE_EQ(s.median_displacement_at_impact_m, 0.175);
  EXPECT_EQ(s.activity_runs, 2);
  EXPECT_EQ(s.activity_guard, 1);
}

TEST(MonteCarlo, AnUnknownControllerIsRefusedWithTheKnownOnes) {
  try {
    fallControllerOverrides("psr");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("psr-mpc, mpc, tracking"), std::string::npos);
  }
}

FallRun runOne(const std::string& scenario, const std::string& controller, std::uint64_t seed) {
  std::vector<std::string> o = findScenario(scenario).overrides;
  const std::vector<std::string> c = fallControllerOverrides(controller);
  o.insert(o.end(), c.begin(), c.end());
  WalkerConfig config = loadConfig(kConfig, o);
  config.sim.seed = seed;
  FallRunOptions ro;
  ro.scenario = scenario;
  ro.controller = controller;
  ro.seconds = 60.0;
  return runFallScenario(config, kConfig, ro);
}

TEST(MonteCarlo, TheShippedControllerKeepsThePatientWhomTrackingOnlyLetsFall) {
  // Seeds 100, 102, 103 (tuning seeds): fatigue events the tracking-only walker pulls away from.
  for (const std::uint64_t seed : {100U, 102U, 103U}) {
    const FallRun tracking = runOne("incoordination", "tracking", seed);
    const FallRun product = runOne("incoordination", "psr-mpc", seed);
    ASSERT_TRUE(tracking.completed && product.completed) << tracking.error << product.error;
    // The same patient and event whatever the controller.
    EXPECT_EQ(tracking.event, product.event);
    EXPECT_EQ(tracking.event_s, product.event_s);
    EXPECT_TRUE(tracking.fell) << seed;
    EXPECT_FALSE(product.fell) << seed;
    EXPECT_LT(product.max_relative_displacement_m, 0.25) << seed;
    EXPECT_FALSE(std::isnan(product.guard_s)) << seed;  // it ended in FALL_GUARD's gentle stop
    EXPECT_GT(product.guard_cycles, 0);
    EXPECT_EQ(product.force_violations, 0);
    EXPECT_EQ(tracking.force_violations, 0);
    EXPECT_LE(product.max_force_n, 60.0 + 1e-9);
  }
}

TEST(MonteCarlo, NormalWalkingRaisesNoAlarm) {
  for (const std::uint64_t seed : {11U, 12U}) {
    const FallRun r = runOne("normal", "psr-mpc", seed);
    EXPECT_EQ(r.event, "none");
    EXPECT_TRUE(std::isnan(r.alarm_s)) << seed << ": alarm at " << r.alarm_s;
    EXPECT_FALSE(r.fell);
    EXPECT_EQ(r.force_violations, 0);
  }
}

}  // namespace
}  // namespace walker::app
