// Acceptance on the simulated patient (SPEC §5, issue 5): walk-forward PSR at 0.3 s against
// persistence, constant velocity and AR(2), on seeds that were never used to choose a
// parameter (seeds 1–8 were; docs/psr.md).
#include "walker/predict/psr_evaluation.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "walker/app/psr_config.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/predict/psr_baselines.hpp"

namespace walker::predict {
namespace {

/// Per axis: the world-frame IMU rate, the IR velocity; and the patient phase per cycle.
struct SimRun {
  std::array<std::vector<double>, 3> x, y;
  std::vector<std::uint8_t> walking;
};

SimRun simulate(const std::string& scenario, std::uint64_t seed) {
  const app::ScenarioDefinition& def = app::findScenario(scenario);
  const std::string config = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";
  app::WalkerConfig c = app::loadConfig(config, def.overrides);
  c.sim.seed = seed;
  SimRun run;
  app::runScenario(c, config, scenario, "tracking", 60.0, "", nullptr,
                   [&](const cycle::CycleOutput& out, const sim::TruthRecord& truth) {
                     const telemetry::TelemetryRecord& r = out.record;
                     for (int a = 0; a < 3; ++a) {
                       run.x[a].push_back(r.imu_gyro_world[a]);
                       run.y[a].push_back(r.patient_velocity_measured[a]);
                     }
                     run.walking.push_back(truth.patient_phase == 0 ? 1 : 0);
                   });
  return run;
}

void expectPsrWins(const SimRun& run, bool walking_only, const std::string& what) {
  const WalkForwardOptions o = app::walkForwardOptions(app::PsrConfig{}, 100.0, 0.3);
  const char* axes[] = {"x", "y", "theta"};
  for (int a = 0; a < 3; ++a) {
    const WalkForwardResult r =
        evaluateWalkForward(run.x[a], run.y[a], o,
                            walking_only ? std::span<const std::uint8_t>(run.walking)
                                         : std::span<const std::uint8_t>{});
    const ForecastErrors& e = r.rmse.back();  // 0.3 s
    ASSERT_EQ(r.report_steps.back(), 30);
    const std::string key = what + "_" + axes[a];
    ::testing::Test::RecordProperty(key + "_psr_over_persistence",
                                    std::to_string(e.psr / e.persistence));
    EXPECT_LE(e.psr, 0.5 * e.persistence) << key;
    EXPECT_LT(e.psr, e.constant_velocity) << key;
    EXPECT_LT(e.psr, e.ar2) << key;
  }
}

TEST(PsrEvaluation, BeatsTheBaselinesByHalfOnTheSimulatedPatient) {
  expectPsrWins(simulate("ellipse", 11), false, "ellipse_seed11");
}

TEST(PsrEvaluation, BeatsTheBaselinesByHalfWhileTheIncoordinatedPatientWalks) {
  // Scored while the patient walks (the fall itself — a 1.3 m pendulum, then lying still —
  // is outside what a velocity forecast for following the patient is for); the predictor
  // sees every sample, the fall included. docs/results.md has the whole-run figures too.
  expectPsrWins(simulate("fall", 12), true, "fall_seed12");
}

TEST(PsrEvaluation, TheWalkForwardOnlyEverSeesThePast) {
  // Changing the future of a series must not change any forecast made before it.
  const SimRun run = simulate("ellipse", 13);
  WalkForwardOptions o = app::walkForwardOptions(app::PsrConfig{}, 100.0, 0.3);
  const WalkForwardResult a = evaluateWalkForward(run.x[0], run.y[0], o);
  std::vector<double> y = run.y[0];
  for (std::size_t i = 3000; i < y.size(); ++i)
    y[i] += 0.5;
  const WalkForwardResult b = evaluateWalkForward(run.x[0], y, o);
  for (std::size_t s = 0; s < a.predicted.size(); ++s)
    for (std::size_t i = 0; i < 3000; ++i)
      if (std::isfinite(a.predicted[s][i])) {
        ASSERT_EQ(a.predicted[s][i], b.predicted[s][i]) << i;
      }
  EXPECT_EQ(a.reestimated_at.front(), b.reestimated_at.front());
}

TEST(PsrEvaluation, BaselinesForecastWhatTheyPromise) {
  const std::vector<double> line{1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0};
  std::array<double, 3> out{};
  persistenceForecast(line, out);
  EXPECT_EQ(out[2], 10.0);
  ASSERT_TRUE(constantVelocityForecast(line, 4, out));
  EXPECT_NEAR(out[0], 11.0, 1e-12);
  EXPECT_NEAR(out[2], 13.0, 1e-12);
  // y(n) = 1.8 y(n−1) − 0.9 y(n−2) + 0.1: AR(2) recovers it and iterates it exactly.
  std::vector<double> ar{0.0, 1.0};
  for (int i = 0; i < 200; ++i)
    ar.push_back(1.8 * ar[ar.size() - 1] - 0.9 * ar[ar.size() - 2] + 0.1);
  std::vector<double> past(ar.begin(), ar.end() - 3);
  ASSERT_TRUE(ar2Forecast(past, out));
  for (int h = 0; h < 3; ++h)
    EXPECT_NEAR(out[h], ar[ar.size() - 3 + h], 1e-9);
  const std::vector<double> flat(50, 2.0);
  EXPECT_FALSE(ar2Forecast(flat, out));  // singular: persistence
  EXPECT_EQ(out[0], 2.0);
  std::vector<double> explosive{1.0, 1.1};  // y(n) = 1.5 y(n−1) − 0.2 y(n−2): a root at 1.35
  for (int i = 0; i < 30; ++i)
    explosive.push_back(1.5 * explosive[explosive.size() - 1] -
                        0.2 * explosive[explosive.size() - 2]);
  EXPECT_FALSE(ar2Forecast(explosive, out));  // not stationary: persistence, not divergence
  EXPECT_EQ(out[2], explosive.back());
}

TEST(PsrEvaluation, InvalidOptionsAreRefusedByName) {
  WalkForwardOptions o;
  o.report_steps = {40};
  const std::vector<double> v(100, 0.0);
  EXPECT_THROW(evaluateWalkForward(v, v, o), std::invalid_argument);
  o = {};
  o.psr.history_samples = 10000;
  EXPECT_NE(o.validate().find("psr.history_samples"), std::string::npos);
}

}  // namespace
}  // namespace walker::predict
