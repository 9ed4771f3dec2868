// The real-time PSR predictor: local linear prediction (eq. 16–18), its fallbacks, the blend
// with persistence, and that push + predict allocate nothing.
#include "walker/predict/psr_predictor.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "alloc_counter.hpp"
#include "test_series.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"
#include "walker/util/rng.hpp"

namespace walker::predict {
namespace {

double stddev(const std::vector<double>& v) {
  double m = 0.0;
  for (const double x : v)
    m += x;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (const double x : v)
    s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

TEST(PsrPredictor, HenonOneStepErrorIsBelowOnePercentOfTheStd) {
  // Acceptance: the Hénon map's x, embedded with its own τ = 1, k = 2, history of 2000 samples.
  const std::vector<double> x = test::henonX(3000);
  PsrOptions o;
  o.history_samples = 2000;
  o.blend_alpha = 0.0;  // the local linear map alone
  PsrAxisPredictor<2048> p(o, /*univariate=*/true);
  ASSERT_TRUE(p.setEmbedding({1, 2}));
  double sum2 = 0.0;
  int n = 0;
  std::array<double, 1> next{};
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    p.push(x[i], x[i]);
    if (i < 2000) continue;
    ASSERT_EQ(p.predict(next).status, PsrStatus::kPredicted);
    sum2 += (next[0] - x[i + 1]) * (next[0] - x[i + 1]);
    ++n;
  }
  const double relative = std::sqrt(sum2 / n) / stddev(x);
  RecordProperty("henon_one_step_rmse_over_std", std::to_string(relative));
  EXPECT_LE(relative, 0.01);
}

/// A gait-like velocity: a mean walking speed, a 1.9 Hz oscillation and sensor noise; the
/// companion is its (noisy) phase-shifted derivative, like a trunk angular rate.
struct Gait {
  std::vector<double> x, y;
};
Gait gait(int n, double noise, std::uint64_t seed) {
  util::Rng rng(seed);
  Gait g;
  const double w = 2 * std::numbers::pi * 1.9;
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i;
    g.y.push_back(0.3 + 0.05 * std::sin(w * t) + noise * rng.normal());
    g.x.push_back(0.2 * std::cos(w * t) + 0.01 * rng.normal());
  }
  return g;
}

TEST(PsrPredictor, BothMultiStepMethodsBeatPersistenceOnAGaitOscillation) {
  const Gait g = gait(1500, 0.005, 1);
  for (const PsrMultiStep method : {PsrMultiStep::kDirect, PsrMultiStep::kIterated}) {
    PsrOptions o;
    o.fit.method = method;
    o.blend_alpha = 0.0;
    PsrAxisPredictor<512> p(o);
    ASSERT_TRUE(p.setEmbedding({13, 3}));
    std::array<double, 30> out{};
    double e_psr = 0.0, e_persist = 0.0;
    int n = 0;
    for (int i = 0; i + 30 < 1500; ++i) {
      p.push(g.x[i], g.y[i]);
      if (i < 500) continue;
      ASSERT_EQ(p.predict(out).status, PsrStatus::kPredicted) << toString(method);
      e_psr += std::pow(out[29] - g.y[i + 30], 2);
      e_persist += std::pow(g.y[i] - g.y[i + 30], 2);
      ++n;
    }
    const double ratio = std::sqrt(e_psr / e_persist);
    RecordProperty(std::string("ratio_") + toString(method), std::to_string(ratio));
    EXPECT_LT(ratio, 0.3) << toString(method);
  }
}

TEST(PsrPredictor, PersistenceWhileTheHistoryIsShortOrWithoutEmbedding) {
  PsrOptions o;
  PsrAxisPredictor<512> p(o);
  std::array<double, 30> out{};
  EXPECT_EQ(p.predict(out).status, PsrStatus::kNoEmbedding);
  EXPECT_EQ(out[0], 0.0);  // nothing seen yet: zero velocity
  ASSERT_TRUE(p.setEmbedding({20, 3}));
  const Gait g = gait(400, 0.005, 2);
  for (int i = 0; i < 90; ++i)
    p.push(g.x[i], g.y[i]);
  const PsrAxisResult r = p.predict(out);
  EXPECT_EQ(r.status, PsrStatus::kShortHistory);
  EXPECT_TRUE(r.fellBack());
  EXPECT_EQ(r.persistence_weight, 1.0);
  for (const double v : out)
    EXPECT_EQ(v, g.y[89]);
  for (int i = 90; i < 400; ++i)
    p.push(g.x[i], g.y[i]);
  EXPECT_EQ(p.predict(out).status, PsrStatus::kPredicted);
}

TEST(PsrPredictor, AConstantSeriesIsIllConditionedAndPredictsItself) {
  PsrAxisPredictor<512> p(PsrOptions{});
  ASSERT_TRUE(p.setEmbedding({5, 2}));
  for (int i = 0; i < 400; ++i)
    p.push(0.1 * std::sin(0.3 * i), 0.42);  // the patient stands still, exactly
  std::array<double, 30> out{};
  EXPECT_EQ(p.predict(out).status, PsrStatus::kIllConditioned);
  for (const double v : out)
    EXPECT_EQ(v, 0.42);
}

TEST(PsrPredictor, HugeValuesNeverYieldANonFiniteForecast) {
  // Squares of 1e200 overflow: whatever the fit makes of it, the output is finite.
  PsrAxisPredictor<512> p(PsrOptions{}, true);
  ASSERT_TRUE(p.setEmbedding({1, 2}));
  util::Rng rng(5);
  for (int i = 0; i < 400; ++i) {
    const double v = 1e200 * (1.0 + rng.normal());
    p.push(v, v);
  }
  std::array<double, 30> out{};
  const PsrAxisResult r = p.predict(out);
  for (const double v : out)
    EXPECT_TRUE(std::isfinite(v)) << toString(r.status);
}

TEST(PsrPredictor, ForecastsStayWithinWhatTheNeighboursDid) {
  // Every forecast step lies within the range of the neighbours' successors, so it can never
  // exceed the history's own extremes (the reference handed to the MPC stays physical).
  const Gait g = gait(1000, 0.01, 9);
  PsrOptions o;
  o.blend_alpha = 0.0;
  PsrAxisPredictor<512> p(o);
  ASSERT_TRUE(p.setEmbedding({13, 3}));
  std::array<double, 30> out{};
  for (int i = 0; i < 1000; ++i) {
    p.push(g.x[i], g.y[i]);
    if (p.predict(out).status != PsrStatus::kPredicted) continue;
    const auto y = p.history().y();
    const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
    for (const double v : out) {
      ASSERT_GE(v, *lo);
      ASSERT_LE(v, *hi);
    }
  }
}

TEST(PsrPredictor, NonFiniteSamplesAreDroppedAndCounted) {
  PsrAxisPredictor<512> p(PsrOptions{});
  EXPECT_TRUE(p.push(0.1, 0.2));
  EXPECT_FALSE(p.push(std::nan(""), 0.2));
  EXPECT_FALSE(p.push(0.1, std::numeric_limits<double>::infinity()));
  EXPECT_EQ(p.size(), 1u);
  EXPECT_EQ(p.dropped(), 2u);
  EXPECT_EQ(p.history().y().back(), 0.2);
}

TEST(PsrPredictor, InvalidEmbeddingsAreRefusedAndTheOldOneKept) {
  PsrOptions o;
  o.history_samples = 100;
  PsrAxisPredictor<512> p(o);
  EXPECT_TRUE(p.setEmbedding({10, 3}));
  EXPECT_FALSE(p.setEmbedding({0, 3}));
  EXPECT_FALSE(p.setEmbedding({10, 0}));
  EXPECT_FALSE(p.setEmbedding({10, kPsrMaxDimension + 1}));
  EXPECT_FALSE(p.setEmbedding({50, 3}));  // (k−1)τ = 100 does not fit in 100 samples
  EXPECT_EQ(p.embedding(), (PsrEmbedding{10, 3}));
}

TEST(PsrPredictor, TheBlendTurnsToPersistenceWhenPsrForecastsWorse) {
  // An oscillation that suddenly stops: the history's analogues are all oscillating, so PSR
  // keeps forecasting swings that no longer come (until the flat stretch has analogues of its
  // own), and the tracked errors shift the weight to persistence within ~30 samples; while
  // the gait oscillates, PSR carries the forecast.
  PsrAxisPredictor<512> p(PsrOptions{});
  ASSERT_TRUE(p.setEmbedding({13, 3}));
  const Gait g = gait(800, 0.002, 4);
  std::array<double, 30> out{};
  PsrAxisResult r;
  for (int i = 0; i < 800; ++i) {
    p.push(g.x[i], g.y[i]);
    r = p.predict(out);
  }
  EXPECT_EQ(r.status, PsrStatus::kPredicted);
  EXPECT_LT(r.persistence_weight, 0.3);
  util::Rng rng(8);
  for (int i = 0; i < 45; ++i) {
    p.push(0.01 * rng.normal(), 0.3 + 0.002 * rng.normal());  // the gait stops: flat
    r = p.predict(out);
  }
  EXPECT_GT(p.psrError(9), p.persistenceError(9));
  EXPECT_GT(r.persistence_weight, 0.5);
}

TEST(PsrPredictor, PushAndPredictOfThreeAxesAllocateNothing) {
  for (const PsrMultiStep method : {PsrMultiStep::kDirect, PsrMultiStep::kIterated}) {
    PsrOptions o;
    o.fit.method = method;
    PsrParameters params;
    params.axes = {PsrEmbedding{13, 3}, PsrEmbedding{20, 4}, PsrEmbedding{25, 2}};
    params.valid = {true, true, true};
    auto p = std::make_unique<PsrVelocityPredictor<400>>(o, params);
    const Gait g = gait(600, 0.01, 3);
    std::array<Vec3, 30> horizon{};
    std::uint64_t allocations = 0;
    {
      test::AllocationCounter counter;
      for (int i = 0; i < 600; ++i) {
        p->push(Vec3(g.x[i], -g.x[i], 0.5 * g.x[i]), Vec3(g.y[i], 0.5 * g.y[i], -g.y[i]));
        p->predict(horizon);
      }
      p->apply(params);
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0u) << toString(method);
    EXPECT_FALSE(p->predict(horizon).fell_back);
  }
}

TEST(PsrPredictor, VelocityPredictorFlagsTheAxisThatFellBack) {
  PsrParameters params;
  params.axes = {PsrEmbedding{13, 3}, PsrEmbedding{13, 3}, PsrEmbedding{13, 3}};
  params.valid = {true, true, false};  // no embedding for θ yet
  auto p = std::make_unique<PsrVelocityPredictor<400>>(PsrOptions{}, params);
  const Gait g = gait(500, 0.01, 6);
  for (int i = 0; i < 500; ++i)
    p->push(Vec3(g.x[i], g.x[i], g.x[i]), Vec3(g.y[i], g.y[i], 0.3));
  std::array<Vec3, 30> horizon{};
  const PsrVelocityPrediction r = p->predict(horizon);
  EXPECT_TRUE(r.fell_back);
  EXPECT_EQ(r.axes[0].status, PsrStatus::kPredicted);
  EXPECT_EQ(r.axes[2].status, PsrStatus::kNoEmbedding);
  EXPECT_EQ(horizon[29].z(), 0.3);  // persistence of the last ω
  params.valid[2] = true;
  EXPECT_EQ(p->apply(params), 3);
}

TEST(PsrPredictor, WorldAngularRateRotatesByTheImuAttitude) {
  // A yaw of 90°: a body-x (roll) rate is a world-y rate.
  const Vec3 w = worldAngularRate(Vec3(1.0, 0.0, 0.0), Vec3(0.0, 0.0, std::numbers::pi / 2));
  EXPECT_NEAR(w.x(), 0.0, 1e-12);
  EXPECT_NEAR(w.y(), 1.0, 1e-12);
  EXPECT_NEAR(w.z(), 0.0, 1e-12);
  // Level and unrotated: unchanged.
  EXPECT_TRUE(worldAngularRate(Vec3(0.1, 0.2, 0.3), Vec3::Zero()).isApprox(Vec3(0.1, 0.2, 0.3)));
}

TEST(PsrPredictor, OptionsAreValidatedByName) {
  PsrOptions o;
  EXPECT_TRUE(o.validate().empty());
  o.fit.neighbours = 2;
  EXPECT_NE(o.validate().find("neighbours"), std::string::npos);
  o = {};
  o.blend_alpha = 1.0;
  EXPECT_NE(o.validate().find("blend_alpha"), std::string::npos);
  o = {};
  o.min_history_samples = 1000;
  EXPECT_NE(o.validate().find("min_history_samples"), std::string::npos);
}

}  // namespace
}  // namespace walker::predict
